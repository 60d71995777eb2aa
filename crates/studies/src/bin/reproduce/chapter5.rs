//! `reproduce chapter5`: the switched robust controller's 50 gains tuned by
//! BBO on a trial's stride ([`studies::chapter5`]).
//!
//! Usage: `reproduce chapter5 [--input FILE --mass KG [--side L|R]
//! [--markers ...] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]] [--stride K] [--overground|--treadmill]
//! [--trials N] [--generations G] [--population P] [--first-seed S]
//! [--evaluate-only] [--gains FILE.json]... [--method ros2|ros34pw2]
//! [--tolerance-scale X] [--max-step S] [--switch-location S]
//! [--knee-tolerance J] [--jacobian-every N] [--fixed-steps N]
//! [--check-integration] [--no-heel-leveling] [--friction-smoothing V]
//! [--mass-scale S] [--physics as-built|chapter5|limited] [--controller-rate HZ] [--gain-blend-us US]`. Defaults are the thesis' (bundled trial, first
//! stride, 5 trials, 50 x 200). Each trial checkpoints to
//! `target/reproduce/chapter5-checkpoints/` and resumes from there; the
//! outputs go to `target/reproduce/chapter5/`, replaced whole only when a
//! run succeeds.

use std::error::Error;
use std::path::PathBuf;

use controllers::hip::Method;
use studies::chapter5::{Config, PhysicsChoice};
use studies::report::output_dir;

use crate::chapter4::{any_side, trial_flag, trial_spec};

const USAGE: &str = "usage: reproduce chapter5 [--input FILE --mass KG [--side L|R] [--markers ...] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]] [--stride K] [--overground|--treadmill] [--trials N] [--generations G] [--population P] [--first-seed S] [--evaluate-only] [--gains FILE.json]... [--tolerance-scale X] [--method ros2|ros34pw2] [--max-step S] [--switch-location S] [--knee-tolerance J] [--jacobian-every N] [--fixed-steps N] [--check-integration] [--no-heel-leveling] [--friction-smoothing V] [--mass-scale S] [--physics as-built|chapter5|limited] [--controller-rate HZ] [--gain-blend-us US]";

/// `value` parsed as the option `flag` needs.
fn parsed<T: std::str::FromStr>(flag: &str, value: String) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    value.parse().map_err(|e| format!("{flag} {value}: {e}"))
}

fn parse(args: &[String]) -> Result<Config, Box<dyn Error>> {
    let mut c = Config::default();
    let mut input = (None, None, any_side());
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().cloned().ok_or_else(|| format!("{flag} needs a value"));
        if trial_flag(flag, &mut value, &mut input)? {
            continue;
        }
        match flag.as_str() {
            "--stride" => c.stride.stride = parsed(flag, value()?)?,
            "--overground" => c.stride.overground = Some(true),
            "--treadmill" => c.stride.overground = Some(false),
            "--trials" => c.trials = parsed(flag, value()?)?,
            "--generations" => c.generations = parsed(flag, value()?)?,
            "--population" => c.population = parsed(flag, value()?)?,
            "--first-seed" => c.first_seed = parsed(flag, value()?)?,
            "--evaluate-only" => c.evaluate_only = true,
            "--jacobian-every" => c.jacobian_every = Some(parsed(flag, value()?)?),
            "--fixed-steps" => c.fixed_substeps = Some(parsed(flag, value()?)?),
            "--tolerance-scale" => c.tolerance_scale = parsed(flag, value()?)?,
            "--max-step" => c.max_step_s = Some(parsed(flag, value()?)?),
            "--switch-location" => c.switch_location_s = Some(parsed(flag, value()?)?),
            "--knee-tolerance" => c.knee_tolerance_j = Some(parsed(flag, value()?)?),
            "--method" => {
                c.method = match value()?.as_str() {
                    "ros2" => Method::Ros2,
                    "ros34pw2" => Method::Ros34pw2,
                    other => {
                        return Err(format!("--method {other}: expected ros2 or ros34pw2").into());
                    }
                }
            }
            "--gains" => c.gains_files.push(PathBuf::from(value()?)),
            "--check-integration" => c.check_integration = true,
            "--no-heel-leveling" => c.stride.heel_leveling = false,
            "--friction-smoothing" => c.stride.friction_smoothing_m_per_s = parsed(flag, value()?)?,
            "--mass-scale" => c.mass_scale = Some(parsed(flag, value()?)?),
            "--controller-rate" => c.controller_rate_hz = Some(parsed(flag, value()?)?),
            "--gain-blend-us" => c.gain_blend_us = Some(parsed(flag, value()?)?),
            "--physics" => c.physics = parse_physics(&value()?)?,
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            other => return Err(format!("unknown argument `{other}`; {USAGE}").into()),
        }
    }
    if let Some(trial) = trial_spec(input)? {
        c.trial = trial;
    }
    Ok(c)
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let mut config = parse(args).map_err(crate::usage)?;
    let out_dir = output_dir("chapter5");
    // Checkpoints outlive a run's outputs, which a run replaces whole: they
    // are kept beside the output folder.
    let checkpoints = out_dir.with_file_name("chapter5-checkpoints");
    std::fs::create_dir_all(&checkpoints)?;
    config.checkpoint_dir = Some(checkpoints);
    config.previous_summary = Some(out_dir.join("summary.json"));
    if config.check_integration {
        // The check writes beside the run it checks (no summary of its own).
        std::fs::create_dir_all(&out_dir)?;
        let report = studies::chapter5::run(&config)?;
        report.write(&out_dir)?;
        print_table(&report.tables_md);
        return Ok(());
    }
    let inputs = crate::input_files(args, Some(config.trial.resolved_path()));
    crate::staged_run("chapter5", args, &inputs, |dir, shown| {
        let report = studies::chapter5::run(&config)?;
        report.write(dir)?;
        let mut table = report.tables_md.clone();
        if let Some(summary) = &report.summary {
            studies::diagnostic::print_all("chapter5", &summary.diagnostics);
            table.push_str(&format!("wrote {} ({:.1} s)\n", shown.display(), summary.wall_time_s));
        }
        Ok(table)
    })
}

#[expect(clippy::print_stdout, reason = "the integration check prints its table")]
fn print_table(table: &str) {
    print!("{table}");
}

/// The `--physics` value of the Chapter V commands: `as-built`, `chapter5`
/// or `limited`.
pub(crate) fn parse_physics(value: &str) -> Result<PhysicsChoice, crate::Usage> {
    match value {
        "as-built" => Ok(PhysicsChoice::AsBuilt),
        "chapter5" => Ok(PhysicsChoice::Chapter5),
        "limited" => Ok(PhysicsChoice::Limited),
        other => {
            Err(crate::Usage(format!("--physics: `{other}` is not as-built, chapter5 or limited")))
        }
    }
}

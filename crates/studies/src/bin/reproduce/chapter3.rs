//! `reproduce chapter3`: arguments -> [`studies::chapter3::Config`] -> run
//! -> write -> table (the study is `studies::chapter3`).
//!
//! ```text
//! reproduce chapter3 [--csv FILE | --input FILE --mass KG [--side R|L | --markers ...] [--stride K | --strides LIST] [--max-gap N]] [--quick] [--seed N]
//! ```
//!
//! Input stride: `--csv FILE` (columns `time_s`, `knee_angle_rad`,
//! `knee_moment_nm`), or heel-strike stride K (from 1; default the first
//! complete one) of the trial `--input FILE --mass KG` by its inverse
//! dynamics; otherwise the thesis' CC stride when `REGEN_LEG_DATA_DIR` is
//! set, else the bundled CSU trial's first stride. `--quick` shrinks the BBO
//! to 40 x 20 (a smoke test). Outputs (atomic) under
//! `target/reproduce/chapter3/`: `summary.json`, one CSV per simulation and
//! per BBO history, SVG figures like thesis Figures 16-29, `table.txt`,
//! `index.html`; the table is printed too.
//!
//! `--strides LIST` (`1-3,7`; the bundled trial without `--input`) runs the
//! study on each of those heel-strike strides, reading only the record
//! around them ([`studies::chapter3::run_strides`]); the per-stride outputs
//! are one CSV per kind (`knee_strides.csv`, `simulation_totals.csv`,
//! `simulations.csv`, `bbo_histories.csv`) beside `summary.json`,
//! `table.txt` and `charge_gain_per_stride.svg`.

use std::error::Error;
use std::path::PathBuf;

use studies::chapter3::{Config, StrideSource, StridesConfig, run as run_study, run_strides};

const USAGE: &str = "usage: reproduce chapter3 [--csv FILE | --input FILE --mass KG [--side R|L | --markers GTRO,LEK,LM,HEE,MT5,SHO] [--stride K | --strides LIST] [--max-gap N]] [--quick] [--seed N]";

/// What the command runs: the study on one stride, or on several.
enum Command {
    One(Config),
    Strides(StridesConfig),
}

fn parse_args(args: &[String]) -> Result<Command, Box<dyn Error>> {
    let mut trial = crate::TrialArgs::default();
    let mut csv: Option<PathBuf> = None;
    let mut stride: Option<usize> = None;
    let mut strides: Option<Vec<usize>> = None;
    let mut config = Config::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if trial.take(a, &mut it)? {
            continue;
        }
        match a.as_str() {
            "--csv" => csv = Some(PathBuf::from(it.next().ok_or("`--csv` needs a file")?)),
            "--stride" => {
                let v = it.next().ok_or("`--stride` needs a number")?;
                stride =
                    Some(v.parse().map_err(|_| format!("--stride: `{v}` is not a whole number"))?);
            }
            "--strides" => {
                let v = it.next().ok_or("`--strides` needs a value")?;
                strides = Some(crate::parse_stride_list(v)?);
            }
            "--quick" => config.quick = true,
            "--seed" => {
                let v = it.next().ok_or("`--seed` needs a number")?;
                config.seed =
                    v.parse().map_err(|_| format!("--seed: `{v}` is not a whole number"))?;
            }
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            other => return Err(format!("chapter3: unknown argument `{other}`; {USAGE}").into()),
        }
    }
    if let Some(strides) = strides {
        if csv.is_some() || stride.is_some() {
            return Err("chapter3: --strides selects strides of a trial (--input FILE --mass KG, or the bundled trial); it excludes --csv and --stride".into());
        }
        return Ok(Command::Strides(StridesConfig {
            trial: trial.spec()?,
            strides,
            quick: config.quick,
            seed: config.seed,
        }));
    }
    let with_trial = trial.has_input()
        || trial.side.is_some()
        || trial.markers.is_some()
        || trial.max_gap.is_some()
        || stride.is_some();
    config.stride = match (csv, with_trial) {
        (Some(_), true) => {
            return Err("chapter3: --csv and --input (or its options) exclude each other".into());
        }
        (Some(path), false) => StrideSource::Csv { path },
        (None, true) => StrideSource::Trial { trial: trial.spec()?, stride },
        (None, false) => StrideSource::Auto,
    };
    Ok(Command::One(config))
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let config = match parse_args(args).map_err(crate::usage)? {
        Command::One(config) => config,
        Command::Strides(config) => {
            let inputs = crate::input_files(args, Some(config.trial.resolved_path()));
            return crate::staged_run("chapter3", args, &inputs, |dir, shown| {
                let report = run_strides(&config, dir)?;
                report.write(dir)?;
                Ok(report.table(shown))
            });
        }
    };
    let default = match &config.stride {
        StrideSource::Trial { trial, .. } => Some(trial.resolved_path()),
        _ => None,
    };
    let inputs = crate::input_files(args, default);
    crate::staged_run("chapter3", args, &inputs, |dir, shown| {
        let report = run_study(&config)?;
        report.write(dir)?;
        Ok(report.table(shown))
    })
}

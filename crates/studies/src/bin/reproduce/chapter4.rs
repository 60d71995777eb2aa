//! `reproduce chapter4`: the contact model fitted to every stride
//! ([`studies::chapter4`]).
//!
//! Usage: `reproduce chapter4 [--input FILE --mass KG [--side L|R]
//! [--markers HIP,KNEE,ANKLE,HEEL,TOE[,TRUNK]] [--max-gap N]
//! [--marker-map FILE.json] [--hip-substitute harrington2007]
//! [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME] [--strides LIST]]
//! [--seeds N] [--table-viii-threshold]`. Without `--input` it fits the
//! thesis' datasets. `--strides 1-3,7` fits only those heel-strike strides
//! of the trial (each as its HS-HS window and the TO-TO window from its toe
//! off), reading only the record around them. Writes under
//! `target/reproduce/chapter4/`.

use std::error::Error;
use std::path::PathBuf;

use studies::chapter4::Config;
use studies::trial::TrialSpec;

const USAGE: &str = "usage: reproduce chapter4 [--input FILE --mass KG [--side L|R] [--markers A,B,C,D,E[,F]] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME] [--strides LIST]] [--seeds N] [--table-viii-threshold]";

/// The trial options shared by chapters 4 and 5: `--input`, `--mass`,
/// `--side`, `--markers`, `--max-gap`, and for C3D `--marker-map`,
/// `--hip-substitute`, `--heel-substitute`. Returns `false` for another flag.
pub(crate) fn trial_flag(
    flag: &str,
    value: &mut dyn FnMut() -> Result<String, String>,
    input: &mut (Option<PathBuf>, Option<f64>, TrialSpec),
) -> Result<bool, Box<dyn Error>> {
    match flag {
        "--input" => input.0 = Some(PathBuf::from(value()?)),
        "--mass" => input.1 = Some(value()?.parse().map_err(|e| format!("--mass: {e}"))?),
        "--side" => input.2.side = Some(value()?),
        "--markers" => input.2.markers = Some(value()?.split(',').map(str::to_owned).collect()),
        "--max-gap" => {
            input.2.max_gap_frames = value()?.parse().map_err(|e| format!("--max-gap: {e}"))?;
        }
        "--trunk-marker" => input.2.trunk_marker = Some(value()?),
        "--marker-map" => input.2.marker_map = Some(PathBuf::from(value()?)),
        "--hip-substitute" => {
            let v = value()?;
            input.2.hip_substitute = Some(
                studies::trial::HipSubstituteSpec::parse(&v)
                    .ok_or_else(|| format!("--hip-substitute: `{v}`, expected harrington2007"))?,
            );
        }
        "--heel-substitute" => {
            let v = value()?;
            input.2.heel_substitute =
                Some(studies::trial::HeelOffsets::parse(&v).ok_or_else(|| {
                    format!(
                        "--heel-substitute: `{v}`, expected {}",
                        studies::trial::HEEL_SUBSTITUTE_FORMAT
                    )
                })?);
        }
        _ => return Ok(false),
    }
    Ok(true)
}

/// The trial options before parsing: side detected.
pub(crate) fn any_side() -> TrialSpec {
    TrialSpec { side: None, ..TrialSpec::bundled() }
}

/// The trial of the shared options: `None` (the study's default data)
/// without `--input`.
pub(crate) fn trial_spec(
    input: (Option<PathBuf>, Option<f64>, TrialSpec),
) -> Result<Option<TrialSpec>, Box<dyn Error>> {
    let (path, mass, base) = input;
    match (path, mass) {
        (Some(path), Some(body_mass_kg)) => {
            let side = base.side.clone();
            Ok(Some(TrialSpec { path: Some(path), body_mass_kg, side, ..base }))
        }
        (Some(_), None) => Err("--input needs --mass KG".into()),
        (None, Some(_)) => Err("--mass needs --input FILE".into()),
        (None, None) if base != any_side() => {
            Err("--side, --markers, --max-gap and the C3D marker options need --input FILE".into())
        }
        (None, None) => Ok(None),
    }
}

fn parse(args: &[String]) -> Result<Config, Box<dyn Error>> {
    let mut config = Config::default();
    let mut input = (None, None, any_side());
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().cloned().ok_or_else(|| format!("`{flag}` needs a value"));
        if trial_flag(flag, &mut value, &mut input)? {
            continue;
        }
        match flag.as_str() {
            "--seeds" => config.seeds = value()?.parse().map_err(|e| format!("--seeds: {e}"))?,
            "--table-viii-threshold" => config.printed_threshold_range = true,
            "--strides" => config.strides = Some(crate::parse_stride_list(&value()?)?),
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            other => return Err(format!("unknown argument `{other}`; {USAGE}").into()),
        }
    }
    config.trial = trial_spec(input)?;
    if config.strides.is_some() && config.trial.is_none() {
        return Err("--strides selects strides of --input FILE's trial (the thesis' datasets are fitted whole)".into());
    }
    Ok(config)
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    use std::fmt::Write as _;
    let config = parse(args).map_err(crate::usage)?;
    let bundled = config.trial.is_none().then(gait_data::data_dirs::bundled_csu_trial);
    let inputs = crate::input_files(args, bundled);
    crate::staged_run("chapter4", args, &inputs, |out_dir, shown| {
        let report = studies::chapter4::run_into(&config, out_dir)?;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "Chapter 4: contact model fits (Table IX shape; z up, stiffness signs per Table VIII)"
        );
        if let Some(f) = &report.fits_file {
            let _ = writeln!(
                o,
                "{} fits of the whole record in blocks, one per line of {} (table_ix.csv / .md beside it): median cost {:.1} N (PSO), {:.1} N (PSO+NM); {} flagged above {:.0} % of body weight",
                f.fits,
                f.file,
                f.median_cost_n,
                f.median_polished_cost_n,
                f.flagged,
                100.0 * studies::chapter4::FLAG_FRACTION_OF_BODY_WEIGHT
            );
        } else {
            o.push_str(&report.table_ix().0);
            let _ = writeln!(
                o,
                "Event timing, model - measured ({} N level on the total vertical force):",
                studies::events::EVENT_LEVEL_N
            );
            for line in report.event_lines() {
                let _ = writeln!(o, "  {line}");
            }
        }
        studies::diagnostic::print_all("chapter4", &report.diagnostics);
        let _ = writeln!(o, "wrote {} ({:.2} s)", shown.display(), report.wall_time_s);
        Ok(o)
    })
}

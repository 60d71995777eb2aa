//! `reproduce chapter4`: the contact model fitted to every stride
//! ([`studies::chapter4`]).
//!
//! Usage: `reproduce chapter4 [--input FILE --mass KG [--side L|R]
//! [--markers HIP,KNEE,ANKLE,HEEL,TOE[,TRUNK]] [--max-gap N]
//! [--marker-map FILE.json] [--hip-substitute harrington2007]
//! [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]] [--seeds N]
//! [--table-viii-threshold]`. Without `--input` it fits the thesis'
//! datasets. Writes under `target/reproduce/chapter4/`.

use std::error::Error;
use std::path::PathBuf;

use studies::chapter4::Config;
use studies::report::output_dir;
use studies::trial::TrialSpec;

const USAGE: &str = "usage: reproduce chapter4 [--input FILE --mass KG [--side L|R] [--markers A,B,C,D,E[,F]] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]] [--seeds N] [--table-viii-threshold]";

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

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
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
            other => return Err(format!("unknown argument `{other}`; {USAGE}").into()),
        }
    }
    config.trial = trial_spec(input)?;
    let report = studies::chapter4::run(&config)?;
    let out_dir = output_dir("chapter4");
    report.write(&out_dir)?;
    println!(
        "Chapter 4: contact model fits (Table IX shape; z up, stiffness signs per Table VIII)"
    );
    print!("{}", report.table_ix().0);
    println!(
        "Event timing, model - measured ({} N level on the total vertical force):",
        studies::events::EVENT_LEVEL_N
    );
    for line in report.event_lines() {
        println!("  {line}");
    }
    studies::diagnostic::print_all("chapter4", &report.summary.diagnostics);
    let shown = out_dir.canonicalize().unwrap_or(out_dir);
    println!("wrote {} ({:.2} s)", shown.display(), report.summary.wall_time_s);
    Ok(())
}

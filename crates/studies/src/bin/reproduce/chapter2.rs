//! `reproduce chapter2`: arguments -> [`studies::chapter2::Config`] -> run
//! -> write -> table (the study is `studies::chapter2`).
//!
//! ```text
//! reproduce chapter2 [--input FILE --mass KG] [--side R|L | --markers GTRO,LEK,LM,HEE,MT5[,SHO]] [--decimation N] [--strides LIST] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]
//! ```
//!
//! Without `--input` it runs on the bundled CSU trial (67.2 kg). Outputs
//! (atomic) under `target/reproduce/chapter2/`: `reference_trajectories.csv`,
//! `kinetics.csv`, `ik_residuals.csv`, `events.json`, `subject.json`,
//! `ik.json`, `summary.json`, `table.txt`, `figure7_reference_trajectories.svg`,
//! `figure_kinetics.svg`, `index.html`, and with the shared data
//! `cc_knee_reference.csv`, `figure3_cc_spline.svg`.

use std::error::Error;

use studies::chapter2::{Config, WHOLE_RECORD_BLOCK_STRIDES, run_into};

const USAGE: &str = "usage: reproduce chapter2 [--input FILE --mass KG] [--side R|L | --markers GTRO,LEK,LM,HEE,MT5[,SHO]] [--decimation N] [--strides LIST] [--max-gap N] [--marker-map FILE.json] [--hip-substitute harrington2007] [--heel-substitute ALONG_M,UP_M] [--trunk-marker NAME]";

fn parse_args(args: &[String]) -> Result<Config, Box<dyn Error>> {
    let mut trial = crate::TrialArgs::default();
    let mut config = Config::bundled();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if trial.take(a, &mut it)? {
            continue;
        }
        match a.as_str() {
            "--decimation" => {
                let v = it.next().ok_or("`--decimation` needs a value")?;
                config.decimation =
                    v.parse().map_err(|_| format!("--decimation: `{v}` is not a whole number"))?;
            }
            "--strides" => {
                let v = it.next().ok_or("`--strides` needs a value")?;
                config.strides = Some(crate::parse_stride_list(v)?);
            }
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            other => return Err(format!("chapter2: unknown argument `{other}`; {USAGE}").into()),
        }
    }
    config.trial = trial.spec()?;
    Ok(config)
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let config = parse_args(args).map_err(crate::usage)?;
    let inputs = crate::input_files(args, Some(config.trial.resolved_path()));
    crate::staged_run("chapter2", args, &inputs, |dir, shown| {
        let written = run_into(&config, dir, WHOLE_RECORD_BLOCK_STRIDES)?;
        Ok(written.table(shown))
    })
}

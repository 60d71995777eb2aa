//! `reproduce system`: the whole prosthesis (`docs/system.md`): the Chapter
//! III knee actuator in the Chapter V loop, the powered ankle on its
//! capacitor, strides until the capacitor settles, the regeneration bound.

use std::error::Error;

use studies::system::{Config, DriveModel};

/// Usage of `reproduce system`.
const USAGE: &str = "usage: reproduce system [TRIAL OPTIONS] [--model basic|complex|generalized] [--max-strides N] [--u-max U] [--gains 0|1] [--no-chapter3] [--co-design] [--restart-mechanics] [--quick]
  TRIAL OPTIONS   --input FILE --mass KG, --side R|L, ... as for chapter5 (default: the bundled CSU trial)
  --model M       the knee actuator's Chapter III model (default generalized, Table IV design)
  --max-strides N most strides (default 20; stops earlier when the capacitor settles)
  --u-max U       largest |u| of the DC-DC stage (default 1)
  --gains K       Table XIV candidate for the knee and ankle gains (default 1)
  --no-chapter3   skip the Chapter III designs on the CC stride
  --restart-mechanics  start every stride's mechanics from the reference (default: where the last ended)
  --co-design     BBO (Table II) over the actuator design on the closed-loop knee, the optimum back in the loop
  --quick         at most 3 strides and a coarser Chapter III grid (a smoke test)";

/// Parses `args` into a [`Config`].
fn parse(args: &[String]) -> Result<Config, Box<dyn Error>> {
    let mut config = Config::default();
    let mut trial = crate::TrialArgs::default();
    let mut it = args.iter();
    let bad =
        |what: String| -> Box<dyn Error> { Box::new(crate::Usage(format!("{what}; {USAGE}"))) };
    while let Some(a) = it.next() {
        if trial.take(a, &mut it).map_err(crate::usage)? {
            continue;
        }
        let mut value =
            |name: &str| it.next().cloned().ok_or_else(|| bad(format!("`{name}` needs a value")));
        match a.as_str() {
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            "--model" => {
                config.model = match value("--model")?.as_str() {
                    "basic" => DriveModel::Basic,
                    "complex" => DriveModel::Complex,
                    "generalized" => DriveModel::Generalized,
                    other => {
                        return Err(bad(format!(
                            "--model: `{other}` is not basic, complex or generalized"
                        )));
                    }
                }
            }
            "--max-strides" => {
                let v = value("--max-strides")?;
                config.max_strides = v.parse().ok().filter(|&n| n >= 1).ok_or_else(|| {
                    bad(format!("--max-strides: `{v}` is not a whole number >= 1"))
                })?;
            }
            "--u-max" => {
                let v = value("--u-max")?;
                config.u_max = v
                    .parse()
                    .ok()
                    .filter(|&u: &f64| u.is_finite() && u > 0.0)
                    .ok_or_else(|| bad(format!("--u-max: `{v}` is not a number > 0")))?;
            }
            "--gains" => {
                let v = value("--gains")?;
                config.gains_candidate = v
                    .parse()
                    .ok()
                    .filter(|&k| k <= 1)
                    .ok_or_else(|| bad(format!("--gains: `{v}` is not 0 or 1")))?;
            }
            "--no-chapter3" => config.chapter3_designs = false,
            "--co-design" => config.co_design = true,
            "--restart-mechanics" => config.continuous_mechanics = false,
            "--quick" => config.quick = true,
            other => return Err(bad(format!("unknown argument `{other}`"))),
        }
    }
    config.trial = trial.spec().map_err(crate::usage)?;
    Ok(config)
}

/// `reproduce system`.
pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let config = parse(args)?;
    let inputs = crate::input_files(args, None);
    crate::staged_run("system", args, &inputs, |dir, shown| {
        let start = std::time::Instant::now();
        let report = studies::system::run(&config)?;
        report.write(dir)?;
        eprintln!(
            "system: {} strides -> {} ({:.1} s)",
            report.strides.len(),
            shown.display(),
            start.elapsed().as_secs_f64()
        );
        Ok(report.table())
    })
}

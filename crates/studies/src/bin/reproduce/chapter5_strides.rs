//! `reproduce chapter5-strides`: Chapter V gain sets evaluated on every
//! Chapter V stride that can be built, with gains tuned on two strides
//! (`docs/strides5.md`). Outputs go to `target/reproduce/chapter5-strides/`;
//! the tuning runs checkpoint to `target/reproduce/chapter5-strides-checkpoints/`.

use std::error::Error;

use studies::chapter5_strides::{Config, run};

/// Usage of `reproduce chapter5-strides`.
const USAGE: &str = "usage: reproduce chapter5-strides [--quick] [--physics as-built|chapter5|limited] [--population N] [--generations N] [--seed N] [--no-tuning]
  --quick          tuning BBO 8 x 2 (a smoke test, not a result)
  --physics P      the closed loop's physics (default as-built: the loop of the stored 50 x 200 optima)
  --population N   tuning BBO population (default 30)
  --generations N  tuning BBO generations (default 60)
  --seed N         tuning BBO seed (default 1)
  --no-tuning      no tuning run: the stored and thesis gain sets only
The strides: the bundled CSU trial (strides 1 and 2, stride 1 mirrored, the left leg); with
REGEN_LEG_DATA_DIR also Winter's trial and the c3d.org gait-pig (R, L) and gait-raw (R) trials.
Tuned on: the bundled stride 1, winter R 1 and gait-pig R 1 (without REGEN_LEG_DATA_DIR: the bundled stride 1 and it mirrored).
Checkpoints: target/reproduce/chapter5-strides-checkpoints/ (resumed when present).";

/// Runs `reproduce chapter5-strides`.
pub(crate) fn run_cli(args: &[String]) -> Result<(), Box<dyn Error>> {
    let data_dir = gait_data::data_dirs::shared_data_dir_checked()?;
    let mut config = Config::new(data_dir.clone());
    let mut it = args.iter();
    let number = |name: &str, v: Option<&String>| -> Result<usize, Box<dyn Error>> {
        let v = v.ok_or_else(|| crate::Usage(format!("`{name}` needs a value; {USAGE}")))?;
        Ok(v.parse()
            .map_err(|_| crate::Usage(format!("{name}: `{v}` is not a whole number >= 0")))?)
    };
    let mut quick = false;
    let (mut population, mut generations, mut seed) = (None, None, None);
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Err(Box::new(crate::Help(USAGE))),
            "--quick" => quick = true,
            "--no-tuning" => config.tune_on.clear(),
            "--population" => population = Some(number("--population", it.next())?),
            "--generations" => generations = Some(number("--generations", it.next())?),
            "--seed" => seed = Some(number("--seed", it.next())? as u64),
            "--physics" => {
                let v = it
                    .next()
                    .ok_or_else(|| crate::Usage(format!("`--physics` needs a value; {USAGE}")))?;
                config.physics = crate::chapter5::parse_physics(v)?;
            }
            other => {
                return Err(Box::new(crate::Usage(format!("unknown argument `{other}`; {USAGE}"))));
            }
        }
    }
    if quick {
        config.bbo = Config::quick(None).bbo;
    }
    if let Some(p) = population {
        config.bbo.population_size = p;
    }
    if let Some(g) = generations {
        config.bbo.generations = g;
    }
    if let Some(s) = seed {
        config.bbo_seed = s;
    }
    config.checkpoint_dir = Some(studies::report::output_dir("chapter5-strides-checkpoints"));
    crate::staged_run("chapter5-strides", args, &[], |dir, shown| {
        let start = std::time::Instant::now();
        let report = run(&config)?;
        report.write(dir)?;
        eprintln!(
            "chapter5-strides: -> {} ({:.1} s)",
            shown.display(),
            start.elapsed().as_secs_f64()
        );
        Ok(report.table_md())
    })
}

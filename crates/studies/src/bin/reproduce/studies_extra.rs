//! `reproduce sensitivity` (Chapter III global sensitivity, the capacitance
//! question, reduced vs full BBO) and `reproduce robustness` (Chapter III
//! designs across the nine Cleveland Clinic strides): `docs/sensitivity.md`;
//! `reproduce chapter3-front` (the Chapter III Pareto fronts): `docs/front3.md`;
//! `reproduce chapter5-front` (the Chapter V front of the 50 gains): `docs/front5.md`.

use std::error::Error;

use studies::{chapter3_front, chapter5_front, cross_strides, sensitivity};

/// Usage of `reproduce chapter3-front`.
const CHAPTER3_FRONT_USAGE: &str = "usage: reproduce chapter3-front [--seed N] [--quick]
  --seed N   seed of the NSGA-II run (default 1; the placed BBO runs keep seeds 1-5)
  --quick    NSGA-II 40 x 20 and BBO 40 x 20 with seed 1 only (a smoke test, not a result)
The stride: the thesis' CC stride with REGEN_LEG_DATA_DIR, else the bundled CSU stride.";

/// `reproduce chapter3-front`: NSGA-II fronts of the basic and generalized
/// models (charge gain, peak axial force, u margin).
pub(crate) fn run_chapter3_front(args: &[String]) -> Result<(), Box<dyn Error>> {
    let mut config = chapter3_front::Config::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Err(Box::new(crate::Help(CHAPTER3_FRONT_USAGE))),
            "--seed" => {
                let v = it.next().ok_or_else(|| {
                    crate::Usage(format!("`--seed` needs a value; {CHAPTER3_FRONT_USAGE}"))
                })?;
                config.seed = v.parse().map_err(|_| {
                    crate::Usage(format!("--seed: `{v}` is not a whole number >= 0"))
                })?;
            }
            "--quick" => {
                config.nsga2.population_size = 40;
                config.nsga2.generations = 20;
                config.bbo.population_size = 40;
                config.bbo.generations = 20;
                config.bbo_seeds = vec![1];
            }
            other => {
                return Err(Box::new(crate::Usage(format!(
                    "unknown argument `{other}`; {CHAPTER3_FRONT_USAGE}"
                ))));
            }
        }
    }
    gait_data::data_dirs::shared_data_dir_checked()?;
    crate::staged_run("chapter3-front", args, &[], |dir, shown| {
        let start = std::time::Instant::now();
        let report = chapter3_front::run(&config)?;
        report.write(dir)?;
        eprintln!(
            "chapter3-front: {} -> {} ({:.1} s)",
            report.stride_source,
            shown.display(),
            start.elapsed().as_secs_f64()
        );
        Ok(report.table())
    })
}

/// `reproduce sensitivity`: takes no options (the bundled CSU stride
/// without `REGEN_LEG_DATA_DIR`, the thesis' CC stride with it).
pub(crate) fn run_sensitivity(args: &[String]) -> Result<(), Box<dyn Error>> {
    if let Some(a) = args.first() {
        if matches!(a.as_str(), "-h" | "--help") {
            return Err(Box::new(crate::Help("usage: reproduce sensitivity")));
        }
        return Err(Box::new(crate::Usage(format!(
            "unknown argument `{a}`; usage: reproduce sensitivity"
        ))));
    }
    // A variable naming no folder is an error here, not a silent fallback.
    gait_data::data_dirs::shared_data_dir_checked()?;
    crate::staged_run("sensitivity", args, &[], |dir, shown| {
        let report = sensitivity::run(&sensitivity::Config::default())?;
        report.write(dir)?;
        eprintln!("sensitivity: {} -> {}", report.stride_source, shown.display());
        Ok(String::new())
    })
}

/// `reproduce robustness`: needs the nine strides of `REGEN_LEG_DATA_DIR`.
pub(crate) fn run_robustness(args: &[String]) -> Result<(), Box<dyn Error>> {
    if let Some(a) = args.first() {
        if matches!(a.as_str(), "-h" | "--help") {
            return Err(Box::new(crate::Help("usage: reproduce robustness")));
        }
        return Err(Box::new(crate::Usage(format!(
            "unknown argument `{a}`; usage: reproduce robustness"
        ))));
    }
    let dir = gait_data::data_dirs::shared_data_dir_checked()?.ok_or(
        "reproduce robustness needs the nine Cleveland Clinic strides of REGEN_LEG_DATA_DIR",
    )?;
    crate::staged_run("robustness", args, &[], |out, shown| {
        let report = cross_strides::run(&cross_strides::Config::new(dir))?;
        report.write(out)?;
        eprintln!("robustness: -> {}", shown.display());
        Ok(String::new())
    })
}

/// Usage of `reproduce chapter5-front`.
const CHAPTER5_FRONT_USAGE: &str = "usage: reproduce chapter5-front [--quick] [--physics as-built|chapter5|limited] [--seed N] [--population N] [--generations N] [--compare-generations N] [--compare-seeds LIST] [--morris-trajectories R]
  --quick                    NSGA-II 12 x 2, weighted runs of 16 evaluations, Morris r = 2 (a smoke test, not a result)
  --physics P                the closed loop's physics (default as-built: the loop of the weighted 50 x 200 optima the front is compared with)
  --seed N                   seed of the NSGA-II run and of the weighted run from the front (default 1)
  --population N             NSGA-II population (a multiple of 4; default 100)
  --generations N            NSGA-II generations (default 100)
  --compare-generations N    BBO generations of the CMA-ES comparison (population 50; default 60), CMA-ES gets the same evaluations
  --compare-seeds LIST       seeds of the CMA-ES vs BBO comparison, each running both (e.g. 1-3,7; default 1)
  --morris-trajectories R    Morris trajectories (default 12; 0: no Morris)
The stride: the bundled CSU trial's first stride (docs/front5.md).
Checkpoints: target/reproduce/chapter5-front-checkpoints/ (resumed when present).";

/// `reproduce chapter5-front`: the NSGA-II front of the 50 Chapter V gains,
/// CMA-ES beside BBO and the Morris effects.
pub(crate) fn run_chapter5_front(args: &[String]) -> Result<(), Box<dyn Error>> {
    let mut config = chapter5_front::Config::default();
    let mut it = args.iter();
    let number = |name: &str, v: Option<&String>| -> Result<usize, Box<dyn Error>> {
        let v = v.ok_or_else(|| {
            crate::Usage(format!("`{name}` needs a value; {CHAPTER5_FRONT_USAGE}"))
        })?;
        Ok(v.parse()
            .map_err(|_| crate::Usage(format!("{name}: `{v}` is not a whole number >= 0")))?)
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => return Err(Box::new(crate::Help(CHAPTER5_FRONT_USAGE))),
            "--quick" => {
                let (seed, physics, comparison_seeds) =
                    (config.seed, config.physics, config.comparison_seeds.clone());
                config = chapter5_front::Config {
                    seed,
                    physics,
                    comparison_seeds,
                    ..chapter5_front::Config::quick()
                };
            }
            "--physics" => {
                let v = it.next().ok_or_else(|| {
                    crate::Usage(format!("`--physics` needs a value; {CHAPTER5_FRONT_USAGE}"))
                })?;
                config.physics = crate::chapter5::parse_physics(v)?;
            }
            "--compare-seeds" => {
                let v = it.next().ok_or_else(|| {
                    crate::Usage(format!("`--compare-seeds` needs a value; {CHAPTER5_FRONT_USAGE}"))
                })?;
                let seeds = crate::parse_stride_list(v).map_err(|_| {
                    crate::Usage(format!(
                        "--compare-seeds: `{v}` is not a list of seeds like 1-3,7"
                    ))
                })?;
                config.comparison_seeds = seeds.into_iter().map(|s| s as u64).collect();
            }
            "--seed" => config.seed = number("--seed", it.next())? as u64,
            "--population" => config.nsga2.population_size = number("--population", it.next())?,
            "--generations" => config.nsga2.generations = number("--generations", it.next())?,
            "--compare-generations" => {
                config.comparison_bbo.generations = number("--compare-generations", it.next())?;
            }
            "--morris-trajectories" => {
                config.morris.trajectories = number("--morris-trajectories", it.next())?;
            }
            other => {
                return Err(Box::new(crate::Usage(format!(
                    "unknown argument `{other}`; {CHAPTER5_FRONT_USAGE}"
                ))));
            }
        }
    }
    let checkpoints = studies::report::output_dir("chapter5-front-checkpoints");
    config.checkpoint_dir = Some(checkpoints);
    crate::staged_run("chapter5-front", args, &[], |dir, shown| {
        let start = std::time::Instant::now();
        let report = chapter5_front::run(&config)?;
        report.write(dir)?;
        eprintln!(
            "chapter5-front: -> {} ({:.1} s)",
            shown.display(),
            start.elapsed().as_secs_f64()
        );
        Ok(report.table())
    })
}

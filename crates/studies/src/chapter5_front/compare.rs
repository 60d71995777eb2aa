//! Single-objective runs on the weighted cost (5.21): BBO and CMA-ES at one
//! budget, the BBO seeded with the front's best weighted point, and the BBO
//! of the GRF term alone.

use std::path::Path;
use std::time::Instant;

use controllers::stride::{GainProblem, StrideSetup};
use evo_opt::{
    Bbo, BboSettings, Checkpoint, Cmaes, CmaesSettings, OptimizationResult, Problem, RunOptions,
    SearchSpace,
};

use super::output::{RunOut, TermsOut};
use super::{Config, evaluate_gains, short_hash};
use crate::StudyError;

/// Which optimizer a weighted run uses.
#[derive(Debug, Clone)]
pub(crate) enum Optimizer {
    Bbo(BboSettings),
    Cmaes(CmaesSettings),
}

impl Optimizer {
    fn name(&self) -> &'static str {
        match self {
            Self::Bbo(_) => "BBO",
            Self::Cmaes(_) => "CMA-ES",
        }
    }

    fn settings_text(&self) -> String {
        match self {
            Self::Bbo(s) => format!(
                "BBO {} x {} (elites {}, mutation {})",
                s.population_size, s.generations, s.elites, s.mutation_probability
            ),
            Self::Cmaes(s) => format!(
                "CMA-ES lambda {} x {} generations (sigma0 {} of each range)",
                s.population_size, s.generations, s.initial_step
            ),
        }
    }
}

/// CPU time of this process, user plus system, all threads (s), from
/// `/proc/self/stat` (clock ticks of `USER_HZ = 100`); `None` where the file
/// does not exist.
pub(crate) fn process_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces.
    let rest = &text[text.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15, i.e. 11 and 12 after field 2.
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// One weighted run of `optimizer` from `seed`, the `initial` candidates in
/// its first population, checkpointed under `config.checkpoint_dir` (file
/// keyed by the problem's tag, the optimizer's settings, the seed and the
/// initial candidates).
pub(crate) fn weighted_run<P: Problem<Param = Vec<f64>> + Sync>(
    config: &Config,
    setup: &StrideSetup,
    problem: &P,
    label: &str,
    optimizer: &Optimizer,
    seed: u64,
    initial: &[Vec<f64>],
) -> Result<RunOut, StudyError> {
    let checkpoint = config.checkpoint_dir.as_ref().map(|dir| {
        let initial_text = format!("{initial:?}");
        let key = short_hash(&[&problem.tag(), &optimizer.settings_text(), &initial_text]);
        Checkpoint {
            path: dir.join(format!("front5_{label}_seed{seed}_{key}.json")),
            every_generations: 5,
        }
    });
    if let Some(dir) = &config.checkpoint_dir {
        create_dir(dir)?;
    }
    let options = RunOptions {
        seed,
        initial_candidates: initial.to_vec(),
        parallel: config.parallel,
        observer: None,
        checkpoint,
    };
    let cpu0 = process_cpu_s();
    let started = Instant::now();
    eprintln!("chapter5-front: {label} ({}), seed {seed} ...", optimizer.settings_text());
    let result: OptimizationResult = match optimizer {
        Optimizer::Bbo(s) => Bbo::new(s.clone())?.minimize(problem, options)?,
        Optimizer::Cmaes(s) => Cmaes::new(s.clone())?.minimize(problem, options)?,
    };
    let cpu_s = match (cpu0, process_cpu_s()) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let terms = evaluate_gains(setup, &result.best_values)?;
    eprintln!(
        "chapter5-front: {label} seed {seed}: best {:.4} after {} evaluations ({:.0} s)",
        result.best_cost,
        result.evaluations,
        started.elapsed().as_secs_f64()
    );
    let history = result.history.iter().map(|r| (r.evaluations, r.best_cost)).collect();
    Ok(RunOut {
        optimizer: optimizer.name().into(),
        settings: optimizer.settings_text(),
        seed,
        best_cost: result.best_cost,
        terms: TermsOut::from(terms),
        evaluations: result.evaluations,
        infeasible_evaluations: result.infeasible_evaluations(),
        wall_time_s: result.elapsed_s,
        cpu_time_s: cpu_s,
        resumed_note:
            "the wall time is summed over the sessions of a resumed run, the CPU time is its last session's"
                .into(),
        gains: result.best_values,
        history,
    })
}

pub(crate) fn create_dir(dir: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir)
        .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
    Ok(())
}

/// The GRF RMS error alone (N) over the gain problem's space: the weighted
/// cost (5.21) is at least `GRF RMS / 200`, so this run's minimum bounds
/// what any weighted optimum can reach. A failed stride is `+inf`.
pub(crate) struct GrfProblem<'a> {
    pub(crate) gains: &'a GainProblem<'a>,
}

impl Problem for GrfProblem<'_> {
    type Param = Vec<f64>;
    type Error = StudyError;

    fn space(&self) -> &SearchSpace {
        self.gains.space()
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, values: &Vec<f64>) -> Result<f64, StudyError> {
        Ok(evaluate_gains(self.gains.setup(), values)?.map_or(f64::INFINITY, |t| t.grf_rms_n))
    }

    fn tag(&self) -> String {
        format!("chapter5-front GRF RMS alone, {}", self.gains.tag())
    }
}

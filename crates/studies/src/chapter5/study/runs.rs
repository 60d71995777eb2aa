//! The runs of the Chapter V study on its stride: the baseline gains (the
//! Table XIV seeds, the thesis' Table XVII gains and the user's) and the
//! seeded BBO trials of the 50 gains (thesis §5.4), each checked.

use std::path::Path;
use std::time::Instant;

use controllers::stride::{GainProblem, StrideRun, StrideSetup};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII};
use evo_opt::{Bbo, GenerationRecord, MultiStartOptions, ProgressLog, TrialCheckpoints};

use super::checkpoints::checkpoint_prefix;
use super::checks::{baseline, fsm_check, loop_physics_out, stuck_diagnostic};
use super::figures::energy_split;
use super::integration_check::finer;
use super::summary::{BaselineOut, LoopPhysicsOut, RobustnessOut, TrialOut};
use super::{Config, scaled_plant};
use crate::{Diagnostic, StudyError};

/// The baselines and the diagnostics of those stuck in swing: the Table
/// XIV seeds (and, for a sampled controller, the same capped for its rate,
/// `seed_rows`: the BBO's seeds then), the thesis' own optimized gains
/// (Table XVII) and the `extra_gains` read from the user's files.
pub(super) fn baselines(
    setup: &StrideSetup,
    seed_rows: &[[f64; 10]],
    extra_gains: &[(String, SwitchedGains)],
) -> Result<(Vec<BaselineOut>, Vec<Diagnostic>), StudyError> {
    let mut baselines = Vec::new();
    let mut stuck = Vec::new();
    let mut named: Vec<(String, [f64; 10])> = TABLE_XIV_CANDIDATES
        .iter()
        .enumerate()
        .map(|(k, c)| (format!("Table XIV candidate {}", k + 1), *c))
        .collect();
    if let Some(rate) = setup.physics.timing.period_s().map(|p| 1.0 / p) {
        named.extend(
            seed_rows
                .iter()
                .enumerate()
                .map(|(k, c)| (format!("Table XIV candidate {} capped for {rate} Hz", k + 1), *c)),
        );
    }
    for (name, cand) in &named {
        let g = SwitchedGains::repeated(*cand, TABLE_XV_HIP)?;
        let t0 = Instant::now();
        let run = setup.simulate(&g)?;
        eprintln!(
            "chapter5: {name}: cost {:.4} ({:.3} s){}",
            run.cost.cost,
            t0.elapsed().as_secs_f64(),
            run.failure.as_ref().map(|f| format!("; failed: {f}")).unwrap_or_default()
        );
        let mut b = baseline(name, &run);
        b.physics.knee_energy_split_j = energy_split(setup, &g)?;
        stuck.extend(stuck_diagnostic(&b.name, &b.fsm, b.terms.cost, run.failure.as_ref()));
        baselines.push(b);
    }
    for (k, trial) in TABLE_XVII.iter().enumerate() {
        let g = SwitchedGains::new(TABLE_XV_HIP, *trial)?;
        let run = setup.simulate(&g)?;
        eprintln!("chapter5: thesis Table XVII trial {} gains: cost {:.4}", k + 1, run.cost.cost);
        let f = fsm_check(&run);
        eprintln!("chapter5:   FSM {:?} entered at {:.3?} s", f.sequence, f.entered_at_s);
        let mut b = baseline(&format!("Table XVII trial {} gains", k + 1), &run);
        b.physics.knee_energy_split_j = energy_split(setup, &g)?;
        stuck.extend(stuck_diagnostic(&b.name, &b.fsm, b.terms.cost, run.failure.as_ref()));
        baselines.push(b);
    }
    for (name, g) in extra_gains {
        let t0 = Instant::now();
        let run = setup.simulate(g)?;
        let f = fsm_check(&run);
        eprintln!(
            "chapter5: gains {name}: cost {:.4} (q3 {:.6} q4 {:.6} E3 {:.4} J GRF {:.2} N), FSM {:?} entered at {:.3?} s, {} steps ({:.3} s){}",
            run.cost.cost,
            run.cost.q3_rms_rad,
            run.cost.q4_rms_rad,
            run.cost.e3_cost_j,
            run.cost.grf_rms_n,
            f.sequence,
            f.entered_at_s,
            run.stats.accepted_steps,
            t0.elapsed().as_secs_f64(),
            run.failure.as_ref().map(|f| format!("; failed: {f}")).unwrap_or_default()
        );
        let mut b = baseline(&format!("gains from {name}"), &run);
        b.physics.knee_energy_split_j = energy_split(setup, g)?;
        stuck.extend(stuck_diagnostic(&b.name, &b.fsm, b.terms.cost, run.failure.as_ref()));
        baselines.push(b);
    }
    Ok((baselines, stuck))
}

/// The BBO trials of a study: their summaries, best runs and histories,
/// in seed order.
#[derive(Default)]
pub(super) struct BboTrials {
    pub(super) trials: Vec<TrialOut>,
    pub(super) best_runs: Vec<StrideRun>,
    pub(super) histories: Vec<Vec<GenerationRecord>>,
}

/// The seeded BBO trials of `config` on `problem`, started from `seeds`,
/// each optimum re-run, checked for robustness to the plant's masses and to
/// a finer integration, and its diagnostics pushed to `diagnostics`.
pub(super) fn bbo_trials(
    config: &Config,
    setup: &StrideSetup,
    path: &Path,
    bbo: &Bbo,
    problem: &GainProblem<'_>,
    seeds: &[Vec<f64>],
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<BboTrials, StudyError> {
    let mut trials = Vec::new();
    let mut best_runs = Vec::new();
    let mut histories = Vec::new();
    // The trials one after another, each population on rayon (one
    // stride costs tens of milliseconds); each trial checkpoints to its
    // own file and resumes from it.
    let options = MultiStartOptions {
        initial_candidates: seeds.to_vec(),
        parallel_trials: false,
        parallel_population: true,
        checkpoints: config.checkpoint_dir.as_ref().map(|dir| TrialCheckpoints {
            dir: dir.clone(),
            prefix: checkpoint_prefix(config, &setup.integration, path),
            every_generations: 5,
        }),
        progress: Some(ProgressLog { label: "chapter5 trial".into(), every: 10 }),
        ..MultiStartOptions::with_seeds(
            (0..config.trials as u64).map(|k| config.first_seed + k).collect(),
        )
    };
    let runs = evo_opt::multi_start(bbo, problem, &options)?;
    for (k, trial) in runs.trials.into_iter().enumerate() {
        let (seed, result) = (trial.seed, trial.result);
        // Over every session of a resumed trial.
        let wall = result.elapsed_s;
        let gains = SwitchedGains::from_vector(&result.best_values, TABLE_XV_HIP)?;
        let run = setup.simulate(&gains)?;
        let c = run.cost;
        let mut robustness = Vec::new();
        for scale in [0.9, 1.1] {
            let rc = scaled_plant(setup, scale)?.cost(&gains)?;
            robustness.push(RobustnessOut { mass_inertia_scale: scale, terms: rc.into() });
        }
        let fc = finer(setup).cost(&gains)?;
        let fine_step = RobustnessOut { mass_inertia_scale: 1.0, terms: fc.into() };
        eprintln!(
            "chapter5: trial {} done: cost {:.4} in {wall:.1} s (finer integration: {:.4}, ΔE3 {:.3} vs {:.3} J)",
            k + 1,
            c.cost,
            fc.cost,
            fc.delta_e3_j,
            c.delta_e3_j
        );
        let fsm = fsm_check(&run);
        diagnostics.extend(stuck_diagnostic(
            &format!("BBO trial {} (seed {seed})", k + 1),
            &fsm,
            c.cost,
            run.failure.as_ref(),
        ));
        trials.push(TrialOut {
            seed,
            terms: c.into(),
            delta_e3_minus_reference_j: c.delta_e3_j - setup.reference_energy_j,
            wall_time_s: wall,
            evaluations: result.evaluations,
            infeasible_evaluations: result.infeasible_evaluations(),
            gains: result.best_values.clone(),
            fsm,
            robustness,
            fine_step,
            physics: LoopPhysicsOut {
                knee_energy_split_j: energy_split(setup, &gains)?,
                ..loop_physics_out(&run)
            },
        });
        histories.push(result.history.clone());
        best_runs.push(run);
    }
    Ok(BboTrials { trials, best_runs, histories })
}

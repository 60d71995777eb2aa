//! Chapter 5 reproduction: the switched robust tracking/impedance controller
//! on the hip robot with the novel contact model, its 50 gains tuned by BBO
//! (Thesis §5.4-§5.6, Tables XII-XVII, Figures 40-45).
//!
//! Data: the bundled CSU trial (the thesis' VA AB01 trial 003 is not public).
//! Its markers go through gait-data's IK and alignment (§2.2) to robot-frame
//! q1..q4 with derivatives; the first toe-off to toe-off stride (vertical GRF
//! crossing 50 N) is the reference, as in Chapter IV. The contact model is
//! fitted to that stride by PSO (Table VII, best of 3 seeds + Nelder-Mead
//! polish) with the heel leveled (Thesis §4.4: the heel point is lowered by
//! its median mid-stance height over the toe, 32.4 mm on this trial, in the
//! fit and, through `TreadmillContact::with_heel_offset`, in the plant;
//! `--no-heel-leveling` turns it off), the robot gets the subject's link lengths (Table X otherwise), and
//! the reference knee energy is `-∫ P_knee dt` from gait-data's 2-D inverse
//! dynamics over the same stride.
//!
//! Usage: `reproduce chapter5 [--trials N] [--generations G] [--population P]
//! [--first-seed S] [--evaluate-only] [--jacobian-every N] [--check-integration]
//! [--method ros2|ros34pw2] [--no-heel-leveling]`; `--method` picks the
//! adaptive setting: `ros34pw2` (default, `Tolerances::chapter5`) or `ros2`
//! (`Tolerances::ros2`, the earlier runs' setting); the tolerance, step and
//! Jacobian flags modify it. Defaults are the thesis' (5 trials,
//! 50 x 200). Each trial checkpoints to `target/reproduce/chapter5/` and
//! resumes from there.

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::cost::StrideCost;
use controllers::fsm::{DEFAULT_MIN_DWELL_S, GaitState};
use controllers::hip::{Integration, Method, Tolerances};
use controllers::stride::{GainProblem, StrideRun, StrideSetup};
use controllers::switched::{
    STATE_GAIN_NAMES, SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP, TABLE_XVII,
};
use evo_opt::{Bbo, BboSettings, Checkpoint, GenerationRecord, Observer, RunOptions};
use hiprobot_dynamics::RobotModel;
use serde::Serialize;
use studies::chapter5::FRICTION_SMOOTHING_M_PER_S;
use studies::report::{CsvTable, Figure, LinePlot, output_dir, write_atomic, write_json};

/// Fixed ROS2 steps per 10 ms reference sample of `--fixed-steps` runs
/// (0.25 ms), the setting of the earlier runs. Fixed steps do not control
/// the error: optimized at 1 ms, ΔE3 was 10.28 J at 1 ms and 5.34 / 5.21 /
/// 5.24 J at 0.25 / 0.125 / 0.0625 ms, and BBO exploited that error; the
/// default is therefore error-controlled (`Integration::chapter5`).
const FIXED_SUBSTEPS: usize = 40;

struct Args {
    trials: usize,
    generations: usize,
    population: usize,
    first_seed: u64,
    evaluate_only: bool,
    /// `Some(n)`: fixed ROS2 steps, n per reference sample (old setting).
    fixed_substeps: Option<usize>,
    /// Jacobian reuse (steps); default 1 for fixed steps, the tolerances'
    /// own for adaptive.
    jacobian_every: Option<usize>,
    /// Multiplies every adaptive tolerance.
    tolerance_scale: f64,
    /// The adaptive setting: ROS34PW2 (`Tolerances::chapter5`, default) or
    /// ROS2 (`Tolerances::ros2`).
    method: Method,
    /// Overrides the adaptive largest step (s).
    max_step_s: Option<f64>,
    /// Locate FSM switches to within this time (s).
    switch_location_s: Option<f64>,
    /// Overrides the (scaled) knee-work absolute tolerance (J).
    knee_tolerance_j: Option<f64>,
    check_integration: bool,
    /// Extra gain vectors (JSON arrays of 50) to evaluate.
    gains_files: Vec<PathBuf>,
    /// Thesis §4.4 heel leveling in the contact fit and the plant (default on).
    heel_leveling: bool,
    /// Smoothing velocity of the contact's Coulomb friction sign (m/s).
    friction_smoothing_m_per_s: f64,
    /// Scales the plant's masses and inertias (controller Θ0 nominal): to
    /// evaluate gains on a perturbed plant (`--evaluate-only --gains`).
    mass_scale: Option<f64>,
}

fn parse_args(args: &[String]) -> Result<Args, Box<dyn Error>> {
    let mut a = Args {
        trials: 5,
        generations: 200,
        population: 50,
        first_seed: 1,
        evaluate_only: false,
        fixed_substeps: None,
        jacobian_every: None,
        tolerance_scale: 1.0,
        method: Method::Ros34pw2,
        max_step_s: None,
        switch_location_s: None,
        knee_tolerance_j: None,
        check_integration: false,
        gains_files: Vec::new(),
        heel_leveling: true,
        friction_smoothing_m_per_s: FRICTION_SMOOTHING_M_PER_S,
        mass_scale: None,
    };
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--trials" => a.trials = value()?.parse()?,
            "--generations" => a.generations = value()?.parse()?,
            "--population" => a.population = value()?.parse()?,
            "--first-seed" => a.first_seed = value()?.parse()?,
            "--evaluate-only" => a.evaluate_only = true,
            "--jacobian-every" => a.jacobian_every = Some(value()?.parse()?),
            "--fixed-steps" => a.fixed_substeps = Some(value()?.parse()?),
            "--tolerance-scale" => a.tolerance_scale = value()?.parse()?,
            "--max-step" => a.max_step_s = Some(value()?.parse()?),
            "--switch-location" => a.switch_location_s = Some(value()?.parse()?),
            "--knee-tolerance" => a.knee_tolerance_j = Some(value()?.parse()?),
            "--method" => {
                a.method = match value()?.as_str() {
                    "ros2" => Method::Ros2,
                    "ros34pw2" => Method::Ros34pw2,
                    other => {
                        return Err(format!("--method {other}: expected ros2 or ros34pw2").into());
                    }
                }
            }
            "--gains" => a.gains_files.push(PathBuf::from(value()?)),
            "--check-integration" => a.check_integration = true,
            "--no-heel-leveling" => a.heel_leveling = false,
            "--friction-smoothing" => a.friction_smoothing_m_per_s = value()?.parse()?,
            "--mass-scale" => a.mass_scale = Some(value()?.parse()?),
            other => {
                return Err(format!(
                    "unknown argument `{other}`; usage: reproduce chapter5 [--trials N] [--generations G] [--population P] [--first-seed S] [--evaluate-only] [--gains FILE.json]... [--tolerance-scale X] [--method ros2|ros34pw2] [--max-step S] [--switch-location S] [--knee-tolerance J] [--jacobian-every N] [--fixed-steps N] [--check-integration] [--no-heel-leveling] [--friction-smoothing V] [--mass-scale S]"
                )
                .into());
            }
        }
    }
    if a.trials == 0 || a.generations == 0 || a.population < 3 {
        return Err("need --trials >= 1, --generations >= 1, --population >= 3".into());
    }
    if !(a.tolerance_scale.is_finite() && a.tolerance_scale > 0.0) {
        return Err(
            format!("--tolerance-scale {} must be finite and > 0", a.tolerance_scale).into()
        );
    }
    for (flag, value) in [
        ("--max-step", a.max_step_s),
        ("--switch-location", a.switch_location_s),
        ("--knee-tolerance", a.knee_tolerance_j),
    ] {
        if let Some(h) = value
            && !(h.is_finite() && h > 0.0)
        {
            return Err(format!("{flag} {h} must be finite and > 0").into());
        }
    }
    if a.fixed_substeps == Some(0) || a.jacobian_every == Some(0) {
        return Err("--fixed-steps and --jacobian-every must be >= 1".into());
    }
    Ok(a)
}

/// The (5.21) terms of one simulated stride as `summary.json` names them
/// (units in the key, as issue 8 asks); one definition for the trials,
/// baselines, robustness and fine-step rows.
#[derive(Serialize, Clone, Copy)]
struct CostTerms {
    q3_rms_rad: f64,
    q4_rms_rad: f64,
    #[serde(rename = "e3_cost_J")]
    e3_cost_j: f64,
    #[serde(rename = "grf_rms_N")]
    grf_rms_n: f64,
    cost: f64,
    #[serde(rename = "delta_e3_J")]
    delta_e3_j: f64,
    diverged: bool,
}

impl From<StrideCost> for CostTerms {
    fn from(c: StrideCost) -> Self {
        Self {
            q3_rms_rad: c.q3_rms_rad,
            q4_rms_rad: c.q4_rms_rad,
            e3_cost_j: c.e3_cost_j,
            grf_rms_n: c.grf_rms_n,
            cost: c.cost,
            delta_e3_j: c.delta_e3_j,
            diverged: c.diverged,
        }
    }
}

#[derive(Serialize)]
struct TrialOut {
    seed: u64,
    #[serde(flatten)]
    terms: CostTerms,
    #[serde(rename = "delta_e3_minus_reference_J")]
    delta_e3_minus_reference_j: f64,
    wall_time_s: f64,
    evaluations: usize,
    infeasible_evaluations: usize,
    gains: Vec<f64>,
    fsm: FsmCheck,
    robustness: Vec<RobustnessOut>,
    /// The same gains re-simulated more finely (adaptive: tolerances / 10;
    /// fixed steps: a quarter of the step):
    /// the integration sensitivity of each term.
    fine_step: RobustnessOut,
}

#[derive(Serialize, Clone)]
struct FsmCheck {
    /// States entered, in order (thesis numbers).
    sequence: Vec<usize>,
    /// Simulated time (s) at which each state of `sequence` was entered.
    entered_at_s: Vec<f64>,
    /// Every state visited exactly once, in ring order from the first
    /// ([`once_per_stride`]); a final return to the first state, the next
    /// cycle's start at the stride's closing toe off, is allowed.
    once_in_order: bool,
    /// The sequence ends with that return to the first state.
    closes_cycle: bool,
    /// Shortest dwell (s) among completed states.
    min_dwell_s: f64,
    /// No dwell shorter than the table's minimum.
    no_chattering: bool,
}

#[derive(Serialize)]
struct RobustnessOut {
    mass_inertia_scale: f64,
    #[serde(flatten)]
    terms: CostTerms,
}

#[derive(Serialize)]
struct BaselineOut {
    name: String,
    #[serde(flatten)]
    terms: CostTerms,
    failure: Option<String>,
    /// Integrated again with ROS2 after ROS34PW2 failed (`Tolerances::ros2_fallback`).
    fell_back_to_ros2: bool,
    fsm: FsmCheck,
}

#[derive(Serialize)]
struct Summary {
    #[serde(rename = "reference_energy_J")]
    reference_energy_j: f64,
    trials: Vec<TrialOut>,
    baselines: Vec<BaselineOut>,
    data: DataOut,
    bbo: BboSettings,
    controller: ControllerOut,
    thesis: ThesisOut,
    wall_time_s: f64,
}

#[derive(Serialize)]
struct DataOut {
    source: &'static str,
    stride_start_s: f64,
    stride_end_s: f64,
    samples: usize,
    #[serde(rename = "body_weight_N")]
    body_weight_n: f64,
    link_lengths_m: [f64; 3],
    belt_surface_velocity_m_per_s: f64,
    #[serde(rename = "contact_fit_cost_N")]
    contact_fit_cost_n: f64,
    contact_params: contact::model::NovelParams,
    /// Thesis §4.4 heel leveling: the heel contact point is this much lower
    /// than the IK heel point, in the contact fit and in the plant (m).
    heel_leveling_offset_m: f64,
    initial_fsm_state: usize,
}

#[derive(Serialize)]
struct ControllerOut {
    rho: f64,
    epsilon: f64,
    compensator_rate_per_s: f64,
    fsm_min_dwell_s: f64,
    hip_gains: controllers::switched::HipGains,
    integrator: &'static str,
    integration: Integration,
}

#[derive(Serialize)]
struct ThesisOut {
    q3_rms_rad: [f64; 2],
    q4_rms_rad: [f64; 2],
    #[serde(rename = "grf_rms_N")]
    grf_rms_n: [f64; 2],
    #[serde(rename = "delta_e3_tolerance_J")]
    delta_e3_tolerance_j: f64,
    #[serde(rename = "reference_energy_J")]
    reference_energy_j: f64,
}

fn baseline(name: &str, run: &StrideRun) -> BaselineOut {
    let c = run.cost;
    BaselineOut {
        name: name.to_owned(),
        terms: c.into(),
        failure: run.failure.as_ref().map(ToString::to_string),
        fell_back_to_ros2: run.stats.fell_back_to_ros2,
        fsm: fsm_check(run, run.time_s.last().copied().unwrap_or(0.0)),
    }
}

fn fsm_check(run: &StrideRun, t_end: f64) -> FsmCheck {
    let sequence: Vec<usize> = run.switches.iter().map(|(_, s)| s.index()).collect();
    let once_in_order = once_per_stride(&sequence);
    let mut dwell = f64::INFINITY;
    for w in run.switches.windows(2) {
        dwell = dwell.min(w[1].0 - w[0].0);
    }
    let _ = t_end;
    FsmCheck {
        closes_cycle: once_in_order && sequence.len() == 6,
        sequence,
        entered_at_s: run.switches.iter().map(|(t, _)| *t).collect(),
        once_in_order,
        min_dwell_s: dwell,
        no_chattering: dwell >= DEFAULT_MIN_DWELL_S - 1e-9,
    }
}

/// The FSM went once around the five-state ring over one stride: the states
/// entered are the ring order from the first one, each once, optionally
/// followed by the first state again. A toe-off to toe-off stride starts
/// and ends with swing flexion, so the closing toe off may fall just inside
/// the last sample (`[3, 4, 0, 1, 2, 3]`) or just after it (`[3, 4, 0, 1, 2]`);
/// both are one cycle. Anything else (a missing state, a repeat, a reversal,
/// more than one return) fails.
fn once_per_stride(sequence: &[usize]) -> bool {
    let Some(&first) = sequence.first() else {
        return false;
    };
    (sequence.len() == 5 || sequence.len() == 6)
        && sequence.iter().enumerate().all(|(k, &s)| s == (first + k) % 5)
}

fn scaled_plant(setup: &StrideSetup, scale: f64) -> Result<StrideSetup, Box<dyn Error>> {
    let p = setup.plant.params().with_mass_scale(scale);
    let mut s = setup.clone();
    s.plant = RobotModel::new(p, setup.plant.friction())?;
    Ok(s)
}

/// Progress and per-generation history for the convergence plot.
struct Progress {
    label: String,
    history: Vec<GenerationRecord>,
    started: Instant,
}

impl Observer for Progress {
    fn observe(&mut self, r: &GenerationRecord) -> std::ops::ControlFlow<()> {
        if r.generation.is_multiple_of(10) {
            eprintln!(
                "{}: generation {} best {:.5} mean {:.4e} infeasible {} ({:.0} s)",
                self.label,
                r.generation,
                r.best_cost,
                r.mean_cost,
                r.infeasible,
                self.started.elapsed().as_secs_f64()
            );
        }
        self.history.push(r.clone());
        std::ops::ControlFlow::Continue(())
    }
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let started = Instant::now();
    let args = parse_args(args)?;
    let out_dir = output_dir("chapter5");
    std::fs::create_dir_all(&out_dir)?;
    eprintln!("chapter5: loading the bundled CSU trial, IK, inverse dynamics, contact fit ...");
    let mut r =
        studies::chapter5::bundled_stride(args.heel_leveling, args.friction_smoothing_m_per_s)?;
    r.setup.integration = match args.fixed_substeps {
        Some(substeps) => {
            Integration::Fixed { substeps, jacobian_every: args.jacobian_every.unwrap_or(1) }
        }
        None => {
            let base = match args.method {
                Method::Ros34pw2 => Tolerances::chapter5(),
                Method::Ros2 => Tolerances::ros2(),
            };
            let tol = base.scaled(args.tolerance_scale);
            Integration::Adaptive(Tolerances {
                jacobian_every: args.jacobian_every.unwrap_or(tol.jacobian_every),
                max_step_s: args.max_step_s.unwrap_or(tol.max_step_s),
                switch_location_s: args.switch_location_s.or(tol.switch_location_s),
                knee_energy_j: args.knee_tolerance_j.unwrap_or(tol.knee_energy_j),
                ..tol
            })
        }
    };
    if let Some(scale) = args.mass_scale {
        eprintln!("chapter5: plant masses and inertias x {scale} (controller Θ0 nominal)");
        r.setup = scaled_plant(&r.setup, scale)?;
    }
    let setup = &r.setup;
    let extra_gains = args
        .gains_files
        .iter()
        .map(|p| read_gains(p).map(|g| (p.display().to_string(), g)))
        .collect::<Result<Vec<_>, _>>()?;
    if args.check_integration {
        return check_integration(&out_dir, setup, &extra_gains);
    }
    let initial = setup.classify_first_sample();
    eprintln!(
        "chapter5: stride {:.2}-{:.2} s ({} samples), reference knee energy {:.3} J, contact fit {:.1} N RMS, initial state {}",
        r.stride_s.0,
        r.stride_s.1,
        setup.reference.time_s().len(),
        setup.reference_energy_j,
        r.contact_cost_n,
        initial.name()
    );
    // Baselines: the Table XIV seeds and the thesis' own optimized gains.
    let mut baselines = Vec::new();
    for (k, cand) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        let g = SwitchedGains::repeated(*cand, TABLE_XV_HIP)?;
        let t0 = Instant::now();
        let run = setup.simulate(&g)?;
        eprintln!(
            "chapter5: Table XIV candidate {}: cost {:.4} ({:.3} s)",
            k + 1,
            run.cost.cost,
            t0.elapsed().as_secs_f64()
        );
        baselines.push(baseline(&format!("Table XIV candidate {}", k + 1), &run));
    }
    for (k, trial) in TABLE_XVII.iter().enumerate() {
        let g = SwitchedGains::new(TABLE_XV_HIP, *trial)?;
        let run = setup.simulate(&g)?;
        eprintln!("chapter5: thesis Table XVII trial {} gains: cost {:.4}", k + 1, run.cost.cost);
        let f = fsm_check(&run, r.stride_s.1);
        eprintln!("chapter5:   FSM {:?} entered at {:.3?} s", f.sequence, f.entered_at_s);
        baselines.push(baseline(&format!("Table XVII trial {} gains", k + 1), &run));
    }
    for (name, g) in &extra_gains {
        let t0 = Instant::now();
        let run = setup.simulate(g)?;
        let f = fsm_check(&run, r.stride_s.1);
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
        baselines.push(baseline(&format!("gains from {name}"), &run));
    }
    let problem = GainProblem::new(setup)?;
    let settings = BboSettings {
        population_size: args.population,
        generations: args.generations,
        ..BboSettings::thesis_controller()
    };
    let bbo = Bbo::new(settings.clone())?;
    let seeds: Vec<Vec<f64>> = TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).map(|g| g.to_vector()))
        .collect::<Result<_, _>>()?;
    let mut trials = Vec::new();
    let mut best_runs = Vec::new();
    let mut histories = Vec::new();
    if !args.evaluate_only {
        for k in 0..args.trials {
            let seed = args.first_seed + k as u64;
            let t0 = Instant::now();
            let mut progress = Progress {
                label: format!("chapter5 trial {} (seed {seed})", k + 1),
                history: Vec::new(),
                started: t0,
            };
            let checkpoint = Checkpoint {
                path: out_dir.join(format!(
                    "checkpoint_seed{seed}_{}x{}_{}{}.json",
                    args.population,
                    args.generations,
                    integration_tag(&setup.integration),
                    if args.heel_leveling { "_leveled" } else { "" }
                )),
                every_generations: 5,
            };
            let result = bbo.minimize(
                &problem,
                RunOptions {
                    initial_candidates: seeds.clone(),
                    observer: Some(&mut progress),
                    checkpoint: Some(checkpoint),
                    ..RunOptions::seeded(seed)
                },
            )?;
            let wall = t0.elapsed().as_secs_f64();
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
            trials.push(TrialOut {
                seed,
                terms: c.into(),
                delta_e3_minus_reference_j: c.delta_e3_j - setup.reference_energy_j,
                wall_time_s: wall,
                evaluations: result.evaluations,
                infeasible_evaluations: result.infeasible_evaluations(),
                gains: result.best_values.clone(),
                fsm: fsm_check(&run, r.stride_s.1),
                robustness,
                fine_step,
            });
            histories.push(if progress.history.is_empty() {
                result.history.clone()
            } else {
                progress.history
            });
            best_runs.push((gains, run));
        }
    }
    write_tables(&out_dir, setup, &trials, &baselines, r.heel_offset_m)?;
    if let Some(k) = trials
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.terms.cost.total_cmp(&b.1.terms.cost))
        .map(|(k, _)| k)
    {
        write_figures(&out_dir, setup, &r, &best_runs[k].1, &histories[k])?;
    } else if let Some(b) = TABLE_XIV_CANDIDATES.first() {
        // Evaluate-only: figures of the first seed candidate.
        let run = setup.simulate(&SwitchedGains::repeated(*b, TABLE_XV_HIP)?)?;
        write_figures(&out_dir, setup, &r, &run, &[])?;
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let summary = Summary {
        reference_energy_j: setup.reference_energy_j,
        trials,
        baselines,
        data: DataOut {
            source: "bundled CSU trial (gaitanalysistoolkit 0.2.0), right leg, first toe-off to toe-off stride",
            stride_start_s: r.stride_s.0,
            stride_end_s: r.stride_s.1,
            samples: setup.reference.time_s().len(),
            body_weight_n: r.body_weight_n,
            link_lengths_m: r.link_lengths_m,
            belt_surface_velocity_m_per_s: r.belt_surface_velocity_m_per_s,
            contact_fit_cost_n: r.contact_cost_n,
            contact_params: r.contact_params,
            heel_leveling_offset_m: r.heel_offset_m,
            initial_fsm_state: initial.index(),
        },
        bbo: settings,
        controller: ControllerOut {
            rho: setup.robust.rho(),
            epsilon: setup.robust.epsilon(),
            compensator_rate_per_s: controllers::robust::DEFAULT_COMPENSATOR_RATE,
            fsm_min_dwell_s: setup.table.min_dwell_s(),
            hip_gains: TABLE_XV_HIP,
            integrator: "linearly implicit W-method, ROS34PW2 (3rd order, embedded 2nd-order estimate) or ROS2 (2nd order, embedded 1st-order estimate) as `integration.method` says; per-state tolerances incl. the knee work; finite-difference Jacobian reused for `jacobian_every` steps and refreshed after a rejection and at FSM switches; FSM switches located to `switch_location_s` when set",
            integration: setup.integration,
        },
        thesis: ThesisOut {
            q3_rms_rad: [0.003954, 0.012917],
            q4_rms_rad: [0.004577, 0.010621],
            grf_rms_n: [51.01, 59.12],
            delta_e3_tolerance_j: 0.05,
            reference_energy_j: 9.565,
        },
        wall_time_s,
    };
    write_json(&out_dir.join("summary.json"), &summary)?;
    println!("wrote {} ({wall_time_s:.1} s)", out_dir.display());
    Ok(())
}

fn write_tables(
    out_dir: &Path,
    setup: &StrideSetup,
    trials: &[TrialOut],
    baselines: &[BaselineOut],
    heel_offset_m: f64,
) -> Result<(), Box<dyn Error>> {
    let mut md = String::new();
    writeln!(
        md,
        "Baselines (heel contact point lowered by {:.1} mm, thesis §4.4 leveling; FSM states entered, thesis numbers 0-4):",
        1e3 * heel_offset_m
    )?;
    writeln!(md)?;
    writeln!(
        md,
        "| gains | q3 RMS (rad) | q4 RMS (rad) | E3 cost (J) | GRF RMS (N) | cost | FSM sequence | once in order | min dwell (s) |"
    )?;
    writeln!(md, "|---|---|---|---|---|---|---|---|---|")?;
    for b in baselines {
        writeln!(
            md,
            "| {} | {:.6} | {:.6} | {:.4} | {:.2} | {:.4}{} | {:?} | {} | {:.3} |",
            b.name,
            b.terms.q3_rms_rad,
            b.terms.q4_rms_rad,
            b.terms.e3_cost_j,
            b.terms.grf_rms_n,
            b.terms.cost,
            if b.terms.diverged { " (diverged)" } else { "" },
            b.fsm.sequence,
            b.fsm.once_in_order,
            b.fsm.min_dwell_s
        )?;
    }
    writeln!(md)?;
    writeln!(md, "Table XVI (shape): cost terms and knee energy of the optimized controllers")?;
    writeln!(
        md,
        "reference energy absorbed at the knee: {:.4} J (thesis AB01: 9.565 J)",
        setup.reference_energy_j
    )?;
    writeln!(md)?;
    write!(md, "| measure |")?;
    for (k, t) in trials.iter().enumerate() {
        write!(md, " trial {} (seed {}) |", k + 1, t.seed)?;
    }
    writeln!(md, " thesis range |")?;
    write!(md, "|---|")?;
    for _ in trials {
        write!(md, "---|")?;
    }
    writeln!(md, "---|")?;
    type Row = (&'static str, fn(&TrialOut) -> f64, &'static str, &'static str);
    let rows: [Row; 7] = [
        ("q3 cost (rad)", |t| t.terms.q3_rms_rad, "{:.6}", "0.0040-0.0129"),
        ("q4 cost (rad)", |t| t.terms.q4_rms_rad, "{:.6}", "0.0046-0.0106"),
        ("E3 cost (J)", |t| t.terms.e3_cost_j, "{:.4}", "0.0010-0.0491"),
        ("GRF cost (N)", |t| t.terms.grf_rms_n, "{:.2}", "51.01-59.12"),
        ("cost", |t| t.terms.cost, "{:.4}", "0.2708-0.3131"),
        ("ΔE3 (J)", |t| t.terms.delta_e3_j, "{:.4}", "9.5606-9.6141"),
        ("ΔE3 - reference (J)", |t| t.delta_e3_minus_reference_j, "{:+.4}", "within ±0.05"),
    ];
    for (name, f, fmt, thesis) in rows {
        write!(md, "| {name} |")?;
        for t in trials {
            let v = f(t);
            let s = match fmt {
                "{:.6}" => format!("{v:.6}"),
                "{:.4}" => format!("{v:.4}"),
                "{:.2}" => format!("{v:.2}"),
                _ => format!("{v:+.4}"),
            };
            write!(md, " {s} |")?;
        }
        writeln!(md, " {thesis} |")?;
    }
    writeln!(md)?;
    writeln!(
        md,
        "Robustness (plant masses and inertias scaled, controller Θ0 nominal): cost at 0.9 / 1.1"
    )?;
    for (k, t) in trials.iter().enumerate() {
        let c: Vec<String> = t
            .robustness
            .iter()
            .map(|r| {
                format!("{:.4}{}", r.terms.cost, if r.terms.diverged { " (diverged)" } else { "" })
            })
            .collect();
        writeln!(md, "- trial {}: nominal {:.4}, {}", k + 1, t.terms.cost, c.join(" / "))?;
    }
    writeln!(md)?;
    writeln!(
        md,
        "Integration check: the optimized gains re-simulated more finely (adaptive: tolerances / 10; fixed: step / 4) (cost; ΔE3 J):"
    )?;
    for (k, t) in trials.iter().enumerate() {
        writeln!(
            md,
            "- trial {}: {:.4} vs {:.4}; ΔE3 {:.4} vs {:.4}; GRF {:.2} vs {:.2} N",
            k + 1,
            t.fine_step.terms.cost,
            t.terms.cost,
            t.fine_step.terms.delta_e3_j,
            t.terms.delta_e3_j,
            t.fine_step.terms.grf_rms_n,
            t.terms.grf_rms_n
        )?;
    }
    writeln!(md)?;
    writeln!(
        md,
        "FSM on the optimized runs (sequence of states entered; once in order; min dwell):"
    )?;
    for (k, t) in trials.iter().enumerate() {
        writeln!(
            md,
            "- trial {}: {:?}, once in order: {}, min dwell {:.3} s",
            k + 1,
            t.fsm.sequence,
            t.fsm.once_in_order,
            t.fsm.min_dwell_s
        )?;
    }
    // Table XVII: gains per state and trial.
    writeln!(md)?;
    writeln!(md, "Table XVII (shape): optimized gains")?;
    writeln!(md)?;
    write!(md, "| state | gain |")?;
    for k in 0..trials.len() {
        write!(md, " trial {} |", k + 1)?;
    }
    writeln!(md)?;
    write!(md, "|---|---|")?;
    for _ in trials {
        write!(md, "---|")?;
    }
    writeln!(md)?;
    let mut gains_csv = CsvTable::new();
    for s in 0..5 {
        for (g, name) in STATE_GAIN_NAMES.iter().enumerate() {
            write!(
                md,
                "| {} | {name} |",
                if g == 0 { format!("State {s}") } else { String::new() }
            )?;
            for t in trials {
                write!(md, " {:.2} |", t.gains[10 * s + g])?;
            }
            writeln!(md)?;
        }
    }
    for (k, t) in trials.iter().enumerate() {
        gains_csv = gains_csv.column(
            &format!("trial{}_seed{} (state-major, Table XIII order)", k + 1, t.seed),
            &t.gains,
        )?;
    }
    let mut csv = CsvTable::new();
    let col = |f: fn(&TrialOut) -> f64| trials.iter().map(f).collect::<Vec<f64>>();
    csv = csv
        .column("seed (-)", &col(|t| t.seed as f64))?
        .column("q3_rms (rad)", &col(|t| t.terms.q3_rms_rad))?
        .column("q4_rms (rad)", &col(|t| t.terms.q4_rms_rad))?
        .column("e3_cost (J)", &col(|t| t.terms.e3_cost_j))?
        .column("grf_rms (N)", &col(|t| t.terms.grf_rms_n))?
        .column("cost (-)", &col(|t| t.terms.cost))?
        .column("delta_e3 (J)", &col(|t| t.terms.delta_e3_j))?
        .column("wall_time (s)", &col(|t| t.wall_time_s))?;
    if !trials.is_empty() {
        csv.write(&out_dir.join("table_xvi.csv"))?;
        gains_csv.write(&out_dir.join("table_xvii.csv"))?;
    }
    write_atomic(&out_dir.join("tables.md"), md.as_bytes())?;
    print!("{md}");
    Ok(())
}

fn write_figures(
    out_dir: &Path,
    setup: &StrideSetup,
    r: &studies::chapter5::BundledStride,
    run: &StrideRun,
    history: &[GenerationRecord],
) -> Result<(), Box<dyn Error>> {
    let t = &run.time_s;
    if run.q[0].len() != t.len() {
        eprintln!("chapter5: the plotted run failed ({:?}); no trajectory figures", run.failure);
        return Ok(());
    }
    // Figure 40: convergence of the best cost and its terms (terms
    // re-evaluated for the best candidate of each generation).
    if !history.is_empty() {
        let gens: Vec<f64> = history.iter().map(|h| h.generation as f64).collect();
        let mut terms: Vec<StrideCost> = Vec::with_capacity(history.len());
        let mut last: Option<(Vec<f64>, StrideCost)> = None;
        for h in history {
            let c = match &last {
                Some((v, c)) if *v == h.best_values => *c,
                _ => {
                    let c = setup.cost(&SwitchedGains::from_vector(&h.best_values, setup.hip)?)?;
                    last = Some((h.best_values.clone(), c));
                    c
                }
            };
            terms.push(c);
        }
        let pick = |f: fn(&StrideCost) -> f64| terms.iter().map(f).collect::<Vec<f64>>();
        Figure::new(2)
            .panel(LinePlot::new("best cost (5.21)", "generation", "cost").series(
                "cost",
                &gens,
                &pick(|c| c.cost),
            ))
            .panel(
                LinePlot::new("tracking terms", "generation", "RMS (rad)")
                    .series("q3", &gens, &pick(|c| c.q3_rms_rad))
                    .series("q4", &gens, &pick(|c| c.q4_rms_rad)),
            )
            .panel(LinePlot::new("energy term", "generation", "E3 cost (J)").series(
                "E3",
                &gens,
                &pick(|c| c.e3_cost_j),
            ))
            .panel(LinePlot::new("GRF term", "generation", "GRF RMS (N)").series(
                "GRF",
                &gens,
                &pick(|c| c.grf_rms_n),
            ))
            .write(&out_dir.join("fig40_convergence.svg"))?;
    }
    // Figure 41: tracking of all four joints.
    let names = ["q1 hip slide (m)", "q2 hip (rad)", "q3 knee (rad)", "q4 ankle (rad)"];
    let mut fig = Figure::new(2);
    for (j, name) in names.iter().enumerate() {
        fig =
            fig.panel(
                LinePlot::new(name, "time (s)", name)
                    .series("simulated", t, &run.q[j])
                    .dashed_series("reference", t, setup.reference.positions(j)),
            );
    }
    fig.write(&out_dir.join("fig41_tracking.svg"))?;
    // Figure 42: vertical GRF.
    LinePlot::new("vertical GRF", "time (s)", "force (N)")
        .series("simulated total", t, &run.grf_vertical_n)
        .series("heel", t, &run.heel_vertical_n)
        .series("toe", t, &run.toe_vertical_n)
        .dashed_series("measured", t, &setup.grf_reference_n)
        .write(&out_dir.join("fig42_grf.svg"))?;
    // Figure 43: FSM state.
    let states: Vec<f64> = run.state.iter().map(|&s| s as f64).collect();
    LinePlot::new("gait state (0 early stance .. 4 swing extension)", "time (s)", "state")
        .series("state", t, &states)
        .write(&out_dir.join("fig43_states.svg"))?;
    // Figure 44: control efforts.
    let mut fig = Figure::new(2);
    let unames = ["u1 slide (N)", "u2 hip (N m)", "u3 knee (N m)", "u4 ankle (N m)"];
    for (j, name) in unames.iter().enumerate() {
        fig = fig.panel(LinePlot::new(name, "time (s)", name).series("u", t, &run.u[j]));
    }
    fig.write(&out_dir.join("fig44_torques.svg"))?;
    // Figure 45: ΔE3 over the stride vs the reference.
    let mut e_ref = vec![0.0; t.len()];
    for k in 1..t.len() {
        e_ref[k] =
            e_ref[k - 1] - 0.5 * (r.knee_power_w[k] + r.knee_power_w[k - 1]) * (t[k] - t[k - 1]);
    }
    LinePlot::new("energy absorbed at the knee", "time (s)", "ΔE3 (J)")
        .series("simulated -∫u3 q3' dt", t, &run.knee_absorbed_j)
        .dashed_series("reference -∫P_knee dt", t, &e_ref)
        .write(&out_dir.join("fig45_delta_e3.svg"))?;
    let mut csv = CsvTable::new()
        .column("time (s)", t)?
        .column("q1 (m)", &run.q[0])?
        .column("q2 (rad)", &run.q[1])?
        .column("q3 (rad)", &run.q[2])?
        .column("q4 (rad)", &run.q[3])?
        .column("q3_ref (rad)", setup.reference.positions(2))?
        .column("q4_ref (rad)", setup.reference.positions(3))?
        .column("u3 (N m)", &run.u[2])?
        .column("u4 (N m)", &run.u[3])?
        .column("grf_sim (N)", &run.grf_vertical_n)?
        .column("grf_ref (N)", &setup.grf_reference_n)?
        .column("delta_e3_sim (J)", &run.knee_absorbed_j)?
        .column("delta_e3_ref (J)", &e_ref)?;
    csv = csv.column("state (-)", &states)?;
    csv.write(&out_dir.join("best_run.csv"))?;
    let _ = GaitState::ALL;
    Ok(())
}

/// A gain vector from a JSON file: an array of 50 numbers, or an object
/// with a `gains` array (a trial of `summary.json`).
fn read_gains(path: &Path) -> Result<SwitchedGains, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let array = value.get("gains").unwrap_or(&value);
    let gains: Vec<f64> = array
        .as_array()
        .ok_or_else(|| format!("{}: expected an array of 50 gains", path.display()))?
        .iter()
        .enumerate()
        .map(|(k, v)| {
            v.as_f64().ok_or_else(|| format!("{}: gain {k} is not a number", path.display()))
        })
        .collect::<Result<_, _>>()?;
    SwitchedGains::from_vector(&gains, TABLE_XV_HIP)
        .map_err(|e| format!("{}: {e}", path.display()).into())
}

/// A short name of the integration setting, for checkpoint file names (a
/// checkpoint is never resumed into another setting).
fn integration_tag(integration: &Integration) -> String {
    match integration {
        Integration::Fixed { substeps, .. } => format!("substeps{substeps}"),
        Integration::Adaptive(t) => {
            // Relative to the method's own base setting; ROS2 runs keep the
            // tags of the checkpoints written before ROS34PW2 existed.
            let (reference, method) = match t.method {
                Method::Ros2 => (Tolerances::ros2(), ""),
                Method::Ros34pw2 => (Tolerances::chapter5(), "_ros34pw2"),
            };
            let located = t.switch_location_s.map(|s| format!("_loc{s:.0e}")).unwrap_or_default();
            format!(
                "adaptive_tol{:.0e}{method}{located}",
                t.knee_energy_j / reference.knee_energy_j
            )
        }
    }
}

/// The same setup integrated more finely: adaptive tolerances / 10, or a
/// fixed step / 4.
fn finer(setup: &StrideSetup) -> StrideSetup {
    let mut fine = setup.clone();
    fine.integration = match setup.integration {
        Integration::Fixed { substeps, jacobian_every } => {
            Integration::Fixed { substeps: 4 * substeps, jacobian_every }
        }
        Integration::Adaptive(t) => Integration::Adaptive(t.scaled(0.1)),
    };
    fine
}

/// Integration study: the baselines, the trials of `summary.json` and any
/// `--gains` vectors simulated with fixed steps of 0.25 ms and 1/16 ms and
/// with error control at the run's tolerances x 1, 0.1 and 0.01 and with
/// the other method (ROS2 at `Tolerances::ros2` x 0.01, switches located);
/// writes
/// `integration_check.md` / `.json`.
fn check_integration(
    out_dir: &Path,
    setup: &StrideSetup,
    extra: &[(String, SwitchedGains)],
) -> Result<(), Box<dyn Error>> {
    #[derive(Serialize)]
    struct Row {
        gains: String,
        integration: String,
        q3_rms_rad: f64,
        q4_rms_rad: f64,
        #[serde(rename = "grf_rms_N")]
        grf_rms_n: f64,
        #[serde(rename = "delta_e3_J")]
        delta_e3_j: f64,
        cost: f64,
        accepted_steps: usize,
        rejected_steps: usize,
        rhs_calls: usize,
        min_step_s: f64,
        wall_time_s: f64,
        failure: Option<String>,
    }
    let mut sets: Vec<(String, SwitchedGains)> = Vec::new();
    for (k, c) in TABLE_XIV_CANDIDATES.iter().enumerate() {
        sets.push((
            format!("Table XIV candidate {}", k + 1),
            SwitchedGains::repeated(*c, TABLE_XV_HIP)?,
        ));
    }
    for (k, t) in TABLE_XVII.iter().enumerate() {
        sets.push((format!("Table XVII trial {}", k + 1), SwitchedGains::new(TABLE_XV_HIP, *t)?));
    }
    if let Ok(text) = std::fs::read_to_string(out_dir.join("summary.json")) {
        let summary: serde_json::Value = serde_json::from_str(&text)?;
        for t in summary["trials"].as_array().into_iter().flatten() {
            let gains: Vec<f64> = t["gains"]
                .as_array()
                .ok_or("summary.json: trial without gains")?
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .collect();
            let name = format!("summary.json trial seed {}", t["seed"]);
            sets.push((name, SwitchedGains::from_vector(&gains, setup.hip)?));
        }
    }
    sets.extend(extra.iter().cloned());
    // The run's own adaptive settings (--tolerance-scale, --jacobian-every).
    let base = match setup.integration {
        Integration::Adaptive(t) => t,
        Integration::Fixed { .. } => Tolerances::chapter5(),
    };
    let settings: Vec<(String, Integration)> = vec![
        (
            "fixed 0.25 ms".into(),
            Integration::Fixed { substeps: FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        (
            "fixed 0.0625 ms".into(),
            Integration::Fixed { substeps: 4 * FIXED_SUBSTEPS, jacobian_every: 1 },
        ),
        ("adaptive tol x1".into(), Integration::Adaptive(base)),
        ("adaptive tol x0.1".into(), Integration::Adaptive(base.scaled(0.1))),
        ("adaptive tol x0.01".into(), Integration::Adaptive(base.scaled(0.01))),
        (
            "ROS2 at Tolerances::ros2 x0.01, located (independent)".into(),
            Integration::Adaptive(Tolerances {
                switch_location_s: Some(1e-5),
                ..Tolerances::ros2().scaled(0.01)
            }),
        ),
    ];
    let mut rows = Vec::new();
    let mut md = String::from(
        "| gains | integration | q3 RMS (rad) | q4 RMS (rad) | GRF RMS (N) | ΔE3 (J) | cost | steps (rejected) | RHS calls | min step (s) | time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (name, g) in &sets {
        for (label, integration) in &settings {
            let mut s = setup.clone();
            s.integration = *integration;
            let t0 = Instant::now();
            let run = s.simulate(g)?;
            let wall = t0.elapsed().as_secs_f64();
            let c = run.cost;
            writeln!(
                md,
                "| {name} | {label} | {:.6} | {:.6} | {:.2} | {:.4} | {:.4} | {} ({}) | {} | {:.2e} | {wall:.3} |",
                c.q3_rms_rad,
                c.q4_rms_rad,
                c.grf_rms_n,
                c.delta_e3_j,
                c.cost,
                run.stats.accepted_steps,
                run.stats.rejected_steps,
                run.stats.rhs_calls,
                run.stats.min_step_s,
            )?;
            eprintln!(
                "chapter5: {name}, {label}: cost {:.4}, ΔE3 {:.4} J, {} steps ({wall:.2} s){}",
                c.cost,
                c.delta_e3_j,
                run.stats.accepted_steps,
                run.failure.as_ref().map(|f| format!(" FAILED: {f}")).unwrap_or_default()
            );
            rows.push(Row {
                gains: name.clone(),
                integration: label.clone(),
                q3_rms_rad: c.q3_rms_rad,
                q4_rms_rad: c.q4_rms_rad,
                grf_rms_n: c.grf_rms_n,
                delta_e3_j: c.delta_e3_j,
                cost: c.cost,
                accepted_steps: run.stats.accepted_steps,
                rejected_steps: run.stats.rejected_steps,
                rhs_calls: run.stats.rhs_calls,
                min_step_s: run.stats.min_step_s,
                wall_time_s: wall,
                failure: run.failure.as_ref().map(ToString::to_string),
            });
        }
    }
    write_atomic(&out_dir.join("integration_check.md"), md.as_bytes())?;
    write_json(&out_dir.join("integration_check.json"), &rows)?;
    print!("{md}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::once_per_stride;

    #[test]
    fn one_cycle_with_or_without_the_closing_return() {
        assert!(once_per_stride(&[3, 4, 0, 1, 2]));
        assert!(once_per_stride(&[3, 4, 0, 1, 2, 3]));
        assert!(once_per_stride(&[0, 1, 2, 3, 4]));
        // Stuck in swing (the unleveled CSU run), a skipped state, a second
        // cycle, a reversal, nothing.
        assert!(!once_per_stride(&[3, 4]));
        assert!(!once_per_stride(&[3, 4, 0, 2, 3]));
        assert!(!once_per_stride(&[3, 4, 0, 1, 2, 3, 4]));
        assert!(!once_per_stride(&[3, 4, 3, 4, 0]));
        assert!(!once_per_stride(&[]));
    }
}

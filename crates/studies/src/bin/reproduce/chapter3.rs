//! Chapter 3 reproduction: the regenerative crank-slider knee actuator,
//! simulated at the thesis' parameters and designed by BBO (thesis Ch. III).
//!
//! ```text
//! reproduce chapter3 [--csv FILE] [--quick] [--seed N]
//! ```
//!
//! Input stride, in this order of preference:
//! 1. `--csv FILE`: a user's stride with columns `time_s`, `knee_angle_rad`
//!    (flexion positive) and `knee_moment_nm` (internal, extensor positive),
//!    uniformly sampled;
//! 2. the thesis' own Cleveland Clinic stride
//!    (`ccf-orthotrak/orthotrak_sub1_fast_walk.csv` under `REGEN_LEG_DATA_DIR`,
//!    READING-NOTES), the only input the thesis' numbers can be compared with;
//! 3. otherwise the first heel-strike stride of the bundled CSU trial, knee
//!    moment from `gait-data`'s 2-D inverse dynamics (the output says so).
//!
//! Runs: the basic model at Table IV; the complex-friction model at Table IV
//! with the preload 10 % of the basic model's peak axial force (3.25); the
//! generalized model at Table V trial 1; five seeded BBO trials of the basic
//! model (Table II settings, seeds N..N+4) and the complex model at the best
//! of them; five seeded BBO trials of the generalized model; five of the
//! complex model with its screw sized per candidate (not in the thesis,
//! [`DesignProblem::complex_sized`]). The fifteen trials
//! run in parallel across trials (one per core; each trial is bit-identical
//! whatever the scheduling). `--quick` shrinks the BBO to 40 x 20 and the
//! polishes to 100 evaluations (a smoke test).
//!
//! Outputs (atomic) under `target/reproduce/chapter3/`: `summary.json`,
//! one CSV per simulation and per BBO history, SVG figures shaped like
//! thesis Figures 16-29, and a table beside the thesis' values on stdout.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use actuator::design::{DesignProblem, Polished, values_from_design};
use actuator::model::{Actuator, Friction, GENERALIZED_SCREW_EFFICIENCY};
use actuator::params::{ComplexFrictionParams, DesignParams};
use actuator::reference::{KneeSample, StrideReference};
use actuator::simulate::{StrideSimulation, simulate_stride};
use evo_opt::{Bbo, BboSettings, OptimizationResult, ProgressLog, RunOptions};
use gait_data::data_dirs::{bundled_csu_trial, shared_data_dir};
use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
use gait_data::inverse_dynamics::{InverseDynamicsConfig, inverse_dynamics_2d};
use gait_data::readers::orthotrak::read_cc_knee_stride;
use gait_data::readers::read_trial2d;
use gait_data::spline::{SplineDerivatives, spline};
use serde_json::{Value, json};
use studies::report::{CsvTable, Figure, LinePlot, output_dir, write_json};

/// RK4 steps per data interval for the reported simulations (h = 1.04 ms at 60 Hz).
const REPORT_SUBSTEPS: usize = 16;
/// RK4 steps per data interval inside the BBO (h = 2.08 ms at 60 Hz): the
/// charge gain differs from the h/8 value by ~1e-6 C (see docs/chapter3.md);
/// every optimum is re-simulated at [`REPORT_SUBSTEPS`].
const BBO_SUBSTEPS: usize = 8;
/// Nelder-Mead polish budget per BBO optimum (evaluations; not in the thesis).
const POLISH_EVALUATIONS: usize = 4000;
/// The polish budget of `--quick` (a smoke test).
const QUICK_POLISH_EVALUATIONS: usize = 100;
/// Seeded BBO trials per model (issue: "five seeded trials per model").
const TRIALS: u64 = 5;
/// Body mass of the bundled CSU trial's subject (kg).
const BUNDLED_MASS_KG: f64 = 67.2;
/// Inverse-dynamics cutoff for the bundled trial (Hz), as the CSU lab's test.
const ID_CUTOFF_HZ: f64 = 6.0;

/// Thesis values (Tables IV, V; §3.3.1-§3.3.3).
mod thesis {
    pub(super) const BASIC_CHARGE_C: f64 = 0.3932;
    pub(super) const BASIC_ENERGY_J: f64 = 11.94;
    pub(super) const HUMAN_ENERGY_J: f64 = 26.58;
    pub(super) const PEAK_AXIAL_FORCE_N: f64 = 1421.0;
    pub(super) const BASIC_RMS_RAD: f64 = 7.52e-5;
    pub(super) const PRELOAD_N: f64 = 142.1;
    pub(super) const COMPLEX_CHARGE_C: f64 = 0.2620;
    pub(super) const COMPLEX_ENERGY_J: f64 = 7.95;
    pub(super) const COMPLEX_MIN_EFFICIENCY: f64 = 0.97;
    pub(super) const COMPLEX_RMS_RAD: f64 = 7.9578e-5;
    pub(super) const GEN_CHARGE_C: f64 = 0.056;
    pub(super) const GEN_ENERGY_J: f64 = 1.85;
    pub(super) const GEN_FRICTION_J: f64 = 9.67;
    pub(super) const GEN_RMS_RAD: f64 = 1.1e-3;
    /// Table V: (charge C, energy J, friction J) of trials 1-5.
    pub(super) const TABLE_V: [(f64, f64, f64); 5] = [
        (0.056, 1.85, 9.67),
        (0.060, 1.92, 9.58),
        (0.056, 1.85, 9.66),
        (0.055, 1.84, 9.66),
        (0.060, 1.94, 9.53),
    ];
}

struct Args {
    csv: Option<PathBuf>,
    quick: bool,
    seed: u64,
}

fn parse_args(args: &[String]) -> Result<Args, Box<dyn Error>> {
    let mut out = Args { csv: None, quick: false, seed: 1 };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--csv" => out.csv = Some(PathBuf::from(it.next().ok_or("--csv needs a file")?)),
            "--quick" => out.quick = true,
            "--seed" => out.seed = it.next().ok_or("--seed needs a number")?.parse()?,
            other => {
                return Err(format!(
                    "unknown argument `{other}`; usage: reproduce chapter3 [--csv FILE] [--quick] [--seed N]"
                )
                .into());
            }
        }
    }
    Ok(out)
}

/// A knee stride: samples and where they came from.
struct Stride {
    source: String,
    comparable_with_thesis: bool,
    time_s: Vec<f64>,
    knee_angle_rad: Vec<f64>,
    knee_moment_nm: Vec<f64>,
}

fn load_stride(args: &Args) -> Result<Stride, Box<dyn Error>> {
    if let Some(path) = &args.csv {
        return read_user_csv(path);
    }
    if let Some(dir) = shared_data_dir() {
        let s = read_cc_knee_stride(&dir)?;
        return Ok(Stride {
            source: format!("thesis CC stride {} ({} kg)", s.source.display(), s.body_mass_kg),
            comparable_with_thesis: true,
            time_s: s.time_s,
            knee_angle_rad: s.knee_angle_rad,
            knee_moment_nm: s.knee_moment_nm,
        });
    }
    let path = bundled_csu_trial();
    let trial = read_trial2d(&path, BUNDLED_MASS_KG)?;
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(ID_CUTOFF_HZ))?;
    let fp = trial.force_plate.as_ref().ok_or("bundled trial has no force plate")?;
    let events = detect_events(&path, &trial.time_s, &fp.fy_n, &EventConfig::default_50n())?;
    let stride = *strides(&events, StrideBoundary::HeelStrike)
        .first()
        .ok_or("no complete heel-strike stride in the bundled trial")?;
    // One sample past the next heel strike closes the stride.
    let range = stride.start.index..(stride.end.index + 1).min(id.time_s.len());
    let t0 = id.time_s[range.start];
    Ok(Stride {
        source: format!(
            "bundled CSU trial {} (first heel-strike stride, {:.3} s; knee moment from 2-D inverse dynamics at {ID_CUTOFF_HZ} Hz, {BUNDLED_MASS_KG} kg). NOT the thesis' stride: the thesis' numbers are not comparable",
            path.display(),
            stride.duration_s()
        ),
        comparable_with_thesis: false,
        time_s: id.time_s[range.clone()].iter().map(|t| t - t0).collect(),
        knee_angle_rad: id.knee.angle_rad[range.clone()].to_vec(),
        // inverse_dynamics_2d: knee flexion positive, so the extensor moment is negative.
        knee_moment_nm: id.knee.moment_nm_per_kg[range]
            .iter()
            .map(|m| -m * BUNDLED_MASS_KG)
            .collect(),
    })
}

fn read_user_csv(path: &Path) -> Result<Stride, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| format!("{}: empty file", path.display()))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |n: &str| {
        names
            .iter()
            .position(|h| *h == n)
            .ok_or_else(|| format!("{}: no column `{n}`", path.display()))
    };
    let (it, ia, im) = (col("time_s")?, col("knee_angle_rad")?, col("knee_moment_nm")?);
    let (mut t, mut a, mut m) = (vec![], vec![], vec![]);
    for (line_no, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |i: usize| -> Result<f64, String> {
            let raw = fields.get(i).ok_or_else(|| {
                format!("{}:{}: missing column {}", path.display(), line_no + 1, i + 1)
            })?;
            raw.parse::<f64>()
                .map_err(|e| format!("{}:{}:{}: `{raw}`: {e}", path.display(), line_no + 1, i + 1))
        };
        t.push(get(it)?);
        a.push(get(ia)?);
        m.push(get(im)?);
    }
    Ok(Stride {
        source: format!("user CSV {}", path.display()),
        comparable_with_thesis: false,
        time_s: t,
        knee_angle_rad: a,
        knee_moment_nm: m,
    })
}

/// The stride splined as thesis §2.1 (not-a-knot; angle with two
/// derivatives, moment without), sampled on the RK4 grid.
fn reference(stride: &Stride, substeps: usize) -> Result<StrideReference, Box<dyn Error>> {
    let angle = SplineDerivatives::fit(&stride.time_s, &stride.knee_angle_rad)?;
    let moment = spline(&stride.time_s, &stride.knee_moment_nm)?;
    let (t0, t1) = (stride.time_s[0], stride.time_s[stride.time_s.len() - 1]);
    Ok(StrideReference::from_fn(t0, t1, stride.time_s.len() - 1, substeps, |t| KneeSample {
        knee_angle_rad: angle.position.evaluate(t),
        knee_velocity_rad_per_s: angle.velocity.evaluate(t),
        knee_acceleration_rad_per_s2: angle.acceleration.evaluate(t),
        knee_moment_nm: moment.evaluate(t),
    })?)
}

fn design_json(d: &DesignParams) -> Value {
    json!({
        "capacitance_F": d.capacitance_f,
        "spring_stiffness_Nm_per_rad": d.spring_stiffness_nm_per_rad,
        "link_a_m": d.link_a_m,
        "link_d_m": d.link_d_m,
        "gamma_rad": d.gamma_rad,
        "phi_l_rad": d.phi_l_rad,
        "lead_mm_per_rev": d.lead_mm_per_rev,
        "initial_charge_C": d.initial_charge_c,
    })
}

fn write_simulation(dir: &Path, name: &str, sim: &StrideSimulation) -> Result<(), Box<dyn Error>> {
    let r = &sim.record;
    CsvTable::new()
        .column("time_s", &r.time_s)?
        .column("knee_angle_ref_rad", &r.knee_angle_ref_rad)?
        .column("knee_angle_rad", &r.knee_angle_rad)?
        .column("motor_speed_rad_per_s", &r.motor_speed_rad_per_s)?
        .column("capacitor_charge_C", &r.capacitor_charge_c)?
        .column("capacitor_voltage_V", &r.capacitor_voltage_v)?
        .column("capacitor_current_A", &r.capacitor_current_a)?
        .column("converter_ratio_u", &r.converter_ratio)?
        .column("axial_force_N", &r.axial_force_n)?
        .column("screw_force_N", &r.screw_force_n)?
        .column("eta", &r.eta)?
        .column("power_human_W", &r.power_human_w)?
        .column("power_spring_W", &r.power_spring_w)?
        .column("power_nut_W", &r.power_nut_w)?
        .column("power_motor_inertia_W", &r.power_motor_inertia_w)?
        .column("power_armature_W", &r.power_armature_w)?
        .column("power_friction_W", &r.power_friction_w)?
        .column("power_capacitor_W", &r.power_capacitor_w)?
        .column("energy_human_J", &r.energy_human_j)?
        .column("energy_spring_J", &r.energy_spring_j)?
        .column("energy_nut_J", &r.energy_nut_j)?
        .column("energy_motor_inertia_J", &r.energy_motor_inertia_j)?
        .column("energy_armature_J", &r.energy_armature_j)?
        .column("energy_friction_J", &r.energy_friction_j)?
        .column("energy_capacitor_J", &r.energy_capacitor_j)?
        .column("screw_efficiency", &r.screw_efficiency)?
        .write(&dir.join(format!("{name}.csv")))?;
    Ok(())
}

/// Figures like the thesis' per-model set: tracking (17/19/25), electrical
/// (18/20/26), energy (21/27), power (22/28), efficiency (23/29).
fn write_figures(
    dir: &Path,
    name: &str,
    label: &str,
    numbers: [&str; 5],
    sim: &StrideSimulation,
) -> Result<(), Box<dyn Error>> {
    let r = &sim.record;
    let t = &r.time_s;
    let err: Vec<f64> =
        r.knee_angle_ref_rad.iter().zip(&r.knee_angle_rad).map(|(a, b)| b - a).collect();
    Figure::new(2)
        .panel(
            LinePlot::new(&format!("{label}: tracking"), "time (s)", "knee angle (rad)")
                .dashed_series("reference", t, &r.knee_angle_ref_rad)
                .series("simulated", t, &r.knee_angle_rad),
        )
        .panel(
            LinePlot::new(
                &format!("{label}: tracking error"),
                "time (s)",
                "phi_sim - phi_ref (rad)",
            )
            .series("error", t, &err),
        )
        .write(&dir.join(format!("fig{}_{name}_tracking.svg", numbers[0])))?;
    let dq: Vec<f64> = r.capacitor_charge_c.iter().map(|q| q - r.capacitor_charge_c[0]).collect();
    Figure::new(3)
        .panel(
            LinePlot::new("(a) capacitor charge gained", "time (s)", "q_C - q_C0 (C)")
                .series("charge", t, &dq),
        )
        .panel(LinePlot::new("(b) capacitor voltage", "time (s)", "voltage (V)").series(
            "voltage",
            t,
            &r.capacitor_voltage_v,
        ))
        .panel(LinePlot::new("(c) capacitor current", "time (s)", "current (A)").series(
            "current",
            t,
            &r.capacitor_current_a,
        ))
        .write(&dir.join(format!("fig{}_{name}_electrical.svg", numbers[1])))?;
    // Thesis sign convention for Figures 21/27: a negative change is energy
    // gained by the component; the human's input is plotted as delivered.
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    LinePlot::new(
        &format!("{label}: change in energy per component (negative = gained)"),
        "time (s)",
        "energy (J)",
    )
    .series("human (input)", t, &r.energy_human_j)
    .series("spring", t, &neg(&r.energy_spring_j))
    .series("nut", t, &neg(&r.energy_nut_j))
    .series("motor inertia", t, &neg(&r.energy_motor_inertia_j))
    .series("armature R", t, &neg(&r.energy_armature_j))
    .series("friction", t, &neg(&r.energy_friction_j))
    .series("capacitor", t, &neg(&r.energy_capacitor_j))
    .write(&dir.join(format!("fig{}_{name}_energy.svg", numbers[2])))?;
    LinePlot::new(
        &format!("{label}: power per component (positive = into the bond graph)"),
        "time (s)",
        "power (W)",
    )
    .series("human", t, &r.power_human_w)
    .series("spring", t, &neg(&r.power_spring_w))
    .series("nut", t, &neg(&r.power_nut_w))
    .series("motor inertia", t, &neg(&r.power_motor_inertia_w))
    .series("armature R", t, &neg(&r.power_armature_w))
    .series("friction", t, &neg(&r.power_friction_w))
    .series("capacitor", t, &neg(&r.power_capacitor_w))
    .write(&dir.join(format!("fig{}_{name}_power.svg", numbers[3])))?;
    LinePlot::new(
        &format!("{label}: cumulative ballscrew efficiency"),
        "time (s)",
        "efficiency (-)",
    )
    .series("efficiency", t, &r.screw_efficiency)
    .write(&dir.join(format!("fig{}_{name}_efficiency.svg", numbers[4])))?;
    Ok(())
}

fn write_history(
    dir: &Path,
    name: &str,
    result: &OptimizationResult,
) -> Result<(), Box<dyn Error>> {
    let g: Vec<f64> = result.history.iter().map(|h| h.generation as f64).collect();
    let best: Vec<f64> = result.history.iter().map(|h| h.best_cost).collect();
    let mean: Vec<f64> = result.history.iter().map(|h| h.mean_cost).collect();
    let infeasible: Vec<f64> = result.history.iter().map(|h| h.infeasible as f64).collect();
    CsvTable::new()
        .column("generation", &g)?
        .column("best_cost_C", &best)?
        .column("mean_finite_cost_C", &mean)?
        .column("infeasible_count", &infeasible)?
        .write(&dir.join(format!("{name}_history.csv")))?;
    Ok(())
}

/// One seeded BBO trial: the run, its best design, its wall time (s) and,
/// if asked, the Nelder-Mead polish of that design (not in the thesis).
struct Trial {
    seed: u64,
    run: OptimizationResult,
    best: DesignParams,
    secs: f64,
    polished: Option<Polished>,
}

/// A BBO trial to run: the problem, the seed, a log label and the problem
/// (at the report step) to polish its optimum on, if any.
struct TrialJob<'a> {
    problem: &'a DesignProblem,
    polish_evaluations: usize,
    seed: u64,
    label: &'static str,
    polish_on: Option<&'a DesignProblem>,
}

fn bbo(
    job: &TrialJob<'_>,
    settings: &BboSettings,
    parallel: bool,
) -> Result<Trial, Box<dyn Error>> {
    let start = Instant::now();
    let mut log = ProgressLog { label: format!("{} seed {}", job.label, job.seed), every: 25 };
    let options = RunOptions { observer: Some(&mut log), parallel, ..RunOptions::seeded(job.seed) };
    let run = Bbo::new(settings.clone())?.minimize(job.problem, options)?;
    let best = actuator::design::design_from_values(&run.best_values);
    let polished = match job.polish_on {
        Some(p) => Some(p.polish(&best, job.polish_evaluations)?),
        None => None,
    };
    Ok(Trial { seed: job.seed, run, best, secs: start.elapsed().as_secs_f64(), polished })
}

/// Run independent BBO trials in parallel, one per thread (as many threads
/// as cores). Each trial is a pure function of its seed (evo-opt runs are
/// bit-identical for any thread count), so the results do not depend on the
/// scheduling; they are returned in job order.
fn bbo_trials(jobs: &[TrialJob<'_>], settings: &BboSettings) -> Result<Vec<Trial>, Box<dyn Error>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(jobs.len());
    // With several trials per thread pool, evaluate each population serially.
    let inner_parallel = threads <= 1;
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<Trial, String>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..threads.max(1) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let result = bbo(job, settings, inner_parallel).map_err(|e| e.to_string());
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(result);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|slot| match slot.into_inner().ok().flatten() {
            Some(Ok(trial)) => Ok(trial),
            Some(Err(e)) => Err(e.into()),
            None => Err("a BBO trial thread panicked".into()),
        })
        .collect()
}

/// Simulate a BBO optimum at the report step; an optimum on the `|u| <= 1`
/// boundary can be infeasible there by ~1e-6, in which case it is simulated
/// at the BBO step it was found at (and the log says so).
fn resimulate(
    actuator: &Actuator,
    report: &StrideReference,
    bbo: &StrideReference,
) -> Result<StrideSimulation, Box<dyn Error>> {
    match simulate_stride(actuator, report) {
        Ok(s) => Ok(s),
        Err(e) => {
            eprintln!(
                "chapter3: optimum infeasible at the report step ({e}); simulated at the BBO step"
            );
            Ok(simulate_stride(actuator, bbo)?)
        }
    }
}

/// `summary.json` entry of one BBO trial with its Nelder-Mead polish.
fn polished_trial_json(
    seed: u64,
    run: &OptimizationResult,
    best: &DesignParams,
    sim: &StrideSimulation,
    secs: f64,
    polished: &Polished,
    polished_sim: &StrideSimulation,
) -> Value {
    json!({
        "seed": seed,
        "charge_gain_C": sim.summary.charge_gain_c,
        "energy_gain_J": sim.summary.capacitor_energy_gain_j,
        "friction_loss_J": sim.summary.friction_loss_j,
        "polished": {
            "charge_gain_C": polished_sim.summary.charge_gain_c,
            "energy_gain_J": polished_sim.summary.capacitor_energy_gain_j,
            "friction_loss_J": polished_sim.summary.friction_loss_j,
            "evaluations": polished.evaluations,
            "design": design_json(&polished.design),
            "summary": polished_sim.summary,
        },
        "bbo_best_cost_C": run.best_cost,
        "evaluations": run.evaluations,
        "infeasible_evaluations": run.infeasible_evaluations(),
        "wall_time_s": secs,
        "design": design_json(best),
        "summary": sim.summary,
    })
}

fn row(what: &str, ours: f64, thesis: Option<f64>) -> String {
    match thesis {
        Some(th) => {
            format!("{what:<46} {ours:>12.5} {th:>12.5} {:>+9.2} %", 100.0 * (ours - th) / th.abs())
        }
        None => format!("{what:<46} {ours:>12.5} {:>12} {:>11}", "-", "-"),
    }
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let wall = Instant::now();
    let args = parse_args(args)?;
    let dir = output_dir("chapter3");
    let stride = load_stride(&args)?;
    eprintln!("chapter3: input {}", stride.source);
    let comparable = stride.comparable_with_thesis;
    let th = |v: f64| comparable.then_some(v);
    let report_ref = reference(&stride, REPORT_SUBSTEPS)?;
    let bbo_ref = reference(&stride, BBO_SUBSTEPS)?;
    eprintln!(
        "chapter3: {} samples, {:.3} s; report step {:.3} ms, BBO step {:.3} ms",
        stride.time_s.len(),
        report_ref.t_end_s() - report_ref.t_start_s(),
        1e3 * report_ref.step_s(),
        1e3 * bbo_ref.step_s()
    );

    // Thesis parameter sets. On a stride other than the CC one these may be
    // infeasible (|u| > 1): reported, not fatal.
    let basic_iv = simulate_stride(&Actuator::basic(DesignParams::table_iv())?, &report_ref);
    let preload_iv = basic_iv
        .as_ref()
        .map(|s| ComplexFrictionParams::preload_from_peak_axial_force(s.summary.peak_axial_force_n))
        .unwrap_or(thesis::PRELOAD_N);
    let complex_iv =
        simulate_stride(&Actuator::complex(DesignParams::table_iv(), preload_iv)?, &report_ref);
    let table_v1 = DesignParams::table_v_trial(1).ok_or("Table V trial 1")?;
    let gen_v1 = simulate_stride(&Actuator::generalized(table_v1)?, &report_ref);
    for (name, sim, numbers) in [
        ("basic_table_iv", &basic_iv, ["17", "18", "21b", "22b", "23b"]),
        ("complex_table_iv", &complex_iv, ["19", "20", "21", "22", "23"]),
        ("generalized_table_v_trial1", &gen_v1, ["25", "26", "27", "28", "29"]),
    ] {
        match sim {
            Ok(s) => {
                write_simulation(&dir, name, s)?;
                write_figures(&dir, name, name, numbers, s)?;
            }
            Err(e) => eprintln!("chapter3: {name}: {e}"),
        }
    }

    // BBO, Table II.
    let settings = if args.quick {
        BboSettings { population_size: 40, generations: 20, ..BboSettings::thesis_actuator() }
    } else {
        BboSettings::thesis_actuator()
    };
    let polish_evaluations = if args.quick { QUICK_POLISH_EVALUATIONS } else { POLISH_EVALUATIONS };
    let basic_problem = DesignProblem::new(bbo_ref.clone(), Friction::None)?;
    let gen_problem = DesignProblem::new(
        bbo_ref.clone(),
        Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
    )?;
    let gen_polish_problem = DesignProblem::new(
        report_ref.clone(),
        Friction::Generalized { efficiency: GENERALIZED_SCREW_EFFICIENCY },
    )?;
    // The complex model with its screw sized per candidate (not in the
    // thesis, which simulated it only at the basic optimum).
    let complex_problem = DesignProblem::complex_sized(bbo_ref.clone())?;
    let complex_polish_problem = DesignProblem::complex_sized(report_ref.clone())?;
    // Five seeded trials per model, all fifteen run in parallel across trials.
    let bbo_start = Instant::now();
    let mut jobs: Vec<TrialJob<'_>> = (0..TRIALS)
        .map(|k| TrialJob {
            problem: &basic_problem,
            seed: args.seed + k,
            polish_evaluations,
            label: "bbo basic",
            polish_on: None,
        })
        .collect();
    jobs.extend((0..TRIALS).map(|k| TrialJob {
        problem: &gen_problem,
        seed: args.seed + k,
        polish_evaluations,
        label: "bbo generalized",
        polish_on: Some(&gen_polish_problem),
    }));
    jobs.extend((0..TRIALS).map(|k| TrialJob {
        problem: &complex_problem,
        seed: args.seed + k,
        polish_evaluations,
        label: "bbo complex",
        polish_on: Some(&complex_polish_problem),
    }));
    let mut trials = bbo_trials(&jobs, &settings)?;
    let bbo_secs = bbo_start.elapsed().as_secs_f64();
    let complex_runs = trials.split_off(2 * TRIALS as usize);
    let gen_runs = trials.split_off(TRIALS as usize);
    let basic_runs = trials;

    // Basic model: every trial re-simulated at the report step; the best of
    // the five is the reported optimum (polished, complex model at it).
    let mut basic_trials = Vec::new();
    let mut basic_convergence = LinePlot::new(
        "Figure 16: BBO basic model, best cost per generation",
        "generation",
        "cost -(q_final - q_initial) (C)",
    );
    for (k, trial) in basic_runs.into_iter().enumerate() {
        write_history(&dir, &format!("bbo_basic_trial{}", k + 1), &trial.run)?;
        let sim = resimulate(&Actuator::basic(trial.best)?, &report_ref, &bbo_ref)?;
        let g: Vec<f64> = trial.run.history.iter().map(|h| h.generation as f64).collect();
        let c: Vec<f64> = trial.run.history.iter().map(|h| h.best_cost).collect();
        basic_convergence = basic_convergence.series(&format!("seed {}", trial.seed), &g, &c);
        basic_trials.push((trial, sim));
    }
    basic_convergence.write(&dir.join("fig16_bbo_basic_convergence.svg"))?;
    let best_k = (0..basic_trials.len())
        .max_by(|&a, &b| {
            basic_trials[a]
                .1
                .summary
                .charge_gain_c
                .total_cmp(&basic_trials[b].1.summary.charge_gain_c)
        })
        .ok_or("no basic BBO trial")?;
    let (basic_trial, basic_bbo_sim) = &basic_trials[best_k];
    let basic_bbo_design = basic_trial.best;
    let basic_seed = basic_trial.seed;
    write_history(&dir, "bbo_basic", &basic_trial.run)?;
    // The polish works at the report step, so that its boundary optimum
    // (|u| = 1 to within 1e-7) stays feasible where it is reported.
    let basic_polish = DesignProblem::new(report_ref.clone(), Friction::None)?
        .polish(&basic_bbo_design, polish_evaluations)?;
    let basic_best = basic_polish.design;
    let basic_best_sim = simulate_stride(&Actuator::basic(basic_best)?, &report_ref)?;
    write_simulation(&dir, "bbo_basic_best", &basic_best_sim)?;
    write_figures(
        &dir,
        "bbo_basic_best",
        "BBO basic optimum",
        ["17o", "18o", "21o", "22o", "23o"],
        &basic_best_sim,
    )?;
    // The complex model at the BBO optimum (before the polish, which puts
    // |u| on its bound so that any added friction makes it infeasible).
    let preload_opt = ComplexFrictionParams::preload_from_peak_axial_force(
        basic_bbo_sim.summary.peak_axial_force_n,
    );
    let complex_opt =
        simulate_stride(&Actuator::complex(basic_bbo_design, preload_opt)?, &report_ref);
    if let Ok(s) = &complex_opt {
        write_simulation(&dir, "complex_at_bbo_basic", s)?;
        write_figures(
            &dir,
            "complex_at_bbo_basic",
            "complex at BBO basic optimum",
            ["19o", "20o", "21o2", "22o2", "23o2"],
            s,
        )?;
    }

    let mut gen_trials = Vec::new();
    let mut convergence = LinePlot::new(
        "Figure 24: BBO generalized friction, best cost per generation",
        "generation",
        "cost -(q_final - q_initial) (C)",
    );
    for (trial_index, trial) in gen_runs.into_iter().enumerate() {
        let Trial { seed, run, best, secs, polished } = trial;
        let polished = polished.ok_or("generalized trial without its polish")?;
        write_history(&dir, &format!("bbo_generalized_trial{}", trial_index + 1), &run)?;
        let sim = resimulate(&Actuator::generalized(best)?, &report_ref, &bbo_ref)?;
        let polished_sim = simulate_stride(&Actuator::generalized(polished.design)?, &report_ref)?;
        write_simulation(
            &dir,
            &format!("bbo_generalized_trial{}_polished", trial_index + 1),
            &polished_sim,
        )?;
        write_simulation(&dir, &format!("bbo_generalized_trial{}", trial_index + 1), &sim)?;
        if trial_index == 0 {
            write_figures(
                &dir,
                "bbo_generalized_trial1",
                "BBO generalized trial 1",
                ["25o", "26o", "27o", "28o", "29o"],
                &sim,
            )?;
        }
        let g: Vec<f64> = run.history.iter().map(|h| h.generation as f64).collect();
        let c: Vec<f64> = run.history.iter().map(|h| h.best_cost).collect();
        convergence = convergence.series(&format!("seed {seed}"), &g, &c);
        gen_trials.push((seed, run, best, sim, secs, polished, polished_sim));
    }
    convergence.write(&dir.join("fig24_bbo_generalized_convergence.svg"))?;

    // Complex model, screw sized per candidate: each optimum re-simulated at
    // the report step with the screw sized for it there.
    let mut complex_trials = Vec::new();
    let mut complex_convergence = LinePlot::new(
        "BBO complex friction (screw sized per candidate), best cost per generation",
        "generation",
        "cost -(q_final - q_initial) (C)",
    );
    for (trial_index, trial) in complex_runs.into_iter().enumerate() {
        let Trial { seed, run, best, secs, polished } = trial;
        let polished = polished.ok_or("complex trial without its polish")?;
        let name = format!("bbo_complex_trial{}", trial_index + 1);
        write_history(&dir, &name, &run)?;
        let act = complex_polish_problem.actuator(best)?;
        let preload_n = match act.friction() {
            Friction::Complex(p) => p.preload_n,
            _ => f64::NAN,
        };
        let sim = match simulate_stride(&act, &report_ref) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("chapter3: {name}: infeasible at the report step ({e}); BBO step");
                simulate_stride(&complex_problem.actuator(best)?, &bbo_ref)?
            }
        };
        let polished_sim =
            simulate_stride(&complex_polish_problem.actuator(polished.design)?, &report_ref)?;
        write_simulation(&dir, &name, &sim)?;
        write_simulation(&dir, &format!("{name}_polished"), &polished_sim)?;
        let g: Vec<f64> = run.history.iter().map(|h| h.generation as f64).collect();
        let c: Vec<f64> = run.history.iter().map(|h| h.best_cost).collect();
        complex_convergence = complex_convergence.series(&format!("seed {seed}"), &g, &c);
        complex_trials.push((seed, run, best, sim, secs, polished, polished_sim, preload_n));
    }
    complex_convergence.write(&dir.join("bbo_complex_convergence.svg"))?;

    // summary.json
    let sim_json = |s: &Result<StrideSimulation, actuator::ActuatorError>| match s {
        Ok(s) => serde_json::to_value(s.summary).unwrap_or(Value::Null),
        Err(e) => json!({ "infeasible": e.to_string() }),
    };
    let pick = |s: &Result<StrideSimulation, actuator::ActuatorError>,
                f: fn(&StrideSimulation) -> f64| {
        s.as_ref().map(f).map_or(Value::Null, Value::from)
    };
    let gen_list: Vec<Value> = gen_trials
        .iter()
        .map(|(seed, run, best, sim, secs, polished, polished_sim)| {
            polished_trial_json(*seed, run, best, sim, *secs, polished, polished_sim)
        })
        .collect();
    let complex_list: Vec<Value> = complex_trials
        .iter()
        .map(|(seed, run, best, sim, secs, polished, polished_sim, preload_n)| {
            let mut v = polished_trial_json(*seed, run, best, sim, *secs, polished, polished_sim);
            v["armature_loss_J"] = json!(sim.summary.armature_loss_j);
            v["min_screw_efficiency"] = json!(sim.summary.min_screw_efficiency);
            v["peak_axial_force_N"] = json!(sim.summary.peak_axial_force_n);
            v["preload_N"] = json!(preload_n);
            v["lead_mm_per_rev"] = json!(best.lead_mm_per_rev);
            v
        })
        .collect();
    let basic_list: Vec<Value> = basic_trials
        .iter()
        .map(|(t, sim)| {
            json!({
                "seed": t.seed,
                "charge_gain_C": sim.summary.charge_gain_c,
                "energy_gain_J": sim.summary.capacitor_energy_gain_j,
                "lead_mm_per_rev": t.best.lead_mm_per_rev,
                "max_abs_converter_ratio": sim.summary.max_abs_converter_ratio,
                "bbo_best_cost_C": t.run.best_cost,
                "evaluations": t.run.evaluations,
                "infeasible_evaluations": t.run.infeasible_evaluations(),
                "wall_time_s": t.secs,
                "design": design_json(&t.best),
            })
        })
        .collect();
    let basic_gains: Vec<f64> = basic_trials.iter().map(|t| t.1.summary.charge_gain_c).collect();
    let (bmin, bmax) = basic_gains
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &g| (a.min(g), b.max(g)));
    let gains: Vec<f64> = gen_trials.iter().map(|t| t.3.summary.charge_gain_c).collect();
    let (gmin, gmax) =
        gains.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &g| (a.min(g), b.max(g)));
    let polished_gains: Vec<f64> = gen_trials.iter().map(|t| t.6.summary.charge_gain_c).collect();
    let (pmin, pmax) = polished_gains
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &g| (a.min(g), b.max(g)));
    let total_secs = wall.elapsed().as_secs_f64();
    let summary = json!({
        "input": stride.source,
        "comparable_with_thesis": comparable,
        "report_step_s": report_ref.step_s(),
        "bbo_step_s": bbo_ref.step_s(),
        "bbo_settings": {
            "population_size": settings.population_size,
            "generations": settings.generations,
            "elites": settings.elites,
            "mutation_probability": settings.mutation_probability,
        },
        "basic_table_iv": {
            "charge_gain_C": pick(&basic_iv, |s| s.summary.charge_gain_c),
            "energy_gain_J": pick(&basic_iv, |s| s.summary.capacitor_energy_gain_j),
            "human_energy_J": pick(&basic_iv, |s| s.summary.human_energy_j),
            "peak_axial_force_N": pick(&basic_iv, |s| s.summary.peak_axial_force_n),
            "tracking_rms_rad": pick(&basic_iv, |s| s.summary.tracking_rms_rad),
            "preload_N": preload_iv,
            "summary": sim_json(&basic_iv),
        },
        "complex_table_iv": {
            "charge_gain_C": pick(&complex_iv, |s| s.summary.charge_gain_c),
            "energy_gain_J": pick(&complex_iv, |s| s.summary.capacitor_energy_gain_j),
            "min_screw_efficiency": pick(&complex_iv, |s| s.summary.min_screw_efficiency),
            "friction_loss_J": pick(&complex_iv, |s| s.summary.friction_loss_j),
            "armature_loss_J": pick(&complex_iv, |s| s.summary.armature_loss_j),
            "preload_N": preload_iv,
            "summary": sim_json(&complex_iv),
        },
        "generalized_table_v_trial1": {
            "charge_gain_C": pick(&gen_v1, |s| s.summary.charge_gain_c),
            "energy_gain_J": pick(&gen_v1, |s| s.summary.capacitor_energy_gain_j),
            "friction_loss_J": pick(&gen_v1, |s| s.summary.friction_loss_j),
            "tracking_rms_rad": pick(&gen_v1, |s| s.summary.tracking_rms_rad),
            "summary": sim_json(&gen_v1),
        },
        "bbo_basic": {
            "best_charge_gain_C": basic_bbo_sim.summary.charge_gain_c,
            "polished_charge_gain_C": basic_best_sim.summary.charge_gain_c,
            "polish_evaluations": basic_polish.evaluations,
            "seed": basic_seed,
            "bbo_best_cost_C": basic_trial.run.best_cost,
            "evaluations": basic_trial.run.evaluations,
            "infeasible_evaluations": basic_trial.run.infeasible_evaluations(),
            "wall_time_s": basic_trial.secs,
            "trials": basic_list,
            "spread_C": { "min": bmin, "max": bmax },
            "design": design_json(&basic_best),
            "design_values": values_from_design(&basic_best),
            "summary": basic_best_sim.summary,
            "complex_at_optimum": {
                "preload_N": preload_opt,
                "peak_axial_force_N": basic_bbo_sim.summary.peak_axial_force_n,
                "design": "the BBO optimum before the polish",
                "summary": sim_json(&complex_opt),
            },
        },
        "bbo_generalized": gen_list,
        "bbo_generalized_spread_C": { "min": gmin, "max": gmax },
        "bbo_generalized_polished_spread_C": { "min": pmin, "max": pmax },
        "bbo_complex": {
            "note": "not in the thesis: the complex-friction model designed by BBO with the Nook screw of §3.3.2 sized per candidate (preload 10 % of its peak axial force (3.25) on the reference)",
            "trials": complex_list,
        },
        "polish": "Nelder-Mead (fminsearch) from each BBO optimum over the continuous variables, lead fixed, not in the thesis",
        "wall_time_s": total_secs,
        "bbo_wall_time_s": bbo_secs,
        "bbo_threads": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "thesis": {
            "basic_table_iv": { "charge_gain_C": thesis::BASIC_CHARGE_C, "energy_gain_J": thesis::BASIC_ENERGY_J, "human_energy_J": thesis::HUMAN_ENERGY_J, "peak_axial_force_N": thesis::PEAK_AXIAL_FORCE_N, "tracking_rms_rad": thesis::BASIC_RMS_RAD },
            "complex_table_iv": { "charge_gain_C": thesis::COMPLEX_CHARGE_C, "energy_gain_J": thesis::COMPLEX_ENERGY_J, "min_screw_efficiency": thesis::COMPLEX_MIN_EFFICIENCY, "preload_N": thesis::PRELOAD_N },
            "generalized_table_v": thesis::TABLE_V.iter().map(|(q, e, f)| json!({"charge_gain_C": q, "energy_gain_J": e, "friction_loss_J": f})).collect::<Vec<_>>(),
        },
    });
    write_json(&dir.join("summary.json"), &summary)?;

    // Table on stdout.
    let mut out = String::new();
    let push = |out: &mut String, s: String| {
        out.push_str(&s);
        out.push('\n');
    };
    push(&mut out, format!("Chapter III reproduction — input: {}", stride.source));
    if !comparable {
        push(&mut out, "NOTE: not the thesis' CC stride; thesis columns omitted.".into());
    }
    push(&mut out, format!("{:<46} {:>12} {:>12} {:>11}", "quantity", "ours", "thesis", "diff"));
    let s = |r: &Result<StrideSimulation, actuator::ActuatorError>,
             f: fn(&StrideSimulation) -> f64| { r.as_ref().map(f).unwrap_or(f64::NAN) };
    push(&mut out, "-- Table IV, basic model".into());
    push(
        &mut out,
        row(
            "charge gain (C)",
            s(&basic_iv, |x| x.summary.charge_gain_c),
            th(thesis::BASIC_CHARGE_C),
        ),
    );
    push(
        &mut out,
        row(
            "capacitor energy gain (J)",
            s(&basic_iv, |x| x.summary.capacitor_energy_gain_j),
            th(thesis::BASIC_ENERGY_J),
        ),
    );
    push(
        &mut out,
        row(
            "net human input (J)",
            s(&basic_iv, |x| x.summary.human_energy_j),
            th(thesis::HUMAN_ENERGY_J),
        ),
    );
    push(
        &mut out,
        row(
            "peak axial force (3.25) (N)",
            s(&basic_iv, |x| x.summary.peak_axial_force_n),
            th(thesis::PEAK_AXIAL_FORCE_N),
        ),
    );
    push(
        &mut out,
        row(
            "tracking RMS (3.24) (rad)",
            s(&basic_iv, |x| x.summary.tracking_rms_rad),
            th(thesis::BASIC_RMS_RAD),
        ),
    );
    push(&mut out, row("armature loss (J)", s(&basic_iv, |x| x.summary.armature_loss_j), None));
    push(&mut out, row("energy residual (J)", s(&basic_iv, |x| x.summary.energy_residual_j), None));
    push(&mut out, "-- Table IV, complex friction model".into());
    push(&mut out, row("preload F_P = 10 % peak (N)", preload_iv, th(thesis::PRELOAD_N)));
    push(
        &mut out,
        row(
            "charge gain (C)",
            s(&complex_iv, |x| x.summary.charge_gain_c),
            th(thesis::COMPLEX_CHARGE_C),
        ),
    );
    push(
        &mut out,
        row(
            "capacitor energy gain (J)",
            s(&complex_iv, |x| x.summary.capacitor_energy_gain_j),
            th(thesis::COMPLEX_ENERGY_J),
        ),
    );
    push(
        &mut out,
        row(
            "lowest screw efficiency",
            s(&complex_iv, |x| x.summary.min_screw_efficiency),
            th(thesis::COMPLEX_MIN_EFFICIENCY),
        ),
    );
    push(&mut out, row("friction loss (J)", s(&complex_iv, |x| x.summary.friction_loss_j), None));
    push(&mut out, row("armature loss (J)", s(&complex_iv, |x| x.summary.armature_loss_j), None));
    push(
        &mut out,
        row(
            "tracking RMS (3.24) (rad)",
            s(&complex_iv, |x| x.summary.tracking_rms_rad),
            th(thesis::COMPLEX_RMS_RAD),
        ),
    );
    push(
        &mut out,
        row("energy residual (J)", s(&complex_iv, |x| x.summary.energy_residual_j), None),
    );
    push(&mut out, "-- Table V trial 1, generalized friction model".into());
    push(
        &mut out,
        row("charge gain (C)", s(&gen_v1, |x| x.summary.charge_gain_c), th(thesis::GEN_CHARGE_C)),
    );
    push(
        &mut out,
        row(
            "capacitor energy gain (J)",
            s(&gen_v1, |x| x.summary.capacitor_energy_gain_j),
            th(thesis::GEN_ENERGY_J),
        ),
    );
    push(
        &mut out,
        row(
            "friction loss (J)",
            s(&gen_v1, |x| x.summary.friction_loss_j),
            th(thesis::GEN_FRICTION_J),
        ),
    );
    push(
        &mut out,
        row("imbalance - friction (J)", s(&gen_v1, |x| x.summary.energy_residual_j), None),
    );
    push(
        &mut out,
        row(
            "tracking RMS (3.24) (rad)",
            s(&gen_v1, |x| x.summary.tracking_rms_rad),
            th(thesis::GEN_RMS_RAD),
        ),
    );
    push(
        &mut out,
        format!(
            "-- BBO basic model, five trials ({} x {}; all ten trials {:.1} s wall)",
            settings.population_size, settings.generations, bbo_secs
        ),
    );
    for (k, (t, sim)) in basic_trials.iter().enumerate() {
        push(
            &mut out,
            format!(
                "trial {} (seed {}, {:.1} s, {} of {} candidates infeasible): lead {} mm/rev, charge gain {:.5} C, max |u| {:.6}",
                k + 1,
                t.seed,
                t.secs,
                t.run.infeasible_evaluations(),
                t.run.evaluations,
                t.best.lead_mm_per_rev,
                sim.summary.charge_gain_c,
                sim.summary.max_abs_converter_ratio
            ),
        );
    }
    push(
        &mut out,
        format!("five-trial charge gain spread: {bmin:.5} .. {bmax:.5} C; best: seed {basic_seed}"),
    );
    push(
        &mut out,
        row(
            "best charge gain, BBO (C)",
            basic_bbo_sim.summary.charge_gain_c,
            th(thesis::BASIC_CHARGE_C),
        ),
    );
    push(
        &mut out,
        row(
            "best charge gain, BBO + polish (C)",
            basic_best_sim.summary.charge_gain_c,
            th(thesis::BASIC_CHARGE_C),
        ),
    );
    push(&mut out, format!("   design {:?}", values_from_design(&basic_best)));
    push(&mut out, row("complex at optimum: preload (N)", preload_opt, None));
    push(
        &mut out,
        row(
            "complex at optimum: charge gain (C)",
            s(&complex_opt, |x| x.summary.charge_gain_c),
            None,
        ),
    );
    push(
        &mut out,
        format!(
            "-- BBO generalized model, five trials ({} x {})",
            settings.population_size, settings.generations
        ),
    );
    for (k, (seed, run, best, sim, secs, _, polished_sim)) in gen_trials.iter().enumerate() {
        let (tq, te, tf) = thesis::TABLE_V[k];
        push(
            &mut out,
            format!(
                "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev",
                k + 1,
                run.infeasible_evaluations(),
                run.evaluations,
                best.lead_mm_per_rev
            ),
        );
        push(&mut out, row("   charge gain (C)", sim.summary.charge_gain_c, th(tq)));
        push(
            &mut out,
            row("   capacitor energy gain (J)", sim.summary.capacitor_energy_gain_j, th(te)),
        );
        push(&mut out, row("   friction loss (J)", sim.summary.friction_loss_j, th(tf)));
        push(
            &mut out,
            row("   after polish: charge gain (C)", polished_sim.summary.charge_gain_c, th(tq)),
        );
    }
    push(
        &mut out,
        format!(
            "five-trial charge gain spread: {gmin:.5} .. {gmax:.5} C (thesis 0.055 .. 0.060 C)"
        ),
    );
    push(&mut out, format!("after Nelder-Mead polish:      {pmin:.5} .. {pmax:.5} C"));
    push(
        &mut out,
        format!(
            "-- BBO complex friction model, screw sized per candidate (not in the thesis), five trials ({} x {})",
            settings.population_size, settings.generations
        ),
    );
    for (k, (seed, run, best, sim, secs, _, polished_sim, preload_n)) in
        complex_trials.iter().enumerate()
    {
        push(
            &mut out,
            format!(
                "trial {} (seed {seed}, {secs:.1} s, {} of {} candidates infeasible): lead {} mm/rev, preload {preload_n:.1} N, charge gain {:.5} C ({:.5} C polished), friction {:.3} J, armature {:.3} J, lowest screw efficiency {:.4}",
                k + 1,
                run.infeasible_evaluations(),
                run.evaluations,
                best.lead_mm_per_rev,
                sim.summary.charge_gain_c,
                polished_sim.summary.charge_gain_c,
                sim.summary.friction_loss_j,
                sim.summary.armature_loss_j,
                sim.summary.min_screw_efficiency,
            ),
        );
    }
    push(
        &mut out,
        format!(
            "complex at the BBO basic optimum: {}",
            match &complex_opt {
                Ok(_) => "feasible".to_string(),
                Err(e) => e.to_string(),
            }
        ),
    );
    push(&mut out, format!("wall time: {total_secs:.1} s; outputs in {}", dir.display()));
    print!("{out}");
    studies::report::write_atomic(&dir.join("table.txt"), out.as_bytes())?;
    Ok(())
}

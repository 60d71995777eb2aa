//! The run of the Chapter V front study: NSGA-II with its archive, the
//! placed gains, the weighted runs and Morris, gathered into a [`Report`].

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::stride::{GainProblem, StrideSetup};
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use evo_opt::{
    Checkpoint, FrontRecord, MultiObjectiveOptions, Nsga2, Nsga2Result, Nsga2Settings, hypervolume,
};
use serde::{Deserialize, Serialize};

use super::compare::{GrfProblem, Optimizer, create_dir, process_cpu_s, weighted_run};
use super::front::{canonical, dominates, extremes, ideal, non_dominated};
use super::morris::MorrisOut;
use super::output::{
    ComparisonOut, FloorOut, FrontOut, HistoryRow, PlacedOut, RunOut, Summary, TermsOut,
    WeightedRunOut,
};
use super::{
    Config, FrontPoint, FrontProblem, THESIS_BEST_COST, evaluate_gains, placed_gains, short_hash,
    weighted_cost,
};
use crate::StudyError;
use crate::chapter5::TrialStride;
use crate::report::write_atomic;

/// A Chapter V front run: its summary (serialized as `summary.json`), the
/// whole front and the archive's size.
#[derive(Debug, Clone)]
pub struct Report {
    /// `summary.json`.
    pub summary: Summary,
    /// The front, in canonical order (sorted by objectives).
    pub front: Vec<FrontPoint>,
    /// Every feasible point NSGA-II evaluated, canonical order.
    pub archive: Vec<FrontPoint>,
}

/// The archive file saved beside an NSGA-II checkpoint.
#[derive(Serialize, Deserialize)]
struct ArchiveFile {
    tag: String,
    points: Vec<FrontPoint>,
}

/// Builds the stride of `config` ([`super::build_stride`]) and runs the
/// study on it.
///
/// # Errors
/// As [`super::build_stride`] and [`run_on_stride`].
pub fn run(config: &Config) -> Result<Report, StudyError> {
    eprintln!("chapter5-front: loading the trial, IK, inverse dynamics, contact fit ...");
    let stride = super::build_stride(config)?;
    run_on_stride(config, &stride)
}

/// The study on a stride already built (its `setup` as it is: loop physics
/// and integration included).
///
/// # Errors
/// [`StudyError::Option`] for bad settings; the simulation's, optimizers'
/// and checkpoints' errors.
pub fn run_on_stride(config: &Config, stride: &TrialStride) -> Result<Report, StudyError> {
    config.validate()?;
    let started = Instant::now();
    let cpu0 = process_cpu_s();
    let setup = &stride.setup;
    let gain_problem = GainProblem::new(setup)?;
    let problem = FrontProblem::new(setup)?;
    let nsga2_settings = Nsga2Settings {
        reference_point: Some(config.reference_point.to_vec()),
        ..config.nsga2.clone()
    };
    let files = checkpoint_files(config, &problem, &nsga2_settings);
    if let (Some(dir), Some((_, archive_path))) = (&config.checkpoint_dir, &files) {
        create_dir(dir)?;
        resume_archive(archive_path, &problem)?;
    }
    let initial: Vec<Vec<f64>> = TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| SwitchedGains::repeated(*c, TABLE_XV_HIP).map(|g| g.to_vector()))
        .collect::<Result<_, _>>()?;
    let nsga_started = Instant::now();
    let nsga_cpu0 = process_cpu_s();
    let result = run_nsga2(config, &problem, &nsga2_settings, files.as_ref(), &initial)?;
    let nsga_wall = nsga_started.elapsed().as_secs_f64();
    let nsga_cpu = cpu_since(nsga_cpu0);
    let mut archive = problem.archive().clone();
    canonical(&mut archive);
    let front = non_dominated(archive.clone());
    let objectives: Vec<Vec<f64>> = front.iter().map(|p| p.objectives.to_vec()).collect();
    let hv = hypervolume(&objectives, &config.reference_point)?;
    let population_front: Vec<Vec<f64>> = result.front_objectives();
    let hv_population = hypervolume(&population_front, &config.reference_point)?;
    eprintln!(
        "chapter5-front: front {} points of {} feasible evaluated (hypervolume {hv:.6} rad N J)",
        front.len(),
        archive.len()
    );

    // The front's best weighted point, and the placed gains.
    let best_front = front
        .iter()
        .min_by(|a, b| {
            a.cost().total_cmp(&b.cost()).then_with(|| {
                a.gains
                    .iter()
                    .zip(&b.gains)
                    .map(|(x, y)| x.total_cmp(y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
        })
        .cloned();
    let mut placed = Vec::new();
    for (name, gains) in placed_gains()? {
        placed.push(place(setup, &front, &name, gains)?);
    }

    let weighted = weighted_from_front(
        config,
        setup,
        &gain_problem,
        &front,
        best_front.as_ref(),
        &mut placed,
    )?;
    let grf_only = grf_only(config, setup, &gain_problem, &front, &mut placed)?;
    let morris = morris(config, setup, &gain_problem, &placed)?;
    let comparison = comparison(config, setup, &gain_problem, &front, &initial, &mut placed)?;
    let floor = floor(&archive, &front, &placed);
    let reached = floor.min_weighted_cost_evaluated <= THESIS_BEST_COST;
    let summary = Summary {
        question: format!(
            "is a weighted cost (5.21) <= {THESIS_BEST_COST} reachable on this stride?"
        ),
        answer: if reached {
            format!(
                "yes: {:.4} ({})",
                floor.min_weighted_cost_evaluated, floor.min_weighted_cost_point
            )
        } else {
            format!(
                "not by any of the {} feasible points kept (the NSGA-II archive and the placed gains, the optima of every weighted run among them): the lowest weighted cost is {:.4} ({}); the lowest GRF RMS of any of them is {:.2} N, whose GRF term alone is {:.4}",
                floor.evaluated_points,
                floor.min_weighted_cost_evaluated,
                floor.min_weighted_cost_point,
                floor.ideal_point[1],
                floor.ideal_point[1] * controllers::cost::GRF_WEIGHT_PER_N
            )
        },
        reached,
        stride: format!(
            "{:.3}-{:.3} s, {} samples, reference knee energy {:.3} J, contact fit {:.2} N RMS",
            stride.stride_s.0,
            stride.stride_s.1,
            setup.reference.time_s().len(),
            setup.reference_energy_j,
            stride.contact_cost_n
        ),
        physics: config.physics,
        integration: format!("{:?}", setup.integration),
        objectives: super::OBJECTIVE_NAMES.iter().map(|s| (*s).to_owned()).collect(),
        nsga2: nsga2_settings,
        seed: config.seed,
        front: FrontOut {
            size: front.len(),
            feasible_evaluated: archive.len(),
            evaluations: result.evaluations,
            infeasible_evaluations: result.infeasible_evaluations(),
            hypervolume_rad_n_j: hv,
            final_population_front_size: result.front.len(),
            final_population_hypervolume_rad_n_j: hv_population,
            reference_point: config.reference_point,
            minima: extremes(&front),
            wall_time_s: nsga_wall,
            cpu_time_s: nsga_cpu,
        },
        history: result
            .history
            .iter()
            .map(|r| HistoryRow {
                generation: r.generation,
                evaluations: r.evaluations,
                front_size: r.front_size,
                feasible: r.feasible,
                infeasible: r.infeasible,
                hypervolume: r.hypervolume,
            })
            .collect(),
        placed,
        floor,
        weighted_from_front: weighted,
        grf_only,
        comparison: ComparisonOut { budget: config.comparison_budget(), runs: comparison },
        morris,
        wall_time_s: started.elapsed().as_secs_f64(),
        cpu_time_s: cpu_since(cpu0),
    };
    Ok(Report { summary, front, archive })
}

/// The NSGA-II checkpoint and archive files of the run, in
/// `config.checkpoint_dir` when set; named by the problem's tag and the
/// settings.
fn checkpoint_files(
    config: &Config,
    problem: &FrontProblem,
    nsga2_settings: &Nsga2Settings,
) -> Option<(PathBuf, PathBuf)> {
    config.checkpoint_dir.as_ref().map(|dir| {
        let key = short_hash(&[&problem.tag, &format!("{nsga2_settings:?}")]);
        let stem = format!(
            "front5_nsga2_{}x{}_seed{}_{key}",
            nsga2_settings.population_size, nsga2_settings.generations, config.seed
        );
        (dir.join(format!("{stem}.json")), dir.join(format!("{stem}_archive.json")))
    })
}

/// The problem's archive read back from `archive_path`, when that file is
/// there (a resumed run).
///
/// # Errors
/// [`StudyError::Optimizer`] for an archive that cannot be read or was
/// written for another problem.
fn resume_archive(archive_path: &Path, problem: &FrontProblem) -> Result<(), StudyError> {
    if archive_path.exists() {
        let text = gait_data::readers::read_text(archive_path)
            .map_err(|e| bad_archive(archive_path, &e.to_string()))?;
        let file: ArchiveFile =
            serde_json::from_str(&text).map_err(|e| bad_archive(archive_path, &e.to_string()))?;
        if file.tag != problem.tag {
            return Err(bad_archive(archive_path, "written for another problem (its tag differs)"));
        }
        *problem.archive() = file.points;
    }
    Ok(())
}

/// NSGA-II on `problem` from the `initial` candidates, with progress on
/// stderr and, when `files` are given, its checkpoint and the archive saved
/// every 5 generations and at the last.
fn run_nsga2(
    config: &Config,
    problem: &FrontProblem,
    nsga2_settings: &Nsga2Settings,
    files: Option<&(PathBuf, PathBuf)>,
    initial: &[Vec<f64>],
) -> Result<Nsga2Result, StudyError> {
    let save_archive = |generation: usize| -> Result<(), StudyError> {
        if let Some((_, path)) = files {
            let mut points = problem.archive().clone();
            canonical(&mut points);
            let file = ArchiveFile { tag: problem.tag.clone(), points };
            let bytes = serde_json::to_vec(&file).map_err(|e| bad_archive(path, &e.to_string()))?;
            write_atomic(path, &bytes)?;
            eprintln!("chapter5-front: NSGA-II generation {generation}: archive saved");
        }
        Ok(())
    };
    let every = 5;
    let mut archive_error = None;
    let mut observer = |r: &FrontRecord| {
        if r.generation.is_multiple_of(10) {
            eprintln!(
                "chapter5-front: NSGA-II generation {} ({} evaluations): front {}, feasible {}, hypervolume {}",
                r.generation,
                r.evaluations,
                r.front_size,
                r.feasible,
                r.hypervolume.map_or_else(|| "-".into(), |h| format!("{h:.6}"))
            );
        }
        if (r.generation.is_multiple_of(every) || r.generation == nsga2_settings.generations)
            && let Err(e) = save_archive(r.generation)
        {
            archive_error = Some(e);
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    };
    let result = Nsga2::new(nsga2_settings.clone())?.minimize(
        problem,
        MultiObjectiveOptions {
            seed: config.seed,
            initial_candidates: initial.to_vec(),
            parallel: config.parallel,
            observer: Some(&mut observer),
            checkpoint: files
                .map(|(path, _)| Checkpoint { path: path.clone(), every_generations: every }),
        },
    )?;
    if let Some(e) = archive_error {
        return Err(e);
    }
    Ok(result)
}

/// The weighted run (BBO of the cost (5.21)) seeded from the front's best
/// weighted point and the lowest placed gains, its optimum placed; `None`
/// without a front or generations.
fn weighted_from_front(
    config: &Config,
    setup: &StrideSetup,
    gain_problem: &GainProblem,
    front: &[FrontPoint],
    best_front: Option<&FrontPoint>,
    placed: &mut Vec<PlacedOut>,
) -> Result<Option<WeightedRunOut>, StudyError> {
    Ok(match (best_front, config.weighted_bbo.generations) {
        (Some(best), g) if g > 0 => {
            let mut seeds = vec![best.gains.clone()];
            if let Some(p) = placed
                .iter()
                .filter(|p| p.weighted_cost.is_finite())
                .min_by(|a, b| a.weighted_cost.total_cmp(&b.weighted_cost))
            {
                seeds.push(p.gains.clone());
            }
            let run = weighted_run(
                config,
                setup,
                gain_problem,
                "weighted_from_front",
                &Optimizer::Bbo(config.weighted_bbo.clone()),
                config.seed,
                &seeds,
            )?;
            placed.push(place(
                setup,
                front,
                "weighted BBO seeded from the front's best point",
                run.gains.clone(),
            )?);
            Some(WeightedRunOut {
                seeded_with: "the front's lowest-weighted-cost point and the lowest placed gains"
                    .into(),
                run,
            })
        }
        _ => None,
    })
}

/// The GRF term alone (BBO), from the lowest-GRF front point and placed
/// gains, its optimum placed; `None` without generations.
fn grf_only(
    config: &Config,
    setup: &StrideSetup,
    gain_problem: &GainProblem,
    front: &[FrontPoint],
    placed: &mut Vec<PlacedOut>,
) -> Result<Option<WeightedRunOut>, StudyError> {
    Ok(if config.grf_bbo.generations > 0 {
        let mut seeds: Vec<Vec<f64>> = Vec::new();
        if let Some(p) = front.iter().min_by(|a, b| a.objectives[1].total_cmp(&b.objectives[1])) {
            seeds.push(p.gains.clone());
        }
        if let Some(p) = placed
            .iter()
            .filter(|p| !p.terms.failed)
            .min_by(|a, b| a.terms.grf_rms_n.total_cmp(&b.terms.grf_rms_n))
        {
            seeds.push(p.gains.clone());
        }
        let grf = GrfProblem { gains: gain_problem };
        let run = weighted_run(
            config,
            setup,
            &grf,
            "grf_only",
            &Optimizer::Bbo(config.grf_bbo.clone()),
            config.seed,
            &seeds,
        )?;
        placed.push(place(setup, front, "BBO of the GRF term alone", run.gains.clone())?);
        Some(WeightedRunOut {
            seeded_with: "the front's lowest-GRF point and the lowest-GRF placed gains".into(),
            run,
        })
    } else {
        None
    })
}

/// Morris screening of the gains over the Table XIII box and, when asked,
/// over a box around the lowest placed weighted cost.
fn morris(
    config: &Config,
    setup: &StrideSetup,
    gain_problem: &GainProblem,
    placed: &[PlacedOut],
) -> Result<Vec<MorrisOut>, StudyError> {
    let mut morris = Vec::new();
    if config.morris.trajectories > 0 {
        use evo_opt::Problem as _;
        morris.push(super::morris::analyse(
            config,
            setup,
            gain_problem.space(),
            "the Table XIII box",
        )?);
        let best = placed
            .iter()
            .filter(|p| p.weighted_cost.is_finite())
            .min_by(|a, b| a.weighted_cost.total_cmp(&b.weighted_cost));
        if let Some(best) = best.filter(|_| config.local_morris) {
            let f = super::LOCAL_BOX_FRACTION;
            let space = super::morris::local_box(gain_problem.space(), &best.gains, f)?;
            let label = format!(
                "the box of +-{:.0} % around the lowest placed weighted cost ({}, {:.4})",
                100.0 * f,
                best.name,
                best.weighted_cost
            );
            morris.push(super::morris::analyse(config, setup, &space, &label)?);
        }
    }
    Ok(morris)
}

/// CMA-ES beside BBO at one budget, for each comparison seed; both optima
/// placed.
fn comparison(
    config: &Config,
    setup: &StrideSetup,
    gain_problem: &GainProblem,
    front: &[FrontPoint],
    initial: &[Vec<f64>],
    placed: &mut Vec<PlacedOut>,
) -> Result<Vec<RunOut>, StudyError> {
    let mut comparison = Vec::new();
    for &seed in &config.comparison_seeds {
        let bbo = weighted_run(
            config,
            setup,
            gain_problem,
            "bbo",
            &Optimizer::Bbo(config.comparison_bbo.clone()),
            seed,
            initial,
        )?;
        let cmaes = weighted_run(
            config,
            setup,
            gain_problem,
            "cmaes",
            &Optimizer::Cmaes(config.comparison_cmaes()),
            seed,
            initial,
        )?;
        placed.push(place(
            setup,
            front,
            &format!("BBO seed {seed} ({} evaluations)", bbo.evaluations),
            bbo.gains.clone(),
        )?);
        placed.push(place(
            setup,
            front,
            &format!("CMA-ES seed {seed} ({} evaluations)", cmaes.evaluations),
            cmaes.gains.clone(),
        )?);
        comparison.push(bbo);
        comparison.push(cmaes);
    }
    Ok(comparison)
}

fn cpu_since(start: Option<f64>) -> Option<f64> {
    Some(process_cpu_s()? - start?)
}

fn bad_archive(path: &Path, reason: &str) -> StudyError {
    StudyError::Optimizer(evo_opt::EvoOptError::Checkpoint {
        path: path.display().to_string(),
        reason: reason.to_owned(),
    })
}

/// Evaluates `gains` and places them against `front`.
fn place(
    setup: &controllers::stride::StrideSetup,
    front: &[FrontPoint],
    name: &str,
    gains: Vec<f64>,
) -> Result<PlacedOut, StudyError> {
    let terms = evaluate_gains(setup, &gains)?;
    let (objectives, dominated_by_front, dominates_front_points) = match &terms {
        Some(t) => {
            let o = t.objectives();
            (
                Some(o),
                front.iter().any(|p| dominates(&p.objectives, &o)),
                front.iter().filter(|p| dominates(&o, &p.objectives)).count(),
            )
        }
        None => (None, false, 0),
    };
    let weighted = objectives.as_ref().map_or(f64::INFINITY, weighted_cost);
    Ok(PlacedOut {
        name: name.to_owned(),
        terms: TermsOut::from(terms),
        weighted_cost: weighted,
        dominated_by_front,
        dominates_front_points,
        gains,
    })
}

/// The floor of the weighted cost over everything evaluated.
fn floor(archive: &[FrontPoint], front: &[FrontPoint], placed: &[PlacedOut]) -> FloorOut {
    let mut all: Vec<(String, [f64; 3], f64)> =
        archive.iter().map(|p| ("NSGA-II archive".to_owned(), p.objectives, p.cost())).collect();
    for p in placed {
        if let Some(o) = p.terms.objectives() {
            all.push((p.name.clone(), o, p.weighted_cost));
        }
    }
    let best = all.iter().min_by(|a, b| a.2.total_cmp(&b.2));
    let points: Vec<FrontPoint> = all
        .iter()
        .map(|(_, o, c)| FrontPoint {
            gains: Vec::new(),
            objectives: *o,
            detail: [0.0, 0.0, 0.0, *c],
        })
        .collect();
    let ideal_point = ideal(&points);
    let front_min = front.iter().map(FrontPoint::cost).fold(f64::INFINITY, f64::min);
    let archive_min = archive.iter().map(FrontPoint::cost).fold(f64::INFINITY, f64::min);
    FloorOut {
        threshold: THESIS_BEST_COST,
        evaluated_points: all.len(),
        min_weighted_cost_evaluated: best.map_or(f64::INFINITY, |b| b.2),
        min_weighted_cost_point: best.map_or_else(|| "none".into(), |b| b.0.clone()),
        min_weighted_cost_archive: archive_min,
        min_weighted_cost_front: front_min,
        ideal_point,
        ideal_point_weighted_cost: weighted_cost(&ideal_point),
        grf_rms_needed_n: THESIS_BEST_COST / controllers::cost::GRF_WEIGHT_PER_N,
        points_with_grf_below_needed: all
            .iter()
            .filter(|(_, o, _)| o[1] <= THESIS_BEST_COST / controllers::cost::GRF_WEIGHT_PER_N)
            .count(),
    }
}

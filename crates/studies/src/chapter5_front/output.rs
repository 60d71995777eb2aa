//! What the Chapter V front study reports: `summary.json`'s types, the
//! front and archive CSV files, the 2-D projections, the Morris bars and
//! `table.txt`.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::morris::MorrisOut;
use super::study::Report;
use super::{FrontPoint, OBJECTIVE_NAMES, THESIS_BEST_COST, Terms};
use crate::StudyError;
use crate::chapter5::PhysicsChoice;
use crate::report::{
    CsvTable, Marker, ScatterFigure, ScatterPlot, ScatterSeries, write_atomic, write_index_html,
    write_summary_json_marking,
};
use crate::report_heatmap::{Bar, BarChart};

/// The terms of a stride; NaN for a failed stride (written as
/// "not computed: ..." in `summary.json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TermsOut {
    /// The stride failed or diverged (the thesis' `+inf`).
    pub failed: bool,
    /// q3 RMS (rad).
    pub q3_rms_rad: f64,
    /// q4 RMS (rad).
    pub q4_rms_rad: f64,
    /// GRF RMS (N).
    pub grf_rms_n: f64,
    /// `|ΔE3 - ref|` (J).
    pub e3_cost_j: f64,
    /// `ΔE3` (J).
    pub delta_e3_j: f64,
    /// The weighted cost (5.21).
    pub cost: f64,
}

impl From<Option<Terms>> for TermsOut {
    fn from(t: Option<Terms>) -> Self {
        match t {
            Some(t) => Self {
                failed: false,
                q3_rms_rad: t.q3_rms_rad,
                q4_rms_rad: t.q4_rms_rad,
                grf_rms_n: t.grf_rms_n,
                e3_cost_j: t.e3_cost_j,
                delta_e3_j: t.delta_e3_j,
                cost: t.cost,
            },
            None => Self {
                failed: true,
                q3_rms_rad: f64::NAN,
                q4_rms_rad: f64::NAN,
                grf_rms_n: f64::NAN,
                e3_cost_j: f64::NAN,
                delta_e3_j: f64::NAN,
                cost: f64::INFINITY,
            },
        }
    }
}

impl TermsOut {
    /// The objectives, `None` for a failed stride.
    #[must_use]
    pub fn objectives(&self) -> Option<[f64; 3]> {
        (!self.failed).then_some([
            self.q3_rms_rad + self.q4_rms_rad,
            self.grf_rms_n,
            self.e3_cost_j,
        ])
    }
}

/// The front point that minimises one objective.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExtremeOut {
    /// The objective minimised.
    pub minimised: String,
    /// The point's objectives.
    pub objectives: [f64; 3],
    /// q3 RMS (rad).
    pub q3_rms_rad: f64,
    /// q4 RMS (rad).
    pub q4_rms_rad: f64,
    /// `ΔE3` (J).
    pub delta_e3_j: f64,
    /// Its weighted cost (5.21).
    pub weighted_cost: f64,
}

/// The front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontOut {
    /// Non-dominated points of the archive.
    pub size: usize,
    /// Distinct feasible gain vectors NSGA-II evaluated (the archive).
    pub feasible_evaluated: usize,
    /// NSGA-II evaluations, `N (generations + 1)`.
    pub evaluations: usize,
    /// Infeasible (failed) strides among them.
    pub infeasible_evaluations: usize,
    /// Hypervolume of the front (rad N J).
    pub hypervolume_rad_n_j: f64,
    /// The final population's first front.
    pub final_population_front_size: usize,
    /// Its hypervolume (rad N J).
    pub final_population_hypervolume_rad_n_j: f64,
    /// Hypervolume reference point (rad, N, J).
    pub reference_point: [f64; 3],
    /// The front's extremes.
    pub minima: Vec<ExtremeOut>,
    /// Wall time of the NSGA-II run in this process (s): after a resume,
    /// the part run before the checkpoint is not counted.
    pub wall_time_s: f64,
    /// CPU time of the NSGA-II run in this process (s), as the wall time.
    pub cpu_time_s: Option<f64>,
}

/// One NSGA-II generation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HistoryRow {
    /// Generation (0: the initial population).
    pub generation: usize,
    /// Evaluations so far.
    pub evaluations: usize,
    /// The population's feasible first front.
    pub front_size: usize,
    /// Feasible members.
    pub feasible: usize,
    /// Infeasible evaluations of the generation.
    pub infeasible: usize,
    /// The population front's hypervolume (rad N J).
    pub hypervolume: Option<f64>,
}

/// A gain set evaluated and placed against the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlacedOut {
    /// What it is.
    pub name: String,
    /// Its terms.
    pub terms: TermsOut,
    /// Its weighted cost (5.21).
    pub weighted_cost: f64,
    /// A front point dominates it.
    pub dominated_by_front: bool,
    /// Front points it dominates.
    pub dominates_front_points: usize,
    /// The gains.
    pub gains: Vec<f64>,
}

/// The weighted cost's floor over everything evaluated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloorOut {
    /// The thesis' best cost, the question's threshold.
    pub threshold: f64,
    /// Feasible points counted (archive and placed).
    pub evaluated_points: usize,
    /// The lowest weighted cost of any of them.
    pub min_weighted_cost_evaluated: f64,
    /// Where it is.
    pub min_weighted_cost_point: String,
    /// The lowest over the NSGA-II archive.
    pub min_weighted_cost_archive: f64,
    /// The lowest over the front (equal to the archive's: the weighted cost
    /// is a positive combination of the objectives).
    pub min_weighted_cost_front: f64,
    /// Each objective's minimum over every evaluated point (rad, N, J).
    pub ideal_point: [f64; 3],
    /// The weighted cost of the ideal point, a lower bound of every
    /// evaluated point's.
    pub ideal_point_weighted_cost: f64,
    /// The GRF RMS error whose term alone is the threshold (N).
    pub grf_rms_needed_n: f64,
    /// Evaluated points with a GRF RMS at most that.
    pub points_with_grf_below_needed: usize,
}

/// One single-objective run on the weighted cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOut {
    /// BBO or CMA-ES.
    pub optimizer: String,
    /// Its settings.
    pub settings: String,
    /// Seed.
    pub seed: u64,
    /// Best weighted cost.
    pub best_cost: f64,
    /// The best point's terms (simulated again).
    pub terms: TermsOut,
    /// Cost evaluations.
    pub evaluations: usize,
    /// Failed strides among them.
    pub infeasible_evaluations: usize,
    /// Wall time, summed over the sessions of a resumed run (s).
    pub wall_time_s: f64,
    /// CPU time of the last session, all threads (s).
    pub cpu_time_s: Option<f64>,
    /// About the times of a resumed run.
    pub resumed_note: String,
    /// Best gains.
    pub gains: Vec<f64>,
    /// `(evaluations, best cost)` per generation.
    pub history: Vec<(usize, f64)>,
}

/// The weighted run seeded from the front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeightedRunOut {
    /// Its initial candidates.
    pub seeded_with: String,
    /// The run.
    pub run: RunOut,
}

/// CMA-ES beside BBO.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComparisonOut {
    /// Budget of cost evaluations of each run.
    pub budget: usize,
    /// BBO then CMA-ES, per seed.
    pub runs: Vec<RunOut>,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The question.
    pub question: String,
    /// Its answer.
    pub answer: String,
    /// Whether a point reached the threshold.
    pub reached: bool,
    /// The stride.
    pub stride: String,
    /// The loop physics.
    pub physics: PhysicsChoice,
    /// The integration setting.
    pub integration: String,
    /// The objectives.
    pub objectives: Vec<String>,
    /// NSGA-II settings.
    pub nsga2: evo_opt::Nsga2Settings,
    /// NSGA-II seed.
    pub seed: u64,
    /// The front.
    pub front: FrontOut,
    /// NSGA-II per generation.
    pub history: Vec<HistoryRow>,
    /// The placed gains.
    pub placed: Vec<PlacedOut>,
    /// The floor.
    pub floor: FloorOut,
    /// The weighted run from the front's best point.
    pub weighted_from_front: Option<WeightedRunOut>,
    /// The BBO of the GRF term alone (its best GRF bounds the weighted
    /// cost from below by `GRF / 200`).
    pub grf_only: Option<WeightedRunOut>,
    /// CMA-ES beside BBO.
    pub comparison: ComparisonOut,
    /// Morris: over the Table XIII box, then around the best placed point.
    pub morris: Vec<MorrisOut>,
    /// Wall time of the study in this process (s): after a resume, the
    /// part run before the checkpoints is not counted.
    pub wall_time_s: f64,
    /// CPU time of the study in this process (s), as the wall time.
    pub cpu_time_s: Option<f64>,
}

fn null_text(pointer: &str) -> String {
    if pointer.contains("/terms/") || pointer.starts_with("/placed/") {
        crate::report::not_computed("the closed-loop stride failed or diverged; its cost is +inf")
    } else if pointer.contains("cpu_time") {
        crate::report::not_computed("no /proc/self/stat on this system")
    } else if pointer.starts_with("/weighted_from_front") || pointer.starts_with("/grf_only") {
        crate::report::not_computed("not run (no generations, or no feasible front point)")
    } else if pointer.starts_with("/morris") {
        crate::report::not_computed("not run (no trajectories), or no feasible effect")
    } else if pointer.contains("hypervolume") {
        crate::report::not_computed("no reference point")
    } else {
        crate::report::not_computed("infinite: no feasible point")
    }
}

fn points_csv(points: &[FrontPoint], with_gains: bool) -> Result<CsvTable, StudyError> {
    let col = |f: &dyn Fn(&FrontPoint) -> f64| points.iter().map(f).collect::<Vec<f64>>();
    let mut t = CsvTable::new()
        .column("tracking_q3_plus_q4_rms_rad", &col(&|p| p.objectives[0]))?
        .column("grf_rms_n", &col(&|p| p.objectives[1]))?
        .column("e3_cost_j", &col(&|p| p.objectives[2]))?
        .column("q3_rms_rad", &col(&|p| p.detail[0]))?
        .column("q4_rms_rad", &col(&|p| p.detail[1]))?
        .column("delta_e3_j", &col(&|p| p.detail[2]))?
        .column("weighted_cost", &col(&|p| p.detail[3]))?;
    if with_gains {
        for (i, name) in gain_names().iter().enumerate() {
            t = t.column(name, &col(&|p| p.gains.get(i).copied().unwrap_or(f64::NAN)))?;
        }
    }
    Ok(t)
}

fn gain_names() -> Vec<String> {
    (0..50)
        .map(|i| format!("state{}_{}", i / 10, controllers::switched::STATE_GAIN_NAMES[i % 10]))
        .collect()
}

impl Report {
    /// The figure of the three 2-D projections of the front with the placed
    /// gains, and the hypervolume per generation. `zoom`: only the placed
    /// gains within 1.25 times the front's largest value of each objective
    /// (the others are in the full figure), so that the front is resolved.
    #[must_use]
    pub fn projections(&self, zoom: bool) -> ScatterFigure {
        let pairs = [(1usize, 0usize), (1, 2), (0, 2)];
        let mut upper = [f64::INFINITY; 3];
        if zoom {
            for (k, u) in upper.iter_mut().enumerate() {
                let m = self.front.iter().map(|p| p.objectives[k]).fold(0.0, f64::max);
                *u = 1.25 * m;
            }
        }
        let inside = |o: &[f64; 3]| o.iter().zip(&upper).all(|(v, u)| v <= u);
        let mut panels = Vec::new();
        for (x, y) in pairs {
            let mut plot = ScatterPlot::new(
                &format!("front: {} vs {}", OBJECTIVE_NAMES[y], OBJECTIVE_NAMES[x]),
                OBJECTIVE_NAMES[x],
                OBJECTIVE_NAMES[y],
            );
            let fx: Vec<f64> = self.front.iter().map(|p| p.objectives[x]).collect();
            let fy: Vec<f64> = self.front.iter().map(|p| p.objectives[y]).collect();
            plot = plot.with(ScatterSeries::points(
                &format!("front ({} points)", fx.len()),
                &fx,
                &fy,
                Marker::Dot,
            ));
            for (k, (label, marker)) in [
                ("Table XIV", Marker::Square),
                ("Table XVII", Marker::Diamond),
                ("as-built BBO", Marker::Circle),
                ("BBO seeded", Marker::Cross),
                ("BBO seed", Marker::Cross),
                ("BBO of the GRF", Marker::Cross),
                ("CMA-ES", Marker::Cross),
            ]
            .into_iter()
            .enumerate()
            {
                let pts: Vec<[f64; 3]> = self
                    .summary
                    .placed
                    .iter()
                    .filter(|p| {
                        p.name.starts_with(label)
                            || (label == "BBO seeded" && p.name.starts_with("weighted BBO"))
                    })
                    .filter_map(|p| p.terms.objectives())
                    .filter(|o| inside(o))
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let px: Vec<f64> = pts.iter().map(|o| o[x]).collect();
                let py: Vec<f64> = pts.iter().map(|o| o[y]).collect();
                plot = plot.with(ScatterSeries::points(label, &px, &py, marker).colored(k + 1));
            }
            if (x, y) == (1, 0) {
                // cost (5.21) = threshold with a zero energy term.
                let g_max = THESIS_BEST_COST * 200.0;
                let top = if zoom { upper[0] } else { 0.2 * THESIS_BEST_COST };
                let g_min = g_max - 200.0 * top.min(THESIS_BEST_COST);
                let gx = [g_min, g_max];
                let gy = [THESIS_BEST_COST - g_min / 200.0, 0.0];
                plot = plot.with(
                    ScatterSeries::joined(
                        &format!("cost {THESIS_BEST_COST} at zero energy error"),
                        &gx,
                        &gy,
                        Marker::Dot,
                    )
                    .colored(7),
                );
            }
            panels.push(plot);
        }
        let gens: Vec<f64> = self.summary.history.iter().map(|h| h.generation as f64).collect();
        let hv: Vec<f64> =
            self.summary.history.iter().map(|h| h.hypervolume.unwrap_or(f64::NAN)).collect();
        panels.push(
            ScatterPlot::new(
                "NSGA-II population front hypervolume",
                "generation",
                "hypervolume (rad N J)",
            )
            .with(ScatterSeries::joined("hypervolume", &gens, &hv, Marker::Dot)),
        );
        ScatterFigure { panels, columns: 2 }
    }

    /// One bar chart per term: `mu*` summed per FSM state and per gain kind,
    /// with bootstrap intervals.
    #[must_use]
    pub fn morris_charts(&self) -> Vec<(String, BarChart)> {
        let mut out = Vec::new();
        for (b, m) in self.summary.morris.iter().enumerate() {
            out.extend(m.terms.iter().enumerate().map(|(k, t)| {
                let groups = t
                    .per_state
                    .iter()
                    .chain(&t.per_kind)
                    .map(|g| {
                        vec![Bar {
                            label: g.group.clone(),
                            value: g.mu_star_sum,
                            interval: Some(g.ci95),
                        }]
                    })
                    .collect();
                (
                    format!("morris_{}_{k}.svg", if b == 0 { "global" } else { "local" }),
                    BarChart {
                        title: format!(
                            "Morris mu* of {} per FSM state and gain kind ({}, r = {})",
                            t.term,
                            if b == 0 { "Table XIII box" } else { "local box" },
                            m.trajectories
                        ),
                        y_label: format!("sum of mu* ({} per range)", t.unit),
                        series: vec!["mu* (95 % bootstrap interval)".into()],
                        groups,
                    },
                )
            }));
        }
        out
    }

    /// `table.txt`: the answer, the front, the floor, the placed gains, the
    /// comparison and the top Morris effects.
    #[must_use]
    pub fn table(&self) -> String {
        let s = &self.summary;
        let mut t = String::new();
        let _ = writeln!(t, "Chapter V front ({:?} loop), stride {}", s.physics, s.stride);
        let _ = writeln!(t, "{}\n{}", s.question, s.answer);
        let f = &s.front;
        let _ = writeln!(
            t,
            "NSGA-II {} x {} seed {}: {} evaluations ({} infeasible), {} feasible distinct, front {} points, hypervolume {:.6} rad N J (reference {:?}); final population front {} points, {:.6}",
            s.nsga2.population_size,
            s.nsga2.generations,
            s.seed,
            f.evaluations,
            f.infeasible_evaluations,
            f.feasible_evaluated,
            f.size,
            f.hypervolume_rad_n_j,
            f.reference_point,
            f.final_population_front_size,
            f.final_population_hypervolume_rad_n_j
        );
        for e in &f.minima {
            let _ = writeln!(
                t,
                "  front minimum of {}: tracking {:.5} rad, GRF {:.2} N, E3 {:.4} J, cost {:.4}",
                e.minimised, e.objectives[0], e.objectives[1], e.objectives[2], e.weighted_cost
            );
        }
        let fl = &s.floor;
        let _ = writeln!(
            t,
            "floor: lowest weighted cost {:.4} ({}); archive {:.4}, front {:.4}; ideal point ({:.5} rad, {:.2} N, {:.4} J), its cost {:.4}; GRF needed for {} alone: {:.1} N, points at or below it: {}",
            fl.min_weighted_cost_evaluated,
            fl.min_weighted_cost_point,
            fl.min_weighted_cost_archive,
            fl.min_weighted_cost_front,
            fl.ideal_point[0],
            fl.ideal_point[1],
            fl.ideal_point[2],
            fl.ideal_point_weighted_cost,
            fl.threshold,
            fl.grf_rms_needed_n,
            fl.points_with_grf_below_needed
        );
        let _ = writeln!(
            t,
            "| placed | q3 (rad) | q4 (rad) | GRF (N) | E3 (J) | cost | dominated by the front | dominates front points |"
        );
        let _ = writeln!(t, "|---|---|---|---|---|---|---|---|");
        for p in &s.placed {
            let r = &p.terms;
            if r.failed {
                let _ = writeln!(t, "| {} | failed | | | | inf | | |", p.name);
            } else {
                let _ = writeln!(
                    t,
                    "| {} | {:.6} | {:.6} | {:.2} | {:.4} | {:.4} | {} | {} |",
                    p.name,
                    r.q3_rms_rad,
                    r.q4_rms_rad,
                    r.grf_rms_n,
                    r.e3_cost_j,
                    p.weighted_cost,
                    if p.dominated_by_front { "yes" } else { "no" },
                    p.dominates_front_points
                );
            }
        }
        let _ = writeln!(t, "CMA-ES beside BBO, {} evaluations each:", s.comparison.budget);
        let _ = writeln!(
            t,
            "| run | seed | best cost | q3 | q4 | GRF | E3 | evaluations | infeasible | CPU (s) | wall (s) |"
        );
        let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|");
        for r in s
            .comparison
            .runs
            .iter()
            .chain(s.weighted_from_front.iter().chain(&s.grf_only).map(|w| &w.run))
        {
            let _ = writeln!(
                t,
                "| {} | {} | {:.4} | {:.6} | {:.6} | {:.2} | {:.4} | {} | {} | {} | {:.0} |",
                r.settings,
                r.seed,
                r.best_cost,
                r.terms.q3_rms_rad,
                r.terms.q4_rms_rad,
                r.terms.grf_rms_n,
                r.terms.e3_cost_j,
                r.evaluations,
                r.infeasible_evaluations,
                r.cpu_time_s.map_or_else(|| "-".into(), |c| format!("{c:.0}")),
                r.wall_time_s
            );
        }
        for m in &s.morris {
            let _ = writeln!(
                t,
                "Morris over {}, r = {}, p = {} ({} strides, {} failed):",
                m.sampled_box, m.trajectories, m.levels, m.evaluations, m.infeasible_evaluations
            );
            for term in &m.terms {
                let mut groups: Vec<_> = term.per_state.iter().chain(&term.per_kind).collect();
                groups.sort_by(|a, b| b.mu_star_sum.total_cmp(&a.mu_star_sum));
                let g: Vec<String> = groups
                    .iter()
                    .take(4)
                    .map(|g| {
                        format!(
                            "{} {:.3e} [{:.3e}, {:.3e}]",
                            g.group, g.mu_star_sum, g.ci95[0], g.ci95[1]
                        )
                    })
                    .collect();
                let _ = writeln!(
                    t,
                    "  {} ({}): top gains {:?}; top groups {}",
                    term.term,
                    term.unit,
                    term.top,
                    g.join("; ")
                );
            }
        }
        t
    }

    /// Writes `summary.json` (no `null`), `front.csv` (objectives, terms and
    /// gains), `archive.csv` (objectives and terms of every feasible point),
    /// `front.svg` and `front_zoom.svg`, `morris_*.svg`, `table.txt` and `index.html` under `dir`.
    ///
    /// # Errors
    /// [`StudyError::Report`] when a file cannot be written.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        points_csv(&self.front, true)?.write(&dir.join("front.csv"))?;
        points_csv(&self.archive, false)?.write(&dir.join("archive.csv"))?;
        self.projections(false).write(&dir.join("front.svg"))?;
        self.projections(true).write(&dir.join("front_zoom.svg"))?;
        for (name, chart) in self.morris_charts() {
            chart.write(&dir.join(name))?;
        }
        write_atomic(&dir.join("table.txt"), self.table().as_bytes())?;
        write_summary_json_marking(&dir.join("summary.json"), &self.summary, &null_text)?;
        write_index_html(dir, "Chapter V: Pareto front of the 50 gains")?;
        Ok(())
    }
}

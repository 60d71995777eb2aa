//! One Chapter IV fit: the contact model fitted by seeded PSO runs and a
//! Nelder-Mead polish to one stride's vertical GRF (thesis §4.2-§4.3), its
//! event offsets and diagnostics, and the time series behind its files.

use std::ops::Range;
use std::path::Path;

use contact::filter::DerivativeFilter;
use contact::fit::{
    ContactFitProblem, ModelVariant, ParameterRanges, PolishedFit, PreparedStride, StrideInput,
};
use contact::model::{BeltFriction, NovelModel, NovelParams};
use evo_opt::{MultiStartOptions, OptimizationResult, Pso, PsoSettings};
use gait_data::events::GaitEventKind;

use super::datasets::{Dataset, StrideSpec, stride_ranges};
use super::summary::{EventOut, FitOut, PolishedOut, PsoOut, SpuriousOut, VariantOut};
use super::{Config, EVENT_MATCH_S, FLAG_FRACTION_OF_BODY_WEIGHT, G};
use crate::events::{EVENT_LEVEL_N, grf_events};
use crate::report::{CsvTable, Figure, LinePlot};
use crate::{Diagnostic, Severity, StudyError};

/// Time series of one fit, for its CSV and figures.
#[derive(Debug, Clone)]
pub(super) struct FitCurves {
    pub(super) id: String,
    pub(super) dataset: String,
    pub(super) window: &'static str,
    pub(super) stride: usize,
    time_s: Vec<f64>,
    measured: Vec<f64>,
    measured_horizontal: Vec<f64>,
    heel_z: Vec<f64>,
    toe_z: Vec<f64>,
    fit: FitSeries,
    polished: FitSeries,
    initial: FitSeries,
    threshold_m: f64,
    novel_history: Vec<evo_opt::GenerationRecord>,
    initial_history: Vec<evo_opt::GenerationRecord>,
}

/// Flags a fit whose model never reaches the event level over the stride:
/// a contact model that never touches the ground (its threshold below every
/// heel and toe height) explains nothing, whatever its cost.
pub(super) fn contact_diagnostics(fit: &FitOut, c: &FitCurves) -> Vec<Diagnostic> {
    let peak = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    [("PSO", &c.fit, fit.cost_n), ("PSO+NM", &c.polished, fit.polished.cost_n)]
        .into_iter()
        .filter(|(_, s, _)| peak(&s.total) < EVENT_LEVEL_N)
        .map(|(method, s, cost)| {
            Diagnostic::new(
                Severity::Warning,
                "contact_never_touches",
                format!(
                    "{} {} stride {} ({method}): the fitted model never touches the ground (peak {:.1} N, below the {EVENT_LEVEL_N} N event level; cost {cost:.1} N RMS); threshold range {:.3} to {:.3} m",
                    fit.dataset,
                    fit.window,
                    fit.stride,
                    peak(&s.total),
                    fit.threshold_range_m[0],
                    fit.threshold_range_m[1]
                ),
            )
        })
        .collect()
}

/// Index of the first sample at or after `t` (clamped).
pub(super) fn index_at(time_s: &[f64], t: f64) -> usize {
    time_s.partition_point(|&x| x < t).min(time_s.len() - 1)
}

/// Fits the novel and initial contact models to stride `s` of `ds` (best
/// of `config.seeds` PSO runs each, then Nelder-Mead), with the event
/// offsets of the fit and its time series.
pub(super) fn fit_stride(
    ds: &Dataset,
    s: &StrideSpec,
    filter: DerivativeFilter,
    config: &Config,
) -> Result<(FitOut, FitCurves), StudyError> {
    let (r, window_range, i0, i1) = stride_ranges(ds, s);
    let input = StrideInput {
        time_s: &ds.time_s[r.clone()],
        heel_height_m: &ds.heel_z_m[r.clone()],
        toe_height_m: &ds.toe_z_m[r.clone()],
        heel_horizontal_velocity_m_per_s: &ds.heel_vx[r.clone()],
        toe_horizontal_velocity_m_per_s: &ds.toe_vx[r.clone()],
        measured_vertical_grf_n: &ds.grf_vertical_n[r.clone()],
        cost_window: window_range.clone(),
    };
    let prepared = PreparedStride::new(&input, filter)?;
    let threshold_range = threshold_range(&input, config);
    let ranges =
        ParameterRanges::table_viii().with_threshold(threshold_range[0], threshold_range[1]);
    let id = format!("{}_{}{}", ds.name, s.window.replace('-', "").to_lowercase(), s.stride);
    eprintln!(
        "chapter4: fitting {id}: {:.2}-{:.2} s, {} samples, {} seeds x 2 models",
        ds.time_s[i0],
        ds.time_s[i1],
        window_range.len(),
        config.seeds
    );
    let novel_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Novel, ranges)?;
    let initial_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Initial, ranges)?;
    let novel = best_of_seeds(&novel_problem, config.seeds)?;
    let initial = best_of_seeds(&initial_problem, config.seeds)?;
    let friction = BeltFriction::thesis(ds.belt_surface_velocity_m_per_s)?;
    let novel_params = novel_problem.decode(&novel.best.best_values)?;
    let polished_params = novel_problem.decode(&novel.polished.values)?;
    let initial_params = initial_problem.decode(&initial.best.best_values)?;
    let initial_polished_params = initial_problem.decode(&initial.polished.values)?;
    let series = |p: NovelParams| {
        fit_series(&prepared, &NovelModel::new(p, friction, filter)?, window_range.clone())
    };
    let fit = series(novel_params)?;
    let pol = series(polished_params)?;
    let ini = series(initial_params)?;

    let t = &input.time_s[window_range.clone()];
    let w = |v: &[f64]| v[window_range.clone()].to_vec();
    let measured = w(input.measured_vertical_grf_n);
    let measured_h = ds.grf_horizontal_n[r.clone()][window_range.clone()].to_vec();
    let horizontal_rms_n = rms_diff(&measured_h, &fit.horizontal);
    let peak = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let heel_peak_ratio = {
        let (a, b) = (peak(&fit.heel), peak(&ini.heel));
        (b > 1.0).then(|| a / b)
    };

    // Event timing: the same detector on measured and modelled total force,
    // over the lead-in and the stride, keeping the events inside the stride
    // (the first event of the window lies between its first sample and the
    // one before).
    let t_first = input.time_s[window_range.start.saturating_sub(1)];
    let t_last = t[t.len() - 1];
    let source = Path::new(&ds.source);
    let events_of = |model: &[f64]| -> Result<(Vec<EventOut>, Vec<SpuriousOut>), StudyError> {
        let (e, s) = event_offsets(source, input.time_s, input.measured_vertical_grf_n, model)?;
        Ok((
            e.into_iter().filter(|e| e.measured_s >= t_first && e.measured_s <= t_last).collect(),
            s.into_iter().filter(|s| s.model_s >= t_first && s.model_s <= t_last).collect(),
        ))
    };
    let (events, spurious) = events_of(&fit.total_with_lead_in)?;
    let (events_polished, spurious_polished) = events_of(&pol.total_with_lead_in)?;

    let body_weight_n = ds.body_mass_kg * G;
    let percent = |c: f64| 100.0 * c / body_weight_n;
    let flagged = |c: f64| c > FLAG_FRACTION_OF_BODY_WEIGHT * body_weight_n;
    let cost_n = novel.best.best_cost;
    let out = FitOut {
        dataset: ds.name.clone(),
        stride: s.stride,
        window: s.window,
        start_s: ds.time_s[i0],
        end_s: ds.time_s[i1],
        samples: window_range.len(),
        cost_n,
        cost_percent_body_weight: percent(cost_n),
        flagged_above_15_percent_bw: flagged(cost_n),
        params: (&novel_params).into(),
        best_seed: novel.best_seed,
        seed_costs_n: novel.seed_costs.clone(),
        polished: PolishedOut {
            cost_n: novel.polished.cost_n,
            cost_percent_body_weight: percent(novel.polished.cost_n),
            flagged_above_15_percent_bw: flagged(novel.polished.cost_n),
            params: (&polished_params).into(),
            seed_costs_n: novel.polished_seed_costs.clone(),
            events: events_polished,
            spurious_model_events: spurious_polished,
        },
        threshold_range_m: threshold_range,
        initial_model: VariantOut {
            cost_n: initial.best.best_cost,
            params: (&initial_params).into(),
            best_seed: initial.best_seed,
            seed_costs_n: initial.seed_costs.clone(),
            polished_cost_n: initial.polished.cost_n,
            polished_params: (&initial_polished_params).into(),
        },
        heel_peak_ratio_novel_over_initial: heel_peak_ratio,
        horizontal_rms_n,
        events,
        spurious_model_events: spurious,
        kinematics: ds.kinematics.clone(),
        belt_surface_velocity_m_per_s: ds.belt_surface_velocity_m_per_s,
    };
    let curves = FitCurves {
        id,
        dataset: ds.name.clone(),
        window: s.window,
        stride: s.stride,
        time_s: t.to_vec(),
        measured,
        measured_horizontal: measured_h,
        heel_z: w(input.heel_height_m),
        toe_z: w(input.toe_height_m),
        fit,
        polished: pol,
        initial: ini,
        threshold_m: novel_params.threshold_m,
        novel_history: novel.best.history.clone(),
        initial_history: initial.best.history.clone(),
    };
    Ok((out, curves))
}

/// The contact threshold's search range (m): Table VIII's width (0.07 m)
/// placed from 1 cm below the lowest point of the stride (our heights are
/// above the walking surface, the thesis' are in an unpublished processed
/// frame), or Table VIII's printed range when the config asks for it.
fn threshold_range(input: &StrideInput, config: &Config) -> [f64; 2] {
    let low = input
        .cost_window
        .clone()
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let printed = ParameterRanges::table_viii().threshold_m;
    if config.printed_threshold_range {
        [printed.lower, printed.upper]
    } else {
        [low - 0.01, low + 0.06]
    }
}

/// The forces and filtered rates of `model` simulated on the stride, over
/// the cost window (the total vertical force also over the lead-in).
fn fit_series(
    prepared: &PreparedStride,
    model: &NovelModel,
    window_range: Range<usize>,
) -> Result<FitSeries, StudyError> {
    let sim = prepared.simulate(model);
    let pick = |f: &dyn Fn(&contact::model::FootForces) -> f64| {
        sim.forces[window_range.clone()].iter().map(f).collect::<Vec<f64>>()
    };
    Ok(FitSeries {
        heel: pick(&|f| f.heel.vertical_n),
        toe: pick(&|f| f.toe.vertical_n),
        total: pick(&|f| f.total_vertical_n()),
        horizontal: pick(&|f| f.total_horizontal_n()),
        total_with_lead_in: sim.forces.iter().map(|f| f.total_vertical_n()).collect(),
        heel_rate: sim.heel_filtered_rate_m_per_s[window_range.clone()].to_vec(),
        toe_rate: sim.toe_filtered_rate_m_per_s[window_range].to_vec(),
    })
}

impl FitCurves {
    /// The fit's time series (one row per stride sample).
    pub(super) fn table(&self) -> Result<CsvTable, StudyError> {
        let t = &self.time_s;
        let (fit, pol, ini) = (&self.fit, &self.polished, &self.initial);
        Ok(CsvTable::new()
            .column("time_s", t)?
            .column("measured_vertical_grf_N", &self.measured)?
            .column("model_heel_vertical_N", &fit.heel)?
            .column("model_toe_vertical_N", &fit.toe)?
            .column("model_total_vertical_N", &fit.total)?
            .column("polished_heel_vertical_N", &pol.heel)?
            .column("polished_toe_vertical_N", &pol.toe)?
            .column("polished_total_vertical_N", &pol.total)?
            .column("initial_model_heel_vertical_N", &ini.heel)?
            .column("initial_model_toe_vertical_N", &ini.toe)?
            .column("initial_model_total_vertical_N", &ini.total)?
            .column("measured_horizontal_grf_N", &self.measured_horizontal)?
            .column("model_total_horizontal_N", &fit.horizontal)?
            .column("heel_height_m", &self.heel_z)?
            .column("toe_height_m", &self.toe_z)?
            .column("heel_filtered_penetration_rate_m_per_s", &fit.heel_rate)?
            .column("toe_filtered_penetration_rate_m_per_s", &fit.toe_rate)?)
    }

    /// Generation numbers and best (and mean) costs of the best seed's runs.
    fn histories(&self) -> [Vec<f64>; 4] {
        let history = |h: &[evo_opt::GenerationRecord],
                       f: fn(&evo_opt::GenerationRecord) -> f64| {
            h.iter().map(f).collect::<Vec<f64>>()
        };
        [
            history(&self.novel_history, |g| g.generation as f64),
            history(&self.novel_history, |g| g.best_cost),
            history(&self.novel_history, |g| g.mean_cost),
            history(&self.initial_history, |g| g.best_cost),
        ]
    }

    /// The PSO convergence of the best seed (one row per generation).
    pub(super) fn convergence_table(&self) -> Result<CsvTable, StudyError> {
        let [gx, gb, gm, ib] = self.histories();
        Ok(CsvTable::new()
            .column("generation", &gx)?
            .column("novel_best_cost_N", &gb)?
            .column("novel_mean_cost_N", &gm)?
            .column("initial_best_cost_N", &ib)?)
    }

    /// The fit's SVG figures (Figs. 31-38).
    pub(super) fn write_figures(&self, fits_dir: &Path) -> Result<(), StudyError> {
        let (id, t) = (&self.id, &self.time_s);
        let (fit, pol, ini) = (&self.fit, &self.polished, &self.initial);
        let rel_t: Vec<f64> = t.iter().map(|x| x - t[0]).collect();
        let tl = "time from stride start (s)";
        let vertical = |title: &str, s: &FitSeries| {
            LinePlot::new(title, tl, "vertical force (N)")
                .dashed_series("measured", &rel_t, &self.measured)
                .series("model total", &rel_t, &s.total)
                .series("model heel", &rel_t, &s.heel)
                .series("model toe", &rel_t, &s.toe)
        };
        Figure::new(1)
            .panel(vertical(
                &format!("{id}: novel model, PSO (Table VII) fit (cf. Figs. 36-38)"),
                fit,
            ))
            .panel(vertical(&format!("{id}: novel model, PSO + Nelder-Mead polish"), pol))
            .write(&fits_dir.join(format!("{id}_vertical.svg")))?;
        vertical(&format!("{id}: initial model without damping, PSO fit (cf. Fig. 31)"), ini)
            .write(&fits_dir.join(format!("{id}_vertical_initial_model.svg")))?;
        LinePlot::new(&format!("{id}: horizontal GRF (cf. Fig. 32)"), tl, "horizontal force (N)")
            .dashed_series("measured", &rel_t, &self.measured_horizontal)
            .series("model (4.3), PSO fit", &rel_t, &fit.horizontal)
            .write(&fits_dir.join(format!("{id}_horizontal.svg")))?;
        let thr = vec![self.threshold_m; rel_t.len()];
        Figure::new(1)
            .panel(
                LinePlot::new(
                    &format!("{id}: heel and toe heights (cf. Fig. 33)"),
                    tl,
                    "height above surface (m)",
                )
                .series("heel", &rel_t, &self.heel_z)
                .series("toe", &rel_t, &self.toe_z)
                .dashed_series("fitted threshold (PSO)", &rel_t, &thr),
            )
            .panel(
                LinePlot::new("filtered penetration rate, eq. (4.7)", tl, "d(delta)/dt (m/s)")
                    .series("heel", &rel_t, &fit.heel_rate)
                    .series("toe", &rel_t, &fit.toe_rate),
            )
            .write(&fits_dir.join(format!("{id}_trajectories.svg")))?;
        let [gx, gb, gm, ib] = self.histories();
        let gm_clipped: Vec<f64> = gm.iter().zip(&gb).map(|(m, b)| m.min(5.0 * b)).collect();
        let ix: Vec<f64> = self.initial_history.iter().map(|g| g.generation as f64).collect();
        LinePlot::new(
            &format!("{id}: PSO convergence, best seed (cf. Fig. 34)"),
            "generation",
            "cost (4.10) (N)",
        )
        .series("novel model, best", &gx, &gb)
        .dashed_series("novel model, swarm mean (clipped at 5x best)", &gx, &gm_clipped)
        .series("initial model, best", &ix, &ib)
        .write(&fits_dir.join(format!("{id}_convergence.svg")))?;
        Ok(())
    }
}

/// Model outputs over the stride window (and the total with lead-in, for
/// event detection).
#[derive(Debug, Clone)]
struct FitSeries {
    heel: Vec<f64>,
    toe: Vec<f64>,
    total: Vec<f64>,
    horizontal: Vec<f64>,
    total_with_lead_in: Vec<f64>,
    heel_rate: Vec<f64>,
    toe_rate: Vec<f64>,
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt()
}

/// Matches every measured event with the nearest modelled event of the same
/// kind within [`EVENT_MATCH_S`] (both by [`crate::events`]); offsets in ms
/// and in samples (median sample interval). Also returns the modelled
/// events that match no measured one (spurious contact onsets or releases,
/// e.g. a toe that dips below the threshold in swing).
fn event_offsets(
    source: &Path,
    t: &[f64],
    measured: &[f64],
    model: &[f64],
) -> Result<(Vec<EventOut>, Vec<SpuriousOut>), StudyError> {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    let n = t.len().min(measured.len()).min(model.len());
    let m = grf_events(source, &t[..n], &measured[..n])?.events;
    let s = grf_events(source, &t[..n], &model[..n])?.events;
    let kind = |k: GaitEventKind| match k {
        GaitEventKind::HeelStrike => "heel_strike",
        GaitEventKind::ToeOff => "toe_off",
    };
    let mut used = vec![false; s.len()];
    let events = m
        .iter()
        .map(|c| {
            let nearest = s
                .iter()
                .enumerate()
                .filter(|(_, x)| x.kind == c.kind && (x.time_s - c.time_s).abs() <= EVENT_MATCH_S)
                .min_by(|a, b| {
                    (a.1.time_s - c.time_s).abs().total_cmp(&(b.1.time_s - c.time_s).abs())
                });
            if let Some((j, _)) = nearest {
                used[j] = true;
            }
            let nearest = nearest.map(|(_, x)| x);
            EventOut {
                kind: kind(c.kind),
                measured_s: c.time_s,
                model_s: nearest.map(|x| x.time_s),
                offset_ms: nearest.map(|x| 1e3 * (x.time_s - c.time_s)),
                offset_samples: nearest.map(|x| (x.time_s - c.time_s) / dt),
            }
        })
        .collect();
    let spurious = s
        .iter()
        .zip(&used)
        .filter(|(_, u)| !**u)
        .map(|(x, _)| SpuriousOut {
            kind: match x.kind {
                GaitEventKind::HeelStrike => "contact_onset",
                GaitEventKind::ToeOff => "contact_release",
            },
            model_s: x.time_s,
        })
        .collect();
    Ok((events, spurious))
}

struct SeededBest {
    best: OptimizationResult,
    best_seed: u64,
    seed_costs: Vec<f64>,
    polished: PolishedFit,
    polished_seed_costs: Vec<f64>,
}

/// Seeded PSO runs 1..=seeds (`evo_opt::multi_start`); the best is kept
/// (the thesis' practice), and every seed's result is also polished by
/// Nelder-Mead ([`ContactFitProblem::polish_options`], 5 rounds).
fn best_of_seeds(problem: &ContactFitProblem, seeds: u64) -> Result<SeededBest, StudyError> {
    if seeds == 0 {
        return Err(StudyError::Option { option: "--seeds", reason: "must be at least 1".into() });
    }
    // Sequential evaluation inside a run: one cost is well under a
    // microsecond, far below rayon's task overhead.
    let pso = Pso::new(PsoSettings::thesis_contact())?;
    let options = MultiStartOptions {
        polish: Some(ContactFitProblem::polish_options(5)),
        ..MultiStartOptions::first_seeds(seeds)
    };
    let runs = evo_opt::multi_start(&pso, problem, &options)?;
    let polished_of = |t: &evo_opt::Trial| {
        t.polished.as_ref().map(|p| PolishedFit {
            values: p.values.clone(),
            cost_n: p.cost,
            evaluations: p.evaluations,
        })
    };
    let best_trial = &runs.trials[runs.best_unpolished_index()];
    let polished = polished_of(runs.best())
        .ok_or(StudyError::Option { option: "--seeds", reason: "no polished trial".into() })?;
    Ok(SeededBest {
        best: best_trial.result.clone(),
        best_seed: best_trial.seed,
        seed_costs: runs.trials.iter().map(|t| t.result.best_cost).collect(),
        polished,
        polished_seed_costs: runs
            .trials
            .iter()
            .map(|t| t.polished.as_ref().map_or(f64::INFINITY, |p| p.cost))
            .collect(),
    })
}

pub(super) fn pso_settings_out() -> PsoOut {
    let s = PsoSettings::thesis_contact();
    PsoOut {
        population_size: s.population_size,
        generations: s.generations,
        elites: s.elites,
        neighborhood_size: s.neighborhood_size,
        phi: [s.phi_personal_max, s.phi_neighborhood_max, s.phi_global_max],
        alpha: s.alpha,
        kappa: s.kappa(),
    }
}

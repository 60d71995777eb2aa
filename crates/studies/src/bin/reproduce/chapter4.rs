//! Chapter 4 reproduction: the heel/toe contact model fitted by PSO to the
//! measured vertical GRF of every stride we have (thesis §4.2-§4.3, Table IX,
//! Figures 30-38).
//!
//! Usage: `reproduce chapter4 [--input FILE --mass KG] [--seeds N]`.
//!
//! Without `--input` it fits the bundled CSU trial and, when
//! `REGEN_LEG_DATA_DIR` names the shared data, Winter's Appendix A trial and
//! OpenSim subject01 (the datasets with heel + toe markers and a force plate
//! for the same foot). Each stride is a dataset: toe-off to toe-off as in the
//! thesis, and heel-strike to heel-strike as a second window.
//!
//! Heel and toe heights are the measured heel and fifth-metatarsal (toe)
//! markers relative to the walking surface (lab y = 0); see
//! `docs/chapter4.md` for why and for every other departure.
//!
//! Writes under `target/reproduce/chapter4/`: `table_ix.csv` / `.md`,
//! `summary.json`, one CSV of time series and SVG figures per fit.

use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use contact::filter::DerivativeFilter;
use contact::fit::{
    ContactFitProblem, Crossing, ModelVariant, ParameterRanges, Polished, PreparedStride,
    StrideInput, level_crossings,
};
use contact::model::{Friction, NovelModel, NovelParams};
use evo_opt::{OptimizationResult, Pso, PsoSettings, RunOptions};
use gait_data::table::Trial2d;
use serde::Serialize;
use studies::report::{CsvTable, Figure, LinePlot, output_dir, write_atomic, write_json};

/// Vertical GRF level for heel strike / toe off (N), as in the data README.
const EVENT_LEVEL_N: f64 = 50.0;
/// A modelled event farther than this from the measured one is "not
/// reproduced" (s).
const EVENT_MATCH_S: f64 = 0.15;
/// Samples before the stride used only to warm up the derivative filter (s).
const FILTER_LEAD_IN_S: f64 = 0.3;
/// A fit above this fraction of body weight (RMS) is flagged (issue 7).
const FLAG_FRACTION_OF_BODY_WEIGHT: f64 = 0.15;
/// Default number of seeded PSO runs per stride and model.
const DEFAULT_SEEDS: u64 = 10;
/// Standard gravity (m/s^2) for body weight.
const G: f64 = 9.806_65;
/// Body mass of the CSU subject (kg), from the lab's test script (data README §2.1).
const CSU_BODY_MASS_KG: f64 = 67.2;
/// Body mass of OpenSim subject01 (kg), from its scale setup (data README §3).
const OPENSIM_BODY_MASS_KG: f64 = 72.6;

/// One trial reduced to what the contact fit needs.
struct Dataset {
    name: String,
    source: String,
    kinematics: String,
    time_s: Vec<f64>,
    heel_z_m: Vec<f64>,
    toe_z_m: Vec<f64>,
    heel_vx: Vec<f64>,
    toe_vx: Vec<f64>,
    grf_vertical_n: Vec<f64>,
    grf_horizontal_n: Vec<f64>,
    body_mass_kg: f64,
    belt_surface_velocity_m_per_s: f64,
    treadmill: bool,
    /// Events labelled in the file (Winter's TOR/HCR), used instead of the
    /// GRF crossings when the force plate saw only one stance.
    labelled_events: Option<Vec<Crossing>>,
}

#[derive(Serialize)]
struct ParamsOut {
    threshold_m: f64,
    #[serde(rename = "k_heel_N_per_m")]
    k_heel_n_per_m: f64,
    #[serde(rename = "k_toe_N_per_m")]
    k_toe_n_per_m: f64,
    b_heel: f64,
    b_toe: f64,
}

impl From<&NovelParams> for ParamsOut {
    fn from(p: &NovelParams) -> Self {
        Self {
            threshold_m: p.threshold_m,
            k_heel_n_per_m: p.k_heel_n_per_m,
            k_toe_n_per_m: p.k_toe_n_per_m,
            b_heel: p.b_heel,
            b_toe: p.b_toe,
        }
    }
}

#[derive(Serialize)]
struct EventOut {
    kind: &'static str,
    measured_s: f64,
    model_s: Option<f64>,
    offset_ms: Option<f64>,
    offset_samples: Option<f64>,
}

#[derive(Serialize)]
struct PolishedOut {
    #[serde(rename = "cost_N")]
    cost_n: f64,
    cost_percent_body_weight: f64,
    flagged_above_15_percent_bw: bool,
    params: ParamsOut,
    /// Polished cost from each seed's PSO result (N): distinct values are
    /// distinct local minima.
    seed_costs_n: Vec<f64>,
    events: Vec<EventOut>,
    spurious_model_events: Vec<SpuriousOut>,
}

#[derive(Serialize)]
struct VariantOut {
    #[serde(rename = "cost_N")]
    cost_n: f64,
    params: ParamsOut,
    best_seed: u64,
    seed_costs_n: Vec<f64>,
    #[serde(rename = "polished_cost_N")]
    polished_cost_n: f64,
    polished_params: ParamsOut,
}

#[derive(Serialize)]
struct FitOut {
    dataset: String,
    stride: usize,
    window: &'static str,
    start_s: f64,
    end_s: f64,
    samples: usize,
    /// Best of the seeded Table VII PSO runs (the thesis' method).
    #[serde(rename = "cost_N")]
    cost_n: f64,
    cost_percent_body_weight: f64,
    flagged_above_15_percent_bw: bool,
    params: ParamsOut,
    best_seed: u64,
    seed_costs_n: Vec<f64>,
    /// PSO result refined by Nelder-Mead (not in the thesis).
    polished: PolishedOut,
    threshold_range_m: [f64; 2],
    initial_model: VariantOut,
    heel_peak_ratio_novel_over_initial: Option<f64>,
    #[serde(rename = "horizontal_rms_N")]
    horizontal_rms_n: f64,
    events: Vec<EventOut>,
    spurious_model_events: Vec<SpuriousOut>,
    kinematics: String,
    belt_surface_velocity_m_per_s: f64,
}

#[derive(Serialize)]
struct DatasetOut {
    name: String,
    source: String,
    kinematics: String,
    samples: usize,
    sample_rate_hz: f64,
    body_mass_kg: f64,
    body_weight_n: f64,
    treadmill: bool,
    belt_surface_velocity_m_per_s: f64,
    heel_strikes_s: Vec<f64>,
    toe_offs_s: Vec<f64>,
}

#[derive(Serialize)]
struct Summary {
    fits: Vec<FitOut>,
    datasets: Vec<DatasetOut>,
    skipped: Vec<String>,
    pso: PsoOut,
    seeds_per_fit: u64,
    event_level_n: f64,
    flag_fraction_of_body_weight: f64,
    wall_time_s: f64,
}

#[derive(Serialize)]
struct PsoOut {
    population_size: usize,
    generations: usize,
    elites: usize,
    neighborhood_size: usize,
    phi: [f64; 3],
    alpha: f64,
    kappa: f64,
}

struct Args {
    input: Option<(PathBuf, f64)>,
    seeds: u64,
}

fn parse_args(args: &[String]) -> Result<Args, Box<dyn Error>> {
    let (mut input, mut mass, mut seeds) = (None, None, DEFAULT_SEEDS);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("`{a}` needs a value"));
        match a.as_str() {
            "--input" => input = Some(PathBuf::from(value()?)),
            "--mass" => mass = Some(value()?.parse::<f64>().map_err(|e| format!("--mass: {e}"))?),
            "--seeds" => seeds = value()?.parse::<u64>().map_err(|e| format!("--seeds: {e}"))?,
            other => {
                return Err(format!(
                    "unknown argument `{other}`; usage: reproduce chapter4 [--input FILE --mass KG] [--seeds N]"
                )
                .into());
            }
        }
    }
    if seeds == 0 {
        return Err("--seeds must be at least 1".into());
    }
    let input = match (input, mass) {
        (Some(p), Some(m)) if m.is_finite() && m > 0.0 => Some((p, m)),
        (Some(_), Some(m)) => {
            return Err(format!("--mass must be a positive number of kg, got {m}").into());
        }
        (Some(_), None) => return Err("--input needs --mass KG".into()),
        (None, Some(_)) => return Err("--mass needs --input FILE".into()),
        (None, None) => None,
    };
    Ok(Args { input, seeds })
}

pub(crate) fn run(args: &[String]) -> Result<(), Box<dyn Error>> {
    let started = Instant::now();
    let args = parse_args(args)?;
    let out_dir = output_dir("chapter4");
    // Per-fit files go to `fits/`, emptied first so that no stale fit of an
    // earlier run (other data or options) is left beside this run's.
    let fits_dir = out_dir.join("fits");
    if fits_dir.is_dir() {
        std::fs::remove_dir_all(&fits_dir)?;
    }
    std::fs::create_dir_all(&fits_dir)?;
    let (datasets, skipped) = load_datasets(&args)?;
    for s in &skipped {
        eprintln!("chapter4: skipped {s}");
    }
    let filter = DerivativeFilter::thesis();
    let mut fits = Vec::new();
    let mut dataset_out = Vec::new();
    for ds in &datasets {
        let crossings = match &ds.labelled_events {
            Some(e) => e.clone(),
            None => level_crossings(&ds.time_s, &ds.grf_vertical_n, EVENT_LEVEL_N),
        };
        let hs: Vec<&Crossing> = crossings.iter().filter(|c| c.rising).collect();
        let to: Vec<&Crossing> = crossings.iter().filter(|c| !c.rising).collect();
        let body_weight_n = ds.body_mass_kg * G;
        eprintln!(
            "chapter4: {}: {} samples, {} heel strikes, {} toe offs, belt surface {:.3} m/s",
            ds.name,
            ds.time_s.len(),
            hs.len(),
            to.len(),
            ds.belt_surface_velocity_m_per_s
        );
        dataset_out.push(DatasetOut {
            name: ds.name.clone(),
            source: ds.source.clone(),
            kinematics: ds.kinematics.clone(),
            samples: ds.time_s.len(),
            sample_rate_hz: (ds.time_s.len() - 1) as f64
                / (ds.time_s[ds.time_s.len() - 1] - ds.time_s[0]),
            body_mass_kg: ds.body_mass_kg,
            body_weight_n,
            treadmill: ds.treadmill,
            belt_surface_velocity_m_per_s: ds.belt_surface_velocity_m_per_s,
            heel_strikes_s: hs.iter().map(|c| c.time_s).collect(),
            toe_offs_s: to.iter().map(|c| c.time_s).collect(),
        });
        for (window, events) in [("TO-TO", &to), ("HS-HS", &hs)] {
            for (k, pair) in events.windows(2).enumerate() {
                let fit =
                    fit_stride(ds, window, k + 1, pair[0], pair[1], filter, args.seeds, &fits_dir)?;
                fits.push(fit);
            }
        }
    }
    if fits.is_empty() {
        return Err(
            "no complete stride (two toe-offs or two heel strikes) found in any dataset".into()
        );
    }
    let (table, csv) = table_ix(&fits);
    write_atomic(&out_dir.join("table_ix.csv"), csv.as_bytes())?;
    write_atomic(&out_dir.join("table_ix.md"), table.as_bytes())?;
    println!(
        "Chapter 4: contact model fits (Table IX shape; z up, stiffness signs per Table VIII)"
    );
    print!("{table}");
    println!(
        "Event timing, model - measured ({EVENT_LEVEL_N} N level on the total vertical force):"
    );
    let describe = |events: &[EventOut], spurious: &[SpuriousOut]| -> String {
        let mut parts: Vec<String> = events
            .iter()
            .map(|e| match (e.offset_ms, e.offset_samples) {
                (Some(ms), Some(n)) => format!("{} {ms:+.1} ms ({n:+.2} samples)", e.kind),
                _ => format!("{} not reproduced", e.kind),
            })
            .collect();
        if !spurious.is_empty() {
            parts.push(format!("{} spurious model crossing(s)", spurious.len()));
        }
        parts.join(", ")
    };
    for f in &fits {
        println!(
            "  {} {} {}: PSO: {}; PSO+NM: {}",
            f.dataset,
            f.window,
            f.stride,
            describe(&f.events, &f.spurious_model_events),
            describe(&f.polished.events, &f.polished.spurious_model_events)
        );
    }
    let pso = pso_settings_out();
    let wall_time_s = started.elapsed().as_secs_f64();
    let summary = Summary {
        fits,
        datasets: dataset_out,
        skipped,
        pso,
        seeds_per_fit: args.seeds,
        event_level_n: EVENT_LEVEL_N,
        flag_fraction_of_body_weight: FLAG_FRACTION_OF_BODY_WEIGHT,
        wall_time_s,
    };
    write_json(&out_dir.join("summary.json"), &summary)?;
    let shown = out_dir.canonicalize().unwrap_or(out_dir);
    println!("wrote {} ({wall_time_s:.2} s)", shown.display());
    Ok(())
}

/// Table IX-shaped markdown and CSV: one row per fit and method (the thesis'
/// PSO, and PSO + Nelder-Mead polish), with the initial model's cost beside.
fn table_ix(fits: &[FitOut]) -> (String, String) {
    let mut md = String::from(
        "| dataset | window | stride | method | threshold (m) | k_heel (N/m) | k_toe (N/m) | b_heel (s^2/m^2) | b_toe (s^2/m^2) | cost (N) | cost (% BW) | initial model cost (N) | flag |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "dataset,window,stride,method,threshold_m,k_heel_N_per_m,k_toe_N_per_m,b_heel_s2_per_m2,b_toe_s2_per_m2,cost_N,cost_percent_body_weight,initial_model_cost_N,flagged_above_15_percent_bw\n",
    );
    for f in fits {
        let rows = [
            (
                "PSO",
                &f.params,
                f.cost_n,
                f.cost_percent_body_weight,
                f.initial_model.cost_n,
                f.flagged_above_15_percent_bw,
            ),
            (
                "PSO+NM",
                &f.polished.params,
                f.polished.cost_n,
                f.polished.cost_percent_body_weight,
                f.initial_model.polished_cost_n,
                f.polished.flagged_above_15_percent_bw,
            ),
        ];
        for (method, p, cost, pct, initial, flagged) in rows {
            let flag = if flagged { "**> 15 % BW**" } else { "" };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {method} | {:.4} | {:.0} | {:.0} | {:.2} | {:.2} | {cost:.2} | {pct:.1} | {initial:.2} | {flag} |",
                f.dataset,
                f.window,
                f.stride,
                p.threshold_m,
                p.k_heel_n_per_m,
                p.k_toe_n_per_m,
                p.b_heel,
                p.b_toe
            );
            let _ = writeln!(
                csv,
                "{},{},{},{method},{},{},{},{},{},{cost},{pct},{initial},{flagged}",
                f.dataset,
                f.window,
                f.stride,
                p.threshold_m,
                p.k_heel_n_per_m,
                p.k_toe_n_per_m,
                p.b_heel,
                p.b_toe
            );
        }
    }
    (md, csv)
}

/// Index of the first sample at or after `t` (clamped).
fn index_at(time_s: &[f64], t: f64) -> usize {
    time_s.partition_point(|&x| x < t).min(time_s.len() - 1)
}

#[expect(clippy::too_many_arguments, reason = "one call site; the inputs are distinct")]
fn fit_stride(
    ds: &Dataset,
    window: &'static str,
    stride: usize,
    start: &Crossing,
    end: &Crossing,
    filter: DerivativeFilter,
    seeds: u64,
    fits_dir: &Path,
) -> Result<FitOut, Box<dyn Error>> {
    // Stride samples: from the sample at the first event to the sample at the
    // next one, both included; the filter starts FILTER_LEAD_IN_S earlier.
    let (i0, i1) = (start.index, end.index.min(ds.time_s.len() - 1));
    let lead = index_at(&ds.time_s, ds.time_s[i0] - FILTER_LEAD_IN_S);
    // A short tail after the stride lets the event detector see a modelled
    // toe off or heel strike that comes late.
    let tail = index_at(&ds.time_s, ds.time_s[i1] + EVENT_MATCH_S);
    let r = lead..tail.max(i1) + 1;
    let window_range = (i0 - lead)..(i1 + 1 - lead);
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
    // Threshold range: Table VIII's width (0.07 m) placed from 1 cm below the
    // lowest point of the stride (our heights are above the walking surface,
    // the thesis' are in an unpublished processed frame).
    let low = window_range
        .clone()
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let threshold_range = [low - 0.01, low + 0.06];
    let ranges =
        ParameterRanges::table_viii().with_threshold(threshold_range[0], threshold_range[1]);
    let id = format!("{}_{}{}", ds.name, window.replace('-', "").to_lowercase(), stride);
    eprintln!(
        "chapter4: fitting {id}: {:.2}-{:.2} s, {} samples, {seeds} seeds x 2 models",
        ds.time_s[i0],
        ds.time_s[i1],
        window_range.len()
    );
    let novel_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Novel, ranges)?;
    let initial_problem = ContactFitProblem::new(prepared.clone(), ModelVariant::Initial, ranges)?;
    let novel = best_of_seeds(&novel_problem, seeds)?;
    let initial = best_of_seeds(&initial_problem, seeds)?;
    let friction = Friction::thesis(ds.belt_surface_velocity_m_per_s)?;
    let novel_params = novel_problem.decode(&novel.best.best_values)?;
    let polished_params = novel_problem.decode(&novel.polished.values)?;
    let initial_params = initial_problem.decode(&initial.best.best_values)?;
    let initial_polished_params = initial_problem.decode(&initial.polished.values)?;
    let series = |p: NovelParams| -> Result<FitSeries, Box<dyn Error>> {
        let sim = prepared.simulate(&NovelModel::new(p, friction, filter)?);
        let pick = |f: &dyn Fn(&contact::model::ContactForces) -> f64| {
            sim.forces[window_range.clone()].iter().map(f).collect::<Vec<f64>>()
        };
        Ok(FitSeries {
            heel: pick(&|f| f.heel.vertical_n),
            toe: pick(&|f| f.toe.vertical_n),
            total: pick(&|f| f.total_vertical_n()),
            horizontal: pick(&|f| f.total_horizontal_n()),
            total_with_lead_in: sim.forces.iter().map(|f| f.total_vertical_n()).collect(),
            heel_rate: sim.heel_filtered_rate_m_per_s[window_range.clone()].to_vec(),
            toe_rate: sim.toe_filtered_rate_m_per_s[window_range.clone()].to_vec(),
        })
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
    let events_of = |model: &[f64]| -> (Vec<EventOut>, Vec<SpuriousOut>) {
        let (e, s) = event_offsets(input.time_s, input.measured_vertical_grf_n, model);
        (
            e.into_iter().filter(|e| e.measured_s >= t_first && e.measured_s <= t_last).collect(),
            s.into_iter().filter(|s| s.model_s >= t_first && s.model_s <= t_last).collect(),
        )
    };
    let (events, spurious) = events_of(&fit.total_with_lead_in);
    let (events_polished, spurious_polished) = events_of(&pol.total_with_lead_in);

    // Time series and figures.
    let rel_t: Vec<f64> = t.iter().map(|x| x - t[0]).collect();
    CsvTable::new()
        .column("time_s", t)?
        .column("measured_vertical_grf_N", &measured)?
        .column("model_heel_vertical_N", &fit.heel)?
        .column("model_toe_vertical_N", &fit.toe)?
        .column("model_total_vertical_N", &fit.total)?
        .column("polished_heel_vertical_N", &pol.heel)?
        .column("polished_toe_vertical_N", &pol.toe)?
        .column("polished_total_vertical_N", &pol.total)?
        .column("initial_model_heel_vertical_N", &ini.heel)?
        .column("initial_model_toe_vertical_N", &ini.toe)?
        .column("initial_model_total_vertical_N", &ini.total)?
        .column("measured_horizontal_grf_N", &measured_h)?
        .column("model_total_horizontal_N", &fit.horizontal)?
        .column("heel_height_m", &w(input.heel_height_m))?
        .column("toe_height_m", &w(input.toe_height_m))?
        .column("heel_filtered_penetration_rate_m_per_s", &fit.heel_rate)?
        .column("toe_filtered_penetration_rate_m_per_s", &fit.toe_rate)?
        .write(&fits_dir.join(format!("{id}.csv")))?;
    let tl = "time from stride start (s)";
    let vertical = |title: &str, s: &FitSeries| {
        LinePlot::new(title, tl, "vertical force (N)")
            .dashed_series("measured", &rel_t, &measured)
            .series("model total", &rel_t, &s.total)
            .series("model heel", &rel_t, &s.heel)
            .series("model toe", &rel_t, &s.toe)
    };
    Figure::new(1)
        .panel(vertical(&format!("{id}: novel model, PSO (Table VII) fit (cf. Figs. 36-38)"), &fit))
        .panel(vertical(&format!("{id}: novel model, PSO + Nelder-Mead polish"), &pol))
        .write(&fits_dir.join(format!("{id}_vertical.svg")))?;
    vertical(&format!("{id}: initial model without damping, PSO fit (cf. Fig. 31)"), &ini)
        .write(&fits_dir.join(format!("{id}_vertical_initial_model.svg")))?;
    LinePlot::new(&format!("{id}: horizontal GRF (cf. Fig. 32)"), tl, "horizontal force (N)")
        .dashed_series("measured", &rel_t, &measured_h)
        .series("model (4.3), PSO fit", &rel_t, &fit.horizontal)
        .write(&fits_dir.join(format!("{id}_horizontal.svg")))?;
    let thr = vec![novel_params.threshold_m; rel_t.len()];
    Figure::new(1)
        .panel(
            LinePlot::new(
                &format!("{id}: heel and toe heights (cf. Fig. 33)"),
                tl,
                "height above surface (m)",
            )
            .series("heel", &rel_t, &w(input.heel_height_m))
            .series("toe", &rel_t, &w(input.toe_height_m))
            .dashed_series("fitted threshold (PSO)", &rel_t, &thr),
        )
        .panel(
            LinePlot::new("filtered penetration rate, eq. (4.7)", tl, "d(delta)/dt (m/s)")
                .series("heel", &rel_t, &fit.heel_rate)
                .series("toe", &rel_t, &fit.toe_rate),
        )
        .write(&fits_dir.join(format!("{id}_trajectories.svg")))?;
    let history = |r: &OptimizationResult, f: fn(&evo_opt::GenerationRecord) -> f64| {
        r.history.iter().map(f).collect::<Vec<f64>>()
    };
    let gx = history(&novel.best, |g| g.generation as f64);
    let gb = history(&novel.best, |g| g.best_cost);
    let gm = history(&novel.best, |g| g.mean_cost);
    let gm_clipped: Vec<f64> = gm.iter().zip(&gb).map(|(m, b)| m.min(5.0 * b)).collect();
    let ix = history(&initial.best, |g| g.generation as f64);
    let ib = history(&initial.best, |g| g.best_cost);
    LinePlot::new(
        &format!("{id}: PSO convergence, best seed (cf. Fig. 34)"),
        "generation",
        "cost (4.10) (N)",
    )
    .series("novel model, best", &gx, &gb)
    .dashed_series("novel model, swarm mean (clipped at 5x best)", &gx, &gm_clipped)
    .series("initial model, best", &ix, &ib)
    .write(&fits_dir.join(format!("{id}_convergence.svg")))?;
    CsvTable::new()
        .column("generation", &gx)?
        .column("novel_best_cost_N", &gb)?
        .column("novel_mean_cost_N", &gm)?
        .column("initial_best_cost_N", &ib)?
        .write(&fits_dir.join(format!("{id}_convergence.csv")))?;

    let body_weight_n = ds.body_mass_kg * G;
    let percent = |c: f64| 100.0 * c / body_weight_n;
    let flagged = |c: f64| c > FLAG_FRACTION_OF_BODY_WEIGHT * body_weight_n;
    let cost_n = novel.best.best_cost;
    Ok(FitOut {
        dataset: ds.name.clone(),
        stride,
        window,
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
    })
}

/// Model outputs over the stride window (and the total with lead-in, for
/// event detection).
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

/// Matches every measured crossing with the nearest modelled crossing of the
/// same direction within [`EVENT_MATCH_S`]; offsets in ms and in samples
/// (median sample interval). Also returns the modelled crossings that match
/// no measured one (spurious contact onsets or releases, e.g. a toe that
/// dips below the threshold in swing).
fn event_offsets(t: &[f64], measured: &[f64], model: &[f64]) -> (Vec<EventOut>, Vec<SpuriousOut>) {
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps.get(steps.len() / 2).copied().unwrap_or(f64::NAN);
    let m = level_crossings(t, measured, EVENT_LEVEL_N);
    let s = level_crossings(t, model, EVENT_LEVEL_N);
    let kind = |rising: bool| if rising { "heel_strike" } else { "toe_off" };
    let mut used = vec![false; s.len()];
    let events = m
        .iter()
        .map(|c| {
            let nearest = s
                .iter()
                .enumerate()
                .filter(|(_, x)| {
                    x.rising == c.rising && (x.time_s - c.time_s).abs() <= EVENT_MATCH_S
                })
                .min_by(|a, b| {
                    (a.1.time_s - c.time_s).abs().total_cmp(&(b.1.time_s - c.time_s).abs())
                });
            if let Some((j, _)) = nearest {
                used[j] = true;
            }
            let nearest = nearest.map(|(_, x)| x);
            EventOut {
                kind: kind(c.rising),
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
            kind: if x.rising { "contact_onset" } else { "contact_release" },
            model_s: x.time_s,
        })
        .collect();
    (events, spurious)
}

#[derive(Serialize)]
struct SpuriousOut {
    kind: &'static str,
    model_s: f64,
}

struct SeededBest {
    best: OptimizationResult,
    best_seed: u64,
    seed_costs: Vec<f64>,
    polished: Polished,
    polished_seed_costs: Vec<f64>,
}

/// Seeded PSO runs 1..=seeds; the best is kept (the thesis' practice), and
/// every seed's result is also polished by Nelder-Mead.
fn best_of_seeds(problem: &ContactFitProblem, seeds: u64) -> Result<SeededBest, Box<dyn Error>> {
    let mut best: Option<(OptimizationResult, u64)> = None;
    let mut polished: Option<Polished> = None;
    let (mut seed_costs, mut polished_seed_costs) = (Vec::new(), Vec::new());
    for seed in 1..=seeds {
        let result = optimize(problem, seed)?;
        seed_costs.push(result.best_cost);
        let p = problem.polish(&result.best_values, 5)?;
        polished_seed_costs.push(p.cost_n);
        if polished.as_ref().is_none_or(|b| p.cost_n < b.cost_n) {
            polished = Some(p);
        }
        if best.as_ref().is_none_or(|(b, _)| result.best_cost < b.best_cost) {
            best = Some((result, seed));
        }
    }
    let (best, best_seed) = best.ok_or("no seeds")?;
    let polished = polished.ok_or("no seeds")?;
    Ok(SeededBest { best, best_seed, seed_costs, polished, polished_seed_costs })
}

/// One PSO run with the thesis' Table VII settings. Sequential evaluation:
/// one cost is well under a microsecond, far below rayon's task overhead.
fn optimize(problem: &ContactFitProblem, seed: u64) -> Result<OptimizationResult, Box<dyn Error>> {
    let pso = Pso::new(PsoSettings::thesis_contact())?;
    Ok(pso.minimize(problem, RunOptions { parallel: false, ..RunOptions::seeded(seed) })?)
}

fn pso_settings_out() -> PsoOut {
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

// ---------------------------------------------------------------------------
// Data loading.

fn load_datasets(args: &Args) -> Result<(Vec<Dataset>, Vec<String>), Box<dyn Error>> {
    let mut skipped = Vec::new();
    if let Some((path, mass)) = &args.input {
        let mut trial = gait_data::readers::read_trial2d(path, *mass)?;
        let name = path
            .file_stem()
            .map_or_else(|| "input".to_owned(), |s| s.to_string_lossy().into_owned());
        let markers = dataset_from_trial(&format!("{name}-markers"), &trial, true, None)?;
        let side =
            ["R", "L", ""].into_iter().find(|s| trial.markers.contains_key(&format!("{s}GTRO")));
        let mut out = Vec::new();
        match side {
            Some(side) => {
                gait_data::gaps::fill_trial_gaps(
                    &mut trial,
                    &[],
                    &gait_data::gaps::GapPolicy::default_for_markers(),
                )?;
                out.push(with_ik_kinematics(&markers, &name, &trial, side)?);
            }
            None => skipped
                .push(format!("{name}: no GTRO/LEK/LM markers for IK; markers used directly")),
        }
        out.push(markers);
        return Ok((out, skipped));
    }
    let bundled = gait_data::data_dirs::bundled_csu_trial();
    let mut csu = gait_data::readers::csu::read_csu_trial(&bundled, CSU_BODY_MASS_KG)?;
    let csu_markers =
        dataset_from_trial("csu-bundled-markers", &csu, true, Some(("RHEE", "RMT5")))?;
    gait_data::gaps::fill_trial_gaps(
        &mut csu,
        &[],
        &gait_data::gaps::GapPolicy::default_for_markers(),
    )?;
    let csu_ik = with_ik_kinematics(&csu_markers, "csu-bundled", &csu, "R")?;
    let csu_leveled = leveled_heel(&csu_ik, "csu-bundled-leveled");
    let mut datasets = vec![csu_ik, csu_leveled, csu_markers];
    match gait_data::data_dirs::shared_data_dir() {
        None => skipped.push(format!(
            "shared data: {} is not set, only the bundled trial is fitted",
            gait_data::data_dirs::SHARED_DATA_ENV
        )),
        Some(dir) => {
            let shared_csu = dir.join("csu-leg2d").join("rawdata.txt");
            if std::fs::read(&shared_csu).ok() == std::fs::read(&bundled).ok() {
                skipped
                    .push(format!("{}: byte-identical to the bundled trial", shared_csu.display()));
            } else {
                let t = gait_data::readers::csu::read_csu_trial(&shared_csu, CSU_BODY_MASS_KG)?;
                datasets.push(dataset_from_trial(
                    "csu-shared-markers",
                    &t,
                    true,
                    Some(("RHEE", "RMT5")),
                )?);
            }
            let w = dir.join("winter");
            let a5_path = w.join("winter_A5_reaction_forces_moments.csv");
            let winter = gait_data::readers::winter::read_winter_trial(
                &w.join("winter_A1_raw_marker_coordinates_cm.csv"),
                &a5_path,
            )?;
            let mut wm = dataset_from_trial(
                "winter-appendix-a-markers",
                &winter,
                false,
                Some(("heel", "mt5")),
            )?;
            // One force plate: the second right stance (from HCR 97) is not
            // recorded, so strides come from Winter's own event labels.
            let a5 = gait_data::readers::winter::read_winter_table(&a5_path)?;
            wm.labelled_events = Some(
                a5.text("event")?
                    .iter()
                    .enumerate()
                    .filter_map(|(i, l)| match l.trim() {
                        "TOR" => Some(Crossing { index: i, time_s: wm.time_s[i], rising: false }),
                        "HCR" => Some(Crossing { index: i, time_s: wm.time_s[i], rising: true }),
                        _ => None,
                    })
                    .collect(),
            );
            // Winter's marker names, renamed to the five IK markers.
            let mut renamed = winter.clone();
            renamed.markers.clear();
            for (from, to) in [
                ("gtro_hip", "GTRO"),
                ("lek_knee", "LEK"),
                ("lm_ankle", "LM"),
                ("heel", "HEE"),
                ("mt5", "MT5"),
            ] {
                renamed.markers.insert(to.to_owned(), winter.marker(from)?.clone());
            }
            let winter_ik = with_ik_kinematics(&wm, "winter-appendix-a", &renamed, "")?;
            let winter_leveled = leveled_heel(&winter_ik, "winter-appendix-a-leveled");
            datasets.extend([winter_ik, winter_leveled, wm]);
            datasets.push(load_opensim(&dir.join("opensim-subject01"))?);
            skipped.push(
                "opensim-subject01 IK path: the walking trial has no trochanter, knee or ankle markers; heel/toe markers used directly"
                    .into(),
            );
            skipped.push("ccf-orthotrak: no heel or MT5 markers".into());
            skipped.push("csu-leg2d/example_vertical_grf.csv: no markers".into());
        }
    }
    Ok((datasets, skipped))
}

/// Heel and toe from the thesis pipeline: subject dimensions from the
/// walking trial (medians), 2-D IK (Levenberg-Marquardt), §2.2.3 alignment
/// with the lab origin as datum (q1 = hip height above the walking surface),
/// §2.2.4 resampling (decimate by 3, not-a-knot splines), then the hip-robot
/// foot kinematics (2.19)-(2.22) and `v = J q'` of `hiprobot-dynamics`.
fn with_ik_kinematics(
    base: &Dataset,
    name: &str,
    trial: &Trial2d,
    side: &str,
) -> Result<Dataset, Box<dyn Error>> {
    let studies::pipeline::RobotReference {
        ik,
        reference,
        heel_z_m: hz,
        toe_z_m: tz,
        heel_vx_m_per_s: hvx,
        toe_vx_m_per_s: tvx,
        ..
    } = studies::pipeline::robot_reference(trial, side)?;
    let body_weight = base.body_mass_kg * G;
    let belt = if base.treadmill {
        studies::pipeline::belt_surface_velocity(
            &hz,
            &tz,
            &hvx,
            &tvx,
            &base.grf_vertical_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    let [_, _, _, rms_heel, rms_toe] = ik.rms_per_marker_m;
    Ok(Dataset {
        name: name.to_owned(),
        kinematics: format!(
            "heel/toe of the triangular foot (2.19)-(2.22) from the aligned reference q (IK RMS {:.1} mm; heel {:.1} mm, toe {:.1} mm), heights above the walking surface",
            1e3 * ik.rms_m,
            1e3 * rms_heel,
            1e3 * rms_toe
        ),
        heel_z_m: hz,
        toe_z_m: tz,
        heel_vx: hvx,
        toe_vx: tvx,
        belt_surface_velocity_m_per_s: belt,
        time_s: reference.time_s.clone(),
        source: base.source.clone(),
        grf_vertical_n: base.grf_vertical_n.clone(),
        grf_horizontal_n: base.grf_horizontal_n.clone(),
        body_mass_kg: base.body_mass_kg,
        treadmill: base.treadmill,
        labelled_events: base.labelled_events.clone(),
    })
}

/// OpenSim subject01: markers at 60 Hz, right-foot GRF at 600 Hz linearly
/// interpolated to the marker times. Toe marker: R.Toe.Lat (lateral toe,
/// the closest to the thesis' fifth metatarsal head).
fn load_opensim(dir: &Path) -> Result<Dataset, Box<dyn Error>> {
    let trc = gait_data::readers::trc::read_trc(&dir.join("subject01_walk1.trc"))?;
    let mut trial = gait_data::readers::trc::trc_to_trial2d(&trc, OPENSIM_BODY_MASS_KG)?;
    let mot = gait_data::readers::mot::read_mot(&dir.join("subject01_walk1_grf.mot"))?;
    let plate = gait_data::readers::mot::grf_to_force_plate2d(&mot, "")?;
    let grf_t = mot.table.time_s();
    let interp =
        |v: &[f64]| trial.time_s.iter().map(|&t| interpolate(grf_t, v, t)).collect::<Vec<f64>>();
    trial.force_plate = Some(gait_data::table::ForcePlate2d {
        fx_n: interp(&plate.fx_n),
        fy_n: interp(&plate.fy_n),
        mz_nm: interp(&plate.mz_nm),
    });
    let mut ds = dataset_from_trial(
        "opensim-subject01-markers",
        &trial,
        true,
        Some(("R.Heel", "R.Toe.Lat")),
    )?;
    ds.source = format!(
        "{} + {} (right foot, 600 Hz interpolated to 60 Hz)",
        dir.join("subject01_walk1.trc").display(),
        "subject01_walk1_grf.mot"
    );
    Ok(ds)
}

fn interpolate(t: &[f64], v: &[f64], x: f64) -> f64 {
    let i = t.partition_point(|&s| s < x);
    if i == 0 {
        return v[0];
    }
    if i >= t.len() {
        return v[t.len() - 1];
    }
    let f = (x - t[i - 1]) / (t[i] - t[i - 1]);
    v[i - 1] + f * (v[i] - v[i - 1])
}

fn find_marker<'a>(trial: &'a Trial2d, suffixes: &[&str]) -> Option<&'a str> {
    suffixes.iter().find_map(|s| trial.markers.keys().find(|k| k.ends_with(s)).map(String::as_str))
}

fn dataset_from_trial(
    name: &str,
    trial: &Trial2d,
    treadmill: bool,
    names: Option<(&str, &str)>,
) -> Result<Dataset, Box<dyn Error>> {
    let (heel_name, toe_name) = match names {
        Some(n) => n,
        None => (
            find_marker(trial, &["HEE", "Heel", "heel"])
                .ok_or("no heel marker (…HEE) in the input")?,
            find_marker(trial, &["MT5", "mt5", "Toe.Lat"])
                .ok_or("no toe marker (…MT5) in the input")?,
        ),
    };
    let heel = trial.marker(heel_name)?;
    let toe = trial.marker(toe_name)?;
    let plate = trial.force_plate()?;
    for (label, v) in [
        ("heel y", &heel.y_m),
        ("toe y", &toe.y_m),
        ("heel x", &heel.x_m),
        ("toe x", &toe.x_m),
        ("Fy", &plate.fy_n),
        ("Fx", &plate.fx_n),
    ] {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "{name}: {label} is missing at frame {} (line {})",
                i + 1,
                trial.line_of_frame(i)
            )
            .into());
        }
    }
    let t = &trial.time_s;
    let heel_vx = central_difference(t, &heel.x_m);
    let toe_vx = central_difference(t, &toe.x_m);
    let body_weight = trial.body_mass_kg * G;
    let belt = if treadmill {
        studies::pipeline::belt_surface_velocity(
            &heel.y_m,
            &toe.y_m,
            &heel_vx,
            &toe_vx,
            &plate.fy_n,
            0.5 * body_weight,
        )
    } else {
        0.0
    };
    Ok(Dataset {
        name: name.to_owned(),
        source: trial.source.display().to_string(),
        kinematics: format!(
            "measured markers {heel_name} (heel) and {toe_name} (toe), height above lab y = 0"
        ),
        time_s: t.clone(),
        heel_z_m: heel.y_m.clone(),
        toe_z_m: toe.y_m.clone(),
        heel_vx,
        toe_vx,
        grf_vertical_n: plate.fy_n.clone(),
        grf_horizontal_n: plate.fx_n.clone(),
        body_mass_kg: trial.body_mass_kg,
        belt_surface_velocity_m_per_s: belt,
        treadmill,
        labelled_events: None,
    })
}

/// Thesis §4.4's proposed remedy for non-level marker sets: shift the heel
/// down by the median heel-over-toe height in mid-stance (the middle third
/// of every stance, stance = vertical GRF above [`EVENT_LEVEL_N`]), when the
/// foot is flat, so that heel and toe are level then.
fn leveled_heel(base: &Dataset, name: &str) -> Dataset {
    let offset = studies::pipeline::heel_leveling_offset(
        &base.heel_z_m,
        &base.toe_z_m,
        &base.grf_vertical_n,
        EVENT_LEVEL_N,
    );
    Dataset {
        name: name.to_owned(),
        source: base.source.clone(),
        kinematics: format!(
            "{}; heel lowered by {:.1} mm to level it with the toe in foot-flat stance (thesis §4.4)",
            base.kinematics,
            1e3 * offset
        ),
        time_s: base.time_s.clone(),
        heel_z_m: base.heel_z_m.iter().map(|z| z - offset).collect(),
        toe_z_m: base.toe_z_m.clone(),
        heel_vx: base.heel_vx.clone(),
        toe_vx: base.toe_vx.clone(),
        grf_vertical_n: base.grf_vertical_n.clone(),
        grf_horizontal_n: base.grf_horizontal_n.clone(),
        body_mass_kg: base.body_mass_kg,
        belt_surface_velocity_m_per_s: base.belt_surface_velocity_m_per_s,
        treadmill: base.treadmill,
        labelled_events: base.labelled_events.clone(),
    }
}

/// Central differences (one-sided at the ends), any sample spacing.
fn central_difference(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            (x[b] - x[a]) / (t[b] - t[a])
        })
        .collect()
}

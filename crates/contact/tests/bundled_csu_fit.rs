//! The acceptance criteria on the bundled CSU trial (markers RHEE and
//! RMT5 as heel and toe, force plate FP2), toe-off to toe-off:
//! - the Table VII PSO (3 seeds) plus polish fits the vertical GRF better
//!   than 15 % of body weight RMS (the thesis reached 71-128 N at ~700 N);
//! - the fitted model's contact onset and release (50 N crossings of the
//!   total force) fall within 8 samples (80 ms) of the measured heel strike
//!   and toe off.
//!
//! A model that never loads the foot costs the RMS of the measured force
//! (~400 N here) and has no events, so both checks can fail.

use contact::filter::DerivativeFilter;
use contact::fit::{
    ContactFitProblem, ModelVariant, ParameterRanges, PreparedStride, StrideInput, level_crossings,
};
use contact::model::{BeltFriction, NovelModel};
use evo_opt::{Pso, PsoSettings, RunOptions};
use gait_data::data_dirs::{BUNDLED_CSU_BODY_MASS_KG, bundled_csu_trial};
use gait_data::events::EVENT_LEVEL_N;
use gait_data::readers::csu::read_csu_trial;

#[test]
fn bundled_csu_to_to_stride_fits_within_15_percent_body_weight() {
    let trial = read_csu_trial(&bundled_csu_trial(), BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let heel = trial.marker("RHEE").unwrap();
    let toe = trial.marker("RMT5").unwrap();
    let fp = trial.force_plate().unwrap();
    let t = &trial.time_s;
    let vx = |x: &[f64]| -> Vec<f64> {
        (0..x.len())
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(x.len() - 1));
                (x[b] - x[a]) / (t[b] - t[a])
            })
            .collect()
    };
    let (heel_vx, toe_vx) = (vx(&heel.x_m), vx(&toe.x_m));
    let crossings = level_crossings(t, &fp.fy_n, EVENT_LEVEL_N);
    let toe_offs: Vec<usize> = crossings.iter().filter(|c| !c.rising).map(|c| c.index).collect();
    assert_eq!(toe_offs.len(), 2, "the bundled trial has two toe-offs (7.97 s, 9.16 s)");
    let (i0, i1) = (toe_offs[0], toe_offs[1]);
    let lead = i0 - 30;
    let r = lead..i1 + 16;
    let input = StrideInput {
        time_s: &t[r.clone()],
        heel_height_m: &heel.y_m[r.clone()],
        toe_height_m: &toe.y_m[r.clone()],
        heel_horizontal_velocity_m_per_s: &heel_vx[r.clone()],
        toe_horizontal_velocity_m_per_s: &toe_vx[r.clone()],
        measured_vertical_grf_n: &fp.fy_n[r.clone()],
        cost_window: (i0 - lead)..(i1 + 1 - lead),
    };
    let filter = DerivativeFilter::thesis();
    let stride = PreparedStride::new(&input, filter).unwrap();
    let low = input
        .cost_window
        .clone()
        .map(|i| input.heel_height_m[i].min(input.toe_height_m[i]))
        .fold(f64::INFINITY, f64::min);
    let ranges = ParameterRanges::table_viii().with_threshold(low - 0.01, low + 0.06);
    let problem = ContactFitProblem::new(stride.clone(), ModelVariant::Novel, ranges).unwrap();
    let pso = Pso::new(PsoSettings::thesis_contact()).unwrap();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for seed in 1..=3 {
        let r = pso
            .minimize(&problem, RunOptions { parallel: false, ..RunOptions::seeded(seed) })
            .unwrap();
        let p = problem.polish(&r.best_values, 5).unwrap();
        if best.as_ref().is_none_or(|b| p.cost_n < b.0) {
            best = Some((p.cost_n, p.values));
        }
    }
    let (cost, x) = best.unwrap();
    let body_weight = BUNDLED_CSU_BODY_MASS_KG * 9.806_65;
    eprintln!("bundled CSU TO-TO: cost {cost:.2} N = {:.1} % BW", 100.0 * cost / body_weight);
    assert!(cost < 0.15 * body_weight, "cost {cost} N");

    let model =
        NovelModel::new(problem.decode(&x).unwrap(), BeltFriction::thesis(-1.0).unwrap(), filter)
            .unwrap();
    let total: Vec<f64> =
        stride.simulate(&model).forces.iter().map(|f| f.total_vertical_n()).collect();
    let measured =
        level_crossings(stride.time_s(), stride.measured_vertical_grf_n(), EVENT_LEVEL_N);
    let modelled = level_crossings(stride.time_s(), &total, EVENT_LEVEL_N);
    for m in &measured {
        let nearest = modelled
            .iter()
            .filter(|c| c.rising == m.rising)
            .map(|c| (c.time_s - m.time_s) / 0.01)
            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap_or(f64::INFINITY);
        eprintln!(
            "{} at {:.3} s: model offset {nearest:+.2} samples",
            if m.rising { "heel strike" } else { "toe off" },
            m.time_s
        );
        assert!(nearest.abs() <= 8.0, "event at {} s: offset {nearest} samples", m.time_s);
    }
}

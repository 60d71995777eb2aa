//! The fast cost must equal an independent evaluation through the public
//! per-point model, and a stride synthesized from known parameters must
//! have zero cost at those parameters.

use super::*;
use approx::assert_abs_diff_eq;

/// A synthetic stride at 100 Hz: heel and toe heights dip below 0.05 m.
fn synthetic(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let heel: Vec<f64> =
        t.iter().map(|&t| 0.06 - 0.03 * (std::f64::consts::PI * t / 1.2).sin().powi(3)).collect();
    let toe: Vec<f64> = t
        .iter()
        .map(|&t| 0.055 - 0.02 * (std::f64::consts::PI * (t - 0.1) / 1.1).sin().max(0.0))
        .collect();
    let vx: Vec<f64> = t.iter().map(|&t| (6.0 * t).cos()).collect();
    (t, heel, toe, vx)
}

fn prepared(measured: &[f64], t: &[f64], heel: &[f64], toe: &[f64], vx: &[f64]) -> PreparedStride {
    let input = StrideInput {
        time_s: t,
        heel_height_m: heel,
        toe_height_m: toe,
        heel_horizontal_velocity_m_per_s: vx,
        toe_horizontal_velocity_m_per_s: vx,
        measured_vertical_grf_n: measured,
        cost_window: 10..t.len(),
    };
    PreparedStride::new(&input, DerivativeFilter::thesis()).unwrap()
}

#[test]
fn cost_matches_independent_evaluation_and_vanishes_at_truth() {
    let (t, heel, toe, vx) = synthetic(120);
    let truth = NovelParams {
        threshold_m: 0.05,
        k_heel_n_per_m: -30_000.0,
        k_toe_n_per_m: -50_000.0,
        b_heel: 300.0,
        b_toe: 3.0,
    };
    let model =
        NovelModel::new(truth, BeltFriction::thesis(-1.0).unwrap(), DerivativeFilter::thesis())
            .unwrap();
    // Independent forward pass: filter each point with the per-point API.
    let f = DerivativeFilter::thesis();
    let mut yh = (heel[0] - heel[1]) / 0.01;
    let mut yt = (toe[0] - toe[1]) / 0.01;
    let mut measured = Vec::new();
    for i in 0..t.len() {
        if i > 0 {
            yh = f.step_linear_signal(yh, -heel[i - 1], -heel[i], t[i] - t[i - 1]);
            yt = f.step_linear_signal(yt, -toe[i - 1], -toe[i], t[i] - t[i - 1]);
        }
        measured.push(
            model.vertical_force(ContactPoint::Heel, heel[i], yh)
                + model.vertical_force(ContactPoint::Toe, toe[i], yt),
        );
    }
    assert!(
        measured.iter().cloned().fold(0.0, f64::max) > 300.0,
        "synthetic stride must load the foot"
    );
    let stride = prepared(&measured, &t, &heel, &toe, &vx);
    assert_abs_diff_eq!(stride.cost(&truth), 0.0, epsilon = 1e-9);
    // A perturbed parameter set: fast cost equals the RMS over the window
    // computed from `simulate`.
    let other = NovelParams { threshold_m: 0.045, b_heel: 10.0, ..truth };
    let sim =
        stride.simulate(&NovelModel::new(other, BeltFriction::thesis(-1.0).unwrap(), f).unwrap());
    let w = stride.window();
    let rms =
        (w.clone().map(|i| (measured[i] - sim.forces[i].total_vertical_n()).powi(2)).sum::<f64>()
            / w.len() as f64)
            .sqrt();
    assert!(rms > 10.0);
    assert_abs_diff_eq!(stride.cost(&other), rms, epsilon = 1e-9 * rms);
}

#[test]
fn problem_decodes_bounds_and_rejects_wrong_length() {
    let (t, heel, toe, vx) = synthetic(50);
    let stride = prepared(&vec![0.0; 50], &t, &heel, &toe, &vx);
    let space = ParameterRanges::table_viii().with_threshold(0.0, 0.1);
    let initial = ContactFitProblem::new(stride.clone(), ModelVariant::Initial, space).unwrap();
    assert_eq!(initial.bounds().len(), 3);
    let p = initial.decode(&[0.05, -1e4, -2e4]).unwrap();
    assert_abs_diff_eq!(p.b_heel, 0.0);
    assert!(matches!(
        initial.cost_of(&[0.05, -1e4]),
        Err(ContactError::DecisionVectorLength { expected: 3, found: 2, .. })
    ));
    let novel = ContactFitProblem::new(stride, ModelVariant::Novel, space).unwrap();
    assert!(novel.cost_of(&[0.05, -1e4, -2e4, 3000.0, 0.0]).unwrap().is_infinite());
    assert!(novel.cost_of(&[0.05, -1e4, -2e4, 30.0, 0.0]).unwrap().is_finite());
}

/// The checkpoint tag follows the data: equal for equal problems,
/// different for another measured force, variant or box.
#[test]
fn problem_tag_covers_the_cost_data() {
    use evo_opt::Problem;
    let (t, heel, toe, vx) = synthetic(50);
    let measured = vec![100.0; 50];
    let stride = prepared(&measured, &t, &heel, &toe, &vx);
    let ranges = ParameterRanges::table_viii().with_threshold(0.0, 0.1);
    let novel = ContactFitProblem::new(stride.clone(), ModelVariant::Novel, ranges).unwrap();
    assert_eq!(novel.tag(), novel.clone().tag());
    assert!(novel.tag().starts_with("contact-fit novel "), "{}", novel.tag());
    let mut other = measured.clone();
    other[20] += 1e-9;
    let changed =
        ContactFitProblem::new(prepared(&other, &t, &heel, &toe, &vx), ModelVariant::Novel, ranges)
            .unwrap();
    assert_ne!(novel.tag(), changed.tag());
    let initial = ContactFitProblem::new(stride.clone(), ModelVariant::Initial, ranges).unwrap();
    assert_ne!(novel.tag(), initial.tag());
    let wider =
        ContactFitProblem::new(stride, ModelVariant::Novel, ranges.with_threshold(0.0, 0.2))
            .unwrap();
    assert_ne!(novel.tag(), wider.tag());
}

#[test]
fn input_validation_names_the_series() {
    let (t, heel, toe, vx) = synthetic(30);
    let measured = vec![0.0; 30];
    let ok = StrideInput {
        time_s: &t,
        heel_height_m: &heel,
        toe_height_m: &toe,
        heel_horizontal_velocity_m_per_s: &vx,
        toe_horizontal_velocity_m_per_s: &vx,
        measured_vertical_grf_n: &measured,
        cost_window: 0..30,
    };
    let f = DerivativeFilter::thesis();
    let short = &toe[..29];
    assert!(matches!(
        PreparedStride::new(&StrideInput { toe_height_m: short, ..ok.clone() }, f),
        Err(ContactError::LengthMismatch { series: "toe_height_m", expected: 30, found: 29 })
    ));
    let mut bad = heel.clone();
    bad[7] = f64::NAN;
    assert!(matches!(
        PreparedStride::new(&StrideInput { heel_height_m: &bad, ..ok.clone() }, f),
        Err(ContactError::NonFiniteSample { series: "heel_height_m", index: 7, .. })
    ));
    let mut tt = t.clone();
    tt[5] = tt[4];
    assert!(matches!(
        PreparedStride::new(&StrideInput { time_s: &tt, ..ok.clone() }, f),
        Err(ContactError::NonIncreasingTime { index: 5, .. })
    ));
    assert!(matches!(
        PreparedStride::new(&StrideInput { cost_window: 28..31, ..ok.clone() }, f),
        Err(ContactError::TooFewSamples { .. })
    ));
    let bad_space = ParameterRanges {
        b_toe: Bound { lower: -1.0, upper: 100.0 },
        ..ParameterRanges::table_viii()
    };
    let stride = PreparedStride::new(&ok, f).unwrap();
    assert!(matches!(
        ContactFitProblem::new(stride, ModelVariant::Novel, bad_space),
        Err(ContactError::InvalidBound { parameter: "b_toe", .. })
    ));
}

#[test]
fn level_crossings_are_interpolated() {
    let t = [0.0, 0.01, 0.02, 0.03, 0.04];
    let f = [0.0, 40.0, 80.0, 60.0, 0.0];
    let c = level_crossings(&t, &f, 50.0);
    assert_eq!(c.len(), 2);
    assert!(c[0].rising && !c[1].rising);
    assert_abs_diff_eq!(c[0].time_s, 0.0125, epsilon = 1e-12);
    assert_abs_diff_eq!(c[1].time_s, 0.03 + 0.01 / 6.0, epsilon = 1e-12);
}

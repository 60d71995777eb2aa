//! Tests of the MATLAB-equivalent not-a-knot spline and its §2.1 derivatives.
//!
//! - A cubic is reproduced exactly (the not-a-knot spline of a cubic is the
//!   cubic itself), with its derivatives: tolerance 1e-11 (round-off only).
//! - Derivative splines match central differences of the position spline.
//! - Values and derivatives match SciPy's `CubicSpline(bc_type="not-a-knot")`
//!   (an independent implementation; reference values generated once by
//!   `tests/data/scipy_not_a_knot_reference.py`) to 1e-12.
//! - Bad input is a typed error.

use gait_data::error::GaitDataError;
use gait_data::spline::{DERIVATIVE_MATRIX, PiecewisePolynomial, SplineDerivatives, spline};

fn cubic(t: f64) -> (f64, f64, f64) {
    // p(t) = 2 t^3 - 3 t^2 + 0.5 t - 1
    (2.0 * t.powi(3) - 3.0 * t * t + 0.5 * t - 1.0, 6.0 * t * t - 6.0 * t + 0.5, 12.0 * t - 6.0)
}

#[test]
fn reproduces_a_cubic_exactly_with_derivatives() {
    // Non-uniform sites; any not-a-knot spline through samples of a cubic is that cubic.
    let x = [-1.0, -0.6, -0.1, 0.35, 0.4, 1.2, 1.5, 2.3];
    let y: Vec<f64> = x.iter().map(|&t| cubic(t).0).collect();
    let s = SplineDerivatives::fit(&x, &y).unwrap();
    for k in 0..=200 {
        let t = -1.2 + 3.7 * f64::from(k) / 200.0; // includes extrapolation
        let (p, v, a) = cubic(t);
        assert!((s.position.evaluate(t) - p).abs() < 1e-11, "p at {t}");
        assert!((s.velocity.evaluate(t) - v).abs() < 1e-11, "v at {t}");
        assert!((s.acceleration.evaluate(t) - a).abs() < 1e-10, "a at {t}");
    }
}

#[test]
fn four_points_give_the_interpolating_cubic() {
    // With 4 points the not-a-knot spline is the unique cubic through them.
    let x = [0.0, 1.0, 3.0, 4.0];
    let y: Vec<f64> = x.iter().map(|&t| cubic(t).0).collect();
    let pp = spline(&x, &y).unwrap();
    for t in [-0.5, 0.5, 2.0, 3.5, 4.5] {
        assert!((pp.evaluate(t) - cubic(t).0).abs() < 1e-12);
    }
}

#[test]
fn interpolates_the_data_and_has_continuous_second_derivative() {
    let x: Vec<f64> = (0..30).map(|k| 0.01 * f64::from(k) + 0.002 * f64::from(k % 3)).collect();
    let y: Vec<f64> = x.iter().map(|t| (7.0 * t).sin() + 0.1 * (31.0 * t).cos()).collect();
    let s = SplineDerivatives::fit(&x, &y).unwrap();
    assert_eq!(s.position.pieces(), x.len() - 1);
    for (xi, yi) in x.iter().zip(&y) {
        assert!((s.position.evaluate(*xi) - yi).abs() < 1e-14);
    }
    // C2 at each interior break: left-piece limit equals right-piece value.
    for i in 1..x.len() - 1 {
        let left = &s.acceleration.coefficients()[i - 1];
        let h = x[i] - x[i - 1];
        let left_value = left[1] * h * h + left[2] * h + left[3];
        let right_value = s.acceleration.coefficients()[i][3];
        assert!((left_value - right_value).abs() < 1e-8 * right_value.abs().max(1.0), "C2 at {i}");
    }
    // Not-a-knot: the third derivative is continuous at the second and next-to-last sites.
    let jerk = s.acceleration.derivative();
    let c = jerk.coefficients();
    assert!((c[0][3] - c[1][3]).abs() < 1e-7 * c[0][3].abs().max(1.0));
    let m = c.len();
    assert!((c[m - 2][3] - c[m - 1][3]).abs() < 1e-7 * c[m - 1][3].abs().max(1.0));
}

#[test]
fn derivative_is_the_section_2_1_matrix_product() {
    let pp = PiecewisePolynomial::new(
        vec![0.0, 1.0, 2.0],
        vec![[1.0, 2.0, 3.0, 4.0], [-1.0, 0.5, 0.0, 2.0]],
    )
    .unwrap();
    let d = pp.derivative();
    // Small integers: the products are exact.
    let expected = [[0.0, 3.0, 4.0, 3.0], [0.0, -3.0, 1.0, 0.0]];
    for (row, want) in d.coefficients().iter().zip(&expected) {
        assert!(row.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-15), "{row:?}");
    }
    // The matrix itself, as printed in the thesis: 3, 2, 1 on the superdiagonal.
    for (k, row) in DERIVATIVE_MATRIX.iter().enumerate() {
        for (j, &entry) in row.iter().enumerate() {
            let printed = if j == k + 1 { (3 - k) as f64 } else { 0.0 };
            assert!((entry - printed).abs() < 1e-15, "D[{k}][{j}]");
        }
    }
    // Three products leave only the constant third derivative; four leave zero.
    let d4 = d.derivative().derivative().derivative();
    assert!(d4.coefficients().iter().all(|r| r.iter().all(|&c| c == 0.0)));
}

#[test]
fn derivatives_match_central_differences() {
    let x: Vec<f64> = (0..55).map(|k| f64::from(k) / 60.0).collect();
    let y: Vec<f64> = x.iter().map(|t| 0.6 * (6.0 * t).sin() * (2.0 * t).cos()).collect();
    let s = SplineDerivatives::fit(&x, &y).unwrap();
    let h = 1e-5;
    for k in 0..100 {
        // Times away from the breaks, so that t ± h stays inside one piece.
        let t = 0.004 + 0.88 * f64::from(k) / 100.0;
        let fd_v = (s.position.evaluate(t + h) - s.position.evaluate(t - h)) / (2.0 * h);
        let fd_a = (s.velocity.evaluate(t + h) - s.velocity.evaluate(t - h)) / (2.0 * h);
        // Truncation error h^2/6 |p'''| ~ 1e-9; round-off ~ 1e-16/h ~ 1e-11.
        assert!((fd_v - s.velocity.evaluate(t)).abs() < 1e-7, "velocity at {t}");
        assert!((fd_a - s.acceleration.evaluate(t)).abs() < 1e-5, "acceleration at {t}");
    }
}

#[test]
fn matches_scipy_not_a_knot_to_1e_12() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/scipy_not_a_knot_reference.json");
    let text = std::fs::read_to_string(path).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let floats = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    let mut worst = 0.0_f64;
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let x = floats(&case["x"]);
        let y = floats(&case["y"]);
        let t = floats(&case["t"]);
        let s = SplineDerivatives::fit(&x, &y).unwrap();
        let checks = [
            ("value", &s.position, 1e-12),
            ("first_derivative", &s.velocity, 1e-12),
            ("second_derivative", &s.acceleration, 1e-12),
        ];
        for (key, pp, tol) in checks {
            let expected = floats(&case[key]);
            let got = pp.evaluate_many(&t);
            for ((tk, e), g) in t.iter().zip(&expected).zip(&got) {
                // Absolute for values of order 1, relative for the larger derivatives.
                let err = (e - g).abs() / e.abs().max(1.0);
                worst = worst.max(err);
                assert!(
                    err < tol,
                    "{name} {key} at t = {tk}: scipy {e}, ours {g}, rel err {err:e}"
                );
            }
        }
    }
    eprintln!("largest difference from SciPy (absolute, relative above 1): {worst:.2e}");
}

#[test]
fn two_and_three_points_follow_matlab() {
    // n = 2: the straight line, one piece.
    let line = spline(&[1.0, 3.0], &[2.0, -1.0]).unwrap();
    assert_eq!(line.pieces(), 1);
    assert!((line.evaluate(2.0) - 0.5).abs() < 1e-15);
    assert!((line.evaluate(5.0) + 4.0).abs() < 1e-14);
    assert!((line.derivative().evaluate(0.0) + 1.5).abs() < 1e-15);
    // n = 3: the parabola through the points, one piece on [x0, x2] (MATLAB breaks x([1 3])).
    let x = [0.0, 0.4, 1.0];
    let y = [1.0, 3.0, 2.0];
    let parabola = spline(&x, &y).unwrap();
    assert_eq!(parabola.breaks().len(), 2);
    assert!(parabola.breaks()[0].abs() < 1e-15 && (parabola.breaks()[1] - 1.0).abs() < 1e-15);
    for (xi, yi) in x.iter().zip(&y) {
        assert!((parabola.evaluate(*xi) - yi).abs() < 1e-14);
    }
    let second = parabola.derivative().derivative();
    assert!((second.evaluate(0.1) - second.evaluate(0.9)).abs() < 1e-13, "constant curvature");
}

#[test]
fn evaluate_into_handles_any_order_and_extrapolates() {
    let x = [0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.8];
    let y = [0.0, 1.0, -1.0, 0.5, 2.0, 1.0, 0.0];
    let pp = spline(&x, &y).unwrap();
    let t = [0.8, -0.1, 0.3, 0.299_999, 0.0, 0.9, 0.55, 0.1, 0.1, 0.26];
    let many = pp.evaluate_many(&t);
    for (tk, v) in t.iter().zip(&many) {
        assert!((pp.evaluate(*tk) - v).abs() < 1e-15, "{tk}");
    }
    assert_eq!(pp.piece_index(-1.0), 0);
    assert_eq!(pp.piece_index(0.8), x.len() - 2);
    assert_eq!(pp.piece_index(0.25), 2);
    let (lo, hi) = pp.domain();
    assert!(lo.abs() < 1e-15 && (hi - 0.8).abs() < 1e-15);
}

#[test]
fn bad_input_is_a_typed_error() {
    assert!(matches!(
        spline(&[0.0], &[1.0]),
        Err(GaitDataError::TooFewSamples { found: 1, required: 2, .. })
    ));
    assert!(matches!(
        spline(&[0.0, 1.0, 0.5, 2.0], &[0.0; 4]),
        Err(GaitDataError::NonIncreasingKnots { index: 2, .. })
    ));
    assert!(matches!(
        spline(&[0.0, 1.0, 1.0, 2.0], &[0.0; 4]),
        Err(GaitDataError::NonIncreasingKnots { index: 2, .. })
    ));
    assert!(matches!(
        spline(&[0.0, 1.0, 2.0], &[0.0; 4]),
        Err(GaitDataError::LengthMismatch { .. })
    ));
    assert!(matches!(
        spline(&[0.0, 1.0, 2.0], &[0.0, f64::NAN, 1.0]),
        Err(GaitDataError::NonFiniteValue { index: 1, .. })
    ));
    assert!(matches!(
        spline(&[0.0, f64::INFINITY], &[0.0, 1.0]),
        Err(GaitDataError::NonFiniteValue { index: 1, .. })
    ));
    assert!(matches!(
        PiecewisePolynomial::new(vec![0.0, 1.0], vec![]),
        Err(GaitDataError::LengthMismatch { expected: 1, found: 0, .. })
    ));
    let message = spline(&[0.0, 1.0, 0.5], &[0.0; 3]).unwrap_err().to_string();
    assert!(message.contains("`x`[2] = 0.5"), "{message}");
}

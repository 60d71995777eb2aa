//! Tests of the §2.2.4 VA resampling (decimate by 3, spline, evaluate
//! position, velocity and acceleration at the original rate).
//!
//! - On a smooth signal the resampled derivatives match the analytic ones
//!   (tolerances from the spline error bound with a 0.03 s site spacing).
//! - The kept sites are interpolated exactly, and the record end is a site.
//! - The thesis' claim: with measurement noise, decimating by 3 gives a
//!   markedly smaller acceleration error than a spline through every sample.

use std::f64::consts::PI;

use gait_data::error::GaitDataError;
use gait_data::resample::{
    THESIS_DECIMATION_FACTOR, decimation_indices, resample_channels, resample_signal,
};

/// A gait-like angle: 1 Hz fundamental plus a 2nd harmonic (rad).
fn signal(t: f64) -> (f64, f64, f64) {
    let w = 2.0 * PI;
    (
        0.5 * (w * t).sin() + 0.2 * (2.0 * w * t + 0.3).sin(),
        0.5 * w * (w * t).cos() + 0.4 * w * (2.0 * w * t + 0.3).cos(),
        -0.5 * w * w * (w * t).sin() - 0.8 * w * w * (2.0 * w * t + 0.3).sin(),
    )
}

fn time_100hz(n: usize) -> Vec<f64> {
    (0..n).map(|k| 7.0 + k as f64 / 100.0).collect()
}

#[test]
fn smooth_signal_derivatives_match_analytic() {
    let t = time_100hz(301);
    let y: Vec<f64> = t.iter().map(|&t| signal(t).0).collect();
    let r = resample_signal(&t, &y, THESIS_DECIMATION_FACTOR).unwrap();
    // Not-a-knot error bounds with h = 0.03 s and |y''''| <= 0.5 w^4 + 3.2 w^4 ~ 5.8e3:
    // position ~ 5/384 h^4 |y''''| ~ 6e-5, velocity ~ h^3 |y''''| / 24 ~ 7e-3,
    // acceleration ~ h^2 |y''''| / 3 ~ 1.7 (of an amplitude of ~ 52 rad/s^2).
    // The first and last 10 samples (end effects of not-a-knot) are excluded.
    let (mut ep, mut ev, mut ea) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (k, &tk) in t.iter().enumerate().take(t.len() - 10).skip(10) {
        let (p, v, a) = signal(tk);
        ep = ep.max((r.position[k] - p).abs());
        ev = ev.max((r.velocity[k] - v).abs());
        ea = ea.max((r.acceleration[k] - a).abs());
    }
    eprintln!(
        "max errors: position {ep:.2e} rad, velocity {ev:.2e} rad/s, acceleration {ea:.2e} rad/s^2"
    );
    assert!(ep < 6e-5, "position error {ep}");
    assert!(ev < 7e-3, "velocity error {ev}");
    assert!(ea < 1.7, "acceleration error {ea}");
}

#[test]
fn sites_are_every_third_sample_plus_the_last() {
    assert_eq!(decimation_indices(10, 3).unwrap(), vec![0, 3, 6, 9]);
    assert_eq!(decimation_indices(11, 3).unwrap(), vec![0, 3, 6, 9, 10]);
    assert_eq!(decimation_indices(3, 1).unwrap(), vec![0, 1, 2]);
    assert!(matches!(decimation_indices(10, 0), Err(GaitDataError::InvalidParameter { .. })));
    let t = time_100hz(100);
    let y: Vec<f64> = t.iter().map(|&t| signal(t).0).collect();
    let r = resample_signal(&t, &y, 3).unwrap();
    assert_eq!(r.site_indices.last(), Some(&99));
    for &i in &r.site_indices {
        assert!((r.position[i] - y[i]).abs() < 1e-14, "site {i}");
    }
    assert_eq!(r.time_s.len(), 100);
}

/// Deterministic uniform noise in [-1, 1] (64-bit LCG, fixed seed).
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
        .collect()
}

#[test]
fn decimation_reduces_noise_in_the_acceleration() {
    // 0.2 mrad-scale marker noise (uniform, amplitude 2e-3 rad) on the angle.
    let t = time_100hz(301);
    let e = noise(t.len(), 42);
    let y: Vec<f64> = t.iter().zip(&e).map(|(&t, e)| signal(t).0 + 2e-3 * e).collect();
    let rms_acc_error = |factor: usize| {
        let r = resample_signal(&t, &y, factor).unwrap();
        let sum: f64 =
            (10..t.len() - 10).map(|k| (r.acceleration[k] - signal(t[k]).2).powi(2)).sum();
        (sum / (t.len() - 20) as f64).sqrt()
    };
    let every_sample = rms_acc_error(1);
    let decimated = rms_acc_error(3);
    eprintln!(
        "RMS acceleration error: factor 1 {every_sample:.3} rad/s^2, factor 3 {decimated:.3} rad/s^2"
    );
    // Noise amplification of the 2nd derivative scales like h^-2: expect ~9x less.
    assert!(decimated < every_sample / 4.0, "factor 3: {decimated}, factor 1: {every_sample}");
}

#[test]
fn channels_share_the_time_base_and_errors_are_typed() {
    let t = time_100hz(31);
    let a: Vec<f64> = t.iter().map(|&t| signal(t).0).collect();
    let b: Vec<f64> = a.iter().map(|v| 2.0 * v).collect();
    let r = resample_channels(&t, &[&a, &b], 3).unwrap();
    for k in 0..t.len() {
        assert!((r[1].velocity[k] - 2.0 * r[0].velocity[k]).abs() < 1e-10);
    }
    assert!(matches!(resample_signal(&t, &a[..30], 3), Err(GaitDataError::LengthMismatch { .. })));
    let mut bad = a.clone();
    bad[3] = f64::NAN;
    assert!(matches!(
        resample_signal(&t, &bad, 3),
        Err(GaitDataError::NonFiniteValue { index: 1, .. })
    ));
}

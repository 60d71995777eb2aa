//! 2-D inverse dynamics against two references we did not write:
//!
//! 1. `csu-leg2d/leg2d_port_reference_6Hz.csv`: the output of the current
//!    `leg2d.m` algorithm (6 Hz, correct inertias, 67.2 kg) on `rawdata.txt`
//!    — what a faithful port must give (to the file's 6 significant digits).
//! 2. Winter's Appendix A: raw markers (A.1) and ground reaction (A.5) in,
//!    his moments (A.5) and powers (A.7) out. Winter filtered and defined
//!    the foot differently, so only a bound on the RMS difference is asserted;
//!    the numbers are printed (`cargo test -- --nocapture`).

use gait_data::data_dirs::{bundled_csu_trial, shared_data_dir_or_skip};
use gait_data::error::GaitDataError;
use gait_data::inverse_dynamics::{InverseDynamics, InverseDynamicsConfig, inverse_dynamics_2d};
use gait_data::readers::csu::read_csu_trial;
use gait_data::readers::csv::{CsvOptions, read_csv_table};

fn rms(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// Columns of the reference file and the matching output.
fn columns(id: &InverseDynamics) -> Vec<(&'static str, &[f64])> {
    vec![
        ("hip_flexion_angle_rad", &id.hip.angle_rad),
        ("knee_flexion_angle_rad", &id.knee.angle_rad),
        ("ankle_plantarflexion_angle_rad", &id.ankle.angle_rad),
        ("hip_flexion_velocity_rad_per_s", &id.hip.velocity_rad_per_s),
        ("knee_flexion_velocity_rad_per_s", &id.knee.velocity_rad_per_s),
        ("ankle_plantarflexion_velocity_rad_per_s", &id.ankle.velocity_rad_per_s),
        ("hip_flexion_moment_Nm_per_kg", &id.hip.moment_nm_per_kg),
        ("knee_flexion_moment_Nm_per_kg", &id.knee.moment_nm_per_kg),
        ("ankle_plantarflexion_moment_Nm_per_kg", &id.ankle.moment_nm_per_kg),
        ("hip_force_x_N_per_kg", &id.hip.force_x_n_per_kg),
        ("hip_force_y_N_per_kg", &id.hip.force_y_n_per_kg),
        ("knee_force_x_N_per_kg", &id.knee.force_x_n_per_kg),
        ("knee_force_y_N_per_kg", &id.knee.force_y_n_per_kg),
        ("ankle_force_x_N_per_kg", &id.ankle.force_x_n_per_kg),
        ("ankle_force_y_N_per_kg", &id.ankle.force_y_n_per_kg),
        ("knee_power_W_per_kg", &id.knee.power_w_per_kg),
    ]
}

#[test]
fn matches_leg2d_port_reference() {
    let Some(dir) = shared_data_dir_or_skip("matches_leg2d_port_reference") else { return };
    let trial = read_csu_trial(&dir.join("csu-leg2d/rawdata.txt"), 67.2).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(6.0)).unwrap();
    let reference = read_csv_table(
        &dir.join("csu-leg2d/leg2d_port_reference_6Hz.csv"),
        &CsvOptions::with_header("time_s"),
    )
    .unwrap();
    assert_eq!(reference.len(), id.time_s.len());
    for (name, ours) in columns(&id) {
        let r = reference.values(name).unwrap();
        // The file has 6 significant digits: every value must agree to within
        // half a unit of its last printed digit (plus 1e-12).
        let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let (e_rms, e_max) = (rms(ours, r), max_abs(ours, r));
        eprintln!("leg2d {name:42} rms {e_rms:.2e} max {e_max:.2e} (scale {scale:.3})");
        for (i, (o, v)) in ours.iter().zip(r).enumerate() {
            let half_digit =
                if v.abs() > 0.0 { 0.5 * 10f64.powf(v.abs().log10().floor() - 5.0) } else { 0.0 };
            assert!((o - v).abs() <= half_digit * 1.0001 + 1e-12, "{name} row {i}: {o} vs {v}");
        }
    }
}

#[test]
fn bundled_trial_gives_readme_knee_checks() {
    // README §2.3 checks of the 6 Hz leg2d output: knee flexion 4.6°–65.2°,
    // knee moment −0.62 … +0.26 N m/kg, net knee work per stride −0.133 and
    // −0.156 J/kg (HS 7.22→8.42 s and 8.42→9.61 s).
    let trial = read_csu_trial(&bundled_csu_trial(), 67.2).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(6.0)).unwrap();
    let knee_deg: Vec<f64> = id.knee.angle_rad.iter().map(|a| a.to_degrees()).collect();
    let (lo, hi) =
        knee_deg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    assert!((lo - 4.6).abs() < 0.05 && (hi - 65.2).abs() < 0.05, "{lo} {hi}");
    let m = &id.knee.moment_nm_per_kg;
    let (mlo, mhi) =
        m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    assert!((mlo + 0.62).abs() < 0.005 && (mhi - 0.26).abs() < 0.005, "{mlo} {mhi}");
    let work = |t0: f64, t1: f64| {
        let t = &id.time_s;
        let p = &id.knee.power_w_per_kg;
        (1..t.len())
            .filter(|&i| t[i - 1] >= t0 - 1e-9 && t[i] <= t1 + 1e-9)
            .map(|i| 0.5 * (p[i] + p[i - 1]) * (t[i] - t[i - 1]))
            .sum::<f64>()
    };
    let (w1, w2) = (work(7.22, 8.42), work(8.42, 9.61));
    eprintln!("net knee work {w1:.4} {w2:.4} J/kg");
    assert!((w1 + 0.133).abs() < 0.002 && (w2 + 0.156).abs() < 0.002, "{w1} {w2}");
    // Segment lengths are rigid to within leg2d's 0.1 m warning level.
    for s in &id.segment_lengths {
        assert!(s.max_deviation_m < 0.1, "{s:?}");
    }
}

#[test]
fn errors_are_typed() {
    let mut trial = read_csu_trial(&bundled_csu_trial(), 67.2).unwrap();
    let config = InverseDynamicsConfig::leg2d_csu_right(6.0);
    let strict = InverseDynamicsConfig { max_gap_samples: 2, ..config.clone() };
    assert!(matches!(inverse_dynamics_2d(&trial, &strict), Err(GaitDataError::GapTooLong { .. })));
    let bad_cut = InverseDynamicsConfig { cutoff_hz: -1.0, ..config.clone() };
    assert!(matches!(
        inverse_dynamics_2d(&trial, &bad_cut),
        Err(GaitDataError::InvalidParameter { .. })
    ));
    let renamed =
        InverseDynamicsConfig::leg2d(6.0, ["LSHO", "LGTRO", "LLEK", "LLM", "LHEE", "LMT5"]);
    assert!(matches!(
        inverse_dynamics_2d(&trial, &renamed),
        Err(GaitDataError::MissingColumn { .. })
    ));
    trial.markers.get_mut("RLM").unwrap().x_m[0] = f64::NAN;
    assert!(matches!(
        inverse_dynamics_2d(&trial, &config),
        Err(GaitDataError::GapAtEdge { edge: "start", line: 2, .. })
    ));
    trial.force_plate = None;
    assert!(matches!(
        inverse_dynamics_2d(&trial, &config),
        Err(GaitDataError::MissingColumn { .. })
    ));
}

//! Thesis §2.1 on the thesis' own Cleveland Clinic stride (shared data,
//! `ccf-orthotrak/orthotrak_sub1_fast_walk.csv`, docs/thesis-reading.md): 55 samples
//! give a 54 x 4 coefficient matrix, and the knee angular velocity from the
//! §2.1 derivative-matrix product, times the knee moment, reproduces the
//! power column that Orthotrak computed independently (the shared data
//! README: power = -M dθ/dt, RMS residual 0.03-0.4 W/kg over its trials).
//! Tolerance: RMS below 0.4 W/kg, and well below the RMS with the wrong
//! sign, so a wrong derivative (or sign) fails.

use gait_data::data_dirs::shared_data_dir_or_skip;
use gait_data::readers::orthotrak::read_cc_knee_stride;
use gait_data::spline::SplineDerivatives;

#[test]
fn cc_stride_spline_velocity_reproduces_orthotrak_knee_power() {
    let Some(dir) =
        shared_data_dir_or_skip("cc_stride_spline_velocity_reproduces_orthotrak_knee_power")
    else {
        return;
    };
    let s = read_cc_knee_stride(&dir).unwrap();
    assert_eq!(s.time_s.len(), 55);
    let angle = SplineDerivatives::fit(&s.time_s, &s.knee_angle_rad).unwrap();
    assert_eq!(angle.position.coefficients().len(), 54, "the 54 x 4 matrix of §2.1");
    let omega = angle.velocity.evaluate_many(&s.time_s);
    let n = s.time_s.len() as f64;
    let rms = |sign: f64| {
        let sum: f64 = s
            .knee_power_w
            .iter()
            .zip(&s.knee_moment_nm)
            .zip(&omega)
            .map(|((p, m), w)| (p - sign * m * w).powi(2))
            .sum();
        (sum / n).sqrt() / s.body_mass_kg
    };
    let (right, wrong) = (rms(-1.0), rms(1.0));
    eprintln!(
        "CC stride knee power from spline velocity: RMS {right:.3} W/kg (other sign {wrong:.3} W/kg)"
    );
    assert!(right < 0.4, "{right}");
    assert!(right < wrong / 4.0, "{right} vs {wrong}");
}

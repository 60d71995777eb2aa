//! Shared helpers of the integration tests: the thesis' Cleveland Clinic
//! stride (docs/thesis-reading.md: `ccf-orthotrak/orthotrak_sub1_fast_walk.csv`, knee
//! flexion angle in rad as phi_k, knee moment column x 78.0 kg as M_k),
//! splined as in thesis §2.1.

#![allow(dead_code, reason = "each test binary uses a subset")]

use actuator::reference::{KneeSample, StrideReference};
use gait_data::spline::SplineDerivatives;
use std::path::Path;

/// The CC stride as a reference with `substeps` RK4 steps per 1/60 s.
pub(crate) fn cc_reference(dir: &Path, substeps: usize) -> StrideReference {
    let cc = gait_data::readers::orthotrak::read_cc_knee_stride(dir).unwrap();
    assert!((cc.body_mass_kg - 78.0).abs() < 1e-12, "subject 1 mass");
    let (t, a, m) = (cc.time_s, cc.knee_angle_rad, cc.knee_moment_nm);
    let angle = SplineDerivatives::fit(&t, &a).unwrap();
    let moment = gait_data::spline::spline(&t, &m).unwrap();
    let (t0, t1) = (t[0], *t.last().unwrap());
    StrideReference::from_fn(t0, t1, t.len() - 1, substeps, |s| KneeSample {
        knee_angle_rad: angle.position.evaluate(s),
        knee_velocity_rad_per_s: angle.velocity.evaluate(s),
        knee_acceleration_rad_per_s2: angle.acceleration.evaluate(s),
        knee_moment_nm: moment.evaluate(s),
    })
    .unwrap()
}

/// A smooth synthetic stride (no data needed): phi = 0.6 + 0.45 sin(2 pi t)
/// rad, M = 35 sin(2 pi t + 0.6) - 8 N m, over one second, `substeps` RK4
/// steps per 1/50 s.
pub(crate) fn synthetic_reference(substeps: usize) -> StrideReference {
    let w = 2.0 * std::f64::consts::PI;
    StrideReference::from_fn(0.0, 1.0, 50, substeps, |t| KneeSample {
        knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
        knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
        knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
        knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
    })
    .unwrap()
}

/// A small deterministic generator for test inputs (xorshift64*).
pub(crate) struct TestRng(pub(crate) u64);

impl TestRng {
    /// Uniform in [lo, hi).
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (x as f64 / (1u64 << 53) as f64)
    }
}

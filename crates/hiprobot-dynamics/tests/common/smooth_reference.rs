//! The smooth periodic stride used by the tracking test, the dynamics bench
//! and the `stride_throughput` example: one definition, included by `#[path]`
//! where a `tests/` module cannot be reached.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::Vector4;

/// Period of the reference stride (s).
pub(crate) const PERIOD_S: f64 = 1.1;

/// Reference position, velocity, acceleration at time `t`: per joint
/// `c + a cos(n w t + phi)` with (offset, amplitude, frequency multiple,
/// phase) chosen to look like a stride (hip height, hip, knee, ankle).
pub(crate) fn reference(t: f64) -> (Vector4<f64>, Vector4<f64>, Vector4<f64>) {
    let w = 2.0 * PI / PERIOD_S;
    let spec = [
        (0.90, 0.02, 2.0, 0.0),
        (-FRAC_PI_2, 0.35, 1.0, -FRAC_PI_2),
        (-0.55, 0.55, 1.0, 0.3),
        (FRAC_PI_2, 0.15, 1.0, -0.4),
    ];
    let mut q = Vector4::zeros();
    let mut qd = Vector4::zeros();
    let mut qdd = Vector4::zeros();
    for (k, &(c, a, n, phi)) in spec.iter().enumerate() {
        let arg = n * w * t + phi;
        q[k] = c + a * arg.cos();
        qd[k] = -a * n * w * arg.sin();
        qdd[k] = -a * (n * w).powi(2) * arg.cos();
    }
    (q, qd, qdd)
}

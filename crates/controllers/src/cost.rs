//! The controller cost of Thesis eq. (5.21) and the divergence rules of §5.5.
//!
//! ```text
//! cost = q3_cost + q4_cost + E3_cost / 100 + GRF_cost / 200
//! q3_cost, q4_cost = RMS(q_sim - q_ref) over the stride's samples (rad)
//! E3_cost = | ΔE3_sim - E3_ref |  (J)
//! GRF_cost = RMS(GRF_vert,sim - GRF_vert,ref)  (N)
//! ```
//!
//! `ΔE3` is the energy **absorbed** at the knee over the stride, positive when
//! absorbing: `ΔE3_sim = -∫ u3 q3' dt` (the knee actuator's negative work),
//! and its reference `E3_ref = -∫ P_knee,ref dt` from the reference inverse
//! dynamics (docs/thesis-reading.md). The thesis' `E3_cost` is printed as
//! `|(E3(t2) - E3(t1)) - ∫ P3,ref dt|`, i.e. with the reference written as
//! the same (absorbed) quantity; both sides here use one sign.
//!
//! Divergence gives `+inf` (the thesis' penalty): a failed simulation, a
//! non-finite sample, or `|q4[k] - q4[k-1]| > 10°` between consecutive
//! samples.

use crate::error::ControlError;

/// The divergence threshold on consecutive ankle samples (rad): 10°.
pub const MAX_ANKLE_JUMP_RAD: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// Weights of (5.21): `1/100` on the energy term, `1/200` on the GRF term.
pub const ENERGY_WEIGHT_PER_J: f64 = 1.0 / 100.0;
/// See [`ENERGY_WEIGHT_PER_J`].
pub const GRF_WEIGHT_PER_N: f64 = 1.0 / 200.0;

/// The terms of (5.21) for one simulated stride.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrideCost {
    /// RMS knee tracking error (rad).
    pub q3_rms_rad: f64,
    /// RMS ankle tracking error (rad).
    pub q4_rms_rad: f64,
    /// `|ΔE3_sim - E3_ref|` (J).
    pub e3_cost_j: f64,
    /// RMS vertical GRF error (N).
    pub grf_rms_n: f64,
    /// Energy absorbed at the knee in simulation, `ΔE3` (J).
    pub delta_e3_j: f64,
    /// The weighted sum (5.21); `+inf` if diverged.
    pub cost: f64,
    /// Whether the stride was declared divergent.
    pub diverged: bool,
}

impl StrideCost {
    /// The cost of a divergent stride: every term `+inf`.
    pub fn diverged() -> Self {
        Self {
            q3_rms_rad: f64::INFINITY,
            q4_rms_rad: f64::INFINITY,
            e3_cost_j: f64::INFINITY,
            grf_rms_n: f64::INFINITY,
            delta_e3_j: f64::NAN,
            cost: f64::INFINITY,
            diverged: true,
        }
    }
}

/// Root mean square of `a - b`.
///
/// # Errors
/// [`ControlError::DimensionMismatch`] for different or zero lengths.
pub fn rms_error(a: &[f64], b: &[f64]) -> Result<f64, ControlError> {
    crate::error::check_len("rms series", a.len(), b.len())?;
    if a.is_empty() {
        return Err(ControlError::DimensionMismatch { what: "rms series", expected: 1, found: 0 });
    }
    Ok((a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt())
}

/// Whether consecutive ankle samples jump by more than `max_jump_rad`, or a
/// sample is not finite.
pub fn ankle_diverged(q4: &[f64], max_jump_rad: f64) -> bool {
    q4.iter().any(|v| !v.is_finite()) || q4.windows(2).any(|w| (w[1] - w[0]).abs() > max_jump_rad)
}

/// Samples of one simulated stride at the reference's sample times.
#[derive(Debug, Clone, Copy)]
pub struct StrideSamples<'a> {
    /// Simulated knee angle (rad).
    pub q3_rad: &'a [f64],
    /// Simulated ankle angle (rad).
    pub q4_rad: &'a [f64],
    /// Simulated total vertical GRF (N).
    pub grf_vertical_n: &'a [f64],
    /// Simulated energy absorbed at the knee over the stride (J).
    pub delta_e3_j: f64,
}

/// The reference the cost compares with, at the same sample times.
#[derive(Debug, Clone, Copy)]
pub struct StrideTargets<'a> {
    /// Reference knee angle (rad).
    pub q3_rad: &'a [f64],
    /// Reference ankle angle (rad).
    pub q4_rad: &'a [f64],
    /// Measured vertical GRF (N).
    pub grf_vertical_n: &'a [f64],
    /// Reference energy absorbed at the knee, `-∫ P_knee dt` (J).
    pub reference_energy_j: f64,
}

/// Thesis eq. (5.21) with the divergence rule on q4.
///
/// # Errors
/// [`ControlError::DimensionMismatch`] when series lengths differ.
pub fn stride_cost(
    sim: &StrideSamples<'_>,
    target: &StrideTargets<'_>,
) -> Result<StrideCost, ControlError> {
    crate::error::check_len("q3", target.q3_rad.len(), sim.q3_rad.len())?;
    crate::error::check_len("q4", target.q4_rad.len(), sim.q4_rad.len())?;
    crate::error::check_len("grf", target.grf_vertical_n.len(), sim.grf_vertical_n.len())?;
    if ankle_diverged(sim.q4_rad, MAX_ANKLE_JUMP_RAD)
        || sim.q3_rad.iter().chain(sim.grf_vertical_n).any(|v| !v.is_finite())
        || !sim.delta_e3_j.is_finite()
    {
        return Ok(StrideCost::diverged());
    }
    let q3 = rms_error(sim.q3_rad, target.q3_rad)?;
    let q4 = rms_error(sim.q4_rad, target.q4_rad)?;
    let grf = rms_error(sim.grf_vertical_n, target.grf_vertical_n)?;
    let e3 = (sim.delta_e3_j - target.reference_energy_j).abs();
    let cost = q3 + q4 + ENERGY_WEIGHT_PER_J * e3 + GRF_WEIGHT_PER_N * grf;
    Ok(StrideCost {
        q3_rms_rad: q3,
        q4_rms_rad: q4,
        e3_cost_j: e3,
        grf_rms_n: grf,
        delta_e3_j: sim.delta_e3_j,
        cost,
        diverged: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_matches_table_xvi_arithmetic() {
        // Table XVI trial 1: 0.006352 + 0.009355 + 0.0011/100 + 51.01/200
        // = 0.270769 (printed 0.2708). Build series with exactly those RMS
        // values (constant offsets) and check the weighted sum.
        let n = 10;
        let zeros = vec![0.0; n];
        let q3 = vec![0.006352; n];
        let q4: Vec<f64> = (0..n).map(|k| if k % 2 == 0 { 0.009355 } else { -0.009355 }).collect();
        let grf = vec![51.01; n];
        let sim =
            StrideSamples { q3_rad: &q3, q4_rad: &q4, grf_vertical_n: &grf, delta_e3_j: 9.5639 };
        let target = StrideTargets {
            q3_rad: &zeros,
            q4_rad: &zeros,
            grf_vertical_n: &zeros,
            reference_energy_j: 9.565,
        };
        let c = stride_cost(&sim, &target).unwrap();
        approx::assert_abs_diff_eq!(c.q3_rms_rad, 0.006352, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(c.q4_rms_rad, 0.009355, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(c.e3_cost_j, 0.0011, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(c.cost, 0.2708, epsilon = 5e-5);
    }

    #[test]
    fn ankle_jump_over_ten_degrees_diverges() {
        let ok = [0.0, 0.17, 0.34];
        let jump = [0.0, 0.1, 0.1 + 10.5f64.to_radians()];
        assert!(!ankle_diverged(&ok, MAX_ANKLE_JUMP_RAD));
        assert!(ankle_diverged(&jump, MAX_ANKLE_JUMP_RAD));
        assert!(ankle_diverged(&[0.0, f64::NAN], MAX_ANKLE_JUMP_RAD));
        let z = [0.0; 3];
        let sim = StrideSamples { q3_rad: &z, q4_rad: &jump, grf_vertical_n: &z, delta_e3_j: 0.0 };
        let target =
            StrideTargets { q3_rad: &z, q4_rad: &z, grf_vertical_n: &z, reference_energy_j: 0.0 };
        let c = stride_cost(&sim, &target).unwrap();
        assert!(c.diverged && c.cost.is_infinite());
    }

    #[test]
    fn mismatched_lengths_are_errors() {
        let a = [0.0; 3];
        let b = [0.0; 2];
        let sim = StrideSamples { q3_rad: &a, q4_rad: &a, grf_vertical_n: &a, delta_e3_j: 0.0 };
        let target =
            StrideTargets { q3_rad: &b, q4_rad: &a, grf_vertical_n: &a, reference_energy_j: 0.0 };
        assert!(matches!(
            stride_cost(&sim, &target),
            Err(ControlError::DimensionMismatch { what: "q3", .. })
        ));
    }
}

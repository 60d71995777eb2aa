//! The crate's single error type, [`ActuatorError`], and the typed reasons a
//! design is infeasible ([`Infeasibility`]).

use thiserror::Error;

/// Why a design cannot track the reference stride (thesis §3.3.1, "several
/// constraints were placed on the acceptable solutions"). The BBO cost maps
/// every one of these to `+inf`.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum Infeasibility {
    /// The ballscrew length `b` of thesis eq. (3.4) is not real: the radicand
    /// `a^2 + d^2 - 2 a d cos(theta2) - c^2 sin^2(gamma)` is negative.
    #[error("screw length b not real at theta2 = {theta2_rad} rad (radicand {radicand} m^2)")]
    ScrewLengthNotReal {
        /// Crank angle theta2 (rad).
        theta2_rad: f64,
        /// The negative radicand (m^2).
        radicand: f64,
    },
    /// The modulus `G` of thesis eq. (3.6) is not real or not finite: the
    /// arccos argument of (3.3) is not strictly inside (-1, 1), or `b = 0`.
    #[error(
        "crank-slider modulus G not real/finite at theta2 = {theta2_rad} rad (arccos argument {acos_argument})"
    )]
    ModulusNotReal {
        /// Crank angle theta2 (rad); NaN when the check started from a screw
        /// length (the inverse (3.3)), where theta2 is the unknown.
        theta2_rad: f64,
        /// The arccos argument of (3.3), `-cos(theta2)`.
        acos_argument: f64,
    },
    /// The inverted capacitor charge squared (Appendix C, (C.8)) became
    /// non-positive: `q_C` and hence `u` are not real.
    #[error("inverted capacitor charge not real at t = {time_s} s (q_C^2 = {charge_squared} C^2)")]
    ChargeNotReal {
        /// Time in the stride (s).
        time_s: f64,
        /// The non-positive q_C^2 (C^2).
        charge_squared: f64,
    },
    /// The open-loop simulation drifted from the reference by more than
    /// [`crate::simulate::TRACKING_GUARD_RAD`]: a numerical guard of this
    /// implementation (not in the thesis), see `docs/chapter3.md`.
    #[error("tracking lost at t = {time_s} s (knee angle error {error_rad} rad)")]
    TrackingLost {
        /// Time in the stride (s).
        time_s: f64,
        /// |phi_ref - phi_sim| (rad).
        error_rad: f64,
    },
    /// The inverted converter ratio violates `|u| <= 1` (§3.3.1).
    #[error("converter ratio |u| = {u_abs} > 1 at t = {time_s} s")]
    ConverterRatioOutOfRange {
        /// Time in the stride (s).
        time_s: f64,
        /// |u| found there.
        u_abs: f64,
    },
}

/// Every error `actuator` returns.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ActuatorError {
    /// A model or design parameter is out of its valid range.
    #[error("invalid parameter `{parameter}` = {value}: {reason}")]
    InvalidParameter {
        /// Name of the parameter as spelled in the struct field.
        parameter: &'static str,
        /// The rejected value.
        value: f64,
        /// What the valid range is.
        reason: &'static str,
    },
    /// The reference stride is unusable (too short, non-finite samples, ...).
    #[error("invalid reference stride: {reason}")]
    InvalidReference {
        /// Why it is rejected (names the sample index where relevant).
        reason: String,
    },
    /// The design cannot realise the reference stride.
    #[error("infeasible design: {0}")]
    Infeasible(#[from] Infeasibility),
    /// The integrator failed (non-finite state, bad step, ...); the
    /// integrator's error is the source.
    #[error("integration failed: {0}")]
    Integration(#[from] ode::OdeError),
    /// A bond-graph construction or evaluation failed; the bond-graph error
    /// is the source.
    #[error("bond graph: {0}")]
    BondGraph(#[from] bondgraph::BondGraphError),
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// The wrapped errors stay reachable through `source()`, typed.
    #[test]
    fn integration_and_bond_graph_errors_keep_their_source() {
        let e = ActuatorError::from(ode::OdeError::NonFiniteState { t: 0.25, index: 2 });
        let source = e.source().expect("source kept");
        assert!(matches!(
            source.downcast_ref::<ode::OdeError>(),
            Some(ode::OdeError::NonFiniteState { index: 2, .. })
        ));
        assert!(source.to_string().contains("0.25"), "{source}");

        let e =
            ActuatorError::from(bondgraph::BondGraphError::UnknownElement { index: 7, count: 3 });
        let source = e.source().expect("source kept");
        assert!(matches!(
            source.downcast_ref::<bondgraph::BondGraphError>(),
            Some(bondgraph::BondGraphError::UnknownElement { index: 7, count: 3 })
        ));
        assert!(e.to_string().starts_with("bond graph: "), "{e}");
    }
}

//! Open-loop simulation of one stride (thesis §3.3): the plant of
//! [`crate::model`] driven by the inverted `u(t)`, integrated with the
//! fixed-step RK4 of the `ode` crate on the reference's grid.
//!
//! # How `u(t)` is produced
//! `u(t) = w(t) / sqrt(Q(t))` with `w` from (C.9) and `Q = q_C^2` from the
//! quadrature (C.8). `Q` is carried as a fourth state and integrated by the
//! same RK4 stages as the plant, so `u` is available exactly at every stage
//! time (RK4 on a pure quadrature is Simpson's rule). `Q` depends on time
//! only, never on the plant state: the control stays open-loop.
//!
//! # Step size
//! The reference's step is `1/60 s / substeps` so that the spline knots lie
//! on step boundaries (the spline's second derivative has kinks there, which
//! would cost RK4 its order inside a step). The stiffest plant mode is the
//! motor's electrical damping, time constant `J R / alpha^2 ~ 3.7 ms` for
//! Table I; RK4 is stable below `2.8 tau ~ 10 ms`. On the CC stride at
//! Table IV, `substeps = 16` (h = 1.04 ms) gives 0.3930311 C, h/4 gives
//! 0.3930309 C and 2h (the BBO's step) 0.3930337 C: fourth order.
//!
//! # Switch instants (complex and generalized friction)
//! The Coulomb torque jumps where `theta_m'` changes sign, and `eta` where
//! the power through the screw `e6 l theta_m'` does. A jump inside an RK4
//! step costs the method its order (first order: the generalized gain at
//! Table V trial 1 moved by 1.8e-4 C from 2h to h). With exact tracking the
//! plant follows the reference, so the switch instants are known in advance:
//! they are the roots of the two factors of
//! [`Actuator::switching_factors`] along the reference. Each step is
//! checked for a sign change of either factor between `t_n`, `t_n + h/2` and
//! `t_n + h`; a bracketed root is refined by the Illinois variant of regula
//! falsi on the reference's exact piecewise-cubic interpolant
//! ([`StrideReference::at`]) to `1e-10 h`, and the step is split there. On
//! each sub-step the branch of the reference at its midpoint is imposed on
//! every RK4 stage (plant and inversion), so every stage sees one smooth
//! right-hand side and the order is four again. Two roots of one factor less
//! than `h/2` apart are not bracketed (the sign test sees no change); the
//! step then is first order locally, as any step across a jump. The plant's own branch
//! choice ([`Actuator::evaluate`]) agrees with the imposed one except within
//! the tracking error of an instant; the records use the plant's own.
//!
//! # Energy accounting
//! With [`Outputs::Full`] four more states integrate the human input
//! `int M_k phi_k'`, the armature loss `int R i^2`, the friction loss and
//! `int |M_k phi_k'|` ("energy moved"). Stored energies (spring `K phi^2/2`,
//! kinetic `(J_m + m l^2) theta_m'^2/2`, capacitor `q^2/(2C)`) come from the
//! state, so the balance residual is the integration error alone.

#[cfg(doc)]
use crate::model::Actuator;
#[cfg(doc)]
use crate::reference::StrideReference;

mod cost;
mod record;
mod system;

pub use cost::{
    TRACKING_GUARD_RAD, charge_gain, inverted_charge_gain, peak_reference_axial_force,
    sized_complex_actuator, sized_complex_charge_gain,
};
pub use record::{StrideRecord, StrideSimulation, StrideSummary, simulate_stride};
pub use system::{Outputs, StrideSystem, check_reference_geometry};

#[cfg(test)]
mod tests;

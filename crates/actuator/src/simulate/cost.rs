//! The cost path: the charge gain of a design (the BBO cost (3.23)) and the
//! ballscrew sizing, without heap allocation.

use std::borrow::Cow;
use std::cell::RefCell;

use ode::Rk4;

use super::system::{InversionQuadrature, reference_terms};
use super::{Outputs, StrideSystem};
use crate::error::{ActuatorError, Infeasibility};
use crate::model::{Actuator, ReferenceTerms};
use crate::reference::StrideReference;

/// Largest knee-angle error (rad) a cost evaluation accepts before it calls
/// the design infeasible. Exact inversion tracks to ~1e-7 rad; a larger
/// error means the step is too coarse for this candidate's dynamics (for
/// example a very large `G l` making the spring mode fast), and its charge
/// gain would be a numerical artefact the optimizer could exploit.
pub const TRACKING_GUARD_RAD: f64 = 1e-3;

thread_local! {
    static COST_STEPPER: RefCell<Rk4> = RefCell::new(Rk4::new(4));
    static COST_TERMS: RefCell<Vec<ReferenceTerms>> = const { RefCell::new(Vec::new()) };
}

/// Capacitor charge gain over the stride, `q_C(T) - q_C(0)` (C): the
/// negative of the BBO cost (3.23). Fixed-step RK4 on the reference's grid,
/// no heap allocation (a thread-local stepper and reference-terms buffer).
///
/// # Errors
/// [`ActuatorError::Infeasible`] for a design that violates a constraint,
/// [`ActuatorError::Integration`] if the state stops being finite.
pub fn charge_gain(actuator: &Actuator, reference: &StrideReference) -> Result<f64, ActuatorError> {
    with_cost_system(actuator, reference, |sys| {
        COST_STEPPER.with(|cell| charge_gain_on(sys, &mut cell.borrow_mut()))
    })
}

/// `run` on the cost-path simulation of `actuator` on `reference`, its
/// reference-side terms in the thread-local buffer (no allocation).
fn with_cost_system<T>(
    actuator: &Actuator,
    reference: &StrideReference,
    run: impl FnOnce(&StrideSystem<'_>) -> Result<T, ActuatorError>,
) -> Result<T, ActuatorError> {
    COST_TERMS.with(|terms| {
        let mut terms = terms.borrow_mut();
        reference_terms(actuator, reference, &mut terms)?;
        let sys = StrideSystem::with_terms(
            actuator,
            reference,
            Outputs::ChargeOnly,
            Cow::Borrowed(&terms),
        );
        run(&sys)
    })
}

thread_local! {
    static INVERSION_STEPPER: RefCell<Rk4> = RefCell::new(Rk4::new(1));
}

/// Capacitor charge gain over the stride from the u-inversion alone
/// (Appendix C, (C.8)): `sqrt(q_C0^2 + 2 int(alpha w theta_m'/R - w^2/(R C)) dt)
/// - q_C0`, with `w` of (C.9) on the reference, the same feasibility
/// constraints as the simulation (§3.3.1: `b`, `G` real, no dead centre,
/// `q_C^2 > 0`, `|u| <= 1` at every RK4 stage time) and the same split grid.
///
/// With exact tracking the plant's charge is `sqrt(Q)` (the inversion
/// chooses `u` so that `q_C q_C' = Q'/2`), so this is the charge gain of
/// the continuous model, and [`charge_gain`], which integrates the plant as
/// well, converges to it as the step shrinks (test
/// `simulated_charge_converges_to_the_inversions`). It does not integrate
/// the plant, so it cannot tell that a design's plant is unstable along the
/// stride (an open-loop `u` then loses the reference: [`charge_gain`]'s
/// tracking guard): a design cost must use [`charge_gain`]. No heap
/// allocation.
///
/// # Errors
/// [`ActuatorError::Infeasible`] for a design that violates a constraint.
pub fn inverted_charge_gain(
    actuator: &Actuator,
    reference: &StrideReference,
) -> Result<f64, ActuatorError> {
    with_cost_system(actuator, reference, |sys| {
        let quadrature = InversionQuadrature { sys };
        let q0 = actuator.design().initial_charge_c;
        let mut y = [q0 * q0];
        INVERSION_STEPPER.with(|cell| {
            let stepper = &mut cell.borrow_mut();
            for n in 0..reference.steps() {
                sys.advance_system(&quadrature, stepper, n, &mut y)?;
                if let Some(why) = sys.infeasibility() {
                    return Err(ActuatorError::Infeasible(why));
                }
            }
            Ok::<(), ActuatorError>(())
        })?;
        let t_end = reference.t_end_s();
        sys.control(t_end, reference.grid_index(t_end), y[0])?;
        Ok(y[0].sqrt() - q0)
    })
}

/// The complex-friction model with its ballscrew sized for the design
/// (§3.3.2: preload 10 % of the peak axial force (3.25),
/// [`peak_reference_axial_force`]); `screw` gives the screw's other data
/// (its preload is replaced).
///
/// # Errors
/// [`ActuatorError::InvalidParameter`] for bad parameters,
/// [`ActuatorError::Infeasible`] for a geometrically infeasible reference.
pub fn sized_complex_actuator(
    fixed: crate::params::FixedParams,
    design: crate::params::DesignParams,
    screw: crate::params::ComplexFrictionParams,
    reference: &StrideReference,
) -> Result<Actuator, ActuatorError> {
    COST_TERMS.with(|terms| {
        sized_complex_on_terms(fixed, design, screw, reference, &mut terms.borrow_mut())
    })
}

/// [`charge_gain`] of [`sized_complex_actuator`], and that actuator's
/// preload (N). One pass over the reference serves the sizing and the
/// simulation (the reference-side terms do not depend on the friction
/// torque).
///
/// # Errors
/// As [`charge_gain`] and [`sized_complex_actuator`].
pub fn sized_complex_charge_gain(
    fixed: crate::params::FixedParams,
    design: crate::params::DesignParams,
    screw: crate::params::ComplexFrictionParams,
    reference: &StrideReference,
) -> Result<(f64, f64), ActuatorError> {
    COST_TERMS.with(|terms| {
        let mut terms = terms.borrow_mut();
        let actuator = sized_complex_on_terms(fixed, design, screw, reference, &mut terms)?;
        let preload_n = match actuator.friction() {
            crate::model::Friction::Complex(p) => p.preload_n,
            _ => 0.0,
        };
        let sys = StrideSystem::with_terms(
            &actuator,
            reference,
            Outputs::ChargeOnly,
            Cow::Borrowed(&terms),
        );
        let gain = COST_STEPPER.with(|cell| charge_gain_on(&sys, &mut cell.borrow_mut()))?;
        Ok((gain, preload_n))
    })
}

/// The sized complex actuator, with the reference-side terms of the design
/// left in `terms`.
fn sized_complex_on_terms(
    fixed: crate::params::FixedParams,
    design: crate::params::DesignParams,
    screw: crate::params::ComplexFrictionParams,
    reference: &StrideReference,
    terms: &mut Vec<ReferenceTerms>,
) -> Result<Actuator, ActuatorError> {
    use crate::model::Friction;
    use crate::params::ComplexFrictionParams;
    let unsized_screw = ComplexFrictionParams { preload_n: 0.0, ..screw };
    let unsized_actuator = Actuator::new(fixed, design, Friction::Complex(unsized_screw))?;
    reference_terms(&unsized_actuator, reference, terms)?;
    let preload_n = ComplexFrictionParams::preload_from_peak_axial_force(peak_axial_force(terms));
    Actuator::new(fixed, design, Friction::Complex(ComplexFrictionParams { preload_n, ..screw }))
}

/// `max |G (M_k - K phi_k)|` over reference-side terms (N).
fn peak_axial_force(terms: &[ReferenceTerms]) -> f64 {
    terms.iter().fold(0.0, |peak: f64, t| peak.max(t.axial.abs()))
}

/// The peak axial force (3.25), `max |G (M_k - K phi_k)|` over the
/// reference's half-step samples (N): the ballscrew sizing load of §3.3.2,
/// known before any simulation because the plant tracks the reference.
///
/// # Errors
/// [`Infeasibility`] if the reference motion is geometrically infeasible.
pub fn peak_reference_axial_force(
    actuator: &Actuator,
    reference: &StrideReference,
) -> Result<f64, Infeasibility> {
    COST_TERMS.with(|terms| {
        let mut terms = terms.borrow_mut();
        reference_terms(actuator, reference, &mut terms)?;
        Ok(peak_axial_force(&terms))
    })
}

fn charge_gain_on(sys: &StrideSystem<'_>, stepper: &mut Rk4) -> Result<f64, ActuatorError> {
    let (actuator, reference) = (sys.actuator, sys.reference);
    let r0 = reference.at_step(0);
    let inv = actuator.inversion_from_terms(&sys.terms[0], None);
    let q0 = actuator.design().initial_charge_c;
    let mut y = [r0.knee_angle_rad, inv.motor_speed_rad_per_s, q0, q0 * q0];
    let h = reference.step_s();
    for n in 0..reference.steps() {
        let t = reference.time_of_step(n);
        let plan = sys.sub_steps(n)?;
        if plan.count == 1 {
            sys.charge_grid_step(n, (plan.bounds[0], plan.bounds[1]), plan.branch[0], &mut y)?;
        } else {
            sys.step_plan(sys, stepper, &plan, &mut y)?;
        }
        if let Some(why) = sys.infeasibility() {
            return Err(ActuatorError::Infeasible(why));
        }
        let error_rad = (y[0] - reference.at_step(n + 1).knee_angle_rad).abs();
        if error_rad.is_nan() || error_rad > TRACKING_GUARD_RAD {
            return Err(ActuatorError::Infeasible(Infeasibility::TrackingLost {
                time_s: t + h,
                error_rad,
            }));
        }
    }
    // The end point's control must be feasible too.
    let t_end = reference.t_end_s();
    sys.control(t_end, reference.grid_index(t_end), y[3])?;
    Ok(y[2] - q0)
}

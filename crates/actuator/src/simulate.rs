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
//! step then loses its order locally, as before. The plant's own branch
//! choice ([`Actuator::evaluate`]) agrees with the imposed one except within
//! the tracking error of an instant; the records use the plant's own.
//!
//! # Energy accounting
//! With [`Outputs::Full`] four more states integrate the human input
//! `int M_k phi_k'`, the armature loss `int R i^2`, the friction loss and
//! `int |M_k phi_k'|` ("energy moved"). Stored energies (spring `K phi^2/2`,
//! kinetic `(J_m + m l^2) theta_m'^2/2`, capacitor `q^2/(2C)`) come from the
//! state, so the balance residual is the integration error alone.

use std::borrow::Cow;
use std::cell::{Cell, RefCell};

use ode::{OdeSystem, Rk4};

use crate::error::{ActuatorError, Infeasibility};
use crate::model::{Actuator, ActuatorState, Anchor, Evaluation, ModelKind, ReferenceTerms};
use crate::reference::StrideReference;

/// Which states to integrate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outputs {
    /// Plant and inversion only (4 states): what a cost evaluation needs.
    ChargeOnly,
    /// Plus the energy integrals (8 states).
    Full,
}

/// The stride simulation as an [`OdeSystem`]: state `(phi_k, theta_m', q_C,
/// Q = q_C,inv^2 [, E_human, E_armature, E_friction, E_moved])`.
#[derive(Debug)]
pub struct StrideSystem<'a> {
    actuator: &'a Actuator,
    reference: &'a StrideReference,
    outputs: Outputs,
    /// The first infeasibility met at any stage (rhs cannot return errors).
    infeasible: Cell<Option<Infeasibility>>,
    /// The reference-side terms of the inversion at every half-step sample
    /// ([`reference_terms`]): they depend on the design and the reference,
    /// not on the plant state, so they are computed once per stride (RK4
    /// stages land on the half-step grid; only split sub-steps of the
    /// friction models evaluate the reference between grid points).
    terms: Cow<'a, [ReferenceTerms]>,
    /// One-entry memo `(sample, branch code, w, d(q^2)/dt)` of the inversion
    /// on the grid: RK4 stages 2 and 3 share a sample, and stage 4 is the
    /// next step's stage 1.
    memo: Cell<(usize, u8, f64, f64)>,
    /// The switch branch imposed on the current sub-step (see the module doc).
    branch: Cell<Option<bool>>,
    /// Switching factors at the end node of the last step `(node, theta_m', e6)`.
    factors_carry: Cell<(usize, f64, f64)>,
}

/// Boundaries and imposed branches of the sub-steps of one RK4 step.
#[derive(Debug, Clone, Copy)]
struct SubSteps {
    bounds: [f64; MAX_SUBSTEPS + 1],
    branch: [Option<bool>; MAX_SUBSTEPS],
    count: usize,
}

/// At most two bracketed roots per factor and half step.
const MAX_SUBSTEPS: usize = 5;

#[inline]
fn branch_of(omega: f64, e6: f64) -> bool {
    omega * e6 >= 0.0
}

/// Root of `g` bracketed by `(a, fa)`, `(b, fb)`, `fa fb < 0`: Illinois
/// regula falsi to an interval below `tol`.
fn illinois(
    mut g: impl FnMut(f64) -> Result<f64, Infeasibility>,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    tol: f64,
) -> Result<f64, Infeasibility> {
    for _ in 0..100 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = g(c)?;
        if fc == 0.0 {
            return Ok(c);
        }
        if fc * fb < 0.0 {
            (a, fa) = (b, fb);
        } else {
            fa *= 0.5;
        }
        (b, fb) = (c, fc);
        if (b - a).abs() < tol {
            break;
        }
    }
    Ok(b)
}

/// The reference-side terms of `actuator` at every half-step sample of
/// `reference`, into `out` (cleared first), with the geometric feasibility of
/// the reference motion (§3.3.1: `b` and `G` real at every sample, and the
/// crank angle `theta2` not passing a dead centre (0 or pi, where `G` is
/// infinite) between samples, which sampled data would otherwise step over).
///
/// # Errors
/// The [`Infeasibility`] met first, in sample order.
fn reference_terms(
    actuator: &Actuator,
    reference: &StrideReference,
    out: &mut Vec<ReferenceTerms>,
) -> Result<(), Infeasibility> {
    out.clear();
    let mut previous_positive: Option<bool> = None;
    for (s, &sin_cos) in reference.samples().iter().zip(reference.sin_cos_knee_angle()) {
        let terms = actuator.reference_terms_on_grid(s, sin_cos)?;
        let positive = terms.sin_theta2 > 0.0;
        if previous_positive.is_some_and(|p| p != positive) {
            let theta2 = actuator.geometry().theta2_of_knee_angle(s.knee_angle_rad);
            return Err(Infeasibility::ModulusNotReal {
                theta2_rad: theta2,
                acos_argument: -theta2.cos(),
            });
        }
        previous_positive = Some(positive);
        out.push(terms);
    }
    Ok(())
}

impl<'a> StrideSystem<'a> {
    /// A simulation of `actuator` on `reference`.
    ///
    /// # Errors
    /// [`Infeasibility`] if the reference motion is geometrically infeasible
    /// for this design ([`check_reference_geometry`]).
    pub fn new(
        actuator: &'a Actuator,
        reference: &'a StrideReference,
        outputs: Outputs,
    ) -> Result<Self, Infeasibility> {
        let mut terms = Vec::with_capacity(reference.samples().len());
        reference_terms(actuator, reference, &mut terms)?;
        Ok(Self::with_terms(actuator, reference, outputs, Cow::Owned(terms)))
    }

    fn with_terms(
        actuator: &'a Actuator,
        reference: &'a StrideReference,
        outputs: Outputs,
        terms: Cow<'a, [ReferenceTerms]>,
    ) -> Self {
        Self {
            actuator,
            reference,
            outputs,
            infeasible: Cell::new(None),
            terms,
            memo: Cell::new((usize::MAX, 0, 0.0, 0.0)),
            branch: Cell::new(None),
            factors_carry: Cell::new((usize::MAX, 0.0, 0.0)),
        }
    }

    /// Switching factors at step node `n` (carried over from the previous
    /// step's end node when possible).
    fn factors_at_node(&self, n: usize) -> Option<(f64, f64)> {
        let (node, w, e6) = self.factors_carry.get();
        if node == n {
            return Some((w, e6));
        }
        self.terms[2 * n].switching_factors
    }

    /// The sub-steps of step `n`: split at the switch instants located on
    /// the reference (module doc).
    fn sub_steps(&self, n: usize) -> Result<SubSteps, Infeasibility> {
        let h = self.reference.step_s();
        let t0 = self.reference.time_of_step(n);
        let mut out =
            SubSteps { bounds: [t0 + h; MAX_SUBSTEPS + 1], branch: [None; MAX_SUBSTEPS], count: 1 };
        out.bounds[0] = t0;
        let Some(f0) = self.factors_at_node(n) else {
            return Ok(out);
        };
        let fm = self.terms[2 * n + 1].switching_factors.unwrap_or(f0);
        let f1 = self.terms[2 * n + 2].switching_factors.unwrap_or(f0);
        self.factors_carry.set((n + 1, f1.0, f1.1));
        let points = [(t0, f0), (t0 + 0.5 * h, fm), (t0 + h, f1)];
        let mut roots = [0.0; MAX_SUBSTEPS - 1];
        let mut count = 0;
        let tol = 1e-10 * h;
        for half in 0..2 {
            let ((ta, fa), (tb, fb)) = (points[half], points[half + 1]);
            for factor in 0..2 {
                let pick = |f: (f64, f64)| if factor == 0 { f.0 } else { f.1 };
                let (ga, gb) = (pick(fa), pick(fb));
                if ga * gb < 0.0 && count < roots.len() {
                    let g = |t: f64| {
                        Ok(self
                            .actuator
                            .switching_factors(&self.reference.at(t))?
                            .map_or(1.0, pick))
                    };
                    roots[count] = illinois(g, (ta, ga), (tb, gb), tol)?;
                    count += 1;
                }
            }
        }
        if count == 0 {
            out.branch[0] = Some(branch_of(fm.0, fm.1));
            return Ok(out);
        }
        let roots = &mut roots[..count];
        roots.sort_unstable_by(f64::total_cmp);
        out.count = count + 1;
        out.bounds[1..=count].copy_from_slice(roots);
        for k in 0..out.count {
            let mid = 0.5 * (out.bounds[k] + out.bounds[k + 1]);
            let (w, e6) = self.actuator.switching_factors(&self.reference.at(mid))?.unwrap_or(fm);
            out.branch[k] = Some(branch_of(w, e6));
        }
        Ok(out)
    }

    /// Advance `y` over RK4 step `n`, split at the switch instants.
    fn advance(&self, stepper: &mut Rk4, n: usize, y: &mut [f64]) -> Result<(), ActuatorError> {
        self.advance_system(self, stepper, n, y)
    }

    /// Advance `y` of `system` (this simulation or its inversion alone,
    /// [`InversionQuadrature`]) over RK4 step `n`, split at the switch
    /// instants, with the branch of each sub-step imposed.
    fn advance_system<S: OdeSystem>(
        &self,
        system: &S,
        stepper: &mut Rk4,
        n: usize,
        y: &mut [f64],
    ) -> Result<(), ActuatorError> {
        let plan = self.sub_steps(n)?;
        self.step_plan(system, stepper, &plan, y)
    }

    /// Integrate `system` over the sub-steps of `plan`.
    fn step_plan<S: OdeSystem>(
        &self,
        system: &S,
        stepper: &mut Rk4,
        plan: &SubSteps,
        y: &mut [f64],
    ) -> Result<(), ActuatorError> {
        for k in 0..plan.count {
            let (ta, tb) = (plan.bounds[k], plan.bounds[k + 1]);
            if tb <= ta {
                continue;
            }
            self.branch.set(plan.branch[k]);
            stepper.step(system, ta, y, tb - ta).map_err(ActuatorError::Integration)?;
        }
        self.branch.set(None);
        Ok(())
    }

    /// Initial state: the reference angle, the reference motor speed, `q_C0`,
    /// `Q = q_C0^2`, zero energies.
    ///
    /// # Errors
    /// [`Infeasibility`] if the geometry is infeasible at the first sample.
    pub fn initial_state(&self) -> Result<Vec<f64>, Infeasibility> {
        let r0 = self.reference.at_step(0);
        let inv = self.actuator.inversion_from_terms(&self.terms[0], None);
        let q0 = self.actuator.design().initial_charge_c;
        let mut y = vec![r0.knee_angle_rad, inv.motor_speed_rad_per_s, q0, q0 * q0];
        if self.outputs == Outputs::Full {
            y.extend_from_slice(&[0.0; 4]);
        }
        Ok(y)
    }

    /// The first infeasibility recorded, if any.
    pub fn infeasibility(&self) -> Option<Infeasibility> {
        self.infeasible.get()
    }

    fn flag(&self, why: Infeasibility) {
        if self.infeasible.get().is_none() {
            self.infeasible.set(Some(why));
        }
    }

    /// Converter ratio at time `t` (half-step sample `grid`, if on the
    /// grid) from the inverted charge `Q` (state 3), with the feasibility
    /// checks of §3.3.1.
    #[inline]
    fn control(
        &self,
        t: f64,
        grid: Option<usize>,
        charge_squared: f64,
    ) -> Result<(f64, f64), Infeasibility> {
        let branch = self.branch.get();
        let code = match branch {
            None => 0,
            Some(false) => 1,
            Some(true) => 2,
        };
        let (w, rate) = match grid {
            Some(j) => {
                let (j_memo, code_memo, w, rate) = self.memo.get();
                if j == j_memo && code == code_memo {
                    (w, rate)
                } else {
                    let inv = self.actuator.inversion_from_terms(&self.terms[j], branch);
                    let (w, rate) = (inv.u_times_charge_c, inv.charge_squared_rate);
                    self.memo.set((j, code, w, rate));
                    (w, rate)
                }
            }
            None => {
                let inv = self.actuator.inversion_terms_on_branch(&self.reference.at(t), branch)?;
                (inv.u_times_charge_c, inv.charge_squared_rate)
            }
        };
        if charge_squared.is_nan() || charge_squared <= 0.0 {
            return Err(Infeasibility::ChargeNotReal { time_s: t, charge_squared });
        }
        let u = w / charge_squared.sqrt();
        if u.is_nan() || u.abs() > 1.0 {
            return Err(Infeasibility::ConverterRatioOutOfRange { time_s: t, u_abs: u.abs() });
        }
        Ok((u, rate))
    }

    /// Converter ratio, plant evaluation and reference moment at a state,
    /// with the branch chosen by the plant itself.
    ///
    /// # Errors
    /// [`Infeasibility`] from the inversion or the geometry.
    pub fn evaluate(&self, t: f64, y: &[f64]) -> Result<(f64, Evaluation, f64), Infeasibility> {
        self.branch.set(None);
        let (u, _) = self.control(t, self.reference.grid_index(t), y[3])?;
        let m_k = self.reference.at(t).knee_moment_nm;
        let state = ActuatorState {
            knee_angle_rad: y[0],
            motor_speed_rad_per_s: y[1],
            capacitor_charge_c: y[2],
        };
        Ok((u, self.actuator.evaluate(&state, m_k, u)?, m_k))
    }
}

impl StrideSystem<'_> {
    /// The right-hand side at `t` (half-step sample `grid`, if on the grid):
    /// the inverted `u` and `d(q_C^2)/dt`, the knee moment and the plant's
    /// evaluation on the imposed branch.
    #[inline(always)]
    fn plant_rhs(
        &self,
        t: f64,
        grid: Option<usize>,
        y: &[f64],
    ) -> Result<(f64, f64, f64, Evaluation), Infeasibility> {
        let (u, rate) = self.control(t, grid, y[3])?;
        let (m_k, anchor) = match grid {
            Some(j) => {
                let (r, terms) = (&self.reference.samples()[j], &self.terms[j]);
                let anchor = Anchor {
                    knee_angle_rad: r.knee_angle_rad,
                    sin_theta2: terms.sin_theta2,
                    cos_theta2: terms.cos_theta2,
                    g_taylor: terms.g_taylor,
                    g_taylor_radius_rad: terms.g_taylor_radius_rad,
                };
                (r.knee_moment_nm, Some(anchor))
            }
            None => (self.reference.at(t).knee_moment_nm, None),
        };
        let state = ActuatorState {
            knee_angle_rad: y[0],
            motor_speed_rad_per_s: y[1],
            capacitor_charge_c: y[2],
        };
        self.actuator
            .evaluate_on_branch(&state, m_k, u, self.branch.get(), anchor.as_ref())
            .map(|e| (u, rate, m_k, e))
    }

    /// The cost path's state derivative at half-step sample `j` (time `t`):
    /// `(phi_k', theta_m'', q_C', d(q_C^2)/dt)`.
    #[inline(always)]
    fn charge_rhs(&self, t: f64, j: usize, y: &[f64; 4]) -> Result<[f64; 4], Infeasibility> {
        let (_u, rate, _m_k, e) = self.plant_rhs(t, Some(j), y)?;
        Ok([
            e.knee_velocity_rad_per_s,
            e.motor_acceleration_rad_per_s2,
            e.capacitor_current_a,
            rate,
        ])
    }

    /// One unsplit RK4 step `n` of the cost path on the grid, branch
    /// `branch` imposed: the arithmetic of [`Rk4::step`] (same stage
    /// order, same roundings) with the stages' half-step samples known, a
    /// fixed-size state and the first infeasibility returned at once.
    fn charge_grid_step(
        &self,
        n: usize,
        (t0, t1): (f64, f64),
        branch: Option<bool>,
        y: &mut [f64; 4],
    ) -> Result<(), ActuatorError> {
        let h = t1 - t0;
        let half = 0.5 * h;
        let stage = |k: &[f64; 4], by: f64| std::array::from_fn(|i| y[i] + by * k[i]);
        self.branch.set(branch);
        let k1 = self.charge_rhs(t0, 2 * n, y)?;
        let k2 = self.charge_rhs(t0 + half, 2 * n + 1, &stage(&k1, half))?;
        let k3 = self.charge_rhs(t0 + half, 2 * n + 1, &stage(&k2, half))?;
        let k4 = self.charge_rhs(t0 + h, 2 * n + 2, &stage(&k3, h))?;
        self.branch.set(None);
        let sixth = h / 6.0;
        for i in 0..4 {
            y[i] += sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        match y.iter().position(|v| !v.is_finite()) {
            Some(index) => {
                Err(ActuatorError::Integration(ode::OdeError::NonFiniteState { t: t0 + h, index }))
            }
            None => Ok(()),
        }
    }
}

impl OdeSystem for StrideSystem<'_> {
    fn dim(&self) -> usize {
        match self.outputs {
            Outputs::ChargeOnly => 4,
            Outputs::Full => 8,
        }
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        match self.plant_rhs(t, self.reference.grid_index(t), y) {
            Ok((_u, rate, m_k, e)) => {
                dydt[0] = e.knee_velocity_rad_per_s;
                dydt[1] = e.motor_acceleration_rad_per_s2;
                dydt[2] = e.capacitor_current_a;
                dydt[3] = rate;
                if self.outputs == Outputs::Full {
                    let p_human = m_k * e.knee_velocity_rad_per_s;
                    let r = self.actuator.fixed().armature_resistance_ohm;
                    dydt[4] = p_human;
                    dydt[5] = r * e.armature_current_a * e.armature_current_a;
                    dydt[6] = friction_power(self.actuator, y[1], &e);
                    dydt[7] = p_human.abs();
                }
            }
            Err(why) => {
                self.flag(why);
                dydt.iter_mut().for_each(|d| *d = 0.0);
            }
        }
    }
}

/// The inversion of a [`StrideSystem`] alone: the single state
/// `Q = q_C^2` of (C.8), whose rate depends on time only, with the
/// feasibility of `u = w / sqrt(Q)` checked at every RK4 stage. RK4 on it is
/// Simpson's rule on the same (split) grid as the full simulation.
struct InversionQuadrature<'s, 'a> {
    sys: &'s StrideSystem<'a>,
}

impl OdeSystem for InversionQuadrature<'_, '_> {
    fn dim(&self) -> usize {
        1
    }

    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        match self.sys.control(t, self.sys.reference.grid_index(t), y[0]) {
            Ok((_u, rate)) => dydt[0] = rate,
            Err(why) => {
                self.sys.flag(why);
                dydt[0] = 0.0;
            }
        }
    }
}

/// Power dissipated by the screw friction (W): `Phi(w) w` for the complex
/// model, `(1 - eta) e6 l w` for the generalized model (>= 0 on both
/// branches of eta), zero for the basic model.
#[inline]
fn friction_power(actuator: &Actuator, omega: f64, e: &Evaluation) -> f64 {
    match actuator.kind() {
        ModelKind::Basic => 0.0,
        ModelKind::ComplexFriction => e.friction_torque_nm * omega,
        ModelKind::GeneralizedFriction => {
            (1.0 - e.eta) * e.screw_force_n * actuator.lead_m_per_rad() * omega
        }
    }
}

/// Geometric feasibility of the reference motion (§3.3.1: `b` and `G`
/// real): every half-step sample must have a real, finite modulus, and the
/// crank angle `theta2` must not pass through a dead centre (0 or pi, where
/// `G` is infinite) between samples, which sampled data would otherwise
/// step over. Every simulation checks this first.
///
/// # Errors
/// The [`Infeasibility`] met first.
pub fn check_reference_geometry(
    actuator: &Actuator,
    reference: &StrideReference,
) -> Result<(), Infeasibility> {
    reference_terms(actuator, reference, &mut Vec::with_capacity(reference.samples().len()))
}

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

/// Per-step outputs of a stride simulation (one entry per RK4 node), in SI.
/// Powers are positive when energy leaves the junction structure into the
/// element (stored or dissipated), except `power_human_w`, positive when the
/// human puts energy in (the SE convention of §3.1.2).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StrideRecord {
    /// Time (s).
    pub time_s: Vec<f64>,
    /// Reference knee angle (rad).
    pub knee_angle_ref_rad: Vec<f64>,
    /// Simulated knee angle (rad).
    pub knee_angle_rad: Vec<f64>,
    /// Motor speed (rad/s).
    pub motor_speed_rad_per_s: Vec<f64>,
    /// Capacitor charge (C).
    pub capacitor_charge_c: Vec<f64>,
    /// Capacitor voltage q/C (V).
    pub capacitor_voltage_v: Vec<f64>,
    /// Capacitor current (A).
    pub capacitor_current_a: Vec<f64>,
    /// Converter ratio u (-).
    pub converter_ratio: Vec<f64>,
    /// Axial force of (3.25), `G (M_k - K phi_k)` (N).
    pub axial_force_n: Vec<f64>,
    /// Force on the screw at the nut side, `e6` (N).
    pub screw_force_n: Vec<f64>,
    /// Screw efficiency eta in use (generalized model; 1 otherwise).
    pub eta: Vec<f64>,
    /// Human power into the actuator `M_k phi_k'` (W).
    pub power_human_w: Vec<f64>,
    /// Spring power `K phi phi'` (W).
    pub power_spring_w: Vec<f64>,
    /// Nut kinetic power `m l^2 w w'` (W).
    pub power_nut_w: Vec<f64>,
    /// Motor inertia power `J_m w w'` (W).
    pub power_motor_inertia_w: Vec<f64>,
    /// Armature loss `R i^2` (W).
    pub power_armature_w: Vec<f64>,
    /// Screw friction loss (W).
    pub power_friction_w: Vec<f64>,
    /// Capacitor power `(q/C) i_C` (W).
    pub power_capacitor_w: Vec<f64>,
    /// Human energy input since t0 (J).
    pub energy_human_j: Vec<f64>,
    /// Spring energy change (J).
    pub energy_spring_j: Vec<f64>,
    /// Nut kinetic energy change (J).
    pub energy_nut_j: Vec<f64>,
    /// Motor kinetic energy change (J).
    pub energy_motor_inertia_j: Vec<f64>,
    /// Armature loss since t0 (J).
    pub energy_armature_j: Vec<f64>,
    /// Friction loss since t0 (J).
    pub energy_friction_j: Vec<f64>,
    /// Capacitor energy change (J).
    pub energy_capacitor_j: Vec<f64>,
    /// Cumulative screw efficiency: energy leaving / energy entering the
    /// junction of the friction element (complex) or the TF (generalized),
    /// friction excluded (§3.3.2); NaN until energy has entered; 1 for the
    /// basic model.
    pub screw_efficiency: Vec<f64>,
}

/// Stride totals (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StrideSummary {
    /// q_C(T) - q_C(0) (C).
    pub charge_gain_c: f64,
    /// Capacitor energy change (J).
    pub capacitor_energy_gain_j: f64,
    /// Net human energy input `int M_k phi_k'` (J).
    pub human_energy_j: f64,
    /// Spring energy change (J).
    pub spring_energy_change_j: f64,
    /// Kinetic energy change of motor and nut (J).
    pub kinetic_energy_change_j: f64,
    /// Armature (copper) loss (J).
    pub armature_loss_j: f64,
    /// Screw friction loss (J).
    pub friction_loss_j: f64,
    /// `human - stored changes - armature loss` (J): zero for a
    /// power-conserving model, the friction loss otherwise.
    pub imbalance_without_friction_j: f64,
    /// `imbalance_without_friction - friction_loss` (J): the integration error.
    pub energy_residual_j: f64,
    /// `int |M_k phi_k'|` (J).
    pub energy_moved_j: f64,
    /// Peak |axial force| of (3.25) (N).
    pub peak_axial_force_n: f64,
    /// Tracking error (3.24), `sqrt(sum (phi_ref - phi_sim)^2)` over the
    /// original data samples (rad).
    pub tracking_rms_rad: f64,
    /// Root-mean-square tracking error over every step (rad).
    pub tracking_rms_per_step_rad: f64,
    /// Largest |phi_ref - phi_sim| over the steps (rad); above
    /// [`TRACKING_GUARD_RAD`] the open-loop control has lost the reference
    /// (an unstable design, rejected by [`charge_gain`]).
    pub max_tracking_error_rad: f64,
    /// Lowest cumulative screw efficiency after the first 5 % of the stride.
    pub min_screw_efficiency: f64,
    /// Largest |u| (-).
    pub max_abs_converter_ratio: f64,
}

/// A simulated stride: records and totals.
#[derive(Debug, Clone, PartialEq)]
pub struct StrideSimulation {
    /// Which model was simulated.
    pub model: ModelKind,
    /// Per-step outputs.
    pub record: StrideRecord,
    /// Totals.
    pub summary: StrideSummary,
}

/// Simulate one stride open-loop with all outputs.
///
/// # Errors
/// [`ActuatorError::Infeasible`] or [`ActuatorError::Integration`].
pub fn simulate_stride(
    actuator: &Actuator,
    reference: &StrideReference,
) -> Result<StrideSimulation, ActuatorError> {
    let sys = StrideSystem::new(actuator, reference, Outputs::Full)?;
    let y0 = sys.initial_state()?;
    let fixed = *actuator.fixed();
    let design = *actuator.design();
    let l = actuator.lead_m_per_rad();
    let (c, k) = (design.capacitance_f, design.spring_stiffness_nm_per_rad);
    let (jm, m) = (fixed.motor_inertia_kg_m2, fixed.nut_mass_kg);
    let mut rec = StrideRecord::default();
    let mut step = 0usize;
    let mut observe = |t: f64, y: &[f64]| -> Result<(), Infeasibility> {
        let (u, e, m_k) = sys.evaluate(t, y)?;
        let (phi, w, q) = (y[0], y[1], y[2]);
        let r = reference.at_step(step.min(reference.steps()));
        step += 1;
        rec.time_s.push(t);
        rec.knee_angle_ref_rad.push(r.knee_angle_rad);
        rec.knee_angle_rad.push(phi);
        rec.motor_speed_rad_per_s.push(w);
        rec.capacitor_charge_c.push(q);
        rec.capacitor_voltage_v.push(q / c);
        rec.capacitor_current_a.push(e.capacitor_current_a);
        rec.converter_ratio.push(u);
        rec.axial_force_n.push(e.axial_force_n);
        rec.screw_force_n.push(e.screw_force_n);
        rec.eta.push(e.eta);
        rec.power_human_w.push(m_k * e.knee_velocity_rad_per_s);
        rec.power_spring_w.push(k * phi * e.knee_velocity_rad_per_s);
        rec.power_nut_w.push(m * l * l * w * e.motor_acceleration_rad_per_s2);
        rec.power_motor_inertia_w.push(jm * w * e.motor_acceleration_rad_per_s2);
        rec.power_armature_w.push(fixed.armature_resistance_ohm * e.armature_current_a.powi(2));
        rec.power_friction_w.push(friction_power(actuator, w, &e));
        rec.power_capacitor_w.push(q / c * e.capacitor_current_a);
        rec.energy_human_j.push(y[4]);
        rec.energy_spring_j.push(0.5 * k * (phi * phi - y0[0] * y0[0]));
        rec.energy_nut_j.push(0.5 * m * l * l * (w * w - y0[1] * y0[1]));
        rec.energy_motor_inertia_j.push(0.5 * jm * (w * w - y0[1] * y0[1]));
        rec.energy_armature_j.push(y[5]);
        rec.energy_friction_j.push(y[6]);
        rec.energy_capacitor_j.push((q * q - y0[2] * y0[2]) / (2.0 * c));
        Ok(())
    };
    let mut y = y0.clone();
    let mut stepper = Rk4::new(y.len());
    observe(reference.t_start_s(), &y)?;
    for n in 0..reference.steps() {
        sys.advance(&mut stepper, n, &mut y)?;
        if let Some(why) = sys.infeasibility() {
            return Err(ActuatorError::Infeasible(why));
        }
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(ActuatorError::Integration(ode::OdeError::NonFiniteState {
                t: reference.time_of_step(n + 1),
                index,
            }));
        }
        observe(reference.time_of_step(n + 1), &y)?;
    }
    rec.screw_efficiency = screw_efficiency(actuator, &rec);
    let yf = &y;
    let n = rec.time_s.len() - 1;
    let stored = rec.energy_spring_j[n]
        + rec.energy_nut_j[n]
        + rec.energy_motor_inertia_j[n]
        + rec.energy_capacitor_j[n];
    let imbalance = yf[4] - stored - yf[5];
    let sq = |i: usize| (rec.knee_angle_ref_rad[i] - rec.knee_angle_rad[i]).powi(2);
    let tracking_rms_rad = reference.data_sample_indices().map(sq).sum::<f64>().sqrt();
    let tracking_rms_per_step_rad = ((0..=n).map(sq).sum::<f64>() / (n + 1) as f64).sqrt();
    let skip = n / 20;
    let min_eff = rec.screw_efficiency[skip..]
        .iter()
        .copied()
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min);
    let summary = StrideSummary {
        charge_gain_c: yf[2] - y0[2],
        capacitor_energy_gain_j: rec.energy_capacitor_j[n],
        human_energy_j: yf[4],
        spring_energy_change_j: rec.energy_spring_j[n],
        kinetic_energy_change_j: rec.energy_nut_j[n] + rec.energy_motor_inertia_j[n],
        armature_loss_j: yf[5],
        friction_loss_j: yf[6],
        imbalance_without_friction_j: imbalance,
        energy_residual_j: imbalance - yf[6],
        energy_moved_j: yf[7],
        peak_axial_force_n: rec.axial_force_n.iter().fold(0.0, |a: f64, f| a.max(f.abs())),
        tracking_rms_rad,
        tracking_rms_per_step_rad,
        max_tracking_error_rad: (0..=n).map(sq).fold(0.0, f64::max).sqrt(),
        min_screw_efficiency: if min_eff.is_finite() { min_eff } else { 1.0 },
        max_abs_converter_ratio: rec.converter_ratio.iter().fold(0.0, |a: f64, u| a.max(u.abs())),
    };
    Ok(StrideSimulation { model: actuator.kind(), record: rec, summary })
}

/// Cumulative screw efficiency (§3.3.2 for the complex model, §3.3.3 for the
/// generalized one), trapezoidal integration of the bond powers.
fn screw_efficiency(actuator: &Actuator, rec: &StrideRecord) -> Vec<f64> {
    let n = rec.time_s.len();
    let l = actuator.lead_m_per_rad();
    // (entering, exiting) power at node i, friction excluded.
    let flows = |i: usize| -> (f64, f64) {
        let w = rec.motor_speed_rad_per_s[i];
        match actuator.kind() {
            ModelKind::Basic => (1.0, 1.0),
            ModelKind::ComplexFriction => {
                // 1-junction of the motor inertia: bonds TF (in), I, GY (out), R (out).
                // P_GY = alpha i w = R i^2 + (q/C) i_C (the electrical side is
                // lossless but for R), well conditioned where w ~ 0.
                let p_gy = rec.power_armature_w[i] + rec.power_capacitor_w[i];
                let p_i = rec.power_motor_inertia_w[i];
                // Junction balance: P_TF = P_I + P_GY + P_R.
                let p_tf = p_i + p_gy + rec.power_friction_w[i];
                let enter = p_tf.max(0.0) + (-p_i).max(0.0) + (-p_gy).max(0.0);
                let exit = (-p_tf).max(0.0) + p_i.max(0.0) + p_gy.max(0.0);
                (enter, exit)
            }
            ModelKind::GeneralizedFriction => {
                // TF: nut side e6 l w in, motor side eta e6 l w out.
                let p_a = rec.screw_force_n[i] * l * w;
                let p_b = rec.eta[i] * p_a;
                (p_a.max(0.0) + (-p_b).max(0.0), p_b.max(0.0) + (-p_a).max(0.0))
            }
        }
    };
    let mut out = Vec::with_capacity(n);
    let (mut e_in, mut e_out) = (0.0, 0.0);
    let mut prev = flows(0);
    out.push(if actuator.kind() == ModelKind::Basic { 1.0 } else { f64::NAN });
    for i in 1..n {
        let cur = flows(i);
        let dt = rec.time_s[i] - rec.time_s[i - 1];
        e_in += 0.5 * dt * (prev.0 + cur.0);
        e_out += 0.5 * dt * (prev.1 + cur.1);
        prev = cur;
        out.push(if actuator.kind() == ModelKind::Basic {
            1.0
        } else if e_in > 0.0 {
            e_out / e_in
        } else {
            f64::NAN
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Friction;
    use crate::params::DesignParams;
    use crate::reference::KneeSample;

    /// The plant driven by our inverted `u`, but with the thesis' eta logic
    /// (§3.3.3): `eta = 1` on the first `delay` steps, then on step `n` the
    /// branch the plant itself chose at node `n - delay` (a switch applied
    /// `delay` samples late), no step splitting.
    struct DelayedEta<'a> {
        sys: &'a StrideSystem<'a>,
        lossless: &'a Actuator,
        held: Cell<Option<bool>>,
    }

    impl OdeSystem for DelayedEta<'_> {
        fn dim(&self) -> usize {
            4
        }
        fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
            let grid = self.sys.reference.grid_index(t);
            let (u, rate) = self.sys.control(t, grid, y[3]).expect("feasible inversion");
            let m_k = self.sys.reference.at(t).knee_moment_nm;
            let state = ActuatorState {
                knee_angle_rad: y[0],
                motor_speed_rad_per_s: y[1],
                capacitor_charge_c: y[2],
            };
            let e = match self.held.get() {
                None => self.lossless.evaluate_on_branch(&state, m_k, u, Some(true), None),
                held => self.sys.actuator.evaluate_on_branch(&state, m_k, u, held, None),
            }
            .expect("feasible geometry");
            dydt[0] = e.knee_velocity_rad_per_s;
            dydt[1] = e.motor_acceleration_rad_per_s2;
            dydt[2] = e.capacitor_current_a;
            dydt[3] = rate;
        }
    }

    /// Charge gain (C) and tracking error (3.24) (rad) with the delayed eta.
    fn delayed_eta_run(act: &Actuator, r: &StrideReference, delay: usize) -> (f64, f64) {
        let lossless =
            Actuator::new(*act.fixed(), *act.design(), Friction::Generalized { efficiency: 1.0 })
                .unwrap();
        let sys = StrideSystem::new(act, r, Outputs::ChargeOnly).unwrap();
        let p = DelayedEta { sys: &sys, lossless: &lossless, held: Cell::new(None) };
        let y0 = sys.initial_state().unwrap();
        let mut y = y0.clone();
        let mut stepper = Rk4::new(4);
        let mut own_branch = Vec::with_capacity(r.steps());
        let mut sum_sq = 0.0;
        for n in 0..r.steps() {
            let t = r.time_of_step(n);
            let (_, e, _) = sys.evaluate(t, &y).unwrap();
            own_branch.push((e.eta - crate::model::GENERALIZED_SCREW_EFFICIENCY).abs() < 1e-12);
            p.held.set(n.checked_sub(delay).map(|k| own_branch[k]));
            stepper.step(&p, t, &mut y, r.step_s()).unwrap();
            if (n + 1) % r.substeps() == 0 {
                sum_sq += (y[0] - r.at_step(n + 1).knee_angle_rad).powi(2);
            }
        }
        (y[2] - y0[2], sum_sq.sqrt())
    }

    /// Departure 6 of docs/chapter3.md, quantified: with the thesis' eta
    /// logic (start at eta = 1, switch one or two samples late at h =
    /// 1/960 s) the open-loop plant leaves the reference by 7.6e-4 and
    /// 1.3e-3 rad (3.24), the order of the thesis' 1.1e-3 rad (ours, exact:
    /// 3e-8 rad), and the charge gain of Table V trial 1 rises by 4 % and 8 %
    /// above the exact 0.05517 C (0.05736 and 0.05943 C): a bias of the size
    /// of Table V's whole 0.055-0.060 C spread. Bounds: about a factor 1.5
    /// around the measured values (the thesis' step is not known).
    #[test]
    fn thesis_delayed_eta_explains_its_tracking_error() {
        let Some(dir) = gait_data::data_dirs::shared_data_dir_or_skip(
            "thesis_delayed_eta_explains_its_tracking_error",
        ) else {
            return;
        };
        let cc = gait_data::readers::orthotrak::read_cc_knee_stride(&dir).unwrap();
        let (t, a, m) = (cc.time_s, cc.knee_angle_rad, cc.knee_moment_nm);
        let angle = gait_data::spline::SplineDerivatives::fit(&t, &a).unwrap();
        let moment = gait_data::spline::spline(&t, &m).unwrap();
        let r = StrideReference::from_fn(t[0], t[t.len() - 1], t.len() - 1, 16, |s| KneeSample {
            knee_angle_rad: angle.position.evaluate(s),
            knee_velocity_rad_per_s: angle.velocity.evaluate(s),
            knee_acceleration_rad_per_s2: angle.acceleration.evaluate(s),
            knee_moment_nm: moment.evaluate(s),
        })
        .unwrap();
        let act = Actuator::generalized(DesignParams::table_v_trial(1).unwrap()).unwrap();
        let exact = simulate_stride(&act, &r).unwrap().summary;
        assert!(exact.tracking_rms_rad < 1e-7, "{}", exact.tracking_rms_rad);
        let (gain1, track1) = delayed_eta_run(&act, &r, 1);
        let (gain2, track2) = delayed_eta_run(&act, &r, 2);
        eprintln!(
            "exact {:.5} C / {:.1e} rad; one sample late {gain1:.5} C / {track1:.2e} rad; two {gain2:.5} C / {track2:.2e} rad",
            exact.charge_gain_c, exact.tracking_rms_rad
        );
        assert!((5e-4..1.1e-3).contains(&track1), "{track1}");
        assert!((0.9e-3..2e-3).contains(&track2), "{track2}");
        let rise = |g: f64| g / exact.charge_gain_c - 1.0;
        assert!((0.025..0.06).contains(&rise(gain1)), "{}", rise(gain1));
        assert!((0.05..0.12).contains(&rise(gain2)), "{}", rise(gain2));
    }
}

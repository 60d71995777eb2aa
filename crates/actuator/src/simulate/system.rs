//! The stride simulation as an ODE system: the inverted control, the
//! plant on the imposed switch branch, the step splitting at the switch
//! instants and the inversion quadrature alone.

use std::borrow::Cow;
use std::cell::Cell;

use ode::{OdeSystem, Rk4};

use crate::error::{ActuatorError, Infeasibility};
use crate::model::{Actuator, ActuatorState, Anchor, ModelEvaluation, ModelKind, ReferenceTerms};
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
    pub(super) actuator: &'a Actuator,
    pub(super) reference: &'a StrideReference,
    outputs: Outputs,
    /// The first infeasibility met at any stage (rhs cannot return errors).
    infeasible: Cell<Option<Infeasibility>>,
    /// The reference-side terms of the inversion at every half-step sample
    /// ([`reference_terms`]): they depend on the design and the reference,
    /// not on the plant state, so they are computed once per stride (RK4
    /// stages land on the half-step grid; only split sub-steps of the
    /// friction models evaluate the reference between grid points).
    pub(super) terms: Cow<'a, [ReferenceTerms]>,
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
pub(super) struct SubSteps {
    pub(super) bounds: [f64; MAX_SUBSTEPS + 1],
    pub(super) branch: [Option<bool>; MAX_SUBSTEPS],
    pub(super) count: usize,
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
pub(super) fn reference_terms(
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

    pub(super) fn with_terms(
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
    pub(super) fn sub_steps(&self, n: usize) -> Result<SubSteps, Infeasibility> {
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
    pub(super) fn advance(
        &self,
        stepper: &mut Rk4,
        n: usize,
        y: &mut [f64],
    ) -> Result<(), ActuatorError> {
        self.advance_system(self, stepper, n, y)
    }

    /// Advance `y` of `system` (this simulation or its inversion alone,
    /// [`InversionQuadrature`]) over RK4 step `n`, split at the switch
    /// instants, with the branch of each sub-step imposed.
    pub(super) fn advance_system<S: OdeSystem>(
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
    pub(super) fn step_plan<S: OdeSystem>(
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
    pub(super) fn control(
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
    pub fn evaluate(
        &self,
        t: f64,
        y: &[f64],
    ) -> Result<(f64, ModelEvaluation, f64), Infeasibility> {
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
    ) -> Result<(f64, f64, f64, ModelEvaluation), Infeasibility> {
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
    pub(super) fn charge_grid_step(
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
pub(super) struct InversionQuadrature<'s, 'a> {
    pub(super) sys: &'s StrideSystem<'a>,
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
pub(super) fn friction_power(actuator: &Actuator, omega: f64, e: &ModelEvaluation) -> f64 {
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

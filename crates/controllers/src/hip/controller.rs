//! The switched robust tracking/impedance controller on the hip robot.

use std::cell::RefCell;
use std::ops::ControlFlow;

use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::simulate::{ControlInput, ControlLaw};
use nalgebra::Vector4;

use crate::fsm::{GaitState, GaitStateMachine, TransitionTable};
use crate::knee_drive::{DRIVE_STATES, DriveSample, KneeActuatorDrive};
use crate::physics::{
    ANTI_WINDUP_RAMP, AntiWindup, ControllerTiming, LimitQuantity, LimitViolation, LoopPhysics,
    SwitchRecord,
};
use crate::reference::SampledReference;
use crate::robust::{Desired, GainSet, LawWork, RobustControlLaw};
use crate::sim::Reference;

use super::HipSensing;

/// Number of the controller's continuous states with the knee energy split:
/// `z` (2) and four accumulators ([`crate::physics::KneeEnergySplit`]).
pub const CONTROLLER_STATES: usize = 6;
/// First knee energy split accumulator among the controller's states.
pub const KNEE_SPLIT_START: usize = 2;
/// Absolute tolerance that takes a state out of the error norm.
pub(super) const UNCONTROLLED_ATOL: f64 = 1e30;

/// The switched robust tracking/impedance controller of Thesis §5.4 on the
/// hip robot: q1, q2 motion controlled, q3, q4 impedance controlled, gains
/// per [`GaitState`].
///
/// Its continuous states are the compensator `z` (2) and, with
/// [`LoopPhysics::knee_energy_split`], four accumulators of the knee energy
/// split (robot dynamics, vertical ground force, horizontal ground force,
/// switching window; see [`crate::physics::KneeEnergySplit`]); they feed
/// nothing back and are outside the error norm.
/// The switching window of the split runs from a switch to the first
/// accepted step end at least [`LoopPhysics::transient_window_s`] later
/// ([`SwitchRecord::window_end_s`]).
/// At an FSM switch the compensator is carried by
/// [`crate::physics::LoopPhysics::switching`] as an offset on `z` (the
/// integrator's state is not touched): the law sees `z + offset`.
/// With [`ControllerTiming::Sampled`] the law runs only in
/// [`SwitchedController::on_sample`]: the right-hand side sees the held
/// command and `z' = 0`, and `z` advances at each sample through the same
/// offset.
#[derive(Debug)]
pub struct SwitchedController<'a> {
    law: RobustControlLaw,
    nominal: RobotModel,
    gain_sets: Vec<GainSet>,
    reference: &'a SampledReference,
    sensing: HipSensing,
    fsm: GaitStateMachine,
    physics: LoopPhysics,
    z_offset: [f64; 2],
    window_until_s: f64,
    in_window: bool,
    switch_log: Vec<SwitchRecord>,
    peak_abs_u: [f64; 4],
    peak_limit_use: [f64; 4],
    violation: Option<LimitViolation>,
    /// The command held since the last sample (sampled timing only).
    held_u: Vector4<f64>,
    work: RefCell<(LawWork, [f64; 12])>,
    /// The Chapter III actuator realizing the knee command (`None`: the
    /// knee command is applied as given, an ideal torque source).
    knee_drive: Option<Box<KneeActuatorDrive>>,
    /// The gain blend in progress ([`SwitchRule::GainBlend`]).
    blend: Option<Blend>,
    /// The blended gains at the last time asked (scratch of [`Self::with_gains`]).
    blended: RefCell<GainSet>,
}

/// A gain blend of [`SwitchRule::GainBlend`]: from the gains in effect at the
/// switch to the entered state's, over `[start_s, end_s]`.
#[derive(Debug, Clone)]
struct Blend {
    from: GainSet,
    start_s: f64,
    end_s: f64,
}

impl<'a> SwitchedController<'a> {
    /// The controller with nominal model `nominal` (its Θ is Θ0 and its
    /// friction shape and gravity enter the regressor), one gain set per
    /// state (index = [`GaitState::index`]), the FSM table and initial state,
    /// with [`LoopPhysics::as_built`] (set others with
    /// [`SwitchedController::with_physics`]).
    ///
    /// # Errors
    /// [`crate::ControlError`] if the law is not for 4 joints with 2 MC
    /// joints, or a gain set is invalid, or there are not 5 gain sets.
    #[allow(
        clippy::too_many_arguments,
        reason = "each argument is one documented part of the controller"
    )]
    pub fn new(
        law: RobustControlLaw,
        nominal: RobotModel,
        gain_sets: Vec<GainSet>,
        reference: &'a SampledReference,
        sensing: HipSensing,
        table: TransitionTable,
        initial: GaitState,
        t0_s: f64,
    ) -> Result<Self, crate::ControlError> {
        crate::error::check_len("law joints", 4, law.dof())?;
        crate::error::check_len("motion-controlled joints", 2, law.motion_joints())?;
        crate::error::check_len("gain sets", crate::fsm::STATE_COUNT, gain_sets.len())?;
        crate::error::check_len("reference joints", 4, reference.joints())?;
        for g in &gain_sets {
            g.validate(4, 2)?;
        }
        let physics = LoopPhysics { compensation: law.compensation(), ..LoopPhysics::as_built() };
        let blended = RefCell::new(gain_sets[initial.index()].clone());
        Ok(Self {
            law,
            nominal,
            gain_sets,
            reference,
            sensing,
            fsm: GaitStateMachine::new(table, initial, t0_s),
            physics,
            z_offset: [0.0; 2],
            window_until_s: f64::NEG_INFINITY,
            in_window: false,
            switch_log: Vec::new(),
            peak_abs_u: [0.0; 4],
            peak_limit_use: [0.0; 4],
            violation: None,
            held_u: Vector4::zeros(),
            work: RefCell::new((LawWork::new(4, 12), [0.0; 12])),
            knee_drive: None,
            blend: None,
            blended,
        })
    }

    /// Calls `f` with the gains in effect at `t_s`: the FSM state's, or
    /// during a [`SwitchRule::GainBlend`] the blend of the gains at the switch
    /// and the state's.
    fn with_gains<R>(&self, t_s: f64, f: impl FnOnce(&GainSet) -> R) -> R {
        let current = &self.gain_sets[self.fsm.state().index()];
        match &self.blend {
            Some(b) if t_s < b.end_s => {
                let w = ((t_s - b.start_s) / (b.end_s - b.start_s)).clamp(0.0, 1.0);
                let mut out = self.blended.borrow_mut();
                blend_gains_into(&b.from, current, w, &mut out);
                f(&out)
            }
            _ => f(current),
        }
    }

    /// The same controller with other physics (switch rule, `T_IC` rows,
    /// limits); the law's compensation is set from `physics.compensation`.
    ///
    /// # Errors
    /// As [`LoopPhysics::validate`].
    pub fn with_physics(mut self, physics: LoopPhysics) -> Result<Self, crate::ControlError> {
        physics.validate()?;
        self.law = self.law.with_compensation(physics.compensation);
        self.physics = physics;
        Ok(self)
    }

    /// The same controller with its knee command realized by `drive`
    /// ([`crate::knee_drive`]): the drive's [`DRIVE_STATES`] states are
    /// appended to the controller's.
    ///
    /// # Errors
    /// As [`KneeActuatorDrive::validate`].
    pub fn with_knee_drive(
        mut self,
        drive: KneeActuatorDrive,
    ) -> Result<Self, crate::ControlError> {
        drive.validate()?;
        self.knee_drive = Some(Box::new(drive));
        Ok(self)
    }

    /// The knee drive, if any.
    pub fn knee_drive(&self) -> Option<&KneeActuatorDrive> {
        self.knee_drive.as_deref()
    }

    /// The knee energy split's accumulators among the controller's states
    /// (empty without [`LoopPhysics::knee_energy_split`]).
    pub fn knee_split_states(&self) -> std::ops::Range<usize> {
        if self.physics.knee_energy_split {
            KNEE_SPLIT_START..CONTROLLER_STATES
        } else {
            KNEE_SPLIT_START..KNEE_SPLIT_START
        }
    }

    /// The knee drive's states among the controller's (empty without one).
    pub fn knee_drive_states(&self) -> std::ops::Range<usize> {
        let start = self.knee_split_states().end;
        start..start + if self.knee_drive.is_some() { DRIVE_STATES } else { 0 }
    }

    /// What the knee drive does at `input` with the controller's `state`
    /// (`None` without a drive or where the actuator cannot follow).
    pub fn knee_drive_sample(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
    ) -> Option<DriveSample> {
        let drive = self.knee_drive.as_deref()?;
        let u = if self.physics.timing == ControllerTiming::Continuous {
            let mut z_dot = [0.0; 2];
            self.delivered(input, state, &mut z_dot)
        } else {
            self.held_u
        };
        drive.sample(input, &u, &state[self.knee_drive_states()])
    }

    /// The state machine (its switch history after a run).
    pub fn fsm(&self) -> &GaitStateMachine {
        &self.fsm
    }

    /// The physics options.
    pub fn physics(&self) -> &LoopPhysics {
        &self.physics
    }

    /// Every FSM switch of the run so far with its torque record.
    pub fn switch_log(&self) -> &[SwitchRecord] {
        &self.switch_log
    }

    /// `max |u_i|` over accepted step ends so far (N, N m).
    pub fn peak_abs_u(&self) -> [f64; 4] {
        self.peak_abs_u
    }

    /// Per joint, the largest share of its drive's torque cap the delivered
    /// command used at an accepted step end, `max |u_drive(q)| / cap(q)`
    /// (1 = at the cap; 0 without limits).
    pub fn peak_limit_use(&self) -> [f64; 4] {
        self.peak_limit_use
    }

    /// Updates the peak command and the peak share of the torque caps.
    fn track_peaks(&mut self, u: &Vector4<f64>, q: &Vector4<f64>) {
        for j in 0..4 {
            self.peak_abs_u[j] = self.peak_abs_u[j].max(u[j].abs());
        }
        if let Some(limits) = self.physics.limits {
            for (j, l) in limits.joints.iter().enumerate() {
                let share = l.drive_torque(u[j], q[j]).abs() / l.caps_at(q[j]).0;
                self.peak_limit_use[j] = self.peak_limit_use[j].max(share);
            }
        }
    }

    /// The first drive limit exceeded (the run stops there), if any.
    pub fn violation(&self) -> Option<LimitViolation> {
        self.violation
    }

    /// Whether the FSM would switch on this sample (nothing changes).
    pub(super) fn would_switch(&self, input: &ControlInput<'_>) -> bool {
        let s = self.sensing.signals(input.q.as_slice(), input.qd.as_slice(), input.forces);
        self.fsm.would_switch(input.t, &s)
    }

    /// The law's command (before limits) and `z'`, with `z + offset`.
    fn command(&self, input: &ControlInput<'_>, state: &[f64], z_dot: &mut [f64]) -> Vector4<f64> {
        self.command_held(input, state, &[], z_dot)
    }

    /// [`Self::command`] with the compensators held by the fractions `hold`
    /// ([`RobustControlLaw::evaluate_held`]).
    fn command_held(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        hold: &[f64],
        z_dot: &mut [f64],
    ) -> Vector4<f64> {
        let mut w = self.work.borrow_mut();
        let (work, refs) = &mut *w;
        let (rq, rest) = refs.split_at_mut(4);
        let (rqd, rqdd) = rest.split_at_mut(4);
        self.reference.sample(input.t, rq, rqd, rqdd);
        let te = input.external_torque_te();
        let mut z = [state[0] + self.z_offset[0], state[1] + self.z_offset[1]];
        let mut u = Vector4::zeros();
        self.with_gains(input.t, |gains| {
            if let Some(b) = &self.blend {
                for (j, zj) in z.iter_mut().enumerate() {
                    let error_rad = input.q[2 + j] - rq[2 + j];
                    *zj = blended_z(&b.from, gains, j, *zj, error_rad);
                }
            }
            self.law.evaluate_held(
                &super::robot_plant::AtPosture { model: &self.nominal, trig: input.trig },
                gains,
                input.q.as_slice(),
                input.qd.as_slice(),
                Desired { q: rq, qd: rqd, qdd: rqdd },
                &z,
                te.as_slice(),
                hold,
                u.as_mut_slice(),
                z_dot,
                work,
            );
        });
        u
    }

    /// The first limit `u` (unsaturated) or `q'` exceeds, by the policy.
    fn check_limits(
        &self,
        t_s: f64,
        u: &Vector4<f64>,
        q: &Vector4<f64>,
        qd: &Vector4<f64>,
    ) -> Option<LimitViolation> {
        let limits = self.physics.limits?;
        for (j, l) in limits.joints.iter().enumerate() {
            let v = |quantity, value: f64, limit| LimitViolation {
                t_s,
                joint: j,
                quantity,
                value,
                limit,
            };
            if let Some(e) = &l.envelope {
                if q[j] < e.angle_min_rad {
                    return Some(v(LimitQuantity::Angle, q[j], e.angle_min_rad));
                }
                if q[j] > e.angle_max_rad {
                    return Some(v(LimitQuantity::Angle, q[j], e.angle_max_rad));
                }
            }
            let (torque_cap, speed_cap) = l.caps_at(q[j]);
            if qd[j].abs() > speed_cap {
                return Some(v(LimitQuantity::Speed, qd[j].abs(), speed_cap));
            }
            if limits.policy == crate::physics::LimitPolicy::Infeasible {
                let drive = l.drive_torque(u[j], q[j]);
                if drive.abs() > torque_cap {
                    return Some(v(LimitQuantity::Torque, drive.abs(), torque_cap));
                }
                if (drive * qd[j]).abs() > l.peak_power_w {
                    return Some(v(LimitQuantity::Power, (drive * qd[j]).abs(), l.peak_power_w));
                }
            }
        }
        None
    }
}

impl ControlLaw for SwitchedController<'_> {
    fn state_dim(&self) -> usize {
        self.knee_drive_states().end
    }

    /// `z` on the impedance manifold `r = 0` for the initial error; the
    /// energy accumulators at zero.
    fn initial_state(&self, input: &ControlInput<'_>, state: &mut [f64]) {
        let (mut q, mut qd, mut qdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
        self.reference.sample(input.t, &mut q, &mut qd, &mut qdd);
        let gains = &self.gain_sets[self.fsm.state().index()];
        for j in 0..2 {
            let i = 2 + j;
            state[j] = self.law.z_on_manifold(gains, j, input.q[i] - q[i], input.qd[i] - qd[i])
                - self.z_offset[j];
        }
        state[KNEE_SPLIT_START..].fill(0.0);
        if let Some(drive) = &self.knee_drive {
            drive.initial_state(&mut state[self.knee_drive_states()]);
        }
    }

    fn torque(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> Vector4<f64> {
        let mut u = if self.physics.timing == ControllerTiming::Continuous {
            self.delivered(input, state, &mut state_dot[..2])
        } else {
            state_dot[..2].fill(0.0);
            self.held_u
        };
        if let Some(drive) = &self.knee_drive {
            let range = self.knee_drive_states();
            u[2] = drive.rates(input, &u, &state[range.clone()], &mut state_dot[range]);
        }
        if !self.physics.knee_energy_split {
            return u;
        }
        self.knee_split_rates(input, &u, &mut state_dot[KNEE_SPLIT_START..CONTROLLER_STATES]);
        u
    }

    /// Steps the FSM; at a switch carries `z` by the switch rule and records
    /// the command before and after; tracks the peak command and the limits.
    /// With sampled timing only the speed and angle limits are checked here
    /// (the FSM and the law run in [`SwitchedController::on_sample`]).
    fn after_step(&mut self, input: &ControlInput<'_>, state: &[f64]) -> ControlFlow<()> {
        if self.physics.timing == ControllerTiming::Continuous {
            self.update(input, state, None);
        } else if self.violation.is_none() && self.physics.limits.is_some() {
            self.violation = self.check_limits(input.t, &self.held_u, input.q, input.qd);
        }
        if self.violation.is_some() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }
}

impl SwitchedController<'_> {
    /// One tick of the sampled-data controller ([`ControllerTiming::Sampled`])
    /// at the sensed `input`: the FSM update (and a switch's carry of `z`),
    /// the new command, held from now to the next sample, and `z` advanced
    /// to the next sample by the step-invariant discretization of (5.14).
    /// `state` is the integrator's controller state (its `z` part stays
    /// constant between samples). Breaks when a drive limit is exceeded.
    /// Does nothing in continuous time.
    pub fn on_sample(&mut self, input: &ControlInput<'_>, state: &[f64]) -> ControlFlow<()> {
        let Some(period_s) = self.physics.timing.period_s() else {
            return ControlFlow::Continue(());
        };
        let (u, z_dot) = self.update(input, state, Some(self.held_u));
        self.held_u = u;
        let steps: [f64; 2] = self.with_gains(input.t, |gains| {
            [0, 1].map(|j| {
                crate::physics::zoh_step_factor(self.law.compensator(gains, j).0, period_s)
            })
        });
        for ((offset, &rate), step) in self.z_offset.iter_mut().zip(&z_dot).zip(steps) {
            *offset += step * rate;
        }
        if self.violation.is_some() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }

    /// The law's command with the drive limits applied (saturation and
    /// anti-windup) and `z'` of the delivered command.
    fn delivered(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        z_dot: &mut [f64],
    ) -> Vector4<f64> {
        let state_dot = z_dot;
        let mut u = self.command(input, state, &mut state_dot[..2]);
        if let Some(limits) = self.physics.limits
            && limits.policy == crate::physics::LimitPolicy::Saturate
        {
            if self.physics.anti_windup == AntiWindup::ConditionalIntegration {
                // Hold z_j while u_j is saturated and z_j' drives it further in.
                let mut hold = [0.0; 2];
                for (j, h) in hold.iter_mut().enumerate() {
                    let i = 2 + j;
                    let limit = &limits.joints[i];
                    let excess = u[i] - limit.saturate(u[i], input.q[i], input.qd[i]);
                    if excess * state_dot[j] < 0.0 {
                        let cap = limit.caps_at(input.q[i]).0;
                        *h = (excess.abs() / (ANTI_WINDUP_RAMP * cap)).min(1.0);
                    }
                }
                if hold.iter().any(|&h| h != 0.0) {
                    u = self.command_held(input, state, &hold, &mut state_dot[..2]);
                }
            }
            for j in 0..4 {
                u[j] = limits.joints[j].saturate(u[j], input.q[j], input.qd[j]);
            }
        }
        u
    }

    /// The knee energy split's accumulator rates for the delivered `u`.
    fn knee_split_rates(&self, input: &ControlInput<'_>, u: &Vector4<f64>, acc: &mut [f64]) {
        // Knee energy split: u3 = (M q'' + C q' + G + R)_3 + Te_3, Te = -J^T F.
        let qd3 = input.qd[2];
        let (jac, f) = (input.jacobians, input.forces);
        let te3 = -(jac.heel[(0, 2)] * f.heel.horizontal_n
            + jac.heel[(1, 2)] * f.heel.vertical_n
            + jac.toe[(0, 2)] * f.toe.horizontal_n
            + jac.toe[(1, 2)] * f.toe.vertical_n);
        let te3_vertical =
            -(jac.heel[(1, 2)] * f.heel.vertical_n + jac.toe[(1, 2)] * f.toe.vertical_n);
        if self.in_window {
            acc[..3].fill(0.0);
            acc[3] = -u[2] * qd3;
        } else {
            acc[0] = -(u[2] - te3) * qd3;
            acc[1] = -te3_vertical * qd3;
            acc[2] = -(te3 - te3_vertical) * qd3;
            acc[3] = 0.0;
        }
    }

    /// Steps the FSM; at a switch carries `z` by the switch rule and records
    /// the command before (`applied`, or the law's with the old gains) and
    /// after; tracks the peak command and the limits. Returns the delivered
    /// command with the FSM's state after the update and its `z'`.
    fn update(
        &mut self,
        input: &ControlInput<'_>,
        state: &[f64],
        applied: Option<Vector4<f64>>,
    ) -> (Vector4<f64>, [f64; 2]) {
        let mut scratch = [0.0; 2];
        let s = self.sensing.signals(input.q.as_slice(), input.qd.as_slice(), input.forces);
        let t = input.t;
        let switching = self.fsm.would_switch(t, &s);
        // A finished (or interrupted) blend: its `z` folded into the offset,
        // so the law sees the same `z` after, and the gains it had reached
        // kept as the next blend's start.
        let mut in_effect = None;
        if self.blend.as_ref().is_some_and(|b| switching || t >= b.end_s) {
            let gains = self.with_gains(t, GainSet::clone);
            if let Some(b) = self.blend.take() {
                let (mut rq, mut rqd, mut rqdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
                self.reference.sample(t, &mut rq, &mut rqd, &mut rqdd);
                for j in 0..2 {
                    let z = state[j] + self.z_offset[j];
                    let error_rad = input.q[2 + j] - rq[2 + j];
                    self.z_offset[j] = blended_z(&b.from, &gains, j, z, error_rad) - state[j];
                }
            }
            in_effect = Some(gains);
        }
        let u_now = if switching {
            let from = self.fsm.state();
            let u_before = match applied {
                Some(u) => u,
                None => self.delivered(input, state, &mut scratch),
            };
            let (mut rq, mut rqd, mut rqdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            self.reference.sample(t, &mut rq, &mut rqd, &mut rqdd);
            let old = in_effect.unwrap_or_else(|| self.gain_sets[from.index()].clone());
            self.fsm.update(t, &s);
            let to = self.fsm.state();
            if let crate::physics::SwitchRule::GainBlend { duration_us } = self.physics.switching {
                let end_s = t + f64::from(duration_us) * 1e-6;
                self.blend = Some(Blend { from: old.clone(), start_s: t, end_s });
            }
            let new = &self.gain_sets[to.index()];
            for j in 0..2 {
                let i = 2 + j;
                let z_before = state[j] + self.z_offset[j];
                let z_after = self.physics.switching.carry(
                    z_before,
                    old.impedance[j].inertia,
                    new.impedance[j].inertia,
                    old.lambda[i],
                    new.lambda[i],
                    input.q[i] - rq[i],
                );
                self.z_offset[j] = z_after - state[j];
            }
            let u_after = self.delivered(input, state, &mut scratch);
            self.window_until_s = t + self.physics.transient_window_s;
            self.in_window = self.physics.transient_window_s > 0.0;
            let mut acc = [0.0; 4];
            if self.physics.knee_energy_split {
                acc.copy_from_slice(&state[KNEE_SPLIT_START..CONTROLLER_STATES]);
            }
            self.switch_log.push(SwitchRecord {
                t_s: t,
                from,
                to,
                u_before: [u_before[0], u_before[1], u_before[2], u_before[3]],
                u_after: [u_after[0], u_after[1], u_after[2], u_after[3]],
                max_deviation_in_window: [0.0; 4],
                knee_accumulators_j: acc,
                window_end_s: t,
            });
            self.track_peaks(&u_after, input.q);
            u_after
        } else {
            self.fsm.update(t, &s);
            let u = self.delivered(input, state, &mut scratch);
            self.track_peaks(&u, input.q);
            if self.in_window
                && let Some(rec) = self.switch_log.last_mut()
            {
                for j in 0..4 {
                    let d = (u[j] - rec.u_before[j]).abs();
                    rec.max_deviation_in_window[j] = rec.max_deviation_in_window[j].max(d);
                }
                rec.window_end_s = t;
                // The window closes at the first step end past its length,
                // so no step straddles it (the step sequence is untouched).
                self.in_window = t < self.window_until_s;
            }
            u
        };
        let z_dot = scratch;
        if self.violation.is_none() && self.physics.limits.is_some() {
            let u = self.command(input, state, &mut scratch);
            self.violation = self.check_limits(t, &u, input.q, input.qd);
        }
        (u_now, z_dot)
    }
}

/// The compensator state the law sees during a [`SwitchRule::GainBlend`] from
/// gains `from` to the blended `gains`, for the integrated `z` and tracking
/// error `q~` of impedance joint `j`: `I (z / I_from + (Lambda_from - Lambda)
/// q~)`, which keeps `r = q~' + Lambda q~ + z / I` what it is with the
/// switch-instant gains while they move (the `r`-continuous carry of
/// [`SwitchRule::ContinuousR`], applied at every instant of the blend).
fn blended_z(from: &GainSet, gains: &GainSet, j: usize, z: f64, error_rad: f64) -> f64 {
    let i = 2 + j;
    crate::physics::SwitchRule::ContinuousR.carry(
        z,
        from.impedance[j].inertia,
        gains.impedance[j].inertia,
        from.lambda[i],
        gains.lambda[i],
        error_rad,
    )
}

/// `(1 - w) from + w to`, gain by gain, into `out` (the sets of one plant, so
/// of equal lengths); `w` in `[0, 1]`.
fn blend_gains_into(from: &GainSet, to: &GainSet, w: f64, out: &mut GainSet) {
    let mix = |a: f64, b: f64| a + w * (b - a);
    for ((o, a), b) in out.lambda.iter_mut().zip(&from.lambda).zip(&to.lambda) {
        *o = mix(*a, *b);
    }
    for ((o, a), b) in out.k.iter_mut().zip(&from.k).zip(&to.k) {
        *o = mix(*a, *b);
    }
    for ((o, a), b) in out.impedance.iter_mut().zip(&from.impedance).zip(&to.impedance) {
        o.inertia = mix(a.inertia, b.inertia);
        o.damping = mix(a.damping, b.damping);
        o.stiffness = mix(a.stiffness, b.stiffness);
    }
}

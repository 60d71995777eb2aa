//! The Chapter V closed loop: the hip robot (`hiprobot-dynamics`) with the
//! novel treadmill contact model (`contact`, Ch. IV) under the switched
//! robust tracking/impedance controller, over one stride of a reference.
//!
//! - [`Plant`] is implemented for [`RobotModel`] (4 joints, 12 parameters of
//!   Appendix I), so the generic [`crate::robust::ControlLaw`] drives it.
//! - [`TreadmillContact`] adapts [`contact::model::NovelModel`] (two filter
//!   states, eq. (4.7)) to the robot's [`GroundContact`] plug-in.
//! - [`SwitchedController`] is the robot's [`hiprobot_dynamics::simulate::ControlLaw`]:
//!   gains from the [`GaitStateMachine`]'s state, the FSM updated between
//!   integrator steps (never inside a stage), the ground forces seen as `T_e = -J^T F`
//!   (the quantity the plant sees).
//! - [`HipSensing`] maps the robot's coordinates to the FSM's signal
//!   conventions.

use std::cell::RefCell;
use std::ops::ControlFlow;

use contact::model::{FilterState, NovelModel, PointKinematics as ContactPointKinematics};
use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::contact::{ContactForce, FootForces, GroundContact};
use hiprobot_dynamics::kinematics::FootKinematics;
use hiprobot_dynamics::simulate::{ControlInput, ControlLaw as RobotControlLaw};
use nalgebra::{DMatrix, Vector4};

use crate::fsm::{GaitSignals, GaitState, GaitStateMachine, TransitionTable};
use crate::physics::{
    ANTI_WINDUP_RAMP, AntiWindup, LimitQuantity, LimitViolation, LoopPhysics, SwitchRecord,
};
use crate::plant::Plant;
use crate::reference::SampledReference;
use crate::robust::{ControlLaw, Desired, GainSet, LawWork};
use crate::sim::Reference;

impl Plant for RobotModel {
    fn dof(&self) -> usize {
        4
    }

    fn param_count(&self) -> usize {
        12
    }

    fn parameters(&self) -> &[f64] {
        &self.theta().0
    }

    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::zeros());
        m.copy_from(&t.mass);
    }

    fn coriolis_matrix(&self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::from_column_slice(qd));
        c.copy_from(&t.coriolis);
    }

    fn gravity(&self, q: &[f64], g: &mut [f64]) {
        let t = self.terms(&Vector4::from_column_slice(q), &Vector4::zeros());
        g.copy_from_slice(t.gravity.as_slice());
    }

    fn losses(&self, qd: &[f64], r: &mut [f64]) {
        r.copy_from_slice(self.loss(&Vector4::from_column_slice(qd)).as_slice());
    }

    fn regressor(&self, q: &[f64], qd: &[f64], v: &[f64], a: &[f64], y: &mut DMatrix<f64>) {
        let reg = RobotModel::regressor(
            self,
            &Vector4::from_column_slice(q),
            &Vector4::from_column_slice(qd),
            &Vector4::from_column_slice(v),
            &Vector4::from_column_slice(a),
        );
        y.copy_from(&reg);
    }
}

/// How the robot's coordinates map to the FSM's signals
/// ([`GaitSignals`] conventions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HipSensing {
    /// Added to `ankle_sign * q4` to get the thesis-convention ankle angle (rad).
    pub ankle_offset_rad: f64,
    /// Sign of `q4` in the thesis-convention ankle angle.
    pub ankle_sign: f64,
    /// Knee flexion velocity = `knee_flexion_sign * q3'`.
    pub knee_flexion_sign: f64,
}

impl HipSensing {
    /// The `hiprobot-dynamics` frame (x forward, z up, absolute angles
    /// counter-clockwise): the foot is level with the shank vertical at
    /// `q4 = +90°`; knee flexion (shank swinging back) decreases `q3`, so knee
    /// flexion velocity = `-q3'`. The FSM's ankle angle is `q4 - 180°`
    /// (neutral -90°).
    ///
    /// Caution, measured on the bundled CSU stride: in foot-flat stance the
    /// shank rolls forward (`q2 + q3` from -88° to -112°) while `q4` *rises*
    /// from 82° to 104°, i.e. dorsiflexion **increases** `q4`, and this angle
    /// becomes less negative with dorsiflexion (stance -98° .. -80°,
    /// push-off to -120°). Table XI's -100° middle -> late stance rule
    /// therefore fires on push-off plantarflexion, shortly before toe off,
    /// not at a dorsiflexion of 10°. (In a dorsiflexion-negative convention,
    /// `-q4`, this stride's reference peaks at -99.8°, just short of the
    /// threshold.) The mapping is kept as data so another convention can be
    /// chosen.
    pub fn robot_frame() -> Self {
        Self { ankle_offset_rad: -std::f64::consts::PI, ankle_sign: 1.0, knee_flexion_sign: -1.0 }
    }

    /// The FSM signals for a robot state and the ground forces on it.
    pub fn signals(&self, q: &[f64], qd: &[f64], forces: &FootForces) -> GaitSignals {
        GaitSignals {
            heel_load_n: forces.heel.vertical_n,
            toe_load_n: forces.toe.vertical_n,
            ankle_angle_rad: self.ankle_offset_rad + self.ankle_sign * q[3],
            knee_flexion_velocity_rad_s: self.knee_flexion_sign * qd[2],
        }
    }
}

/// The novel contact model (4.4)-(4.7) as the robot's ground: two internal
/// states, the filtered penetration rates of heel and toe (4.7).
///
/// An optional **heel leveling offset** (Thesis §4.4, the remedy for a
/// non-level marker set) lowers the heel contact point by a constant height:
/// the model sees the heel at `z_heel - offset`. On a marker set whose heel
/// marker sits above the toe marker in foot-flat stance (bundled CSU trial:
/// ~3 cm) one threshold for both points cannot load the heel; the Chapter IV
/// fit with the leveled heel can, and the plant must then use the same
/// leveled heel height, or the fitted parameters would describe another
/// foot. The shift is constant in world height, exactly the transformation
/// applied to the fitted data, so heel velocities are unchanged.
#[derive(Debug, Clone, Copy)]
pub struct TreadmillContact {
    model: NovelModel,
    heel_offset_m: f64,
}

impl TreadmillContact {
    /// Wraps a validated model. Heights are the robot's world `z` (same datum
    /// as `q1`), the frame the Chapter IV fit uses. No heel leveling.
    pub fn new(model: NovelModel) -> Self {
        Self { model, heel_offset_m: 0.0 }
    }

    /// The same contact with the heel contact point lowered by
    /// `heel_offset_m` (Thesis §4.4 leveling; see the type's docs). A negative
    /// offset raises it.
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`] if the offset is not finite.
    pub fn with_heel_offset(self, heel_offset_m: f64) -> Result<Self, crate::ControlError> {
        if !heel_offset_m.is_finite() {
            return Err(crate::ControlError::InvalidParameter {
                parameter: "heel_offset_m".into(),
                value: heel_offset_m,
                reason: "must be finite",
            });
        }
        Ok(Self { heel_offset_m, ..self })
    }

    /// The wrapped model.
    pub fn model(&self) -> &NovelModel {
        &self.model
    }

    /// The heel leveling offset (m): the model sees the heel this much lower.
    pub fn heel_offset_m(&self) -> f64 {
        self.heel_offset_m
    }

    fn points(&self, foot: &FootKinematics) -> (ContactPointKinematics, ContactPointKinematics) {
        let conv =
            |p: &hiprobot_dynamics::kinematics::PointKinematics, dz: f64| ContactPointKinematics {
                height_m: p.z_m - dz,
                vertical_velocity_m_per_s: p.vz_m_s,
                horizontal_velocity_m_per_s: p.vx_m_s,
            };
        (conv(&foot.heel, self.heel_offset_m), conv(&foot.toe, 0.0))
    }
}

impl GroundContact for TreadmillContact {
    fn state_dim(&self) -> usize {
        2
    }

    /// Steady state of the filters for the initial velocities.
    fn initial_state(&self, foot: &FootKinematics, state: &mut [f64]) {
        let (h, t) = self.points(foot);
        let s = NovelModel::steady_state(&h, &t);
        state[0] = s.heel_m_per_s;
        state[1] = s.toe_m_per_s;
    }

    fn forces(
        &self,
        _t: f64,
        foot: &FootKinematics,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> FootForces {
        let (h, t) = self.points(foot);
        let s = FilterState { heel_m_per_s: state[0], toe_m_per_s: state[1] };
        let f = self.model.forces(&s, &h, &t);
        let d = self.model.state_derivative(&s, &h, &t);
        state_dot[0] = d.heel_m_per_s;
        state_dot[1] = d.toe_m_per_s;
        FootForces {
            heel: ContactForce { horizontal_n: f.heel.horizontal_n, vertical_n: f.heel.vertical_n },
            toe: ContactForce { horizontal_n: f.toe.horizontal_n, vertical_n: f.toe.vertical_n },
        }
    }
}

/// Number of the controller's continuous states with the knee energy split:
/// `z` (2) and four accumulators ([`crate::physics::KneeEnergySplit`]).
pub const CONTROLLER_STATES: usize = 6;
/// First knee energy split accumulator among the controller's states.
pub const KNEE_SPLIT_START: usize = 2;
/// Absolute tolerance that takes a state out of the error norm.
const UNCONTROLLED_ATOL: f64 = 1e30;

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
#[derive(Debug)]
pub struct SwitchedController<'a> {
    law: ControlLaw,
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
    work: RefCell<(LawWork, [f64; 12])>,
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
        law: ControlLaw,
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
            work: RefCell::new((LawWork::new(4, 12), [0.0; 12])),
        })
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
    fn would_switch(&self, input: &ControlInput<'_>) -> bool {
        let s = self.sensing.signals(input.q.as_slice(), input.qd.as_slice(), input.forces);
        self.fsm.would_switch(input.t, &s)
    }

    /// The law's command (before limits) and `z'`, with `z + offset`.
    fn command(&self, input: &ControlInput<'_>, state: &[f64], z_dot: &mut [f64]) -> Vector4<f64> {
        self.command_held(input, state, &[], z_dot)
    }

    /// [`Self::command`] with the compensators held by the fractions `hold`
    /// ([`ControlLaw::evaluate_held`]).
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
        let z = [state[0] + self.z_offset[0], state[1] + self.z_offset[1]];
        let mut u = Vector4::zeros();
        self.law.evaluate_held(
            &self.nominal,
            &self.gain_sets[self.fsm.state().index()],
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

impl RobotControlLaw for SwitchedController<'_> {
    fn state_dim(&self) -> usize {
        if self.physics.knee_energy_split { CONTROLLER_STATES } else { KNEE_SPLIT_START }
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
    }

    fn torque(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> Vector4<f64> {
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
        if !self.physics.knee_energy_split {
            return u;
        }
        // Knee energy split: u3 = (M q'' + C q' + G + R)_3 + Te_3, Te = -J^T F.
        let qd3 = input.qd[2];
        let (jac, f) = (input.jacobians, input.forces);
        let te3 = -(jac.heel[(0, 2)] * f.heel.horizontal_n
            + jac.heel[(1, 2)] * f.heel.vertical_n
            + jac.toe[(0, 2)] * f.toe.horizontal_n
            + jac.toe[(1, 2)] * f.toe.vertical_n);
        let te3_vertical =
            -(jac.heel[(1, 2)] * f.heel.vertical_n + jac.toe[(1, 2)] * f.toe.vertical_n);
        let acc = &mut state_dot[KNEE_SPLIT_START..CONTROLLER_STATES];
        if self.in_window {
            acc[..3].fill(0.0);
            acc[3] = -u[2] * qd3;
        } else {
            acc[0] = -(u[2] - te3) * qd3;
            acc[1] = -te3_vertical * qd3;
            acc[2] = -(te3 - te3_vertical) * qd3;
            acc[3] = 0.0;
        }
        u
    }

    /// Steps the FSM; at a switch carries `z` by the switch rule and records
    /// the command before and after; tracks the peak command and the limits.
    fn after_step(&mut self, input: &ControlInput<'_>, state: &[f64]) -> ControlFlow<()> {
        let mut scratch = [0.0; CONTROLLER_STATES];
        let s = self.sensing.signals(input.q.as_slice(), input.qd.as_slice(), input.forces);
        let t = input.t;
        if self.fsm.would_switch(t, &s) {
            let from = self.fsm.state();
            let u_before = self.torque(input, state, &mut scratch);
            let (mut rq, mut rqd, mut rqdd) = ([0.0; 4], [0.0; 4], [0.0; 4]);
            self.reference.sample(t, &mut rq, &mut rqd, &mut rqdd);
            let old = self.gain_sets[from.index()].clone();
            self.fsm.update(t, &s);
            let to = self.fsm.state();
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
            let u_after = self.torque(input, state, &mut scratch);
            self.window_until_s = t + self.physics.transient_window_s;
            self.in_window = self.physics.transient_window_s > 0.0;
            let mut acc = [0.0; 4];
            if state.len() == CONTROLLER_STATES {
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
        } else {
            self.fsm.update(t, &s);
            let u = self.torque(input, state, &mut scratch);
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
        }
        if self.violation.is_none() && self.physics.limits.is_some() {
            let u = self.command(input, state, &mut scratch[..2]);
            self.violation = self.check_limits(t, &u, input.q, input.qd);
        }
        if self.violation.is_some() { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
    }
}

/// One recorded instant of [`simulate_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSample {
    /// Time (s).
    pub t_s: f64,
    /// q1..q4 (m, rad, rad, rad).
    pub q: [f64; 4],
    /// q1'..q4'.
    pub qd: [f64; 4],
    /// Control u1..u4 (N, N m, N m, N m).
    pub u: [f64; 4],
    /// Vertical ground force on the heel (N).
    pub heel_vertical_n: f64,
    /// Vertical ground force on the toe (N).
    pub toe_vertical_n: f64,
    /// Actuator work per joint since the start, `∫ u_i q_i' dt` (J).
    pub actuator_work_j: [f64; 4],
    /// FSM state.
    pub state: GaitState,
    /// The controller's knee energy split accumulators (J): robot dynamics,
    /// vertical ground force, horizontal ground force, switching windows.
    pub knee_split_j: [f64; 4],
}

/// How [`simulate_closed_loop`] integrates: ROS2 ([`ode::Ros2`]) with fixed
/// steps, or error-controlled ([`ode::AdaptiveRosenbrock`] with ROS2 or
/// ROS34PW2, [`Tolerances::method`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Integration {
    /// `substeps` equal ROS2 steps per record interval, a Jacobian every
    /// `jacobian_every` steps and at every FSM switch. Deterministic step
    /// sequence; the error is not controlled (a gain set whose fast modes
    /// the step does not resolve is simulated wrongly without notice).
    Fixed {
        /// Steps per record interval (>= 1).
        substeps: usize,
        /// Jacobian refresh period (steps, >= 1).
        jacobian_every: usize,
    },
    /// Error-controlled W-method steps (ROS2 unless
    /// [`Tolerances::method`] says otherwise): the local error of every
    /// state is held within its tolerance (see [`Tolerances`]), including
    /// the knee's work accumulator, so the energy term of (5.21) is as
    /// accurate as the tracking terms.
    Adaptive(Tolerances),
}

impl Integration {
    /// The default of Chapter V: [`Integration::Adaptive`] with
    /// [`Tolerances::chapter5`].
    pub fn chapter5() -> Self {
        Self::Adaptive(Tolerances::chapter5())
    }
}

/// The W-method of [`Integration::Adaptive`] (see [`ode::RosenbrockMethod`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Method {
    /// ROS2 (Verwer et al. 1999): second order, error estimate `O(h²)`.
    #[default]
    Ros2,
    /// ROS34PW2 (Rang & Angermann 2005): third order, error estimate
    /// `O(h³)`, four stages.
    Ros34pw2,
}

impl Method {
    fn ode(self) -> ode::RosenbrockMethod {
        match self {
            Method::Ros2 => ode::RosenbrockMethod::Ros2,
            Method::Ros34pw2 => ode::RosenbrockMethod::Ros34pw2,
        }
    }
}

/// Error tolerances of [`Integration::Adaptive`], per kind of state
/// (absolute, in the state's SI unit), the step limits and the method.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tolerances {
    /// Relative tolerance (all states).
    pub rtol: f64,
    /// Joint positions q1..q4 (m, rad).
    pub position: f64,
    /// Joint velocities (m/s, rad/s).
    pub velocity: f64,
    /// The knee's actuator work `∫ u3 q3' dt` (J): the (5.21) energy term.
    pub knee_energy_j: f64,
    /// The other energy accumulators (J): reported, not in the cost.
    pub other_energy_j: f64,
    /// Contact filter states (m/s) and controller states.
    pub auxiliary: f64,
    /// Largest step (s): bounds how late an FSM switch can be detected.
    pub max_step_s: f64,
    /// Step budget for one run (accepted + rejected); exceeding it is a
    /// failed simulation.
    pub max_steps: usize,
    /// Accepted steps a Jacobian is reused for.
    pub jacobian_every: usize,
    /// The W-method (absent from settings serialized before it existed:
    /// ROS2, what they were run with).
    #[serde(default)]
    pub method: Method,
    /// Locates FSM switches to within this time (s): a step after which
    /// the FSM would switch is undone and redone in steps of at most this
    /// size, and a step ends where the minimum dwell expires. `None` (the
    /// default, and for settings serialized before it existed): a switch
    /// is taken at the end of the step that crosses it, up to one step
    /// (`max_step_s`) late.
    #[serde(default)]
    pub switch_location_s: Option<f64>,
}

impl Tolerances {
    /// The Chapter V default: ROS34PW2 (third order) at a hundredth of
    /// [`Tolerances::ros2`] (q 1e-8 m/rad, q' 1e-6, knee work 1e-6 J, other
    /// energies 1e-5 J, auxiliary states 1e-6, rtol 1e-8), a Jacobian every
    /// 2 accepted steps, FSM switches located to 10 µs, steps up to 1 ms,
    /// at most 1 000 000 steps per stride.
    ///
    /// Chosen by the convergence study of `docs/chapter5.md` (`reproduce
    /// chapter5 --check-integration`), on the nine Table XIV/XVII baselines
    /// and the seed-1 optimum of the ROS2 run: knee energy within 0.0034 J
    /// of the converged value, where [`Tolerances::ros2`] leaves 0.032 J
    /// (and BBO-optimized gains up to 0.13 J, because BBO exploits what the
    /// tolerance leaves), in half its time (seed-1 optimum 7798 steps, 51 ms
    /// against 42 984 and 120 ms). ROS34PW2's error estimate is less
    /// pessimistic than ROS2's, so it needs tighter tolerances for the same
    /// accuracy; with a Jacobian reused for 8 steps an impact can hide in a
    /// stale `W` (`stride::integration_tests`); and its steps reach the
    /// 1 ms limit, so unlocated switches would be up to 1 ms late.
    pub fn chapter5() -> Self {
        Self {
            jacobian_every: 2,
            switch_location_s: Some(1e-5),
            ..Self::ros2().scaled(0.01).with_method(Method::Ros34pw2)
        }
    }

    /// The ROS2 setting of the previous Chapter V runs: q 1e-6 (m, rad), q'
    /// 1e-4, knee work 1e-4 J, other energies 1e-3 J, auxiliary states 1e-4,
    /// rtol 1e-6, steps up to 1 ms, at most 1 000 000 steps per stride, a
    /// Jacobian reused for up to 8 accepted steps, switches taken at step
    /// ends. Ten times looser, BBO-optimized gains had a knee energy
    /// 0.04-0.49 J away from the converged one; at these, the optimized
    /// gains of the ROS2 run were 0.005-0.13 J off (`docs/chapter5.md`).
    pub fn ros2() -> Self {
        Self {
            rtol: 1e-6,
            position: 1e-6,
            velocity: 1e-4,
            knee_energy_j: 1e-4,
            other_energy_j: 1e-3,
            auxiliary: 1e-4,
            max_step_s: 1e-3,
            max_steps: 1_000_000,
            jacobian_every: 8,
            method: Method::Ros2,
            switch_location_s: None,
        }
    }

    /// The same tolerances with another method.
    pub fn with_method(self, method: Method) -> Self {
        Self { method, ..self }
    }

    /// What a stride is integrated with again when ROS34PW2 fails with a
    /// step-size underflow: ROS2 at ten times these tolerances (for
    /// [`Tolerances::chapter5`]: [`Tolerances::ros2`] x 0.1, ROS2's setting
    /// of about the same accuracy), a Jacobian reused for 8 steps, the same
    /// step limits and switch location. ROS34PW2's embedded estimate can
    /// fail to pass a stance where the smoothed Coulomb friction's slip
    /// velocity sits in its steep region (seen on a perturbed plant:
    /// `docs/chapter5.md`); ROS2 passes it, and a failure of the integrator
    /// is not a divergence of the controller. `None` for ROS2 itself.
    pub fn ros2_fallback(self) -> Option<Self> {
        (self.method == Method::Ros34pw2).then(|| Self {
            method: Method::Ros2,
            jacobian_every: Self::ros2().jacobian_every,
            ..self.scaled(10.0)
        })
    }

    /// Every tolerance multiplied by `factor` (step limits unchanged).
    pub fn scaled(self, factor: f64) -> Self {
        Self {
            rtol: self.rtol * factor,
            position: self.position * factor,
            velocity: self.velocity * factor,
            knee_energy_j: self.knee_energy_j * factor,
            other_energy_j: self.other_energy_j * factor,
            auxiliary: self.auxiliary * factor,
            ..self
        }
    }

    /// The per-state absolute tolerances for a closed loop of `layout`.
    fn atol(&self, layout: &hiprobot_dynamics::simulate::StateLayout) -> Vec<f64> {
        use hiprobot_dynamics::simulate::StateLayout;
        (0..layout.dim())
            .map(|i| match i {
                0..4 => self.position,
                4..8 => self.velocity,
                i if i == StateLayout::ACTUATOR_WORK + 2 => self.knee_energy_j,
                i if i < StateLayout::ROBOT_LEN => self.other_energy_j,
                // The knee-split accumulators are outside the error norm:
                // their parts (the fed-forward ground load in the robot-dynamics
                // and friction parts) vary much faster than their sum, the
                // knee work, which is controlled; they follow its steps.
                i if layout.controller_len == CONTROLLER_STATES
                    && i >= layout.controller_start + KNEE_SPLIT_START =>
                {
                    UNCONTROLLED_ATOL
                }
                _ => self.auxiliary,
            })
            .collect()
    }
}

/// Integration and recording settings of [`simulate_closed_loop`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopSettings {
    /// Time between recorded samples (s); the integrator lands on every one.
    pub record_interval_s: f64,
    /// Number of record intervals (samples recorded: this + 1).
    pub records: usize,
    /// Fixed ROS2 steps or an error-controlled W-method.
    pub integration: Integration,
    /// Stop early (returning the samples so far) when q4 moves more than
    /// this between consecutive recorded samples: the thesis' divergence rule
    /// (§5.5), checked during the run so a diverged candidate costs little.
    pub stop_on_ankle_jump_rad: Option<f64>,
}

/// Integrator work of one [`simulate_closed_loop`] run.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopStats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (adaptive only).
    pub rejected_steps: usize,
    /// Right-hand-side evaluations (including Jacobian columns).
    pub rhs_calls: usize,
    /// Jacobian evaluations.
    pub jacobians: usize,
    /// Smallest accepted step (s).
    pub min_step_s: f64,
    /// The stride was integrated again with ROS2 after ROS34PW2 failed
    /// ([`Tolerances::ros2_fallback`]); the other fields count that run.
    #[serde(default)]
    pub fell_back_to_ros2: bool,
}

/// Simulates the robot `model` on `contact` under `controller` with a
/// linearly implicit W-method ([`ode::Ros2`], [`ode::AdaptiveRosenbrock`]) on
/// the `hiprobot-dynamics` closed-loop system (robot, contact states, energy
/// accumulators, compensator `z`), recording every
/// [`LoopSettings::record_interval_s`]. The FSM is updated after every
/// accepted step; an FSM switch refreshes the Jacobian. The Jacobian skips
/// the energy accumulators' columns (they feed nothing back, so those
/// columns are zero).
///
/// # Errors
/// [`crate::ControlError::Simulation`] when the state becomes non-finite
/// (divergence), the adaptive step budget runs out or the step collapses, or
/// a setting is invalid.
pub fn simulate_closed_loop<C: GroundContact>(
    model: &RobotModel,
    contact: &C,
    controller: &mut SwitchedController<'_>,
    t0_s: f64,
    q0: &Vector4<f64>,
    qd0: &Vector4<f64>,
    settings: &LoopSettings,
) -> Result<(Vec<LoopSample>, LoopStats), crate::ControlError> {
    use hiprobot_dynamics::simulate::{ClosedLoopSystem, SensedState, StateLayout};
    let sim_err = |t_s: f64, source: ode::OdeError| crate::ControlError::Simulation { t_s, source };
    let invalid = |parameter: &str, value: f64, reason| crate::ControlError::InvalidParameter {
        parameter: parameter.into(),
        value,
        reason,
    };
    let dt = settings.record_interval_s;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid("record_interval_s", dt, "must be finite and > 0"));
    }
    if let Integration::Fixed { substeps, jacobian_every } = settings.integration
        && (substeps == 0 || jacobian_every == 0)
    {
        return Err(invalid("substeps / jacobian_every", 0.0, "must be >= 1"));
    }
    if let Integration::Adaptive(Tolerances { switch_location_s: Some(tau), .. }) =
        settings.integration
        && !(tau.is_finite() && tau > 0.0)
    {
        return Err(invalid("switch_location_s", tau, "must be finite and > 0"));
    }
    let (mut y, layout) = {
        let sys = ClosedLoopSystem::new(model, contact, &*controller);
        let y = sys.initial_state(t0_s, q0, qd0).map_err(|e| {
            crate::ControlError::InvalidReference { reason: format!("initial state: {e}") }
        })?;
        (y, sys.layout())
    };
    // The controller's knee-split accumulators feed nothing back either.
    let split = if layout.controller_len == CONTROLLER_STATES {
        layout.controller_start + KNEE_SPLIT_START..layout.dim()
    } else {
        layout.dim()..layout.dim()
    };
    let columns: Vec<bool> =
        (0..layout.dim()).map(|i| layout.feeds_back(i) && !split.contains(&i)).collect();
    let mut out = Vec::with_capacity(settings.records + 1);
    let mut scratch = vec![0.0; layout.contact_len.max(layout.controller_len)];
    let (ce, ke) = (layout.controller_start, layout.dim());
    // Evaluates the controller's view at (t, y): forces, u; optionally steps the FSM.
    let mut observe = |t: f64,
                       y: &[f64],
                       controller: &mut SwitchedController<'_>,
                       step_fsm: bool,
                       record: bool| {
        let sensed =
            SensedState::at(model, contact, &layout, t, y, &mut scratch[..layout.contact_len]);
        let forces = sensed.forces;
        let input = sensed.input(t);
        let before = controller.fsm().state();
        if !step_fsm && !record {
            // A peek: would the FSM switch here?
            return (None, controller.would_switch(&input));
        }
        if step_fsm {
            let _ = controller.after_step(&input, &y[ce..ke]);
        }
        let sample = record.then(|| {
            let u = controller.torque(&input, &y[ce..ke], &mut scratch[..layout.controller_len]);
            let w = StateLayout::ACTUATOR_WORK;
            LoopSample {
                t_s: t,
                q: [y[0], y[1], y[2], y[3]],
                qd: [y[4], y[5], y[6], y[7]],
                u: [u[0], u[1], u[2], u[3]],
                heel_vertical_n: forces.heel.vertical_n,
                toe_vertical_n: forces.toe.vertical_n,
                actuator_work_j: [y[w], y[w + 1], y[w + 2], y[w + 3]],
                state: controller.fsm().state(),
                knee_split_j: if layout.controller_len == CONTROLLER_STATES {
                    let a = ce + KNEE_SPLIT_START;
                    [y[a], y[a + 1], y[a + 2], y[a + 3]]
                } else {
                    [0.0; 4]
                },
            }
        });
        (sample, controller.fsm().state() != before)
    };
    if let (Some(s), _) = observe(t0_s, &y, controller, false, true) {
        out.push(s);
    }
    // Pushes a recorded sample; true when the ankle rule says stop.
    let push = |out: &mut Vec<LoopSample>, s: LoopSample| {
        let jumped = match (settings.stop_on_ankle_jump_rad, out.last()) {
            (Some(max), Some(prev)) => (s.q[3] - prev.q[3]).abs() > max,
            _ => false,
        };
        out.push(s);
        jumped
    };
    let mut stats = LoopStats { min_step_s: f64::INFINITY, ..LoopStats::default() };
    match settings.integration {
        Integration::Fixed { substeps, jacobian_every } => {
            let mut stepper = ode::Ros2::new(y.len(), jacobian_every)
                .with_jacobian_columns(&columns)
                .map_err(|e| sim_err(t0_s, e))?;
            let h = dt / substeps as f64;
            'records: for k in 0..settings.records {
                for m in 0..substeps {
                    let t = t0_s + (k * substeps + m) as f64 * h;
                    {
                        let sys = ClosedLoopSystem::new(model, contact, &*controller);
                        stepper.step(&sys, t, &mut y, h).map_err(|e| sim_err(t, e))?;
                    }
                    let t_next = t0_s + (k * substeps + m + 1) as f64 * h;
                    let record = m + 1 == substeps;
                    let (sample, switched) = observe(t_next, &y, controller, true, record);
                    if switched {
                        stepper.invalidate();
                    }
                    if let Some(s) = sample
                        && push(&mut out, s)
                    {
                        break 'records;
                    }
                    if controller.violation().is_some() {
                        break 'records;
                    }
                }
            }
            stats.accepted_steps = out.len().saturating_sub(1) * substeps;
            stats.rhs_calls = stepper.rhs_calls();
            stats.jacobians = stepper.jacobian_evaluations();
            stats.min_step_s = h;
        }
        Integration::Adaptive(tol) => {
            // The integrator's RMS error norm averages over every state; the
            // knee-split accumulators contribute zero to it (tolerance
            // UNCONTROLLED_ATOL), so the tolerances are scaled by
            // sqrt(controlled / all) to keep the norm over the controlled
            // states, and the step sequence, what they give without them.
            let controlled = layout.dim() - split.len();
            let norm_scale = (controlled as f64 / layout.dim() as f64).sqrt();
            let atol: Vec<f64> = tol
                .atol(&layout)
                .into_iter()
                .map(|a| if a < UNCONTROLLED_ATOL { a * norm_scale } else { a })
                .collect();
            let options = ode::RosenbrockOptions {
                rtol: tol.rtol * norm_scale,
                atol,
                initial_step_s: (dt / 10.0).min(tol.max_step_s),
                max_step_s: tol.max_step_s,
                max_steps: tol.max_steps,
                jacobian_every: tol.jacobian_every,
            };
            let mut ros = {
                let sys = ClosedLoopSystem::new(model, contact, &*controller);
                ode::AdaptiveRosenbrock::new(&sys, t0_s, &y, tol.method.ode(), options)
                    .map_err(|e| sim_err(t0_s, e))?
                    .with_jacobian_columns(&columns)
                    .map_err(|e| sim_err(t0_s, e))?
            };
            // While a switch is being located: the end of the undone step.
            let mut locating_until: Option<f64> = None;
            'records: for k in 1..=settings.records {
                let t_record = t0_s + k as f64 * dt;
                while ros.t() < t_record {
                    let mut target = t_record;
                    if tol.switch_location_s.is_some() {
                        let dwell_end = controller.fsm().dwell_ends_at_s();
                        if dwell_end > ros.t() && dwell_end < target {
                            target = dwell_end;
                        }
                    }
                    {
                        let sys = ClosedLoopSystem::new(model, contact, &*controller);
                        let t = ros.t();
                        ros.step(&sys, target).map_err(|e| sim_err(t, e))?;
                    }
                    stats.min_step_s = stats.min_step_s.min(ros.last_step_s());
                    // (Once locating, steps are <= tau, or up to 1.1 tau when
                    // stretched to land on a record time: never undone again.)
                    if let Some(tau) = tol.switch_location_s
                        && locating_until.is_none()
                        && ros.last_step_s() > tau
                        && observe(ros.t(), ros.y(), controller, false, false).1
                    {
                        // The step crossed a switch: redo it in steps <= tau.
                        locating_until = Some(ros.t());
                        ros.undo_last_step();
                        ros.set_max_step_s(tau).map_err(|e| sim_err(ros.t(), e))?;
                        continue;
                    }
                    let record = ros.t() >= t_record;
                    let (sample, switched) = observe(ros.t(), ros.y(), controller, true, record);
                    if switched {
                        ros.invalidate_jacobian();
                    }
                    if let Some(until) = locating_until
                        && (switched || ros.t() >= until)
                    {
                        locating_until = None;
                        ros.set_max_step_s(tol.max_step_s).map_err(|e| sim_err(ros.t(), e))?;
                    }
                    if let Some(s) = sample
                        && push(&mut out, s)
                    {
                        break 'records;
                    }
                    if controller.violation().is_some() {
                        break 'records;
                    }
                }
            }
            stats.accepted_steps = ros.accepted_steps();
            stats.rejected_steps = ros.rejected_steps();
            stats.rhs_calls = ros.rhs_calls();
            stats.jacobians = ros.jacobian_evaluations();
        }
    }
    Ok((out, stats))
}

#[cfg(test)]
mod tests {
    //! The hip robot under the switched controller, in the air (no contact):
    //! with exact parameters the closed loop must follow a smooth reference to
    //! integration accuracy (passivity: r -> 0 and T_IC = 0), with ±10 %
    //! masses and inertias it must stay close (robust term).
    use hiprobot_dynamics::contact::NoContact;
    use hiprobot_dynamics::simulate::{Simulation, SimulationConfig};
    use hiprobot_dynamics::{HipRobotParams, SlideFriction};

    use super::*;
    use crate::robust::RobustTerm;
    use crate::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};

    use crate::stride::demo_trajectory as analytic;

    fn reference() -> SampledReference {
        let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        SampledReference::from_fn(times, analytic).unwrap()
    }

    fn model(scale: f64) -> RobotModel {
        let p = HipRobotParams::table_x_example().with_mass_scale(scale);
        RobotModel::new(p, SlideFriction::smoothed_default()).unwrap()
    }

    /// Max |q_j - q_d,j| over the run, per joint (ROS2 at `step_s`).
    fn run(truth: RobotModel, nominal: RobotModel, robust: RobustTerm, step_s: f64) -> [f64; 4] {
        let r = reference();
        let law = ControlLaw::new(4, 2, nominal.theta().0.to_vec(), robust).unwrap();
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
        let mut c = SwitchedController::new(
            law,
            nominal,
            gains.gain_sets(),
            &r,
            HipSensing::robot_frame(),
            TransitionTable::table_xi(),
            GaitState::SwingFlexion,
            0.0,
        )
        .unwrap();
        let a0 = analytic(0.0);
        let steps = (1.0 / step_s).round() as usize;
        let settings = LoopSettings {
            record_interval_s: step_s,
            records: steps,
            integration: Integration::Fixed { substeps: 1, jacobian_every: 1 },
            stop_on_ankle_jump_rad: None,
        };
        let (rec, _) = simulate_closed_loop(
            &truth,
            &NoContact,
            &mut c,
            0.0,
            &Vector4::from(a0[0]),
            &Vector4::from(a0[1]),
            &settings,
        )
        .unwrap();
        let mut worst = [0.0f64; 4];
        for s in &rec {
            let a = analytic(s.t_s);
            for j in 0..4 {
                worst[j] = worst[j].max((s.q[j] - a[0][j]).abs());
            }
        }
        worst
    }

    #[test]
    fn rk4_diverges_where_ros2_is_stable() {
        // Why the crate has its own stiff integrator: the same closed loop with
        // the hiprobot-dynamics RK4 loop blows up at h = 1 ms.
        let r = reference();
        let nominal = model(1.0);
        let law = ControlLaw::new(4, 2, nominal.theta().0.to_vec(), RobustTerm::off()).unwrap();
        let gains = SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap();
        let c = SwitchedController::new(
            law,
            nominal,
            gains.gain_sets(),
            &r,
            HipSensing::robot_frame(),
            TransitionTable::table_xi(),
            GaitState::SwingFlexion,
            0.0,
        )
        .unwrap();
        let a0 = analytic(0.0);
        let mut sim = Simulation::new(nominal, NoContact, c);
        let cfg = SimulationConfig { step_s: 1e-3, duration_s: 0.2, record_every: 1 };
        let res = sim.run(0.0, &Vector4::from(a0[0]), &Vector4::from(a0[1]), &cfg);
        assert!(matches!(res, Err(hiprobot_dynamics::DynamicsError::Integration(_))));
        let ros2 = run(nominal, nominal, RobustTerm::off(), 1e-3);
        assert!(ros2.iter().all(|e| *e < 1e-4), "{ros2:?}");
    }

    #[test]
    fn ros2_fallback_is_ros2_at_ten_times_the_tolerances() {
        let t = Tolerances::chapter5();
        let f = t.ros2_fallback().unwrap();
        assert_eq!(f.method, Method::Ros2);
        assert_eq!(f.jacobian_every, Tolerances::ros2().jacobian_every);
        assert!((f.knee_energy_j - 10.0 * t.knee_energy_j).abs() < 1e-18);
        assert!((f.position - Tolerances::ros2().scaled(0.1).position).abs() < 1e-18);
        assert_eq!(f.switch_location_s, t.switch_location_s);
        assert_eq!(f.max_step_s.to_bits(), t.max_step_s.to_bits());
        assert_eq!(Tolerances::ros2().ros2_fallback(), None);
    }

    #[test]
    fn tolerances_serialized_before_the_method_field_read_as_ros2() {
        let t = Tolerances::ros2().with_method(Method::Ros34pw2);
        let json = serde_json::to_value(t).unwrap();
        assert_eq!(serde_json::from_value::<Tolerances>(json.clone()).unwrap(), t);
        let mut old = json;
        old.as_object_mut().unwrap().remove("method");
        let read: Tolerances = serde_json::from_value(old).unwrap();
        assert_eq!(read, Tolerances::ros2());
        assert_eq!(read.method, Method::Ros2);
    }

    #[test]
    fn plant_impl_regressor_matches_dynamics() {
        let m = model(1.0);
        let (mut mm, mut cm, mut y) =
            (DMatrix::zeros(4, 4), DMatrix::zeros(4, 4), DMatrix::zeros(4, 12));
        let (mut g, mut r) = ([0.0; 4], [0.0; 4]);
        for k in 0..10 {
            let f = k as f64;
            let q = [0.9 + 0.01 * f, -1.4 + 0.1 * f, -0.6 + 0.07 * f, 1.5 - 0.05 * f];
            let qd = [0.1 * f.sin(), 1.0 - 0.2 * f, 0.5 * f.cos(), -0.3 + 0.1 * f];
            let v = [qd[1], qd[0], -qd[3], qd[2]];
            let a = [1.0 - f, 0.5 * f, 2.0, -1.0];
            m.mass_matrix(&q, &mut mm);
            m.coriolis_matrix(&q, &qd, &mut cm);
            m.gravity(&q, &mut g);
            m.losses(&qd, &mut r);
            Plant::regressor(&m, &q, &qd, &v, &a, &mut y);
            for i in 0..4 {
                let direct: f64 =
                    (0..4).map(|j| mm[(i, j)] * a[j] + cm[(i, j)] * v[j]).sum::<f64>()
                        + g[i]
                        + r[i];
                let via: f64 = (0..12).map(|p| y[(i, p)] * m.parameters()[p]).sum();
                approx::assert_relative_eq!(via, direct, max_relative = 1e-10, epsilon = 1e-9);
            }
        }
    }

    #[test]
    fn exact_model_in_the_air_tracks_to_integration_accuracy() {
        // Started on the reference with z on the manifold and T_IC = 0, the
        // closed loop stays on r = 0: errors are integration errors only, so
        // they are small at 1 ms and shrink like h^2 (ROS2 is second order).
        let robust = RobustTerm::relative_to(model(1.0).parameters(), 0.1).unwrap();
        let coarse = run(model(1.0), model(1.0), robust.clone(), 1e-3);
        let fine = run(model(1.0), model(1.0), robust, 2.5e-4);
        for j in 0..4 {
            assert!(coarse[j] < 5e-5, "joint {j}: max error {} at 1 ms", coarse[j]);
            assert!(
                fine[j] < coarse[j] / 8.0,
                "joint {j}: {} -> {} not second order",
                coarse[j],
                fine[j]
            );
        }
    }

    #[test]
    fn perturbed_masses_stay_close_with_the_robust_term() {
        // ±10 % on every mass and inertia; ρ = 10 % of |Θ0| covers it. The
        // errors must stay small (below 0.5 mrad / 0.5 mm) and the robust term
        // must cut the worst one at least fivefold (measured: 2.1e-3 -> 1.1e-4).
        // The Lyapunov argument bounds |r| as a whole, not each joint, so the
        // worst joint is compared (the slide, which carries the 52 kg).
        let worst = |e: &[f64; 4]| e.iter().copied().fold(0.0, f64::max);
        for scale in [0.9, 1.1] {
            let nominal = model(1.0);
            // The printed scalar form (5.19) with ρ = |ρ_k| and a narrow
            // deadzone ε = 1 (the default per-parameter form trades some of
            // this tracking for knee-energy fidelity; see the robust docs).
            let rho = RobustTerm::relative_to(nominal.parameters(), 0.1).unwrap().rho();
            let robust = RobustTerm::new(rho, 1.0).unwrap();
            let with = run(model(scale), nominal, robust, 1e-3);
            let without = run(model(scale), nominal, RobustTerm::off(), 1e-3);
            assert!(worst(&with) < 5e-4, "scale {scale}: {with:?}");
            assert!(
                worst(&with) < 0.2 * worst(&without),
                "scale {scale}: with {with:?} without {without:?}"
            );
        }
    }

    #[test]
    fn heel_offset_is_a_constant_shift_of_the_heel_height_only() {
        // The leveled contact at heel height z must give exactly the forces
        // and filter derivatives of the plain contact at z - offset, with the
        // toe untouched; a non-finite offset is a typed error.
        use contact::filter::DerivativeFilter;
        use contact::model::{Friction, NovelParams};
        let params = NovelParams { threshold_m: 0.05, ..NovelParams::table_ix_ab01_003() };
        let model =
            NovelModel::new(params, Friction::thesis(-1.0).unwrap(), DerivativeFilter::thesis())
                .unwrap();
        let plain = TreadmillContact::new(model);
        let offset = 0.0324;
        let leveled = plain.with_heel_offset(offset).unwrap();
        assert!((leveled.heel_offset_m() - offset).abs() < 1e-15);
        let point = |z: f64, vz: f64, vx: f64| hiprobot_dynamics::kinematics::PointKinematics {
            x_m: 0.1,
            z_m: z,
            vx_m_s: vx,
            vz_m_s: vz,
        };
        let state = [0.03, -0.02];
        for (zh, zt) in [(0.07, 0.045), (0.081, 0.06), (0.06, 0.049)] {
            let foot = FootKinematics { heel: point(zh, -0.2, -0.9), toe: point(zt, 0.1, -0.95) };
            let shifted = FootKinematics { heel: point(zh - offset, -0.2, -0.9), ..foot };
            let (mut d1, mut d2) = ([0.0; 2], [0.0; 2]);
            let a = leveled.forces(0.0, &foot, &state, &mut d1);
            let b = plain.forces(0.0, &shifted, &state, &mut d2);
            assert_eq!(a.heel, b.heel, "heel at {zh}");
            assert_eq!(a.toe, b.toe, "toe at {zt}");
            // Same arithmetic on the same numbers: equal to rounding (1e-12 m/s²).
            assert!(d1.iter().zip(&d2).all(|(a, b)| (a - b).abs() < 1e-12), "{d1:?} vs {d2:?}");
        }
        // The offset must matter: at zh = 0.07 the plain heel is above the
        // 0.05 m threshold (no force), the leveled one (0.0376 m) 12 mm below
        // it: 6752 N/m * 0.0124 m = 84 N.
        let foot = FootKinematics { heel: point(0.07, 0.0, 0.0), toe: point(0.1, 0.0, 0.0) };
        let mut d = [0.0; 2];
        assert!(plain.forces(0.0, &foot, &[0.0; 2], &mut d).heel.vertical_n.abs() < 1e-12);
        assert!(leveled.forces(0.0, &foot, &[0.0; 2], &mut d).heel.vertical_n > 50.0);
        assert!(matches!(
            plain.with_heel_offset(f64::NAN),
            Err(crate::ControlError::InvalidParameter { .. })
        ));
    }
}

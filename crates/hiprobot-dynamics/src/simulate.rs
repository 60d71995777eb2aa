//! Simulation of the hip robot over a stride: the closed-loop ODE (robot,
//! contact-law states, controller states, energy accumulators) integrated
//! with the shared `ode` crate's fixed-step RK4, a control callback, and a
//! record of everything a Chapter V cost needs.
//!
//! # State layout
//! `y = [q (4), q' (4), W_u (4), D_slide, D_hip, W_contact, A_u (4),
//! contact states, controller states]`, see [`StateLayout`]. The energy accumulators are
//! integrated with the same RK4 as the motion, so the energy balance
//!
//! ```text
//! E(t) - E(0) = sum_i W_u,i + W_contact - D_slide - D_hip
//! ```
//!
//! (E = kinetic + potential) closes to integration accuracy; the tests check
//! it. `W_u,i = int u_i q_i' dt` is the actuator work at joint `i` (positive
//! when the actuator delivers energy; at the knee, negative work is the
//! energy available for regeneration), `D_slide = int R(1) q1' dt >= 0`,
//! `D_hip = int Theta11 q2'^2 dt >= 0`, `W_contact = int Q_ext . q' dt`, and
//! `A_u,i = int max(0, -u_i q_i') dt` is the energy absorbed by actuator `i`
//! (its kink at zero power costs RK4 a little accuracy in that accumulator
//! only).
//!
//! # Order of evaluation in one right-hand side
//! kinematics → contact law (ground forces) → control law (sees the current
//! ground forces, like load cells) → forward dynamics. Discrete controller
//! logic (a finite state machine) runs between steps in
//! [`ControlLaw::after_step`], never inside a Runge–Kutta stage.
//!
//! For adaptive integration with event location (contact onset, FSM
//! switches), [`ClosedLoopSystem`] is an [`ode::OdeSystem`] usable with
//! `ode::solve_dopri5`.

use std::ops::ControlFlow;

use nalgebra::Vector4;

use crate::DynamicsError;
use crate::dynamics::{
    Acceleration, DynamicTerms, RobotModel, forward_dynamics_from_terms, potential_energy_from_trig,
};
use crate::ground::{FootForces, GroundContact, contact_power_w, generalized_contact_force};
use crate::kinematics::{FootJacobians, FootKinematics, LegTrig, foot_kinematics_from_trig};

/// What a control law sees at one instant.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions `q` (m, rad, rad, rad).
    pub q: &'a Vector4<f64>,
    /// Joint velocities `q'`.
    pub qd: &'a Vector4<f64>,
    /// Heel and toe kinematics.
    pub foot: &'a FootKinematics,
    /// Ground forces on heel and toe at this instant (N).
    pub forces: &'a FootForces,
    /// Heel and toe Jacobians (for `T_e = -(J_h^T F_h + J_t^T F_t)`).
    pub jacobians: &'a FootJacobians,
    /// Sines and cosines of the joint angles, already computed by the plant:
    /// a model-based controller can build its `M`, `C`, `G` or regressor
    /// from them without new trigonometric calls
    /// ([`crate::dynamics::DynamicTerms::from_trig`],
    /// [`crate::dynamics::regressor_from_trig`]).
    pub trig: &'a LegTrig,
}

/// What a controller sees at one closed-loop state `y`: `q`, `q'`, the
/// shared trigonometry, heel and toe kinematics and Jacobians, and the
/// ground forces. Built once per state by [`SensedState::at`] and lent as a
/// [`ControlInput`] by [`SensedState::input`]; the right-hand side, the
/// after-step hook and outside loops (a switched controller's own stepping)
/// all see the same quantities this way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensedState {
    /// Joint positions `q` (m, rad, rad, rad).
    pub q: Vector4<f64>,
    /// Joint velocities `q'`.
    pub qd: Vector4<f64>,
    /// Sines and cosines of the joint angles.
    pub trig: LegTrig,
    /// Heel and toe kinematics.
    pub foot: FootKinematics,
    /// Heel and toe Jacobians.
    pub jacobians: FootJacobians,
    /// Ground forces on heel and toe (N).
    pub forces: FootForces,
}

impl SensedState {
    /// Evaluates the kinematics of `model` and the forces of `contact` at
    /// `(t, y)` for a state laid out as `layout`; the contact law's state
    /// derivatives go to `contact_dot` (length `layout.contact_len`).
    pub fn at<C: GroundContact + ?Sized>(
        model: &RobotModel,
        contact: &C,
        layout: &StateLayout,
        t: f64,
        y: &[f64],
        contact_dot: &mut [f64],
    ) -> Self {
        let q = Vector4::new(y[0], y[1], y[2], y[3]);
        let qd = Vector4::new(y[4], y[5], y[6], y[7]);
        let trig = LegTrig::new(&q);
        let (foot, jacobians) = foot_kinematics_from_trig(model.params(), &q, &qd, &trig);
        let forces = contact.forces(
            t,
            &foot,
            &y[layout.contact_start..layout.controller_start],
            contact_dot,
        );
        Self { q, qd, trig, foot, jacobians, forces }
    }

    /// The controller's view at time `t`.
    pub fn input(&self, t: f64) -> ControlInput<'_> {
        ControlInput {
            t,
            q: &self.q,
            qd: &self.qd,
            foot: &self.foot,
            forces: &self.forces,
            jacobians: &self.jacobians,
            trig: &self.trig,
        }
    }
}

impl ControlInput<'_> {
    /// The thesis' `T_e` of (5.3) at this instant (the quantity the plant
    /// sees, with `T_e = -Q_ext`).
    pub fn external_torque_te(&self) -> Vector4<f64> {
        -generalized_contact_force(self.jacobians, self.forces)
    }
}

/// A control law producing the actuator forces/torques `u` of (5.3).
pub trait ControlLaw {
    /// Number of continuous controller states (e.g. the impedance
    /// compensator `z` of (5.14)).
    fn state_dim(&self) -> usize {
        0
    }

    /// Initial controller states (default: zeros).
    fn initial_state(&self, input: &ControlInput<'_>, state: &mut [f64]) {
        let _ = input;
        state.fill(0.0);
    }

    /// `u = (F1, tau2, tau3, tau4)` (N, N m, N m, N m) and the controller
    /// state derivatives (written into `state_dot`). Called at every
    /// Runge–Kutta stage: must be a pure function of its arguments.
    fn torque(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> Vector4<f64>;

    /// Whether [`ControlLaw::after_step`] does anything; `false` lets the
    /// simulation skip building its input after every step (default `true`).
    fn has_after_step(&self) -> bool {
        true
    }

    /// Discrete update after every accepted step (FSM switching, divergence
    /// checks). Returning [`ControlFlow::Break`] ends the simulation early.
    fn after_step(&mut self, input: &ControlInput<'_>, state: &[f64]) -> ControlFlow<()> {
        let _ = (input, state);
        ControlFlow::Continue(())
    }
}

impl<T: ControlLaw + ?Sized> ControlLaw for &mut T {
    fn state_dim(&self) -> usize {
        (**self).state_dim()
    }
    fn initial_state(&self, input: &ControlInput<'_>, state: &mut [f64]) {
        (**self).initial_state(input, state);
    }
    fn torque(
        &self,
        input: &ControlInput<'_>,
        state: &[f64],
        state_dot: &mut [f64],
    ) -> Vector4<f64> {
        (**self).torque(input, state, state_dot)
    }
    fn has_after_step(&self) -> bool {
        (**self).has_after_step()
    }
    fn after_step(&mut self, input: &ControlInput<'_>, state: &[f64]) -> ControlFlow<()> {
        (**self).after_step(input, state)
    }
}

/// No actuation (`u = 0`): a passive robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ZeroTorque;

impl ControlLaw for ZeroTorque {
    fn has_after_step(&self) -> bool {
        false
    }
    fn torque(&self, _: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4<f64> {
        Vector4::zeros()
    }
}

/// A stateless control law from a closure `f(input) -> u`.
#[derive(Debug, Clone, Copy)]
pub struct ControlFn<F>(pub F);

impl<F: Fn(&ControlInput<'_>) -> Vector4<f64>> ControlLaw for ControlFn<F> {
    fn has_after_step(&self) -> bool {
        false
    }
    fn torque(&self, input: &ControlInput<'_>, _: &[f64], _: &mut [f64]) -> Vector4<f64> {
        (self.0)(input)
    }
}

/// Indices of the parts of the closed-loop state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct StateLayout {
    /// First contact-law state.
    pub contact_start: usize,
    /// Number of contact-law states.
    pub contact_len: usize,
    /// First controller state.
    pub controller_start: usize,
    /// Number of controller states.
    pub controller_len: usize,
}

impl StateLayout {
    /// `q` occupies `0..4`.
    pub const Q: usize = 0;
    /// `q'` occupies `4..8`.
    pub const QD: usize = 4;
    /// Actuator work per joint `W_u` occupies `8..12` (J).
    pub const ACTUATOR_WORK: usize = 8;
    /// Slide friction dissipation (J).
    pub const SLIDE_LOSS: usize = 12;
    /// Hip damping dissipation (J).
    pub const HIP_LOSS: usize = 13;
    /// Work done by the ground (J).
    pub const CONTACT_WORK: usize = 14;
    /// Energy absorbed by each actuator, `int max(0, -u_i q_i') dt`, occupies
    /// `15..19` (J).
    pub const ABSORBED_WORK: usize = 15;
    /// Number of robot and energy states.
    pub const ROBOT_LEN: usize = 19;

    fn new(contact_len: usize, controller_len: usize) -> Self {
        Self {
            contact_start: Self::ROBOT_LEN,
            contact_len,
            controller_start: Self::ROBOT_LEN + contact_len,
            controller_len,
        }
    }

    /// Total state dimension.
    pub fn dim(&self) -> usize {
        self.controller_start + self.controller_len
    }

    /// Whether any right-hand side depends on state `index`. The energy
    /// accumulators (`8..19`) are pure outputs: their columns of the
    /// Jacobian `df/dy` are identically zero, so an implicit integrator can
    /// skip them when it differentiates numerically.
    pub fn feeds_back(&self, index: usize) -> bool {
        !(Self::ACTUATOR_WORK..Self::ROBOT_LEN).contains(&index) && index < self.dim()
    }
}

/// Everything computed at one state (one right-hand side evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateEvaluation {
    /// Heel and toe kinematics.
    pub foot: FootKinematics,
    /// Ground forces (N).
    pub forces: FootForces,
    /// Generalized contact force `Q_ext` (N, N m, N m, N m).
    pub q_ext: Vector4<f64>,
    /// Actuator input `u`.
    pub u: Vector4<f64>,
    /// Accelerations and the applied slide friction.
    pub acceleration: Acceleration,
    /// Potential energy at this state (J).
    pub potential_energy_j: f64,
    /// Kinetic energy at this state (J).
    pub kinetic_energy_j: f64,
}

/// The closed-loop system (robot + contact law + control law) as an
/// [`ode::OdeSystem`].
#[derive(Debug)]
pub struct ClosedLoopSystem<'a, C: ?Sized, K: ?Sized> {
    model: &'a RobotModel,
    contact: &'a C,
    controller: &'a K,
    layout: StateLayout,
}

impl<'a, C: GroundContact + ?Sized, K: ControlLaw + ?Sized> ClosedLoopSystem<'a, C, K> {
    /// Wraps the three parts.
    pub fn new(model: &'a RobotModel, contact: &'a C, controller: &'a K) -> Self {
        let layout = StateLayout::new(contact.state_dim(), controller.state_dim());
        Self { model, contact, controller, layout }
    }

    /// Where each part lives in the state vector.
    pub fn layout(&self) -> StateLayout {
        self.layout
    }

    /// Builds the initial state from `q0`, `q0'` at time `t0`: energy
    /// accumulators zero, contact and controller states from their
    /// `initial_state`.
    ///
    /// # Errors
    /// [`DynamicsError::NonFiniteInput`] for a non-finite `q0` or `qd0`.
    pub fn initial_state(
        &self,
        t0: f64,
        q0: &Vector4<f64>,
        qd0: &Vector4<f64>,
    ) -> Result<Vec<f64>, DynamicsError> {
        check_finite("q0", q0.as_slice())?;
        check_finite("qd0", qd0.as_slice())?;
        let mut y = vec![0.0; self.layout.dim()];
        y[0..4].copy_from_slice(q0.as_slice());
        y[4..8].copy_from_slice(qd0.as_slice());
        let t = LegTrig::new(q0);
        let (foot, jac) = foot_kinematics_from_trig(self.model.params(), q0, qd0, &t);
        let (cs, ce) = (self.layout.contact_start, self.layout.controller_start);
        self.contact.initial_state(&foot, &mut y[cs..ce]);
        let mut scratch = vec![0.0; self.layout.contact_len];
        let forces = self.contact.forces(t0, &foot, &y[cs..ce], &mut scratch);
        let input = ControlInput {
            t: t0,
            q: q0,
            qd: qd0,
            foot: &foot,
            forces: &forces,
            jacobians: &jac,
            trig: &t,
        };
        let ke = self.layout.dim();
        self.controller.initial_state(&input, &mut y[ce..ke]);
        Ok(y)
    }

    /// Evaluates kinematics, contact, control and dynamics at `(t, y)`,
    /// writing the contact and controller state derivatives into
    /// `aux_dot` (length `contact_len + controller_len`).
    #[inline]
    fn evaluate_into(&self, t: f64, y: &[f64], aux_dot: &mut [f64]) -> StateEvaluation {
        let params = self.model.params();
        let l = &self.layout;
        let (contact_dot, controller_dot) = aux_dot.split_at_mut(l.contact_len);
        let sensed = SensedState::at(self.model, self.contact, l, t, y, contact_dot);
        let SensedState { q, qd, trig, foot, forces, .. } = sensed;
        let q_ext = generalized_contact_force(&sensed.jacobians, &forces);
        let u = self.controller.torque(
            &sensed.input(t),
            &y[l.controller_start..l.dim()],
            controller_dot,
        );
        let theta = self.model.theta();
        let terms = DynamicTerms::from_trig(theta, params.gravity_z_m_per_s2, &trig, &qd);
        let acceleration = forward_dynamics_from_terms(
            theta,
            self.model.friction(),
            &q,
            &qd,
            &terms,
            &(u + q_ext),
        )
        .unwrap_or(Acceleration {
            qdd: Vector4::repeat(f64::NAN),
            slide_friction_n: f64::NAN,
            stuck: false,
        });
        StateEvaluation {
            foot,
            forces,
            q_ext,
            u,
            acceleration,
            potential_energy_j: potential_energy_from_trig(
                theta,
                params.gravity_z_m_per_s2,
                q[0],
                &trig,
            ),
            kinetic_energy_j: 0.5 * qd.dot(&(terms.mass * qd)),
        }
    }

    /// Evaluates everything at `(t, y)` without keeping state derivatives.
    pub fn evaluate(&self, t: f64, y: &[f64]) -> StateEvaluation {
        let mut aux = vec![0.0; self.layout.contact_len + self.layout.controller_len];
        self.evaluate_into(t, y, &mut aux)
    }
}

impl<C: GroundContact + ?Sized, K: ControlLaw + ?Sized> ode::OdeSystem
    for ClosedLoopSystem<'_, C, K>
{
    fn dim(&self) -> usize {
        self.layout.dim()
    }

    #[inline]
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let (robot_dot, aux_dot) = dydt.split_at_mut(StateLayout::ROBOT_LEN);
        let e = self.evaluate_into(t, y, aux_dot);
        let qdd = e.acceleration.qdd;
        robot_dot[0..4].copy_from_slice(&y[4..8]);
        robot_dot[4..8].copy_from_slice(qdd.as_slice());
        for i in 0..4 {
            let power = e.u[i] * y[4 + i];
            robot_dot[StateLayout::ACTUATOR_WORK + i] = power;
            robot_dot[StateLayout::ABSORBED_WORK + i] = (-power).max(0.0);
        }
        robot_dot[StateLayout::SLIDE_LOSS] = e.acceleration.slide_friction_n * y[4];
        robot_dot[StateLayout::HIP_LOSS] = self.model.theta().0[10] * y[5] * y[5];
        robot_dot[StateLayout::CONTACT_WORK] = contact_power_w(&e.foot, &e.forces);
    }
}

/// Step size, duration and recording of a simulation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationConfig {
    /// RK4 step (s); the duration is split into equal steps no longer than
    /// this.
    pub step_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Record one sample every this many steps (>= 1); the first and last
    /// states are always recorded.
    pub record_every: usize,
}

impl SimulationConfig {
    /// One stride of `duration_s` at a 1 ms RK4 step (the thesis' data are
    /// sampled at 100-120 Hz; 1 ms resolves the contact springs of Table VI
    /// and VIII, period >= 2 pi sqrt(1 kg / 50 kN/m) ~ 28 ms, with ~30 steps
    /// per period), recording every step.
    pub fn stride(duration_s: f64) -> Self {
        Self { step_s: 1e-3, duration_s, record_every: 1 }
    }

    fn validate(&self) -> Result<(), DynamicsError> {
        if !(self.step_s.is_finite() && self.step_s > 0.0) {
            return Err(DynamicsError::InvalidParameter {
                parameter: "step_s",
                value: self.step_s,
                reason: "must be finite and > 0",
            });
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(DynamicsError::InvalidParameter {
                parameter: "duration_s",
                value: self.duration_s,
                reason: "must be finite and > 0",
            });
        }
        if self.record_every == 0 {
            return Err(DynamicsError::InvalidParameter {
                parameter: "record_every",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(())
    }
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Joint positions (m, rad, rad, rad).
    pub q: [f64; 4],
    /// Joint velocities.
    pub qd: [f64; 4],
    /// Joint accelerations.
    pub qdd: [f64; 4],
    /// Actuator input `u` (N, N m, N m, N m).
    pub u: [f64; 4],
    /// Ground forces on heel and toe (N).
    pub forces: FootForces,
    /// Heel and toe kinematics.
    pub foot: FootKinematics,
    /// Heel in contact (vertical ground force > 0).
    pub heel_contact: bool,
    /// Toe in contact (vertical ground force > 0).
    pub toe_contact: bool,
    /// Karnopp slide friction in its stick branch.
    pub slide_stuck: bool,
    /// Actuator work per joint since the start, `int u_i q_i' dt` (J):
    /// net energy delivered by the actuator to the joint.
    pub actuator_work_j: [f64; 4],
    /// Energy absorbed by each actuator since the start,
    /// `int max(0, -u_i q_i') dt` (J): at the knee, the energy available for
    /// regeneration (thesis Delta E3 is the net `-actuator_work_j[2]`).
    pub absorbed_work_j: [f64; 4],
    /// Slide friction dissipation since the start (J).
    pub slide_friction_loss_j: f64,
    /// Hip damping dissipation since the start (J).
    pub hip_damping_loss_j: f64,
    /// Work done by the ground since the start (J).
    pub contact_work_j: f64,
    /// Kinetic energy (J).
    pub kinetic_energy_j: f64,
    /// Potential energy (J).
    pub potential_energy_j: f64,
}

impl Sample {
    /// Joint power `u_i q_i'` (W).
    pub fn joint_power_w(&self) -> [f64; 4] {
        [0, 1, 2, 3].map(|i| self.u[i] * self.qd[i])
    }

    /// Mechanical energy (J).
    pub fn mechanical_energy_j(&self) -> f64 {
        self.kinetic_energy_j + self.potential_energy_j
    }
}

/// The outcome of [`Simulation::run`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimulationRecord {
    /// Recorded samples, in time order.
    pub samples: Vec<Sample>,
    /// RK4 steps taken.
    pub steps: usize,
    /// Step actually used (s).
    pub step_s: f64,
    /// Whether the controller ended the run early ([`ControlLaw::after_step`]).
    pub stopped_by_controller: bool,
    /// Final full state vector (layout [`StateLayout`]).
    pub final_state: Vec<f64>,
    /// Where each part lives in a state vector.
    pub layout: StateLayout,
    /// The full state at every sample, row after row (`samples.len()` rows
    /// of `layout.dim()`): contact-law and controller states included.
    pub state_history: Vec<f64>,
}

impl SimulationRecord {
    /// The full state vector at sample `k` (`None` past the end).
    pub fn state(&self, k: usize) -> Option<&[f64]> {
        let n = self.layout.dim();
        self.state_history.get(k * n..(k + 1) * n)
    }

    /// The contact law's internal states at sample `k`.
    pub fn contact_states(&self, k: usize) -> Option<&[f64]> {
        let l = self.layout;
        self.state(k).map(|y| &y[l.contact_start..l.controller_start])
    }

    /// The controller's continuous states at sample `k`.
    pub fn controller_states(&self, k: usize) -> Option<&[f64]> {
        let l = self.layout;
        self.state(k).map(|y| &y[l.controller_start..l.dim()])
    }

    /// Energy balance residual at the last sample (J):
    /// `E(t) - E(0) - (sum W_u + W_contact - D_slide - D_hip)`; zero up to
    /// integration error.
    pub fn energy_balance_residual_j(&self) -> f64 {
        match (self.samples.first(), self.samples.last()) {
            (Some(a), Some(b)) => {
                let inflow = b.actuator_work_j.iter().sum::<f64>() + b.contact_work_j
                    - b.slide_friction_loss_j
                    - b.hip_damping_loss_j;
                b.mechanical_energy_j() - a.mechanical_energy_j() - inflow
            }
            _ => 0.0,
        }
    }
}

/// A robot, a ground, and a controller, ready to simulate.
#[derive(Debug, Clone)]
pub struct Simulation<C, K> {
    model: RobotModel,
    contact: C,
    controller: K,
}

impl<C: GroundContact, K: ControlLaw> Simulation<C, K> {
    /// Bundles the parts.
    ///
    /// # Example
    /// ```
    /// use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
    /// use hiprobot_dynamics::ground::NoContact;
    /// use hiprobot_dynamics::simulate::{Simulation, SimulationConfig, ZeroTorque};
    /// use nalgebra::Vector4;
    /// let model = RobotModel::new(HipRobotParams::table_x_example(), SlideFriction::smoothed_default())?;
    /// let mut sim = Simulation::new(model, NoContact, ZeroTorque);
    /// let q0 = Vector4::new(1.0, -1.4, 0.2, 1.6);
    /// let rec = sim.run(0.0, &q0, &Vector4::zeros(), &SimulationConfig::stride(0.2))?;
    /// // Released in the air, the robot falls toward the treadmill.
    /// assert!(rec.samples.last().map_or(false, |s| s.q[0] < q0[0] - 0.1));
    /// # Ok::<(), hiprobot_dynamics::DynamicsError>(())
    /// ```
    pub fn new(model: RobotModel, contact: C, controller: K) -> Self {
        Self { model, contact, controller }
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The contact law.
    pub fn contact(&self) -> &C {
        &self.contact
    }

    /// The controller (e.g. to read its FSM history after a run).
    pub fn controller(&self) -> &K {
        &self.controller
    }

    /// Mutable access to the controller (e.g. to reset it between runs).
    pub fn controller_mut(&mut self) -> &mut K {
        &mut self.controller
    }

    /// Returns the parts.
    pub fn into_parts(self) -> (RobotModel, C, K) {
        (self.model, self.contact, self.controller)
    }

    /// Simulates from `(q0, q0')` at `t0` for `config.duration_s` with RK4.
    ///
    /// # Errors
    /// [`DynamicsError::InvalidParameter`] for a bad config,
    /// [`DynamicsError::NonFiniteInput`] for non-finite initial conditions,
    /// [`DynamicsError::Integration`] when the state becomes non-finite (a
    /// diverging simulation, e.g. a controller returning NaN).
    pub fn run(
        &mut self,
        t0: f64,
        q0: &Vector4<f64>,
        qd0: &Vector4<f64>,
        config: &SimulationConfig,
    ) -> Result<SimulationRecord, DynamicsError> {
        config.validate()?;
        if !t0.is_finite() {
            return Err(DynamicsError::NonFiniteInput { what: "t0", index: 0, value: t0 });
        }
        let steps = ((config.duration_s / config.step_s) * (1.0 - 1e-9)).ceil().max(1.0) as usize;
        let h = config.duration_s / steps as f64;
        let (mut y, layout) = {
            let system = ClosedLoopSystem::new(&self.model, &self.contact, &self.controller);
            (system.initial_state(t0, q0, qd0)?, system.layout())
        };
        let dim = y.len();
        let mut stepper = ode::Rk4::new(dim);
        let mut samples = Vec::with_capacity(steps / config.record_every + 2);
        let mut state_history = Vec::with_capacity((steps / config.record_every + 2) * dim);
        let mut aux = vec![0.0; dim - StateLayout::ROBOT_LEN];
        {
            let system = ClosedLoopSystem::new(&self.model, &self.contact, &self.controller);
            samples.push(record(&system, t0, &y, &mut aux));
            state_history.extend_from_slice(&y);
        }
        let mut stopped_by_controller = false;
        let mut taken = 0;
        for n in 0..steps {
            let t = t0 + n as f64 * h;
            let t_next = t0 + (n + 1) as f64 * h;
            {
                let system = ClosedLoopSystem::new(&self.model, &self.contact, &self.controller);
                stepper.step(&system, t, &mut y, h)?;
            }
            taken = n + 1;
            let flow = if self.controller.has_after_step() {
                after_step(&self.model, &self.contact, &mut self.controller, t_next, &y)
            } else {
                ControlFlow::Continue(())
            };
            let last = n + 1 == steps || flow.is_break();
            if last || (n + 1) % config.record_every == 0 {
                let system = ClosedLoopSystem::new(&self.model, &self.contact, &self.controller);
                samples.push(record(&system, t_next, &y, &mut aux));
                state_history.extend_from_slice(&y);
            }
            if flow.is_break() {
                stopped_by_controller = true;
                break;
            }
        }
        Ok(SimulationRecord {
            samples,
            steps: taken,
            step_s: h,
            stopped_by_controller,
            final_state: y,
            layout,
            state_history,
        })
    }
}

fn after_step<C: GroundContact, K: ControlLaw>(
    model: &RobotModel,
    contact: &C,
    controller: &mut K,
    t: f64,
    y: &[f64],
) -> ControlFlow<()> {
    let layout = StateLayout::new(contact.state_dim(), controller.state_dim());
    // Contact state derivatives are not needed here; a small stack buffer
    // covers the usual two filter states, larger laws use the heap.
    let mut small = [0.0; 8];
    let mut big = Vec::new();
    let scratch: &mut [f64] = if layout.contact_len <= small.len() {
        &mut small[..layout.contact_len]
    } else {
        big.resize(layout.contact_len, 0.0);
        &mut big
    };
    let sensed = SensedState::at(model, contact, &layout, t, y, scratch);
    controller.after_step(&sensed.input(t), &y[layout.controller_start..layout.dim()])
}

fn record<C: GroundContact + ?Sized, K: ControlLaw + ?Sized>(
    system: &ClosedLoopSystem<'_, C, K>,
    t: f64,
    y: &[f64],
    aux: &mut [f64],
) -> Sample {
    let e = system.evaluate_into(t, y, aux);
    let a = |i: usize| [y[i], y[i + 1], y[i + 2], y[i + 3]];
    Sample {
        t,
        q: a(0),
        qd: a(4),
        qdd: [
            e.acceleration.qdd[0],
            e.acceleration.qdd[1],
            e.acceleration.qdd[2],
            e.acceleration.qdd[3],
        ],
        u: [e.u[0], e.u[1], e.u[2], e.u[3]],
        forces: e.forces,
        foot: e.foot,
        heel_contact: e.forces.heel.vertical_n > 0.0,
        toe_contact: e.forces.toe.vertical_n > 0.0,
        slide_stuck: e.acceleration.stuck,
        actuator_work_j: a(StateLayout::ACTUATOR_WORK),
        absorbed_work_j: a(StateLayout::ABSORBED_WORK),
        slide_friction_loss_j: y[StateLayout::SLIDE_LOSS],
        hip_damping_loss_j: y[StateLayout::HIP_LOSS],
        contact_work_j: y[StateLayout::CONTACT_WORK],
        kinetic_energy_j: e.kinetic_energy_j,
        potential_energy_j: e.potential_energy_j,
    }
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), DynamicsError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(DynamicsError::NonFiniteInput { what, index, value: v[index] }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests;

//! How the closed loop is integrated: fixed ROS2 steps or error control.

use super::controller::UNCONTROLLED_ATOL;

/// How [`simulate_closed_loop`](super::simulate_closed_loop) integrates: ROS2 ([`ode::Ros2`]) with fixed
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
    pub(super) fn ode(self) -> ode::RosenbrockMethod {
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
    /// The W-method; settings without this field read as ROS2.
    #[serde(default)]
    pub method: Method,
    /// Locates FSM switches to within this time (s): a step after which
    /// the FSM would switch is undone and redone in steps of at most this
    /// size, and a step ends where the minimum dwell expires. `None` (the
    /// default, also for settings without this field): a switch is taken at
    /// the end of the step that crosses it, up to one step (`max_step_s`)
    /// late.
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
    /// Why these values: the convergence study of `docs/chapter5.md`
    /// (`reproduce chapter5 --check-integration`) on the nine Table XIV/XVII
    /// baselines and a BBO optimum puts the knee energy within 0.0034 J of
    /// the converged value, where [`Tolerances::ros2`] leaves 0.032 J (and
    /// up to 0.13 J on BBO-optimized gains, because BBO exploits what the
    /// tolerance leaves), with fewer steps (the study's step counts and
    /// times are in the docs). ROS34PW2's error estimate is less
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

    /// The default for a sampled-data controller
    /// ([`crate::physics::ControllerTiming::Sampled`]): [`Tolerances::chapter5`]
    /// at a hundredth of its tolerances.
    ///
    /// Why: the held loop carries a state error from one sample's command
    /// to the next, so the stride's error is far above what each step's
    /// tolerance suggests. On the bundled stride's 1 kHz BBO optimum ΔE3 is
    /// 10.281 J at [`Tolerances::chapter5`], 9.618 J at a tenth and 9.557 J
    /// at a hundredth of it, against 9.553 J for ROS2 at a hundredth
    /// (`docs/chapter5.md`, "Sampled-data controller"), at about four times
    /// the steps.
    pub fn sampled() -> Self {
        Self::chapter5().scaled(0.01)
    }

    /// The ROS2 setting, the base [`Tolerances::chapter5`] and
    /// [`Tolerances::ros2_fallback`] are scaled from: q 1e-6 (m, rad), q'
    /// 1e-4, knee work 1e-4 J, other energies 1e-3 J, auxiliary states 1e-4,
    /// rtol 1e-6, steps up to 1 ms, at most 1 000 000 steps per stride, a
    /// Jacobian reused for up to 8 accepted steps, switches taken at step
    /// ends. Its knee energy error on BBO-optimized gains is 0.005-0.13 J,
    /// and 0.04-0.49 J at ten times these tolerances (`docs/chapter5.md`).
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
    /// step limits and switch location: a failure of the integrator is not
    /// a divergence of the controller, so a stride ROS34PW2 cannot pass is
    /// given to the other method before it is scored. `None` for ROS2
    /// itself.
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
    /// `uncontrolled`: the states outside the error norm (the knee-split
    /// accumulators).
    pub(super) fn atol(
        &self,
        layout: &hiprobot_dynamics::simulate::StateLayout,
        uncontrolled: &std::ops::Range<usize>,
    ) -> Vec<f64> {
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
                i if uncontrolled.contains(&i) => UNCONTROLLED_ATOL,
                _ => self.auxiliary,
            })
            .collect()
    }
}

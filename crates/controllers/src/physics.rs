//! What the Chapter V closed loop lets the controller do physically: how the
//! compensator is carried across an FSM gain switch, which joints the
//! measured ground load is fed forward on, and the actuators' torque, speed
//! and power limits; and what the loop reports about it (the torque at every
//! switch, the peak torques, and where the knee's absorbed energy comes from).
//!
//! # Switching (Thesis §5.4 leaves it open)
//! The thesis switches the 50 gains with the FSM state and says nothing about
//! the compensator state `z` of (5.14). With `z` carried unchanged
//! ([`SwitchRule::AsBuilt`]) while `F_r = I^-1` changes, `r = q~' + Λ q~ + z / I`
//! jumps at the switch (seed-1 optimum of `docs/chapter5.md`: `I3` 3.89 ->
//! 0.086 at early -> middle stance), and `u = Y Θ - K r + T` jumps with it.
//! Two bumpless rules re-initialize `z` at the switch instant:
//! - [`SwitchRule::ZOverInertia`]: `z / I` continuous, `z+ = z- I+ / I-`: the
//!   compensator's contribution `F_r z` to `v` and `r` is continuous;
//! - [`SwitchRule::ContinuousR`]: `r` continuous, `z+ = I+ (z- / I- + (Λ- - Λ+) q~)`:
//!   `v = q' - r` is continuous, so `Y Θ` changes only through `a` (the
//!   new `z'`) and `-K r` only through `K`.
//!
//! Neither makes `u` exactly continuous (`K` and `z'` still jump with the
//! gains); the switch record ([`SwitchRecord`]) measures what is left.
//!
//! # External load (T_IC of (5.6)-(5.7))
//! [`crate::robust::ExternalCompensation`]: as printed, the ground's
//! generalized force is fed forward on the impedance-controlled rows (knee,
//! ankle) only ([`crate::robust::ExternalCompensation::ImpedanceJointsOnly`], the default);
//! the all-joints variant cancels the load from the plant exactly and makes
//! it act only through `z`.
//!
//! # Actuator limits
//! [`ActuatorLimits`]: per joint a peak torque, speed and power. The command
//! is saturated to the torque limit and to `|u q'| <= P` (what a current- and
//! power-limited drive delivers; the plant sees the saturated torque), and a
//! joint speed above its limit makes the stride infeasible
//! ([`crate::stride::StrideFailure::LimitExceeded`], cost `+inf`): a drive
//! cannot be driven past its speed rating, while a saturated torque is a
//! degraded but physical command whose consequences the cost (5.21) already
//! sees (tracking, GRF, energy). [`LimitPolicy::Infeasible`] instead rejects
//! any stride whose command needs more than a limit. While an impedance
//! joint saturates, its compensator `z` is kept from winding up by
//! [`AntiWindup`] (conditional integration, the default).

use crate::fsm::GaitState;

mod envelope;
pub use envelope::{AngleEnvelope, ENVELOPE_POINTS};

/// How the compensator state `z` is carried across an FSM gain switch (see
/// the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum SwitchRule {
    /// `z` unchanged (the as-built loop, [`LoopPhysics::as_built`]).
    AsBuilt,
    /// `z / I` continuous across the switch.
    ZOverInertia,
    /// `r` continuous across the switch (default: on the seed-1 optimum of
    /// `docs/chapter5.md` it bounds the knee's torque jump to 17-40 N m,
    /// where `z / I` continuity leaves 1.5-1.8 kN m and `z` unchanged 50 kN m).
    #[default]
    ContinuousR,
    /// The gains move linearly from the state being left to the state
    /// entered over `duration_us` microseconds after the switch, and the
    /// compensator the law sees is carried with them as
    /// [`SwitchRule::ContinuousR`] carries it at a step (`r` continuous at
    /// every instant of the blend): at the switch instant every gain, and so
    /// the command, is continuous, and the change of `K r` and of `Lambda`
    /// in `q_r''` that [`SwitchRule::ContinuousR`] leaves as a step becomes
    /// a ramp. While the gains move, the law uses them as constants (the
    /// `Lambda'` and `(I^-1)'` terms of `q_r''` are left out). A switch
    /// during a blend starts the next blend from the gains in effect at that
    /// instant.
    GainBlend {
        /// Length of the blend (us), > 0.
        duration_us: u32,
    },
}

impl SwitchRule {
    /// The compensator state after a switch from gains `(I-, Λ-)` to
    /// `(I+, Λ+)` of one impedance-controlled joint, with `z-` before the
    /// switch and tracking error `q~` (rad) at the switch.
    pub fn carry(
        self,
        z_before: f64,
        inertia_before: f64,
        inertia_after: f64,
        lambda_before: f64,
        lambda_after: f64,
        error_rad: f64,
    ) -> f64 {
        match self {
            SwitchRule::AsBuilt | SwitchRule::GainBlend { .. } => z_before,
            SwitchRule::ZOverInertia => z_before * inertia_after / inertia_before,
            SwitchRule::ContinuousR => {
                inertia_after
                    * (z_before / inertia_before + (lambda_before - lambda_after) * error_rad)
            }
        }
    }
}

/// Limits of one joint's drive, in the joint's own units (N or N m, m/s or
/// rad/s, W). `f64::INFINITY` means unlimited.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimit {
    /// Peak force or torque the drive can deliver (N, N m).
    pub peak_torque: f64,
    /// Peak joint speed (m/s, rad/s).
    pub peak_speed: f64,
    /// Peak mechanical power of the drive, `|u_drive q'|` (W).
    pub peak_power_w: f64,
    /// Angle-dependent torque and speed caps and a parallel spring (a drive
    /// behind a position-dependent transmission, see [`AngleEnvelope`]);
    /// they apply on top of the constant caps above. `None`: the constant
    /// caps alone, no spring.
    #[serde(default)]
    pub envelope: Option<AngleEnvelope>,
}

impl JointLimit {
    /// No limit.
    pub const UNLIMITED: Self = Self {
        peak_torque: f64::INFINITY,
        peak_speed: f64::INFINITY,
        peak_power_w: f64::INFINITY,
        envelope: None,
    };

    /// Constant caps, no envelope.
    pub const fn constant(peak_torque: f64, peak_speed: f64, peak_power_w: f64) -> Self {
        Self { peak_torque, peak_speed, peak_power_w, envelope: None }
    }

    /// The drive's share of a joint torque command `u` at angle `q`: `u`
    /// minus the parallel spring's torque (N, N m).
    #[inline]
    pub fn drive_torque(&self, u: f64, q: f64) -> f64 {
        match &self.envelope {
            Some(e) => u - e.spring_torque_nm(q),
            None => u,
        }
    }

    /// Drive torque cap and speed cap at angle `q` (the envelope's, clamped
    /// to its range, under the constant caps).
    #[inline]
    pub fn caps_at(&self, q: f64) -> (f64, f64) {
        match &self.envelope {
            Some(e) => {
                let q = q.clamp(e.angle_min_rad, e.angle_max_rad);
                let (t, s) = e.caps_at(q).unwrap_or((0.0, 0.0));
                (t.min(self.peak_torque), s.min(self.peak_speed))
            }
            None => (self.peak_torque, self.peak_speed),
        }
    }

    /// Checks that every limit is positive (infinity allowed).
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`] naming `limits[joint].field`.
    pub fn validate(&self, joint: usize) -> Result<(), crate::ControlError> {
        for (name, v) in [
            ("peak_torque", self.peak_torque),
            ("peak_speed", self.peak_speed),
            ("peak_power_w", self.peak_power_w),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(crate::ControlError::InvalidParameter {
                    parameter: format!("limits[{joint}].{name}"),
                    value: v,
                    reason: "must be > 0 (infinity for none)",
                });
            }
        }
        match &self.envelope {
            Some(e) => e.validate(joint),
            None => Ok(()),
        }
    }

    /// `u` at angle `q` and speed `q'` saturated so that the drive's share
    /// ([`Self::drive_torque`]) keeps to the torque cap and to
    /// `|u_drive q'| <= P`; the spring's torque passes unchanged.
    #[inline]
    pub fn saturate(&self, u: f64, q: f64, qd: f64) -> f64 {
        let by_power = if qd != 0.0 { self.peak_power_w / qd.abs() } else { f64::INFINITY };
        let cap = self.caps_at(q).0.min(by_power);
        match &self.envelope {
            Some(e) => {
                let spring = e.spring_torque_nm(q);
                spring + (u - spring).clamp(-cap, cap)
            }
            None => u.clamp(-cap, cap),
        }
    }
}

/// What happens when a stride needs more than an actuator limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum LimitPolicy {
    /// Torque and power saturate; a speed above the limit is infeasible.
    #[default]
    Saturate,
    /// Any torque, power or speed above its limit is infeasible (the command
    /// is not saturated).
    Infeasible,
}

/// The four drives' limits (slide, hip, knee, ankle) and the policy.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActuatorLimits {
    /// Per joint: q1 slide (N, m/s), q2 hip, q3 knee, q4 ankle (N m, rad/s).
    pub joints: [JointLimit; 4],
    /// Saturate or reject.
    pub policy: LimitPolicy,
}

/// Hip slide of the hip-robot rig (assumption, not a datasheet): a linear
/// drive that carries the leg's and rig's weight and a walking subject's
/// vertical hip motion: 2000 N peak (about three times the 52.5 kg slide
/// mass's weight of Table X), 1.5 m/s, 1500 W.
pub const RIG_SLIDE_LIMIT: JointLimit = JointLimit::constant(2000.0, 1.5, 1500.0);

/// Hip joint of the hip-robot rig (assumption, not a datasheet): 200 N m
/// peak (twice a 67 kg subject's ~1 N m/kg peak hip moment in walking),
/// 10 rad/s, 1000 W.
pub const RIG_HIP_LIMIT: JointLimit = JointLimit::constant(200.0, 10.0, 1000.0);

/// Ankle drive: a maxon EC-4pole 30 brushless motor (200 W class, the motor
/// family of published powered ankles, e.g. Sup, Varol, Goldfarb's
/// knee-ankle prosthesis, Thesis ref. \[45\]) through a Harmonic Drive
/// CSG-25-100 (ratio 100). Limits taken as the gear's repeated peak torque,
/// 157 N m; the gear's maximum input speed with oil lubrication over the
/// ratio, 7500 rpm / 100 = 7.85 rad/s (the grease rating, 5600 rpm / 100 =
/// 5.86 rad/s, is below the bundled stride's 6.1 rad/s reference ankle
/// speed); and twice the motor's 200 W rating for short bursts, 400 W.
/// These are catalogue values as stated here, not checked against a
/// current datasheet; check them before relying on them.
pub const ANKLE_EC4POLE30_CSG25_100: JointLimit = JointLimit::constant(157.0, 7.85, 400.0);

impl ActuatorLimits {
    /// The hip-robot rig ([`RIG_SLIDE_LIMIT`], [`RIG_HIP_LIMIT`]), the
    /// given knee drive (from the Chapter III actuator: its ballscrew's peak
    /// axial force through the crank-slider modulus `G`, computed by the
    /// caller, e.g. `regen-leg`'s `chapter5_physics` example) and the ankle
    /// drive [`ANKLE_EC4POLE30_CSG25_100`], saturating.
    pub fn rig_with_knee(knee: JointLimit) -> Self {
        Self {
            joints: [RIG_SLIDE_LIMIT, RIG_HIP_LIMIT, knee, ANKLE_EC4POLE30_CSG25_100],
            policy: LimitPolicy::Saturate,
        }
    }

    /// Checks every joint's limits.
    ///
    /// # Errors
    /// As [`JointLimit::validate`].
    pub fn validate(&self) -> Result<(), crate::ControlError> {
        self.joints.iter().enumerate().try_for_each(|(j, l)| l.validate(j))
    }
}

/// How the compensator `z` of (5.14) is kept from winding up while a
/// saturating drive ([`LimitPolicy::Saturate`]) cannot deliver the command.
///
/// With an impedance joint's torque capped below what its target impedance
/// needs, the tracking error grows and `z' = A z + K_p q~ + K_d q~' + T_IC`
/// integrates it: `z` (and, through `a = q_d'' - Λ q~' - z' / I` of (5.12),
/// `z'`) grows without bound, and the other rows of `Y(q, q', v, a)` carry
/// the knee's virtual velocity and acceleration to the other joints (on the
/// demonstration stride a knee capped 5 % below need made the ankle jump by
/// 10° within 70 ms). The motion-controlled joints have no integrator, and
/// the robust term (5.19) has no state and is bounded by `|Y diag(ρ_k)|`, so
/// only `z` can wind up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum AntiWindup {
    /// No anti-windup: `z` integrates whatever the drive delivers.
    None,
    /// Conditional integration (Åström & Hägglund, *Advanced PID Control*,
    /// ISA 2006, §3.5; Åström & Rundqwist, "Integrator windup and how to
    /// avoid it", ACC 1989): the compensator of IC joint `j` is held
    /// (`z_j' = 0`, and `a_j` without its `z'` term, see
    /// [`crate::robust::RobustControlLaw::evaluate_held`]) while its command
    /// `u_j` is saturated and the unheld `z_j'` would drive it further into
    /// saturation, `(u_j - sat(u_j)) z_j' < 0` (`u_j` decreases with `z_j`:
    /// `∂u_j/∂z_j = -K_j / I_j` through `-K r`, `-M_jj / I_j` per unit `z_j'`
    /// through `Y Θ`). The hold ramps in with the excess, `z_j'` scaled by
    /// `1 - min(1, |u_j - sat(u_j)| / (ANTI_WINDUP_RAMP peak_torque_j))`,
    /// so the right-hand side stays continuous (a hard hold makes it
    /// switch on the saturation surface, and the error-controlled
    /// integrator chatters along it: 400 000 rejected steps on the
    /// demonstration stride). The excess is that of the unheld law at the
    /// current state; without saturation nothing changes, bit for bit (the
    /// default).
    #[default]
    ConditionalIntegration,
}

/// Width of the ramp of [`AntiWindup::ConditionalIntegration`], as a
/// fraction of the joint's peak torque: the compensator is fully held once
/// the unheld command exceeds the saturated one by 5 % of the limit.
pub const ANTI_WINDUP_RAMP: f64 = 0.05;

/// Default length of the window after a switch whose knee energy is counted
/// as the switching transient (s): 5 ms, long against the ~30 µs of the
/// as-built transient and short against the 40 ms minimum dwell.
pub const DEFAULT_TRANSIENT_WINDOW_S: f64 = 0.005;

/// The physical options of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoopPhysics {
    /// How `z` crosses a gain switch.
    pub switching: SwitchRule,
    /// Which rows get the ground load fed forward.
    pub compensation: crate::robust::ExternalCompensation,
    /// Drive limits (`None`: unlimited).
    pub limits: Option<ActuatorLimits>,
    /// Window after each switch counted as switching transient in the knee
    /// energy split (s).
    pub transient_window_s: f64,
    /// Integrate the knee energy split ([`KneeEnergySplit`]) with the
    /// stride: four more (uncontrolled) states. Off for optimization (the
    /// cost does not read it; with it, the error norm averages over more
    /// states and the step sequence changes at rounding level), on to
    /// report a run.
    #[serde(default)]
    pub knee_energy_split: bool,
    /// Anti-windup of `z` while a drive saturates (only acts with
    /// [`LimitPolicy::Saturate`] limits).
    #[serde(default)]
    pub anti_windup: AntiWindup,
    /// When the law runs: in continuous time (the thesis) or sampled at a
    /// fixed rate (a prosthesis' board); settings without this field read
    /// as continuous.
    #[serde(default)]
    pub timing: ControllerTiming,
}

/// When the switched controller runs.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum ControllerTiming {
    /// In continuous time, as in the thesis: the law and the compensator
    /// `z` are part of the ODE, the FSM is updated after every integrator
    /// step.
    #[default]
    Continuous,
    /// Sampled data at `rate_hz`, as on a prosthesis' controller board: at
    /// each sample instant `t_k = t0 + k / rate_hz` the sensors are read
    /// (`q`, `q'`, the ground forces as load cells give them), the FSM is
    /// updated, the law computes `u_k` (saturated by the drive limits),
    /// and `u_k` is held until `t_{k+1}` (zero-order hold); the plant and
    /// contact are integrated between samples with the held command. The
    /// compensator (5.14) is advanced by its step-invariant (exact
    /// zero-order-hold) discretization, `z_{k+1} = z_k + (e^{A T} - 1) / A
    /// z'_k` with `T = 1 / rate_hz` and `z'_k` the law's `z'` at the sample
    /// (the anti-windup hold included): exact for the compensator's own
    /// linear dynamics with its inputs held, and stable for every `A < 0`,
    /// so an unstable sampled loop is the loop's, not the filter's.
    /// Integrate it with [`crate::hip::Tolerances::sampled`].
    Sampled {
        /// Samples per second (Hz).
        rate_hz: f64,
    },
}

impl ControllerTiming {
    /// The sample period (s), `None` in continuous time.
    pub fn period_s(self) -> Option<f64> {
        match self {
            Self::Continuous => None,
            Self::Sampled { rate_hz } => Some(1.0 / rate_hz),
        }
    }
}

/// The step-invariant (exact zero-order-hold) update factor of a scalar
/// filter `z' = a z + b` over a period `T` with `b` held:
/// `z(T) = z(0) + φ z'(0)` with `φ = (e^{aT} - 1) / a` (`φ = T` at `a = 0`).
/// For `a < 0` the update contracts for every `T` (forward Euler, `φ = T`,
/// needs `a T > -2`).
pub fn zoh_step_factor(rate_per_s: f64, period_s: f64) -> f64 {
    if rate_per_s == 0.0 { period_s } else { (rate_per_s * period_s).exp_m1() / rate_per_s }
}

/// Highest controller rate accepted (Hz): a microsecond period, far above
/// any prosthesis board, where the sampled loop is the continuous one.
pub const MAX_CONTROLLER_RATE_HZ: f64 = 1e6;

impl Default for LoopPhysics {
    /// [`LoopPhysics::chapter5`].
    fn default() -> Self {
        Self::chapter5()
    }
}

impl LoopPhysics {
    /// The default: `r` continuous at switches, `T_IC` fed forward on the
    /// knee and ankle rows only (as printed in (5.6)-(5.7)), conditional
    /// integration of `z` under saturation, no limits (add
    /// them with [`LoopPhysics::with_limits`]: the knee's limit comes from
    /// the Chapter III actuator, which this crate does not depend on).
    pub fn chapter5() -> Self {
        Self {
            switching: SwitchRule::ContinuousR,
            compensation: crate::robust::ExternalCompensation::ImpedanceJointsOnly,
            limits: None,
            transient_window_s: DEFAULT_TRANSIENT_WINDOW_S,
            knee_energy_split: false,
            anti_windup: AntiWindup::ConditionalIntegration,
            timing: ControllerTiming::Continuous,
        }
    }

    /// The as-built loop, the one the as-built BBO runs of
    /// `docs/chapter5.md` use: `z` unchanged at switches, the whole ground
    /// load fed forward on all four joints, no limits (the anti-windup,
    /// which only acts under saturation, is the default's).
    pub fn as_built() -> Self {
        Self {
            switching: SwitchRule::AsBuilt,
            compensation: crate::robust::ExternalCompensation::AllJoints,
            limits: None,
            transient_window_s: DEFAULT_TRANSIENT_WINDOW_S,
            knee_energy_split: false,
            anti_windup: AntiWindup::ConditionalIntegration,
            timing: ControllerTiming::Continuous,
        }
    }

    /// The same with drive limits.
    pub fn with_limits(self, limits: ActuatorLimits) -> Self {
        Self { limits: Some(limits), ..self }
    }

    /// The same with another anti-windup rule.
    pub fn with_anti_windup(self, anti_windup: AntiWindup) -> Self {
        Self { anti_windup, ..self }
    }

    /// The same with another controller timing.
    pub fn with_timing(self, timing: ControllerTiming) -> Self {
        Self { timing, ..self }
    }

    /// The same with the knee energy split integrated.
    pub fn with_knee_energy_split(self) -> Self {
        Self { knee_energy_split: true, ..self }
    }

    /// Checks the window and the limits.
    ///
    /// # Errors
    /// [`crate::ControlError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), crate::ControlError> {
        if !(self.transient_window_s.is_finite() && self.transient_window_s >= 0.0) {
            return Err(crate::ControlError::InvalidParameter {
                parameter: "transient_window_s".into(),
                value: self.transient_window_s,
                reason: "must be finite and >= 0",
            });
        }
        if let SwitchRule::GainBlend { duration_us: 0 } = self.switching {
            return Err(crate::ControlError::InvalidParameter {
                parameter: "switching.duration_us".into(),
                value: 0.0,
                reason: "a gain blend must last > 0 us",
            });
        }
        if let ControllerTiming::Sampled { rate_hz } = self.timing
            && !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= MAX_CONTROLLER_RATE_HZ)
        {
            return Err(crate::ControlError::InvalidParameter {
                parameter: "controller rate (Hz)".into(),
                value: rate_hz,
                reason: "must be finite, > 0 and <= 1e6",
            });
        }
        self.limits.map_or(Ok(()), |l| l.validate())
    }
}

/// One FSM switch of a closed-loop run: the command just before and just
/// after it (same state, old and new gains, `z` carried by the rule), and the
/// largest deviation from the pre-switch command within the transient window.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SwitchRecord {
    /// Switch time (s).
    pub t_s: f64,
    /// State left.
    pub from: GaitState,
    /// State entered.
    pub to: GaitState,
    /// `u` with the old gains (N, N m, N m, N m).
    pub u_before: [f64; 4],
    /// `u` with the new gains at the same instant.
    pub u_after: [f64; 4],
    /// `max |u(t) - u_before|` over accepted step ends in the transient
    /// window after the switch, per joint.
    pub max_deviation_in_window: [f64; 4],
    /// Knee energy split accumulators at the switch (J): robot dynamics,
    /// vertical ground force, horizontal ground force, transient window.
    pub knee_accumulators_j: [f64; 4],
    /// End of the switching window (s): the first accepted step end at
    /// least [`LoopPhysics::transient_window_s`] after the switch (the switch
    /// time itself for a zero window), or the last step end if the run
    /// stopped inside it.
    pub window_end_s: f64,
}

impl SwitchRecord {
    /// `max(|u_after - u_before|, max_deviation_in_window)` per joint: the
    /// torque jump the switch caused.
    pub fn torque_jump(&self) -> [f64; 4] {
        [0, 1, 2, 3].map(|i| {
            (self.u_after[i] - self.u_before[i]).abs().max(self.max_deviation_in_window[i])
        })
    }
}

/// A drive limit a stride exceeded.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LimitViolation {
    /// Time (s).
    pub t_s: f64,
    /// Joint (0 slide .. 3 ankle).
    pub joint: usize,
    /// Which limit: `"torque"`, `"speed"` or `"power"`.
    pub quantity: LimitQuantity,
    /// The value needed.
    pub value: f64,
    /// The limit.
    pub limit: f64,
}

/// Which drive limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum LimitQuantity {
    /// Peak force/torque.
    Torque,
    /// Peak speed.
    Speed,
    /// Peak power.
    Power,
    /// Joint angle outside the range the drive's transmission can reach.
    Angle,
}

impl std::fmt::Display for LimitQuantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LimitQuantity::Torque => "torque",
            LimitQuantity::Speed => "speed",
            LimitQuantity::Power => "power",
            LimitQuantity::Angle => "angle",
        })
    }
}

/// Where the knee's absorbed energy `ΔE3 = -∫ u3 q3' dt` comes from, over one
/// interval (J, positive = absorbed by the knee drive).
///
/// From the plant's knee row, `u3 = (M q'' + C q' + G + R)_3 + T_e,3` with
/// `T_e = -J^T F`, outside the switching windows:
/// - `reference_tracking_j`: the robot's own inverse dynamics along the
///   reference, `-∫ (M q_d'' + C q_d' + G + R)_3(q_d) q_d3' dt`, without ground force;
/// - `inertia_gravity_deviation_j`: the rest of the robot-dynamics part,
///   `-∫ (M q'' + C q' + G + R)_3 q3' dt` minus the reference tracking;
/// - `vertical_ground_j`: `-∫ T_e,3(F_vertical) q3' dt`;
/// - `horizontal_friction_j`: `-∫ T_e,3(F_horizontal) q3' dt`;
/// - `switching_transient_j`: everything absorbed in the window after each
///   FSM switch ([`LoopPhysics::transient_window_s`], closed at the first
///   step end past it: [`SwitchRecord::window_end_s`]).
///
/// `total_j` is the knee work state of the plant (`-W_u,3`), integrated
/// independently of the split; `residual_j = total - sum of the parts`.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KneeEnergySplit {
    /// Robot inverse dynamics along the reference (J).
    pub reference_tracking_j: f64,
    /// Inertia/gravity deviation from it (J).
    pub inertia_gravity_deviation_j: f64,
    /// Vertical ground force (J).
    pub vertical_ground_j: f64,
    /// Horizontal (friction) ground force (J).
    pub horizontal_friction_j: f64,
    /// Switching transients (J).
    pub switching_transient_j: f64,
    /// Total absorbed (J).
    pub total_j: f64,
    /// `total - sum of the parts` (J).
    pub residual_j: f64,
}

impl KneeEnergySplit {
    /// Sum of the five parts (J).
    pub fn parts_sum_j(&self) -> f64 {
        self.reference_tracking_j
            + self.inertia_gravity_deviation_j
            + self.vertical_ground_j
            + self.horizontal_friction_j
            + self.switching_transient_j
    }
}

/// The knee energy split over the stride and per FSM state (summed over the
/// state's visits).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KneeEnergyReport {
    /// Whole stride.
    pub stride: KneeEnergySplit,
    /// Per state, index = thesis state number (0 early stance .. 4 swing
    /// extension).
    pub per_state: Vec<KneeEnergySplit>,
}

/// The robot model's knee energy along the reference (J absorbed): the
/// robot's inverse dynamics `u = M q_d'' + C q_d' + G + R - Q_ext` with and
/// without the ground's force, beside the human inverse dynamics'
/// `reference_energy_J`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotReferenceEnergy {
    /// Without ground force (J).
    pub without_ground_j: f64,
    /// With the contact model's force along the reference kinematics (the
    /// force the Chapter IV fit compares with the measured GRF) (J).
    pub with_contact_model_j: f64,
}

/// Simulated and measured toe-off times of a stride (s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ToeOffTimes {
    /// The simulated total vertical load's last falling crossing of the
    /// level (linear interpolation between samples), `None` if none.
    pub simulated_s: Option<f64>,
    /// The measured vertical GRF's last falling crossing of the level.
    pub measured_s: Option<f64>,
    /// The level (N).
    pub level_n: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bumpless_rules_keep_their_invariant() {
        // Hand derivation: r_IC = e' + Λ e + z / I. The rule's invariant is
        // z / I (ZOverInertia) or Λ e + z / I (ContinuousR) across the switch.
        let (z, i0, i1, l0, l1, e) = (-0.7, 3.89, 0.086, 120.0, 40.0, 0.004);
        let zi = SwitchRule::ZOverInertia.carry(z, i0, i1, l0, l1, e);
        assert!((zi / i1 - z / i0).abs() < 1e-15);
        let zr = SwitchRule::ContinuousR.carry(z, i0, i1, l0, l1, e);
        assert!((l1 * e + zr / i1 - (l0 * e + z / i0)).abs() < 1e-13);
        assert!((SwitchRule::AsBuilt.carry(z, i0, i1, l0, l1, e) - z).abs() < 1e-15);
    }

    #[test]
    fn saturation_respects_torque_and_power() {
        let l = JointLimit::constant(100.0, 5.0, 200.0);
        assert!((l.saturate(150.0, 0.3, 0.0) - 100.0).abs() < 1e-12);
        assert!((l.saturate(-150.0, 0.3, 1.0) + 100.0).abs() < 1e-12);
        // At 4 rad/s the power cap is 50 N m.
        assert!((l.saturate(80.0, 0.3, -4.0) - 50.0).abs() < 1e-12);
        assert!((l.saturate(30.0, 0.3, 4.0) - 30.0).abs() < 1e-12);
        assert!(matches!(
            JointLimit { peak_speed: 0.0, ..l }.validate(3),
            Err(crate::ControlError::InvalidParameter { parameter, .. }) if parameter == "limits[3].peak_speed"
        ));
    }

    /// A drive behind `G(q) = 20 + 10 q` rad/m, 1000 N screw, 0.5 m/s screw
    /// speed, 40 N m/rad spring relaxed at q = 0.2 rad, 300 W.
    fn transmission_drive() -> JointLimit {
        let envelope = AngleEnvelope::tabulate(0.0, 1.0, 40.0, 0.2, |q| {
            let g = 20.0 + 10.0 * q;
            (1000.0 / g, 0.5 * g)
        })
        .unwrap();
        JointLimit {
            envelope: Some(envelope),
            ..JointLimit::constant(f64::INFINITY, f64::INFINITY, 300.0)
        }
    }

    #[test]
    fn an_envelope_caps_the_drive_share_and_passes_the_spring() {
        let l = transmission_drive();
        // At q = 0 (a table point): cap 50 N m, spring +8 N m; so the total
        // torque lies in [8 - 50, 8 + 50].
        assert!((l.saturate(100.0, 0.0, 0.0) - 58.0).abs() < 1e-12);
        assert!((l.saturate(-100.0, 0.0, 0.0) + 42.0).abs() < 1e-12);
        assert!((l.saturate(30.0, 0.0, 0.0) - 30.0).abs() < 1e-12);
        // At q = 1: cap 1000 / 30 N m, spring -32 N m.
        let cap = 1000.0 / 30.0;
        assert!((l.saturate(100.0, 1.0, 0.0) - (cap - 32.0)).abs() < 1e-12);
        assert!((l.drive_torque(l.saturate(-100.0, 1.0, 0.0), 1.0) + cap).abs() < 1e-12);
        // The power cap applies to the drive's share: at 10 rad/s, 30 N m.
        assert!((l.drive_torque(l.saturate(100.0, 0.0, 10.0), 0.0) - 30.0).abs() < 1e-12);
        // Speed cap along the stroke: 10 rad/s at q = 0, 15 rad/s at q = 1.
        assert!((l.caps_at(0.0).1 - 10.0).abs() < 1e-12);
        assert!((l.caps_at(1.0).1 - 15.0).abs() < 1e-12);
        // Beyond the table the end values hold (the loop flags the angle).
        assert_eq!(l.caps_at(1.5), l.caps_at(1.0));
        assert!(l.validate(2).is_ok());
    }
}

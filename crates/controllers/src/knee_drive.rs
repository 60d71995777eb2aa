//! The Chapter III regenerative actuator as the Chapter V loop's knee drive,
//! the powered ankle on the same supercapacitor, and the one mapping between
//! the two chapters' knee conventions.
//!
//! # Conventions ([`convention`])
//! Chapter III drives the crank-slider with the knee flexion angle `φ_k`
//! (rad, flexion positive) and the internal knee moment `M_k` (N m,
//! extensor positive), `M_k φ_k'` being the power the leg gives the
//! actuator. The hip robot's knee coordinate is `q3 = -φ_k`, and the
//! torque on `q3` that matches `M_k` in power is `u3 = M_k`
//! (`-u3 q3' = M_k φ_k'`).
//!
//! # The drive in the loop
//! The controller's knee command `u3*` (after its own drive limits) is
//! realized through the transformer modulus `u` of the DC-DC stage (the MTF
//! of Figure 13), found at each instant by the inversion of Appendix C
//! ((C.9), [`actuator::model::Actuator::inversion_terms`]) with the plant's
//! own knee acceleration under `u3*`: the inner torque loop is taken to
//! know the acceleration exactly, as the Chapter III inversion knows the
//! reference's. While `|u| <= u_max` the realized torque is `u3*`. Where `u`
//! saturates, `u = ±u_max` and the realized torque `τ` is the one at which
//! the motor equation ((3.8), (3.13) or (3.21)) and the plant agree: the
//! motor acceleration of the actuator model at `(M_k = τ, u)` equals
//! `(φ_k'' - φ_k'^2 G'/G)/(G l)` with `φ_k''` the plant's under `τ`
//! (solved by secant iteration; both sides are affine in `τ` on each
//! friction branch). The loop feels the difference.
//!
//! The transmission is rigid ((3.7): `φ_k' = G l θ_m'`), so the motor speed
//! `θ_m' = -q3'/(G l)` and the ballnut's position and speed are functions
//! of the knee's state, not states of their own (integrating them apart
//! from `q3` would duplicate it and drift); the drive records them. The
//! capacitor charge `q_C` is a state of the loop, appended to the
//! controller's states with the energy accumulators ([`DriveState`]).
//!
//! # Power management ([`power`])
//! The ankle's commanded torque is delivered by a motor and gearbox
//! ([`AnkleDrive`]) that draws from (or returns to) the same capacitor
//! through its own DC-DC converter; with [`StorageLimits`] a battery keeps
//! the capacitor voltage inside its limits, taking the knee's excess at the
//! top and supplying the shortfall at the bottom.

use actuator::model::{Actuator, ActuatorState, Friction};
use actuator::reference::KneeSample;
use hiprobot_dynamics::RobotModel;
use hiprobot_dynamics::dynamics::{DynamicTerms, forward_dynamics_from_terms};
use hiprobot_dynamics::ground::generalized_contact_force;
use hiprobot_dynamics::simulate::ControlInput;
use nalgebra::Vector4;

use crate::ControlError;

pub mod power;

pub use power::{AnkleDrive, AnklePower, StorageLimits};

/// The one mapping between Chapter III's knee and the hip robot's `q3`.
pub mod convention {
    /// The hip robot's knee angle `q3` (rad) of a knee flexion angle `φ_k`.
    #[inline]
    pub fn robot_knee_angle_rad(knee_flexion_rad: f64) -> f64 {
        -knee_flexion_rad
    }

    /// The knee flexion angle `φ_k` (rad) of the hip robot's `q3`.
    #[inline]
    pub fn knee_flexion_of_robot_rad(robot_knee_angle_rad: f64) -> f64 {
        -robot_knee_angle_rad
    }

    /// The torque on the hip robot's `q3` (N m) that matches an internal
    /// knee moment `M_k` (N m, extensor positive) in power.
    #[inline]
    pub fn robot_knee_torque_nm(knee_moment_extensor_nm: f64) -> f64 {
        knee_moment_extensor_nm
    }

    /// The internal knee moment `M_k` (N m) of a torque `u3` on `q3`.
    #[inline]
    pub fn knee_moment_of_robot_torque_nm(robot_knee_torque_nm: f64) -> f64 {
        robot_knee_torque_nm
    }
}

use convention::{knee_flexion_of_robot_rad, knee_moment_of_robot_torque_nm};

/// Where each of the drive's states sits among its [`DRIVE_STATES`]
/// (charge in C, the others energies in J integrated from the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum DriveState {
    /// Capacitor charge `q_C` (C).
    Charge = 0,
    /// Mechanical energy the leg gives the knee actuator, `∫ M_k φ_k' dt`.
    KneeInput,
    /// Knee motor armature loss `∫ R i^2 dt`.
    KneeArmature,
    /// Knee screw friction: `∫ Φ θ_m' dt` (complex) and `∫ (1 - η) e6 l θ_m'
    /// dt` (generalized).
    KneeFriction,
    /// Electrical energy the knee delivers to the capacitor, `∫ V i_C dt`
    /// (the thesis' DC-DC stage is an ideal MTF: no converter loss).
    KneeToCapacitor,
    /// Mechanical energy the ankle drive gives the ankle, `∫ u4 q4' dt`.
    AnkleMechanical,
    /// Ankle motor armature loss.
    AnkleArmature,
    /// Ankle gearbox loss.
    AnkleGear,
    /// Ankle DC-DC converter loss.
    AnkleConverter,
    /// Electrical energy the ankle's converter draws from the capacitor.
    AnkleFromCapacitor,
    /// Energy the battery gives the capacitor (negative: takes from it).
    Battery,
    /// Energy moved: `∫ (|M_k φ_k'| + |V i_C| + |P_ankle,C| + |u4 q4'| +
    /// |P_battery|) dt`: every flow into or out of the knee actuator, the
    /// capacitor and the ankle drive.
    Moved,
}

/// Number of the drive's states appended to the controller's.
pub const DRIVE_STATES: usize = 12;

/// The regenerative knee actuator (and optionally the ankle, battery) in
/// the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct KneeActuatorDrive {
    actuator: Actuator,
    plant: RobotModel,
    /// Largest `|u|` the DC-DC stage realizes (1 in the thesis, §3.3.1;
    /// `f64::INFINITY` for an unsaturated study).
    pub u_max: f64,
    /// Capacitor charge at the start of the run (C).
    pub initial_charge_c: f64,
    /// The powered ankle on the same capacitor (`None`: the ankle command is
    /// an ideal torque source outside the energy budget).
    pub ankle: Option<AnkleDrive>,
    /// Capacitor voltage limits held by a battery (`None`: no battery).
    pub storage: Option<StorageLimits>,
}

/// What the drive does at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DriveSample {
    /// Time (s).
    pub t_s: f64,
    /// The controller's knee command `u3*` (N m, robot convention).
    pub commanded_knee_nm: f64,
    /// The torque the actuator realizes on `q3` (N m).
    pub realized_knee_nm: f64,
    /// Transformer modulus `u` of the DC-DC stage.
    pub modulus_u: f64,
    /// The `u` the inversion asked for (equal to `modulus_u` unless saturated).
    pub modulus_wanted_u: f64,
    /// Knee flexion `φ_k` (rad).
    pub knee_flexion_rad: f64,
    /// Knee flexion rate `φ_k'` (rad/s).
    pub knee_velocity_rad_per_s: f64,
    /// Motor speed `θ_m'` (rad/s).
    pub motor_speed_rad_per_s: f64,
    /// Motor acceleration `θ_m''` from the plant's knee acceleration (rad/s^2).
    pub motor_acceleration_rad_per_s2: f64,
    /// Ballnut speed along the screw `l θ_m'` (m/s).
    pub ballnut_speed_m_per_s: f64,
    /// Capacitor voltage `q_C / C` (V).
    pub capacitor_voltage_v: f64,
    /// Knee actuator's stored energy: spring `K φ^2/2` plus motor and nut
    /// kinetic `(J_m + m l^2) θ_m'^2/2` (J).
    pub knee_stored_j: f64,
    /// Capacitor energy `q_C^2/(2C)` (J).
    pub capacitor_j: f64,
    /// Electrical power the ankle's converter draws from the capacitor (W).
    pub ankle_from_capacitor_w: f64,
    /// The drive's states ([`DriveState`]).
    pub states: [f64; DRIVE_STATES],
}

impl DriveSample {
    /// One state by name.
    pub fn state(&self, which: DriveState) -> f64 {
        self.states[which as usize]
    }
}

/// The realized knee torque and the actuator's view at one instant.
#[derive(Debug, Clone, Copy)]
struct Realized {
    torque_nm: f64,
    u: f64,
    wanted_u: f64,
    state: ActuatorState,
    /// Motor acceleration from the plant's knee acceleration (rad/s^2).
    motor_acceleration: f64,
    modulus: f64,
}

impl KneeActuatorDrive {
    /// The drive of `actuator` on the simulated robot `plant` (the true
    /// plant, whose knee acceleration the inversion uses), `|u| <= 1`, the
    /// design's initial charge, no ankle, no battery.
    pub fn new(actuator: Actuator, plant: RobotModel) -> Self {
        let initial_charge_c = actuator.design().initial_charge_c;
        Self { actuator, plant, u_max: 1.0, initial_charge_c, ankle: None, storage: None }
    }

    /// The actuator.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// Checks `u_max`, the initial charge, the ankle and the limits.
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming the first bad field.
    pub fn validate(&self) -> Result<(), ControlError> {
        crate::error::check_positive("knee_drive.u_max", self.u_max)
            .or_else(|e| if self.u_max == f64::INFINITY { Ok(()) } else { Err(e) })?;
        crate::error::check_positive("knee_drive.initial_charge_c", self.initial_charge_c)?;
        if let Some(a) = &self.ankle {
            a.validate()?;
        }
        if let Some(s) = &self.storage {
            s.validate()?;
            let v0 = self.initial_charge_c / self.actuator.design().capacitance_f;
            // A band's width of slack: a run that ends at a limit may have
            // crossed it by the integration error.
            if !(s.min_voltage_v - s.band_v..=s.max_voltage_v + s.band_v).contains(&v0) {
                return Err(ControlError::InvalidParameter {
                    parameter: "knee_drive.initial_charge_c".into(),
                    value: self.initial_charge_c,
                    reason: "puts the capacitor voltage outside the storage limits",
                });
            }
        }
        Ok(())
    }

    /// The drive's initial states.
    pub fn initial_state(&self, state: &mut [f64]) {
        state.fill(0.0);
        state[DriveState::Charge as usize] = self.initial_charge_c;
    }

    /// The plant's knee acceleration `q3''` at `input` with `u3 = tau`.
    #[inline]
    fn knee_acceleration(
        &self,
        input: &ControlInput<'_>,
        terms: &DynamicTerms,
        force: &Vector4<f64>,
        tau: f64,
    ) -> f64 {
        let mut f = *force;
        f[2] += tau;
        forward_dynamics_from_terms(
            self.plant.theta(),
            self.plant.friction(),
            input.q,
            input.qd,
            terms,
            &f,
        )
        .map_or(f64::NAN, |a| a.qdd[2])
    }

    /// The torque the actuator realizes for the command `u` at charge `q_C`.
    fn realize(&self, input: &ControlInput<'_>, u: &Vector4<f64>, charge: f64) -> Option<Realized> {
        let phi = knee_flexion_of_robot_rad(input.q[2]);
        let phid = knee_flexion_of_robot_rad(input.qd[2]);
        let m = self.actuator.modulus(phi).ok()?;
        let (g, dg) = (m.g_rad_per_m, m.dg_dphi_per_m);
        let gl = g * self.actuator.lead_m_per_rad();
        let state = ActuatorState {
            knee_angle_rad: phi,
            motor_speed_rad_per_s: phid / gl,
            capacitor_charge_c: charge,
        };
        let theta = self.plant.theta();
        let terms =
            DynamicTerms::from_trig(theta, self.plant.gravity_z_m_per_s2(), input.trig, input.qd);
        // Every generalized force but the knee drive's: the ground's and the
        // other drives'.
        let mut force = generalized_contact_force(input.jacobians, input.forces) + u;
        force[2] -= u[2];
        let motor_accel = |qdd3: f64| (-qdd3 - phid * phid * dg / g) / gl;
        let commanded = u[2];
        let qdd3 = self.knee_acceleration(input, &terms, &force, commanded);
        let inversion = self
            .actuator
            .inversion_terms(&KneeSample {
                knee_angle_rad: phi,
                knee_velocity_rad_per_s: phid,
                knee_acceleration_rad_per_s2: -qdd3,
                knee_moment_nm: knee_moment_of_robot_torque_nm(commanded),
            })
            .ok()?;
        let wanted_u = inversion.u_times_charge_c / charge;
        if wanted_u.is_nan() {
            return None;
        }
        if wanted_u.abs() <= self.u_max {
            return Some(Realized {
                torque_nm: commanded,
                u: wanted_u,
                wanted_u,
                state,
                motor_acceleration: motor_accel(qdd3),
                modulus: g,
            });
        }
        let u_sat = self.u_max.copysign(wanted_u);
        // Residual of the motor equation against the plant at torque tau.
        let residual = |tau: f64| -> Option<(f64, f64)> {
            let qdd = self.knee_acceleration(input, &terms, &force, tau);
            let ev =
                self.actuator.evaluate(&state, knee_moment_of_robot_torque_nm(tau), u_sat).ok()?;
            let kin = motor_accel(qdd);
            Some((ev.motor_acceleration_rad_per_s2 - kin, kin))
        };
        let (mut t0, mut t1) = (commanded, commanded + 1.0);
        let (mut r0, _) = residual(t0)?;
        let (mut r1, mut kin1) = residual(t1)?;
        for _ in 0..12 {
            if r1 == 0.0 || (r1 - r0).abs() <= f64::MIN_POSITIVE {
                break;
            }
            let t2 = t1 - r1 * (t1 - t0) / (r1 - r0);
            (t0, r0) = (t1, r1);
            t1 = t2;
            (r1, kin1) = residual(t1)?;
            if (t1 - t0).abs() <= 1e-13 * (1.0 + t1.abs()) {
                break;
            }
        }
        Some(Realized {
            torque_nm: t1,
            u: u_sat,
            wanted_u,
            state,
            motor_acceleration: kin1,
            modulus: g,
        })
    }

    /// The realized knee torque for the delivered command `u`, with the
    /// drive's state derivatives into `rates` (length [`DRIVE_STATES`]).
    /// A state the actuator cannot take (infeasible linkage, no charge)
    /// gives `NaN`, which the integrator reports as divergence.
    pub fn rates(
        &self,
        input: &ControlInput<'_>,
        u: &Vector4<f64>,
        state: &[f64],
        rates: &mut [f64],
    ) -> f64 {
        match self.evaluate(input, u, state) {
            Some((tau, r, _)) => {
                rates[..DRIVE_STATES].copy_from_slice(&r);
                tau
            }
            None => {
                rates[..DRIVE_STATES].fill(f64::NAN);
                f64::NAN
            }
        }
    }

    /// What the drive does at one instant (the record of a run).
    pub fn sample(
        &self,
        input: &ControlInput<'_>,
        u: &Vector4<f64>,
        state: &[f64],
    ) -> Option<DriveSample> {
        let (tau, _, s) = self.evaluate(input, u, state)?;
        let mut states = [0.0; DRIVE_STATES];
        states.copy_from_slice(&state[..DRIVE_STATES]);
        Some(DriveSample {
            t_s: input.t,
            commanded_knee_nm: u[2],
            realized_knee_nm: tau,
            states,
            ..s
        })
    }

    /// Realized torque, state rates and the sample's instantaneous fields.
    fn evaluate(
        &self,
        input: &ControlInput<'_>,
        u: &Vector4<f64>,
        state: &[f64],
    ) -> Option<(f64, [f64; DRIVE_STATES], DriveSample)> {
        let charge = state[DriveState::Charge as usize];
        let r = self.realize(input, u, charge)?;
        let fixed = self.actuator.fixed();
        let design = self.actuator.design();
        let l = self.actuator.lead_m_per_rad();
        let omega = r.state.motor_speed_rad_per_s;
        let moment = knee_moment_of_robot_torque_nm(r.torque_nm);
        let ev = self.actuator.evaluate(&r.state, moment, r.u).ok()?;
        let phi = r.state.knee_angle_rad;
        let phid = knee_flexion_of_robot_rad(input.qd[2]);
        let axial = r.modulus * (moment - design.spring_stiffness_nm_per_rad * phi);
        let e6 = axial - fixed.nut_mass_kg * l * r.motor_acceleration;
        let eta = match self.actuator.friction() {
            Friction::Generalized { .. } => ev.eta,
            _ => 1.0,
        };
        let friction_w = ev.friction_torque_nm * omega + (1.0 - eta) * e6 * l * omega;
        let voltage = charge / design.capacitance_f;
        let knee_in = moment * phid;
        let ankle = self.ankle.map(|a| a.power(u[3], input.qd[3])).unwrap_or_default();
        let i_knee = ev.capacitor_current_a;
        let i_ankle = ankle.from_capacitor_w / voltage;
        let i_net = i_knee - i_ankle;
        let i_battery = self.storage.map_or(0.0, |s| s.battery_current_a(voltage, i_net));
        let mut rates = [0.0; DRIVE_STATES];
        rates[DriveState::Charge as usize] = i_net + i_battery;
        rates[DriveState::KneeInput as usize] = knee_in;
        rates[DriveState::KneeArmature as usize] =
            fixed.armature_resistance_ohm * ev.armature_current_a * ev.armature_current_a;
        rates[DriveState::KneeFriction as usize] = friction_w;
        rates[DriveState::KneeToCapacitor as usize] = voltage * i_knee;
        rates[DriveState::AnkleMechanical as usize] = ankle.mechanical_w;
        rates[DriveState::AnkleArmature as usize] = ankle.armature_loss_w;
        rates[DriveState::AnkleGear as usize] = ankle.gear_loss_w;
        rates[DriveState::AnkleConverter as usize] = ankle.converter_loss_w;
        rates[DriveState::AnkleFromCapacitor as usize] = ankle.from_capacitor_w;
        rates[DriveState::Battery as usize] = voltage * i_battery;
        rates[DriveState::Moved as usize] = knee_in.abs()
            + (voltage * i_knee).abs()
            + ankle.from_capacitor_w.abs()
            + ankle.mechanical_w.abs()
            + (voltage * i_battery).abs();
        let inertia = fixed.motor_inertia_kg_m2 + fixed.nut_mass_kg * l * l;
        let sample = DriveSample {
            t_s: input.t,
            commanded_knee_nm: u[2],
            realized_knee_nm: r.torque_nm,
            modulus_u: r.u,
            modulus_wanted_u: r.wanted_u,
            knee_flexion_rad: phi,
            knee_velocity_rad_per_s: phid,
            motor_speed_rad_per_s: omega,
            motor_acceleration_rad_per_s2: r.motor_acceleration,
            ballnut_speed_m_per_s: l * omega,
            capacitor_voltage_v: voltage,
            knee_stored_j: 0.5 * design.spring_stiffness_nm_per_rad * phi * phi
                + 0.5 * inertia * omega * omega,
            capacitor_j: 0.5 * charge * voltage,
            ankle_from_capacitor_w: ankle.from_capacitor_w,
            states: [0.0; DRIVE_STATES],
        };
        Some((r.torque_nm, rates, sample))
    }
}

/// The energy ledger of a run of the drive between two recorded samples.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DriveLedger {
    /// Mechanical energy the leg gave the knee actuator (J).
    pub knee_input_j: f64,
    /// Knee armature loss (J).
    pub knee_armature_j: f64,
    /// Knee screw friction loss (J).
    pub knee_friction_j: f64,
    /// Electrical energy the knee delivered to the capacitor (J): the
    /// knee's regeneration.
    pub knee_regenerated_j: f64,
    /// Mechanical energy the ankle drive gave the ankle (J).
    pub ankle_mechanical_j: f64,
    /// Ankle armature loss (J).
    pub ankle_armature_j: f64,
    /// Ankle gearbox loss (J).
    pub ankle_gear_j: f64,
    /// Ankle converter loss (J).
    pub ankle_converter_j: f64,
    /// Electrical energy the ankle drew from the capacitor (J): its demand.
    pub ankle_demand_j: f64,
    /// Energy the battery gave the capacitor (J, negative: took).
    pub battery_j: f64,
    /// Change of the knee actuator's stored energy (spring, motor, nut) (J).
    pub knee_stored_change_j: f64,
    /// Change of the capacitor's energy (J).
    pub capacitor_change_j: f64,
    /// Energy moved (J), the scale of [`Self::residual_j`].
    pub moved_j: f64,
}

impl DriveLedger {
    /// The ledger from `start` to `end`.
    pub fn between(start: &DriveSample, end: &DriveSample) -> Self {
        let d = |s: DriveState| end.state(s) - start.state(s);
        Self {
            knee_input_j: d(DriveState::KneeInput),
            knee_armature_j: d(DriveState::KneeArmature),
            knee_friction_j: d(DriveState::KneeFriction),
            knee_regenerated_j: d(DriveState::KneeToCapacitor),
            ankle_mechanical_j: d(DriveState::AnkleMechanical),
            ankle_armature_j: d(DriveState::AnkleArmature),
            ankle_gear_j: d(DriveState::AnkleGear),
            ankle_converter_j: d(DriveState::AnkleConverter),
            ankle_demand_j: d(DriveState::AnkleFromCapacitor),
            battery_j: d(DriveState::Battery),
            knee_stored_change_j: end.knee_stored_j - start.knee_stored_j,
            capacitor_change_j: end.capacitor_j - start.capacitor_j,
            moved_j: d(DriveState::Moved),
        }
    }

    /// Energy supplied to the system: the leg's work on the knee actuator
    /// and the battery's (J).
    pub fn supplied_j(&self) -> f64 {
        self.knee_input_j + self.battery_j
    }

    /// Energy dissipated: armature, friction, gear and converter losses (J).
    pub fn dissipated_j(&self) -> f64 {
        self.knee_armature_j
            + self.knee_friction_j
            + self.ankle_armature_j
            + self.ankle_gear_j
            + self.ankle_converter_j
    }

    /// Energy stored: the knee actuator's and the capacitor's change (J).
    pub fn stored_j(&self) -> f64 {
        self.knee_stored_change_j + self.capacitor_change_j
    }

    /// `supplied - stored - dissipated - delivered to the ankle` (J): zero
    /// but for the integration error.
    pub fn residual_j(&self) -> f64 {
        self.supplied_j() - self.stored_j() - self.dissipated_j() - self.ankle_mechanical_j
    }

    /// Share of the ankle's demand the knee's regeneration covers, in
    /// `[0, 1]` (1 without demand).
    pub fn autonomy_fraction(&self) -> f64 {
        if self.ankle_demand_j <= 0.0 {
            1.0
        } else {
            (self.knee_regenerated_j.max(0.0) / self.ankle_demand_j).min(1.0)
        }
    }
}

#[cfg(test)]
mod tests;

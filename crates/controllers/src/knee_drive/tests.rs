//! Tests of the knee drive: the convention, the ideal drive against the
//! torque source, saturation and the energy balance.

#![allow(clippy::float_cmp, reason = "the equalities asserted are exact by construction")]

use super::convention::*;

/// `q3 = -φ_k` and `u3 = M_k`: the power the leg gives the actuator,
/// `M_k φ_k'`, is the power the robot's knee drive absorbs, `-u3 q3'`.
#[test]
fn the_knee_convention_maps_angle_and_power() {
    let (phi, phid, moment) = (0.7, -2.3, 41.0);
    let q3 = robot_knee_angle_rad(phi);
    assert_eq!(q3, -0.7);
    assert_eq!(knee_flexion_of_robot_rad(q3), phi);
    let q3d = robot_knee_angle_rad(phid);
    let u3 = robot_knee_torque_nm(moment);
    assert_eq!(-u3 * q3d, moment * phid);
    assert_eq!(knee_moment_of_robot_torque_nm(u3), moment);
}

use super::{DriveLedger, DriveSample, KneeActuatorDrive, StorageLimits};
use crate::knee_drive::AnkleDrive;
use crate::stride::{StrideRun, StrideSetup, demo_setup};
use crate::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use actuator::model::Actuator;
use actuator::params::DesignParams;

fn gains() -> SwitchedGains {
    SwitchedGains::repeated(TABLE_XIV_CANDIDATES[1], TABLE_XV_HIP).unwrap()
}

fn run(setup: &StrideSetup, drive: &KneeActuatorDrive) -> (StrideRun, Vec<DriveSample>) {
    let (run, samples) = setup.simulate_with_knee_drive(&gains(), drive).unwrap();
    assert!(run.failure.is_none(), "{:?}", run.failure);
    assert_eq!(samples.len(), run.time_s.len());
    (run, samples)
}

/// The basic model with `u` unbounded realizes every command exactly: the
/// loop is the torque-controlled loop (the drive's states only ride along).
#[test]
fn an_unsaturated_basic_drive_reproduces_the_torque_source() {
    let setup = demo_setup(None).unwrap();
    let ideal = setup.simulate(&gains()).unwrap();
    let mut drive =
        KneeActuatorDrive::new(Actuator::basic(DesignParams::table_iv()).unwrap(), setup.plant);
    drive.u_max = f64::INFINITY;
    let (driven, samples) = run(&setup, &drive);
    let mut worst = 0.0f64;
    for j in 0..4 {
        for (a, b) in ideal.q[j].iter().zip(&driven.q[j]) {
            worst = worst.max((a - b).abs());
        }
    }
    assert!(worst <= 1e-6, "tracking differs by {worst} rad");
    for s in &samples {
        assert_eq!(s.realized_knee_nm, s.commanded_knee_nm);
    }
    // The drive moved energy (so the comparison is not vacuous).
    let ledger = DriveLedger::between(&samples[0], samples.last().unwrap());
    assert!(ledger.moved_j > 1.0, "{ledger:?}");
}

/// The demo set-up integrated at a tenth of the Chapter V tolerances: the
/// energy ledger closes to about 1e-8 of the energy moved there (at the
/// default tolerances to about 4e-6).
fn tight_setup() -> StrideSetup {
    let mut setup = demo_setup(None).unwrap();
    if let crate::hip::Integration::Adaptive(t) = setup.integration {
        setup.integration = crate::hip::Integration::Adaptive(t.scaled(0.1));
    }
    setup
}

/// The generalized-friction drive with the powered ankle and a battery:
/// over the stride, supplied = stored + dissipated + delivered to the
/// ankle, to 1e-6 of the energy moved; `|u| <= 1` everywhere; the
/// capacitor voltage inside its limits.
#[test]
fn the_whole_system_balances_its_energy_over_a_stride() {
    let setup = tight_setup();
    let design = DesignParams::table_iv();
    let mut drive = KneeActuatorDrive::new(Actuator::generalized(design).unwrap(), setup.plant);
    drive.ankle = Some(AnkleDrive::table_i_motor(100.0));
    let v0 = design.initial_voltage_v();
    // Limits just around the start so that the battery works.
    drive.storage =
        Some(StorageLimits { min_voltage_v: v0 - 1e-3, max_voltage_v: v0 + 1e-3, band_v: 2e-4 });
    let (_, samples) = run(&setup, &drive);
    let ledger = DriveLedger::between(&samples[0], samples.last().unwrap());
    let saturated = samples.iter().filter(|s| s.modulus_wanted_u.abs() > 1.0).count();
    assert_eq!(saturated, 0);
    for s in &samples {
        assert!(s.modulus_u.abs() <= 1.0, "{s:?}");
        assert!((v0 - 1e-3 - 1e-5..=v0 + 1e-3 + 1e-5).contains(&s.capacitor_voltage_v), "{s:?}");
    }
    assert!(ledger.residual_j().abs() <= 1e-6 * ledger.moved_j, "{ledger:?}");
    assert!(ledger.ankle_demand_j > 0.0 && ledger.battery_j != 0.0, "{ledger:?}");
}

/// A DC-DC stage limited to half the `|u|` the stride asks for saturates:
/// there the realized torque differs from the command, `|u|` stays at its
/// bound, the loop's knee follows another path, and the energy still
/// balances.
#[test]
fn a_saturated_modulus_changes_the_torque_and_the_loop_feels_it() {
    let setup = tight_setup();
    let design = DesignParams::table_iv();
    let mut drive = KneeActuatorDrive::new(Actuator::basic(design).unwrap(), setup.plant);
    drive.u_max = f64::INFINITY;
    let (free, free_samples) = run(&setup, &drive);
    let peak = free_samples.iter().map(|s| s.modulus_u.abs()).fold(0.0, f64::max);
    drive.u_max = 0.5 * peak;
    let (limited, samples) = run(&setup, &drive);
    let mut saturated = 0;
    for s in &samples {
        assert!(s.modulus_u.abs() <= drive.u_max * (1.0 + 1e-12), "{s:?}");
        if s.modulus_wanted_u.abs() > drive.u_max {
            saturated += 1;
            assert_eq!(s.modulus_u.abs(), drive.u_max);
        } else {
            assert_eq!(s.realized_knee_nm, s.commanded_knee_nm);
        }
    }
    assert!(saturated > 0);
    let differs =
        samples.iter().filter(|s| (s.realized_knee_nm - s.commanded_knee_nm).abs() > 1e-3).count();
    assert!(differs > 0);
    let moved = free.q[2].iter().zip(&limited.q[2]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(moved > 1e-4, "the knee moved by {moved} rad");
    let ledger = DriveLedger::between(&samples[0], samples.last().unwrap());
    assert!(ledger.residual_j().abs() <= 1e-6 * ledger.moved_j, "{ledger:?}");
}

/// The ankle's power flows: motoring at `N` = 100, 0.9, 0.9 the converter
/// draws `(τ ω / η_g + R i^2) / η_c` with `i = τ / (N η_g α)`; back-driven it
/// returns `η_c (η_g τ ω + R i^2)` with `i = η_g τ / (N α)`.
#[test]
fn the_ankle_drive_pays_its_losses_both_ways() {
    let a = AnkleDrive::table_i_motor(100.0);
    let (tau, w) = (60.0, 3.0);
    let p = a.power(tau, w);
    let i = tau / (100.0 * 0.9 * 0.054);
    let drawn = (tau * w / 0.9 + 0.0821 * i * i) / 0.9;
    assert!((p.from_capacitor_w - drawn).abs() < 1e-9 * drawn, "{p:?}");
    let back = a.power(tau, -w);
    let i = 0.9 * tau / (100.0 * 0.054);
    let returned = 0.9 * (-0.9 * tau * w + 0.0821 * i * i);
    assert!((back.from_capacitor_w - returned).abs() < 1e-9, "{back:?}");
    for q in [p, back] {
        assert!(q.gear_loss_w > 0.0 && q.converter_loss_w > 0.0 && q.armature_loss_w > 0.0);
        let sum = q.mechanical_w + q.gear_loss_w + q.armature_loss_w + q.converter_loss_w;
        assert!((sum - q.from_capacitor_w).abs() < 1e-9);
    }
}

/// The battery takes all of a net inflow at `V_max`, none below the band,
/// and supplies all of a net outflow at `V_min`.
#[test]
fn the_battery_holds_the_voltage_limits() {
    let s = StorageLimits { min_voltage_v: 10.0, max_voltage_v: 40.0, band_v: 1.0 };
    assert_eq!(s.battery_current_a(40.0, 2.0), -2.0);
    assert_eq!(s.battery_current_a(38.0, 2.0), 0.0);
    assert_eq!(s.battery_current_a(39.5, 2.0), -1.0);
    assert_eq!(s.battery_current_a(40.0, -2.0), 0.0);
    assert_eq!(s.battery_current_a(10.0, -2.0), 2.0);
    assert_eq!(s.battery_current_a(10.0, 2.0), 0.0);
    assert!(StorageLimits { band_v: 20.0, ..s }.validate().is_err());
}

/// A stride started where the last one ended begins at its end state and
/// FSM state, and carries the charge it is given.
#[test]
fn a_stride_continues_from_where_the_last_ended() {
    let setup = demo_setup(None).unwrap();
    let mut drive =
        KneeActuatorDrive::new(Actuator::basic(DesignParams::table_iv()).unwrap(), setup.plant);
    let (first, driven) = setup.simulate_knee_drive_from(&gains(), &drive, None).unwrap();
    assert!(first.failure.is_none(), "{:?}", first.failure);
    let end = driven.end.unwrap();
    let last = driven.samples.last().unwrap();
    drive.initial_charge_c = last.state(super::DriveState::Charge);
    let (second, next) = setup.simulate_knee_drive_from(&gains(), &drive, Some(&end)).unwrap();
    assert!(second.failure.is_none(), "{:?}", second.failure);
    for j in 0..4 {
        assert_eq!(second.q[j][0], end.q[j]);
        assert_eq!(first.q[j].last().copied(), Some(end.q[j]));
    }
    assert_eq!(second.switches[0].1, end.state);
    assert_eq!(next.samples[0].capacitor_voltage_v, last.capacitor_voltage_v);
}

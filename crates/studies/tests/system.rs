//! The whole-prosthesis study (`studies::system`) on the bundled trial in
//! its quick mode: the energy balance of the whole system over the strides,
//! `|u|` within its bound, the summary without `null`, the files written.

use studies::system::{Config, run};

fn has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(has_null),
        serde_json::Value::Object(o) => o.values().any(has_null),
        _ => false,
    }
}

#[test]
fn the_whole_system_balances_over_the_strides_and_reports_without_null() {
    let config = Config { quick: true, ..Config::default() };
    let report = run(&config).unwrap();
    assert!(report.strides.len() >= 2, "{:?}", report.summary.diagnostics);
    let (mut residual, mut moved) = (0.0, 0.0);
    for s in &report.strides {
        residual += s.ledger.residual_j();
        moved += s.ledger.moved_j;
        // The ledger's parts are what the capacitor saw.
        let capacitor = s.ledger.knee_regenerated_j - s.ledger.ankle_demand_j + s.ledger.battery_j;
        assert!((capacitor - s.ledger.capacitor_change_j).abs() <= 1e-6 * s.ledger.moved_j);
        assert!(s.ledger.knee_armature_j > 0.0 && s.ledger.knee_friction_j > 0.0);
        assert!(s.ledger.ankle_demand_j > 0.0);
    }
    assert!(residual.abs() <= 1e-6 * moved, "residual {residual} J of {moved} J moved");
    // Consecutive strides carry the charge: each starts where the last ended.
    for w in report.strides.windows(2) {
        assert!((w[1].voltage_start_v - w[0].voltage_end_v).abs() < 1e-9);
    }
    for s in &report.last_samples {
        assert!(s.modulus_u.abs() <= config.u_max, "{s:?}");
    }
    let dir = std::env::temp_dir().join(format!("regen-leg-system-{}", std::process::id()));
    report.write(&dir).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(!has_null(&summary), "{summary}");
    for key in [
        "strides",
        "knee_regenerated_J_per_stride",
        "ankle_demand_J_per_stride",
        "autonomy_fraction",
        "capacitor_voltage_V",
        "upper_bound_J",
        "fraction_of_bound",
        "battery_J_per_stride",
        "q3_rms_rad",
        "q4_rms_rad",
        "grf_rms_N",
    ] {
        assert!(summary.get(key).is_some(), "{key} missing");
    }
    let a = summary["autonomy_fraction"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&a));
    for f in ["capacitor_voltage.svg", "energy_per_element.svg", "modulus_u.svg", "knee_torque.svg"]
    {
        assert!(std::fs::read_to_string(dir.join(f)).unwrap().contains("<svg"), "{f}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Winter's Appendix A ankle (with the shared data only): heel contact to
/// heel contact, 0.987 s; its positive and net ankle work as integrated
/// independently (trapezoid of `M (ω_foot - ω_leg)` over frames 28-97):
/// 24.1376 J and 19.2798 J; the drive needs more than the positive work.
#[test]
fn winter_s_ankle_work_on_its_stride() {
    let Ok(Some(dir)) = gait_data::data_dirs::shared_data_dir_checked() else {
        return;
    };
    let w = studies::system::winter::winter_ankle(
        &dir.join("winter"),
        studies::system::MOTOR_MAX_SPEED_RAD_PER_S,
    )
    .unwrap();
    assert!((w.stride_s - 0.987).abs() < 1e-9, "{w:?}");
    assert!((w.positive_work_j - 24.1376325).abs() < 1e-6, "{w:?}");
    assert!((w.net_work_j - 19.279766).abs() < 1e-6, "{w:?}");
    assert!(w.drive_demand_j > w.positive_work_j, "{w:?}");
}

/// Co-design in quick mode: the BBO over the design on the closed-loop
/// knee starts from the thesis' Table V trial 1 design and keeps its
/// elites, so its optimum charges at least as much on that knee.
#[test]
fn the_design_optimized_on_the_closed_loop_knee_beats_the_thesis_design_there() {
    let config = Config {
        quick: true,
        co_design: true,
        chapter3_designs: false,
        max_strides: 1,
        ..Config::default()
    };
    let report = run(&config).unwrap();
    let c = &report.summary.co_design;
    let optimum = c["optimum_charge_gain_C"]["closed_loop_knee"].as_f64().unwrap();
    let thesis = c["table_v_trial_1_charge_gain_C"]["closed_loop_knee"].as_f64().unwrap();
    assert!(optimum >= thesis, "{c}");
    assert!(c["optimum_in_the_loop"]["knee_regenerated_J"].as_f64().is_some(), "{c}");
}

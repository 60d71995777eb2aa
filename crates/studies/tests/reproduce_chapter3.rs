//! End-to-end test of Chapter III, quick (BBO shrunk to 40 x 20, polishes
//! to 100 evaluations): `studies::chapter3::run` on the thesis' CC stride
//! when `REGEN_LEG_DATA_DIR` is set (CI) and on the bundled CSU stride
//! otherwise, its report written atomically, and `summary.json` carrying
//! every key scripts read, in SI units, with five trials per designed model.
//! One smoke test runs the `reproduce` binary on the bundled trial and checks
//! that its charge is the library route's to the last bit.
//!
//! On the CC stride the fixed-parameter rows are checked against the
//! thesis' printed values (Table IV: 0.3932 C, 11.94 J, 26.58 J, 1421 N;
//! complex 0.2620 C, 7.95 J, ~97 %; Table V trial 1: 0.056 C, 1.85 J,
//! 9.67 J), at the tolerances (1 %, 3 %, and "about" as 3 %). The
//! shrunk BBO is only required to find feasible designs.

use std::path::Path;
use std::process::Command;

use actuator::model::Actuator;
use actuator::params::DesignParams;
use actuator::simulate::simulate_stride;
use serde_json::Value;
use studies::chapter3::{Config, REPORT_SUBSTEPS, run};
use studies::knee_stride::knee_stride_from_trial;
use studies::trial::{TrialSpec, load};

fn number(summary: &Value, path: &[&str]) -> f64 {
    let mut v = summary;
    for key in path {
        v = &v[*key];
    }
    v.as_f64().unwrap_or_else(|| panic!("summary.json: {} is not a number: {v}", path.join(".")))
}

#[track_caller]
fn within(what: &str, ours: f64, thesis: f64, rel: f64) {
    let e = (ours - thesis).abs() / thesis.abs();
    assert!(e <= rel, "{what}: ours {ours}, thesis {thesis}, rel. error {e:.4} > {rel}");
}

#[test]
fn chapter3_quick_writes_every_summary_key() {
    let out_root = std::env::temp_dir().join(format!("regen-leg-ch3-{}", std::process::id()));
    let data = gait_data::data_dirs::shared_data_dir();
    let report = run(&Config { quick: true, ..Config::default() }).expect("chapter 3 runs");
    let dir = out_root.join("chapter3");
    let index = report.write(&dir).expect("report written");
    assert!(index.ends_with("index.html") && index.exists());
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("summary.json")).expect("summary.json written"),
    )
    .expect("summary.json is JSON");

    for (group, keys) in [
        (
            "basic_table_iv",
            &[
                "charge_gain_C",
                "energy_gain_J",
                "human_energy_J",
                "peak_axial_force_N",
                "tracking_rms_rad",
            ][..],
        ),
        ("complex_table_iv", &["charge_gain_C", "energy_gain_J", "min_screw_efficiency"][..]),
        ("generalized_table_v_trial1", &["charge_gain_C", "energy_gain_J", "friction_loss_J"][..]),
        ("bbo_basic", &["best_charge_gain_C", "seed"][..]),
    ] {
        for key in keys {
            let v = number(&summary, &[group, key]);
            assert!(v.is_finite(), "{group}.{key} = {v}");
        }
    }
    for (list, entries) in [
        ("bbo_generalized", &summary["bbo_generalized"]),
        ("bbo_complex", &summary["bbo_complex"]["trials"]),
        ("bbo_basic.trials", &summary["bbo_basic"]["trials"]),
    ] {
        let entries = entries.as_array().unwrap_or_else(|| panic!("{list} is not a list"));
        assert_eq!(entries.len(), 5, "{list}: five seeded trials");
        let mut seeds: Vec<u64> = entries.iter().map(|t| t["seed"].as_u64().unwrap()).collect();
        seeds.dedup();
        assert_eq!(seeds.len(), 5, "{list}: distinct seeds");
        for t in entries {
            for key in ["charge_gain_C", "energy_gain_J"] {
                let v = t[key].as_f64().unwrap_or(f64::NAN);
                assert!(v.is_finite() && v > 0.0, "{list}: {key} = {v} (a feasible design)");
            }
        }
    }
    for t in summary["bbo_generalized"].as_array().unwrap() {
        assert!(t["friction_loss_J"].as_f64().unwrap() > 0.0);
    }

    if data.is_some() {
        assert_eq!(summary["comparable_with_thesis"], Value::Bool(true));
        within(
            "basic charge",
            number(&summary, &["basic_table_iv", "charge_gain_C"]),
            0.3932,
            0.01,
        );
        within("basic energy", number(&summary, &["basic_table_iv", "energy_gain_J"]), 11.94, 0.01);
        within("human input", number(&summary, &["basic_table_iv", "human_energy_J"]), 26.58, 0.01);
        within(
            "peak force",
            number(&summary, &["basic_table_iv", "peak_axial_force_N"]),
            1421.0,
            0.01,
        );
        let rms = number(&summary, &["basic_table_iv", "tracking_rms_rad"]);
        assert!(rms <= 7.52e-5, "tracking RMS {rms} rad: same order as the thesis' or better");
        within(
            "complex charge",
            number(&summary, &["complex_table_iv", "charge_gain_C"]),
            0.2620,
            0.03,
        );
        within(
            "complex energy",
            number(&summary, &["complex_table_iv", "energy_gain_J"]),
            7.95,
            0.03,
        );
        within(
            "screw efficiency",
            number(&summary, &["complex_table_iv", "min_screw_efficiency"]),
            0.97,
            0.03,
        );
        let table_v1 = "generalized_table_v_trial1";
        within("generalized charge", number(&summary, &[table_v1, "charge_gain_C"]), 0.056, 0.03);
        within("generalized energy", number(&summary, &[table_v1, "energy_gain_J"]), 1.85, 0.03);
        within(
            "generalized friction",
            number(&summary, &[table_v1, "friction_loss_J"]),
            9.67,
            0.03,
        );
    } else {
        assert_eq!(summary["comparable_with_thesis"], Value::Bool(false));
    }

    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("output folder")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left behind: {leftovers:?}");
    assert!(Path::new(&dir.join("table.txt")).exists());
    std::fs::remove_dir_all(&out_root).expect("cleanup");
}

/// The bundled trial's first heel-strike stride, Table IV basic design: the
/// documented library route (gap-filled trial, `Stride::samples()`,
/// `knee_stride`, the one bridge to the actuator) and `reproduce chapter3
/// --input` give the same charge gain, bit for bit.
#[test]
fn bundled_stride_charge_is_one_number_library_and_binary() {
    use gait_data::events::{EventConfig, StrideBoundary, detect_events, strides};
    use gait_data::gaps::{GapPolicy, fill_trial_gaps};
    use gait_data::inverse_dynamics::{
        InverseDynamicsConfig, LEG2D_CUTOFF_HZ, inverse_dynamics_2d,
    };
    use studies::knee_stride::KneeStride;

    // By hand from gait-data, as the gait-data docs describe it.
    let path = gait_data::data_dirs::bundled_csu_trial();
    let mut trial = gait_data::readers::csu::read_csu_trial(
        &path,
        gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG,
    )
    .unwrap();
    let names = ["RSHO", "RGTRO", "RLEK", "RLM", "RHEE", "RMT5"];
    fill_trial_gaps(&mut trial, &names, &GapPolicy::default_for_markers()).unwrap();
    let id = inverse_dynamics_2d(&trial, &InverseDynamicsConfig::leg2d_csu_right(LEG2D_CUTOFF_HZ))
        .unwrap();
    let fy = &trial.force_plate().unwrap().fy_n;
    let events =
        detect_events(&trial.source, &trial.time_s, fy, &EventConfig::default_50n()).unwrap();
    let stride = strides(&events, StrideBoundary::HeelStrike)[0];
    let by_hand = KneeStride::from_gait_data(
        id.knee_stride(
            stride.samples(),
            gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG,
            &trial.source,
        )
        .unwrap(),
        "by hand",
        false,
    );
    // Through studies' own path.
    let (library, excluded) =
        knee_stride_from_trial(&load(&TrialSpec::bundled()).unwrap(), None).unwrap();
    assert!(excluded.is_empty());
    assert_eq!(library.time_s.len(), stride.end.index - stride.start.index + 1, "closed window");
    assert_eq!(by_hand.time_s, library.time_s);
    assert_eq!(by_hand.knee_moment_nm, library.knee_moment_nm);
    let charge = |k: &KneeStride| {
        let r = k.reference(REPORT_SUBSTEPS).unwrap();
        simulate_stride(&Actuator::basic(DesignParams::table_iv()).unwrap(), &r)
            .unwrap()
            .summary
            .charge_gain_c
    };
    let q_library = charge(&library);
    assert_eq!(charge(&by_hand).to_bits(), q_library.to_bits());

    // The binary on the same trial.
    let out_root = std::env::temp_dir().join(format!("regen-leg-ch3-bin-{}", std::process::id()));
    let bundled = path.display().to_string();
    let bundled_mass = gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG.to_string();
    let output = Command::new(env!("CARGO_BIN_EXE_reproduce"))
        .args(["chapter3", "--quick", "--input", &bundled, "--mass", &bundled_mass])
        .env("REGEN_LEG_REPRODUCE_DIR", &out_root)
        .output()
        .expect("reproduce binary runs");
    assert!(
        output.status.success(),
        "reproduce chapter3 --input failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    // The shortest decimal that names an f64 names exactly one: equal text
    // is equal bits (no parse rounding in between).
    let text = std::fs::read_to_string(out_root.join("chapter3").join("summary.json")).unwrap();
    let group = text.find("\"basic_table_iv\"").expect("basic_table_iv in summary.json");
    let key = "\"charge_gain_C\":";
    let at = group + text[group..].find(key).expect("its charge_gain_C") + key.len();
    let q_binary: String = text[at..]
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | 'E' | '+'))
        .collect();
    assert_eq!(
        q_binary,
        serde_json::to_string(&q_library).unwrap(),
        "binary vs library charge (C)"
    );
    assert!(out_root.join("chapter3").join("index.html").exists());
    std::fs::remove_dir_all(&out_root).expect("cleanup");
}

//! The Chapter V across-strides study (`studies::chapter5_strides`) on the
//! bundled trial: its seed-1 cell is the cost of an independently built
//! Chapter V stride, the strides that cannot be built are rows with their
//! typed errors, the mirrored trial gives the same closed loop, a tuning run
//! starts from the Table XIV seeds and resumes from its checkpoint, and
//! `summary.json` holds no `null`. With `REGEN_LEG_DATA_DIR`, the C3D leg
//! without a known-GRF stride is a typed error and the other trials build.

use controllers::physics::LoopPhysics;
use controllers::switched::{SwitchedGains, TABLE_XIV_CANDIDATES, TABLE_XV_HIP};
use evo_opt::BboSettings;
use studies::StudyError;
use studies::chapter5::{PhysicsChoice, SetupError, StrideOptions, trial_stride};
use studies::chapter5_strides::{Config, Report, default_strides, run};
use studies::trial::TrialSpec;

/// The bundled trial's four strides of the study, no tuning.
fn bundled_config() -> Config {
    Config { strides: default_strides(None), tune_on: Vec::new(), ..Config::quick(None) }
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("regen-leg-strides5-{name}-{}", std::process::id()))
}

fn no_null(v: &serde_json::Value, at: &str) {
    match v {
        serde_json::Value::Null => panic!("null at {at}"),
        serde_json::Value::Array(a) => {
            a.iter().enumerate().for_each(|(k, x)| no_null(x, &format!("{at}/{k}")));
        }
        serde_json::Value::Object(o) => {
            o.iter().for_each(|(k, x)| no_null(x, &format!("{at}/{k}")))
        }
        _ => {}
    }
}

fn error_of<'a>(report: &'a Report, label: &str) -> &'a StudyError {
    let b = report.builds.iter().find(|b| b.source.label == label).expect("a stride of the table");
    assert!(b.stride.is_none(), "{label} was built");
    b.error.as_ref().expect("an unbuilt stride keeps its error")
}

#[test]
fn seed1_cell_is_the_cost_of_an_independently_built_stride_and_unbuildable_strides_are_typed() {
    let report = run(&bundled_config()).expect("the study runs on the bundled trial");

    // The same stride built by hand as the Chapter V study builds it.
    let (mut stride, _) =
        trial_stride(&TrialSpec::bundled(), &StrideOptions::default()).expect("bundled stride");
    stride.setup.integration = studies::chapter5::Config::default().integration();
    stride.setup.physics = LoopPhysics::as_built();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/chapter5_seed1_gains.json"
    ))
    .unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let gains: Vec<f64> =
        json["gains"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let g = SwitchedGains::from_vector(&gains, TABLE_XV_HIP).unwrap();
    let expected = stride.setup.cost(&g).unwrap().cost;
    // `docs/chapter5.md`: the seed-1 optimum costs 0.3474 on this loop.
    assert!((expected - 0.3474).abs() < 5e-4, "independent cost {expected}");
    let cell = report.summary.cell("stored as-built optimum seed 1", "csu R 1").expect("cell");
    assert!(cell.feasible);
    assert_eq!(cell.cost.to_bits(), expected.to_bits(), "{} vs {expected}", cell.cost);
    let s1 = &report.summary.strides[0];
    assert_eq!(s1.reference_energy_j.unwrap().to_bits(), stride.setup.reference_energy_j.to_bits());

    // The bundled trial has one toe-off to toe-off stride and no left leg.
    assert!(
        matches!(
            error_of(&report, "csu R 2"),
            StudyError::Setup(SetupError::NoSuchStride { stride: 2, available: 1, .. })
        ),
        "{}",
        error_of(&report, "csu R 2")
    );
    assert!(
        matches!(error_of(&report, "csu L 1"), StudyError::Trial { .. }),
        "{}",
        error_of(&report, "csu L 1")
    );
    // Their columns are empty in every row; the built ones are not.
    let labels: Vec<&str> = report.summary.strides.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels, ["csu R 1", "csu R 2", "csu R 1 mirrored", "csu L 1"]);
    let matrix = report.summary.cost_matrix();
    assert_eq!(matrix.len(), 2 + 2 + 5, "stored, Table XIV and Table XVII rows");
    for row in &matrix {
        assert!(row[1].is_none() && row[3].is_none(), "{row:?}");
        assert!(row[0].is_some() && row[2].is_some(), "{row:?}");
    }
    let md = report.table_md();
    assert!(md.contains("no: --stride 2: the trial has 1"), "{md}");

    // The mirrored trial (a subject walking toward -x) is the same closed loop.
    for g in &report.summary.gain_sets {
        let (a, b) = (g.cells[0].cost, g.cells[1].cost);
        assert_eq!(g.cells[1].stride, "csu R 1 mirrored");
        assert!((a - b).abs() < 1e-3 * a, "{}: {a} vs {b} mirrored", g.name);
    }

    let dir = temp_dir("write");
    report.write(&dir).expect("writes");
    for f in ["summary.json", "table.md", "cells.csv", "cost_matrix.csv", "cost_heatmap.svg"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    no_null(&v, "");
    assert_eq!(v["strides"][1]["built"], false);
    assert!(v["strides"][1]["error"].as_str().unwrap().contains("--stride 2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_tuning_run_starts_from_the_table_xiv_seeds_and_resumes_from_its_checkpoint() {
    let dir = temp_dir("tune");
    let config = Config {
        strides: default_strides(None).into_iter().take(1).collect(),
        tune_on: vec!["csu R 1".into()],
        bbo: BboSettings { population_size: 4, generations: 1, ..BboSettings::thesis_controller() },
        checkpoint_dir: Some(dir.clone()),
        ..Config::quick(None)
    };
    let report = run(&config).expect("runs");
    let s = &report.summary;
    assert_eq!(s.tuned.len(), 1);
    let t = &s.tuned[0];
    assert_eq!(t.evaluations, 8, "4 x (1 + 1) strides");
    let cell = s.cell("BBO 4x1 on csu R 1", "csu R 1").expect("the tuned row");
    // The tuned row's cell is the BBO's own best cost, re-evaluated.
    assert_eq!(cell.cost.to_bits(), t.best_cost.to_bits(), "{} vs {}", cell.cost, t.best_cost);
    // Seeded with the Table XIV candidates: no worse than the better one.
    let seeds = TABLE_XIV_CANDIDATES
        .iter()
        .map(|c| {
            let g = SwitchedGains::repeated(*c, TABLE_XV_HIP).unwrap().to_vector();
            s.gain_sets.iter().find(|x| x.gains == g).expect("a Table XIV row").cells[0].cost
        })
        .fold(f64::INFINITY, f64::min);
    assert!(t.best_cost <= seeds, "tuned {} vs seeds {seeds}", t.best_cost);
    // The checkpoint is there and a second run resumes from it to the same gains.
    let files = std::fs::read_dir(&dir).unwrap().count();
    assert!(files >= 1, "no checkpoint written");
    let again = run(&config).expect("resumes");
    assert_eq!(again.summary.tuned[0].gains, t.gains);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_settings_are_option_errors() {
    let unknown = Config { tune_on: vec!["no such stride".into()], ..bundled_config() };
    let e = run(&unknown).unwrap_err();
    assert!(matches!(e, StudyError::Option { option: "tune_on", .. }), "{e}");
    let mut twice = bundled_config();
    twice.strides.push(twice.strides[0].clone());
    let e = run(&twice).unwrap_err();
    assert!(matches!(e, StudyError::Option { option: "strides", .. }), "{e}");
}

#[test]
fn with_the_shared_data_the_other_trials_build_and_a_leg_without_a_known_grf_stride_is_typed() {
    let Some(data) = gait_data::data_dirs::shared_data_dir_or_skip("strides5_shared") else {
        return;
    };
    let config = Config {
        strides: default_strides(Some(&data)).into_iter().skip(4).collect(),
        tune_on: Vec::new(),
        physics: PhysicsChoice::AsBuilt,
        ..Config::quick(None)
    };
    let report = run(&config).expect("runs");
    assert!(
        matches!(
            error_of(&report, "gait-pig L 1"),
            StudyError::Setup(SetupError::NoKnownGrfStride { stride: 1, available: 0 })
        ),
        "{}",
        error_of(&report, "gait-pig L 1")
    );
    for label in ["winter R 1", "gait-pig R 1", "gait-raw R 1"] {
        let s = report.summary.strides.iter().find(|s| s.label == label).unwrap();
        assert!(s.built, "{label}: {:?}", s.error);
        assert_eq!(s.overground, Some(true), "{label}");
    }
}

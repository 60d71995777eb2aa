//! Chapter IV through the library on the bundled trial: every stride the
//! trial gives is fitted (both windows, IK and marker kinematics), and a fit
//! with Table VIII's printed threshold range, which lies below every heel
//! and toe height of our surface-referenced data, is flagged as never
//! touching the ground instead of being reported like any other fit.

mod common;

use studies::Severity;
use studies::chapter4::{Config, run};
use studies::trial::TrialSpec;

fn bundled(printed_threshold_range: bool) -> studies::chapter4::Report {
    let config = Config {
        trial: Some(TrialSpec::bundled()),
        seeds: 1,
        printed_threshold_range,
        ..Config::default()
    };
    run(&config).expect("chapter 4 runs on the bundled trial")
}

#[test]
fn every_stride_of_the_trial_is_fitted_and_the_model_touches_the_ground() {
    let report = bundled(false);
    let s = &report.summary;
    // The bundled trial: two toe offs and three heel strikes (data README):
    // one TO-TO and two HS-HS strides, for the IK and the marker dataset.
    let windows: Vec<(&str, &str, usize)> =
        s.fits.iter().map(|f| (f.dataset.as_str(), f.window, f.stride)).collect();
    for dataset in ["rawdata", "rawdata-markers"] {
        for (window, stride) in [("TO-TO", 1), ("HS-HS", 1), ("HS-HS", 2)] {
            assert!(
                windows.contains(&(dataset, window, stride)),
                "{dataset} {window} {stride}: {windows:?}"
            );
        }
    }
    assert_eq!(s.fits.len(), 6, "{windows:?}");
    assert!(s.diagnostics.iter().all(|d| d.code != "contact_never_touches"), "{:?}", s.diagnostics);
    for f in &s.fits {
        assert!(
            f.cost_n < 0.2 * gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG * 9.806_65,
            "{} {} {}: {} N",
            f.dataset,
            f.window,
            f.stride,
            f.cost_n
        );
    }
    let dir = std::env::temp_dir().join(format!("regen-leg-ch4-lib-{}", std::process::id()));
    report.write(&dir).expect("report written");
    for file in [
        "summary.json",
        "table_ix.csv",
        "table_ix.md",
        "index.html",
        "fits/index.html",
        "fits/rawdata_toto1_vertical.svg",
        "fit_curves.csv",
        "fit_convergence.csv",
    ] {
        assert!(dir.join(file).is_file(), "{file} not written");
    }
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

#[test]
fn a_fit_that_never_touches_the_ground_is_flagged() {
    let report = bundled(true);
    let flagged: Vec<_> =
        report.summary.diagnostics.iter().filter(|d| d.code == "contact_never_touches").collect();
    // Every fit, PSO and polished, with the printed range stays in the air.
    assert_eq!(flagged.len(), 2 * report.summary.fits.len(), "{:?}", report.summary.diagnostics);
    assert!(flagged.iter().all(|d| d.severity == Severity::Warning));
    let to_to = &report.summary.fits.iter().find(|f| f.window == "TO-TO").expect("a TO-TO fit");
    assert!(
        to_to.cost_n > 400.0,
        "a model in the air leaves the whole GRF as error: {}",
        to_to.cost_n
    );
}

/// The bundled trial with its hip marker (RGTRO) lost for 23 frames
/// (60..83, 7.60-7.82 s, inside heel-strike stride 1 at 7.22-8.42 s): the
/// gap is not filled, the IK dataset leaves out the stride holding it and
/// names the marker, and fits the others; the marker dataset (heel and toe
/// only) fits every stride. The trial is a temporary copy of the bundled
/// file with the marker's cells `NaN`, the lab's code for a lost marker.
#[test]
fn a_23_frame_hip_gap_leaves_out_only_its_stride() {
    let path = common::trial_with_hip_gap("ch4", &[(60, 83)]);
    let trial = common::bundled_subject_right_leg(&path);
    let report = run(&Config { trial: Some(trial), seeds: 1, ..Config::default() })
        .expect("a gap in one stride does not stop the trial");
    std::fs::remove_dir_all(path.parent().unwrap()).unwrap();
    let s = &report.summary;
    let fitted: Vec<(&str, &str, usize)> =
        s.fits.iter().map(|f| (f.dataset.as_str(), f.window, f.stride)).collect();
    assert!(!fitted.contains(&("rawdata", "HS-HS", 1)), "{fitted:?}");
    for stride in [("rawdata", "HS-HS", 2), ("rawdata", "TO-TO", 1)] {
        assert!(fitted.contains(&stride), "{stride:?} not fitted: {fitted:?}");
    }
    for (window, stride) in [("TO-TO", 1), ("HS-HS", 1), ("HS-HS", 2)] {
        assert!(fitted.contains(&("rawdata-markers", window, stride)), "{fitted:?}");
    }
    let excluded: Vec<_> =
        s.diagnostics.iter().filter(|d| d.severity == Severity::Excluded).collect();
    assert_eq!(excluded.len(), 1, "{:?}", s.diagnostics);
    let m = &excluded[0].message;
    assert!(
        m.contains("rawdata HS-HS stride 1") && m.contains("RGTRO") && m.contains("23 frames"),
        "{m}"
    );
}

//! The studies on a real lab C3D file: `gait-pig.c3d` of the c3d.org
//! samples (Vicon, Plug-in Gait lower body, two plates, overground). It has
//! no trochanter and no heel marker, so the trial loads only with the
//! substitutes asked for, each flagged; without them the error names the
//! missing role, the names looked for and the flag. Chapter V's stride runs
//! toe off to toe off over swing plus a clean plate stance with the ground
//! still, and Chapter IV fits that stride. Skipped without
//! `REGEN_LEG_DATA_DIR`, mandatory with it.

use std::path::PathBuf;

use gait_data::c3d::markerset::RoleSource;
use gait_data::error::GaitDataError;
use studies::trial::{HeelOffsets, HipSubstituteSpec, TrialSpec, load};
use studies::{Severity, StudyError};

/// Body mass (kg) from the file's own plates: body weight 593 N by
/// momentum balance over one stride (`docs/c3d.md`), / 9.81 m/s².
const MASS_KG: f64 = 60.5;

/// Heel offsets in the ankle-toe line (m), as the gait-data C3D tests.
const HEEL: HeelOffsets = HeelOffsets { along_m: -0.07, up_m: -0.03 };

fn gait_pig(test: &str) -> Option<PathBuf> {
    Some(
        gait_data::data_dirs::shared_data_dir_or_skip(test)?
            .join("c3d-org-samples")
            .join("gait-pig.c3d"),
    )
}

fn spec(path: PathBuf, hip: bool, heel: bool) -> TrialSpec {
    TrialSpec {
        side: Some("R".into()),
        hip_substitute: hip.then_some(HipSubstituteSpec::Harrington2007),
        heel_substitute: heel.then_some(HEEL),
        trunk_marker: Some("SACR".into()),
        ..TrialSpec::file(path, MASS_KG)
    }
}

#[test]
fn gait_pig_with_substitutes_gives_a_complete_right_leg_with_flagged_substitutes() {
    let Some(path) = gait_pig("gait_pig_with_substitutes") else { return };
    let loaded = load(&spec(path, true, true)).expect("loads with the substitutes");
    assert_eq!(loaded.side_label, "R");
    assert_eq!(loaded.leg_markers, ["RGTRO", "RLEK", "RLM", "RHEE", "RMT5"].map(String::from));
    assert_eq!(loaded.trunk_marker.as_deref(), Some("RSHO"));
    let c3d = loaded.c3d.as_ref().expect("a C3D trial keeps the C3D route's data");
    // Hip and heel are substitutes, knee, ankle and toe markers of the file.
    assert!(matches!(c3d.sources[0], RoleSource::Substitute(_)), "{:?}", c3d.sources);
    assert!(matches!(c3d.sources[3], RoleSource::Substitute(_)), "{:?}", c3d.sources);
    for k in [1, 2, 4] {
        assert!(matches!(c3d.sources[k], RoleSource::Marker(_)), "{:?}", c3d.sources);
    }
    let subs: Vec<_> =
        loaded.diagnostics.iter().filter(|d| d.code == "marker_substitute").collect();
    assert_eq!(subs.len(), 2, "{:?}", loaded.diagnostics);
    assert!(subs.iter().all(|d| d.severity == Severity::Warning));
    assert!(subs.iter().any(|d| d.message.contains("hip") && d.message.contains("Harrington")));
    assert!(subs.iter().any(|d| d.message.contains("heel") && d.message.contains("-0.07")));
    assert!(loaded.diagnostics.iter().any(|d| d.code == "trunk_substitute"));
    // Every leg marker has data over the Chapter V stride, and the right
    // foot has a clean plate stance and a toe-off stride of known GRF.
    assert!(c3d.plate_stances.iter().any(|s| s.clean), "{:?}", c3d.plate_stances);
    let stride = c3d.known_toe_off_strides.first().expect("a toe-off stride of known GRF");
    for name in &loaded.leg_markers {
        let m = loaded.trial.marker(name).expect("marker");
        assert!(stride.samples().all(|k| m.x_m[k].is_finite() && m.y_m[k].is_finite()), "{name}");
    }
    // The kinematic phases of the c3d helper's measurement: 0.680 -> 1.597 s.
    assert!((stride.start.time_s - 0.680).abs() < 0.011, "{:?}", stride.start);
    assert!((stride.end.time_s - 1.597).abs() < 0.011, "{:?}", stride.end);
}

#[test]
fn gait_pig_without_substitutes_names_the_missing_role_and_the_flag() {
    let Some(path) = gait_pig("gait_pig_without_substitutes") else { return };
    for (hip, role, looked_for, flag) in
        [(false, "hip", "RGTRO", "--hip-substitute"), (true, "heel", "RHEE", "--heel-substitute")]
    {
        let err = load(&spec(path.clone(), hip, false)).expect_err("a role is missing");
        let text = err.to_string();
        match &err {
            StudyError::GaitData(GaitDataError::MarkerRoleMissing {
                role: r,
                looked_for: l,
                ..
            }) => {
                assert_eq!(*r, role, "{text}");
                assert!(l.iter().any(|n| n.contains(looked_for)), "{text}");
            }
            other => panic!("expected MarkerRoleMissing, got {other:?}"),
        }
        assert!(text.contains(flag), "{text}");
    }
}

#[test]
fn chapter5_stride_on_gait_pig_is_overground_with_the_grf_known_throughout() {
    let Some(path) = gait_pig("chapter5_stride_on_gait_pig") else { return };
    let loaded = load(&spec(path, true, true)).expect("loads");
    let c3d = loaded.c3d.as_ref().expect("C3D");
    let stride =
        studies::chapter5::stride_from_trial(&loaded, &studies::chapter5::StrideOptions::default())
            .expect("the stride set-up runs");
    assert!(stride.overground);
    assert!(stride.belt_surface_velocity_m_per_s.abs() < 1e-12, "belt moves");
    let known = &c3d.known_toe_off_strides[0];
    assert!((stride.stride_s.0 - known.start.time_s).abs() < 1e-9, "{:?}", stride.stride_s);
    assert!((stride.stride_s.1 - known.end.time_s).abs() < 0.011, "{:?}", stride.stride_s);
    assert!(known.samples().all(|k| c3d.grf_known[k]));
    let grf = &stride.setup.grf_reference_n;
    assert_eq!(grf.len(), known.samples().len());
    assert!(grf.iter().all(|f| f.is_finite()), "GRF unknown inside the stride");
    // Swing (zero force) then a stance that carries about body weight.
    assert!(grf[0].abs() < 1e-12, "swing force {} N", grf[0]);
    let peak = grf.iter().copied().fold(f64::MIN, f64::max);
    assert!(peak > 0.9 * stride.body_weight_n, "peak {peak} N, BW {} N", stride.body_weight_n);
    assert!(stride.diagnostics.iter().any(|d| d.code == "marker_substitute"));
    assert!(stride.contact_cost_n.is_finite() && stride.setup.reference_energy_j.is_finite());
}

#[test]
fn chapter4_on_gait_pig_fits_the_clean_plate_stance() {
    let Some(path) = gait_pig("chapter4_on_gait_pig") else { return };
    let config = studies::chapter4::Config {
        trial: Some(spec(path, true, true)),
        seeds: 1,
        ..studies::chapter4::Config::default()
    };
    let report = studies::chapter4::run(&config).expect("chapter 4 runs");
    let s = &report.summary;
    let toto: Vec<_> = s.fits.iter().filter(|f| f.window == "TO-TO").collect();
    assert!(!toto.is_empty(), "no TO-TO fit");
    for f in &toto {
        // The fitted stride holds the right foot's clean plate stance.
        assert!(f.start_s < 1.05 && f.end_s > 1.55, "{} {}-{}", f.dataset, f.start_s, f.end_s);
        assert!(f.cost_n.is_finite());
    }
    assert!(s.diagnostics.iter().any(|d| d.code == "marker_substitute"));
    // Strides with a stance off the plates are left out, not fitted.
    assert!(s.diagnostics.iter().any(|d| d.code == "stride_excluded_missing_sample"));
}

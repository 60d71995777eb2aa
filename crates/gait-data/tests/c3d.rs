//! C3D reader, projection, marker sets and overground GRF on the c3d.org
//! samples (`$REGEN_LEG_DATA_DIR/c3d-org-samples`), and a round trip of the
//! bundled CSU trial through a C3D file.
#![allow(clippy::disallowed_methods, reason = "the tests write their own input files")]

use std::path::{Path, PathBuf};

use gait_data::c3d::markerset::{HeelSubstitute, HipSubstitute, MarkerSet, RoleSource, Side};
use gait_data::c3d::overground::{
    LegOptions, PhaseSource, c3d_events, kinematic_events, plate_events, read_leg,
};
use gait_data::c3d::{self, C3dTrial};
use gait_data::data_dirs;
use gait_data::error::GaitDataError;
use gait_data::events::{EventConfig, GaitEventKind};
use gait_data::readers::read_trial2d;

fn samples(test: &str) -> Option<PathBuf> {
    Some(data_dirs::shared_data_dir_or_skip(test)?.join("c3d-org-samples"))
}

fn read(dir: &Path, name: &str) -> C3dTrial {
    c3d::read_c3d(&dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("regen-leg-c3d-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Largest |difference| of plate force components, and the largest |force|.
fn max_force_difference(a: &C3dTrial, b: &C3dTrial) -> (f64, f64) {
    assert_eq!(a.plates.len(), b.plates.len());
    let (mut d, mut peak) = (0.0f64, 0.0f64);
    for (p, q) in a.plates.iter().zip(&b.plates) {
        assert_eq!(p.force_n.len(), q.force_n.len());
        for (f, g) in p.force_n.iter().zip(&q.force_n) {
            for k in 0..3 {
                d = d.max((f[k] - g[k]).abs());
                peak = peak.max(f[k].abs());
            }
        }
    }
    (d, peak)
}

/// TYPE-2 (diagonal sensitivities) and TYPE-4 (full calibration matrix) of one
/// recording. The TYPE-4 matrix also has the plate's cross-talk terms, which
/// TYPE-2 leaves out, and each file quantizes its own 12-bit channels, so the
/// two agree to the cross-talk plus a few quantization steps, not exactly:
/// we require 2 % of the peak force, and the vertical peaks within 2 %.
#[test]
fn type2_and_type4_plates_give_the_same_forces() {
    let Some(dir) = samples("type2_and_type4_plates_give_the_same_forces") else { return };
    for (a, b) in [("TYPE-2.C3D", "TYPE-4.C3D"), ("TYPE-2a.c3d", "TYPE-4a.c3d")] {
        let (t2, t4) = (read(&dir, a), read(&dir, b));
        assert!(t2.plates.iter().all(|p| p.plate_type == c3d::PlateType::Type2));
        assert!(t4.plates.iter().all(|p| p.plate_type == c3d::PlateType::Type4));
        assert!(
            t2.plates
                .iter()
                .chain(&t4.plates)
                .all(|p| !p.moment_unit_corrected && !p.load_sign_reversed)
        );
        let (d, peak) = max_force_difference(&t2, &t4);
        println!(
            "{a} vs {b}: max |dF| = {d:.2} N, peak |F| = {peak:.1} N ({:.2} %)",
            100.0 * d / peak
        );
        assert!(peak > 300.0, "{a}: a stance must load the plate, peak {peak} N");
        assert!(d <= 0.02 * peak, "{a} vs {b}: {d} N of {peak} N");
        for (p, q) in t2.plates.iter().zip(&t4.plates) {
            let fz = |pl: &c3d::C3dPlate| pl.force_n.iter().map(|f| f[2]).fold(f64::MIN, f64::max);
            let (z2, z4) = (fz(p), fz(q));
            println!("  plate {}: peak Fz {z2:.1} N vs {z4:.1} N", p.number);
            assert!((z2 - z4).abs() <= 0.02 * z2);
        }
    }
}

/// The vertical axis is +Z in these files and the walk goes along +X; the
/// sagittal projection is x = X, y = Z, and the right axis is -Y.
#[test]
fn sagittal_plane_of_the_gait_trial() {
    let Some(dir) = samples("sagittal_plane_of_the_gait_trial") else { return };
    let t = read(&dir, "gait-raw.c3d");
    let plane = t.sagittal().unwrap();
    let same = |a: [f64; 3], b: [f64; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-15);
    assert!(same(plane.up, [0.0, 0.0, 1.0]));
    assert!(same(plane.forward, [1.0, 0.0, 0.0]));
    assert!(same(plane.right(), [0.0, -1.0, 0.0]));
    let t2 = t.to_trial2d(70.0, &plane).unwrap();
    let sacr = &t.markers["SACR"].xyz_m;
    let s2 = &t2.markers["SACR"];
    for (i, p) in sacr.iter().enumerate() {
        if p[0].is_finite() {
            assert!((s2.x_m[i] - p[0]).abs() < 1e-15 && (s2.y_m[i] - p[2]).abs() < 1e-15);
        }
    }
    // The pelvis is about 0.9-1.0 m above the floor, in metres (POINT:UNITS mm converted).
    let z: Vec<f64> = sacr.iter().map(|p| p[2]).filter(|v| v.is_finite()).collect();
    let mean = z.iter().sum::<f64>() / z.len() as f64;
    assert!((0.8..1.1).contains(&mean), "SACR height {mean} m");
}

/// Body weight from the stance impulses: over one stride the vertical impulse
/// of both feet equals body weight × stride time (vertical momentum balance
/// of a periodic stride), so with one stance of each foot on the plates,
/// BW = (impulse left + impulse right) / stride time.
fn body_weight_from_impulses(t: &C3dTrial, stride_s: f64) -> f64 {
    let dt = 1.0 / t.analog_rate_hz;
    let impulse: f64 =
        t.plates.iter().map(|p| p.force_n.iter().map(|f| f[2].max(0.0)).sum::<f64>() * dt).sum();
    impulse / stride_s
}

#[test]
fn gait_trial_grf_and_events_are_plausible() {
    let Some(dir) = samples("gait_trial_grf_and_events_are_plausible") else { return };
    let pig = read(&dir, "gait-pig.c3d");
    let raw = read(&dir, "gait-raw.c3d");
    let cfg = EventConfig::default_50n();
    // Stride time from the file's right foot strikes (1.036 s and 2.000 s).
    let rs: Vec<f64> = pig
        .events
        .iter()
        .filter(|e| e.side == Some(Side::Right) && e.kind == Some(GaitEventKind::HeelStrike))
        .map(|e| e.time_s)
        .collect();
    assert!(rs.len() >= 2);
    let stride_s = rs[1] - rs[0];
    for t in [&raw, &pig] {
        let bw = body_weight_from_impulses(t, stride_s);
        let mass = bw / 9.81;
        println!(
            "{}: stride {stride_s:.3} s, BW from impulses {bw:.1} N = {mass:.1} kg",
            t.source.display()
        );
        assert!((40.0..120.0).contains(&mass));
        for (p, plate) in t.plates.iter().enumerate() {
            let ev = plate_events(t, p, &cfg).unwrap();
            let kinds: Vec<GaitEventKind> = ev.events.iter().map(|e| e.kind).collect();
            assert_eq!(
                kinds,
                vec![GaitEventKind::HeelStrike, GaitEventKind::ToeOff],
                "plate {}",
                p + 1
            );
            let (hs, to) = (ev.events[0], ev.events[1]);
            let stance = to.time_s - hs.time_s;
            let peak = plate.force_n.iter().map(|f| f[2]).fold(f64::MIN, f64::max) / bw;
            let swing_max = plate.force_n[..hs.index.saturating_sub(40)]
                .iter()
                .chain(&plate.force_n[(to.index + 40).min(plate.force_n.len())..])
                .map(|f| f[2].abs())
                .fold(0.0, f64::max);
            println!(
                "  plate {}: HS {:.3} s TO {:.3} s stance {stance:.3} s = {:.1} % of the stride, peak {peak:.2} BW, off-plate |Fz| <= {swing_max:.1} N",
                p + 1,
                hs.time_s,
                to.time_s,
                100.0 * stance / stride_s
            );
            assert!((1.0..1.3).contains(&peak), "peak {peak} BW");
            // The Vicon 370 files label N mm moments `Nm` and give the origin with
            // the transducer above the surface; both are corrected and flagged.
            assert!(plate.moment_unit_corrected && plate.origin_sign_reversed);
            // The COP rolls forward (+X) from heel to forefoot, on the plate.
            let at =
                |frac: f64| plate.cop_m[hs.index + ((to.index - hs.index) as f64 * frac) as usize];
            let (early, late) = (at(0.2), at(0.8));
            println!("  COP x at 20 % / 80 % of stance: {:.3} / {:.3} m", early[0], late[0]);
            assert!(late[0] - early[0] > 0.08, "COP progression {early:?} -> {late:?}");
            let centre = plate.centre_m;
            for c in [early, late] {
                assert!((c[0] - centre[0]).abs() < 0.25 && (c[1] - centre[1]).abs() < 0.3);
            }
            assert!((0.55..0.68).contains(&(stance / stride_s)));
            assert!(swing_max < 25.0);
        }
    }
    // The file's events agree with the plate events within 3 frames (60 ms).
    let legs = [Side::Left, Side::Right];
    let mut matched = 0;
    for (p, _) in pig.plates.iter().enumerate() {
        for e in plate_events(&pig, p, &cfg).unwrap().events {
            let nearest = pig
                .events
                .iter()
                .filter(|f| f.kind == Some(e.kind) && legs.contains(&f.side.unwrap()))
                .map(|f| (f.time_s - e.time_s).abs())
                .fold(f64::INFINITY, f64::min);
            println!(
                "  plate {} {:?} at {:.3} s: nearest file event {nearest:.3} s away",
                p + 1,
                e.kind,
                e.time_s
            );
            assert!(nearest <= 3.0 / pig.frame_rate_hz);
            matched += 1;
        }
    }
    assert_eq!(matched, 4);
}

#[test]
fn gait_pig_leg_has_a_known_toe_off_stride() {
    let Some(dir) = samples("gait_pig_leg_has_a_known_toe_off_stride") else { return };
    let pig = read(&dir, "gait-pig.c3d");
    assert_eq!(MarkerSet::detect(&pig), Some(MarkerSet::plug_in_gait()));
    // Plug-in Gait has no trochanter marker: a typed error names the role and the names tried.
    let err = read_leg(&pig, 70.0, Side::Right, &MarkerSet::plug_in_gait(), &LegOptions::default())
        .unwrap_err();
    println!("{err}");
    assert!(matches!(err, GaitDataError::MarkerRoleMissing { role: "hip", side: "right", .. }));
    assert!(err.to_string().contains("RGTRO") && err.to_string().contains("Harrington"));
    // The processed file keeps no heel marker either; the foot-frame heel stands in.
    let set = MarkerSet::plug_in_gait()
        .with_hip_substitute(HipSubstitute::Harrington2007)
        .with_heel_substitute(HeelSubstitute::FootFrame { along_m: -0.07, up_m: -0.03 });
    let mut any_stride = false;
    for side in [Side::Left, Side::Right] {
        let leg = read_leg(&pig, 70.0, side, &set, &LegOptions::default()).unwrap();
        assert_eq!(leg.phase_source, PhaseSource::C3dEvents);
        assert!(matches!(&leg.sources[0], RoleSource::Substitute(s) if s.contains("Harrington")));
        println!("{side:?}: stances {:?}", leg.plate_stances);
        println!(
            "  events {:?}",
            leg.events.events.iter().map(|e| (e.kind, e.time_s)).collect::<Vec<_>>()
        );
        assert_eq!(leg.plate_stances.len(), 1, "one plate stance per foot");
        assert!(leg.plate_stances[0].clean);
        let n_known = leg.grf_known.iter().filter(|k| **k).count();
        println!(
            "  known {n_known} of {} frames, strides {:?}",
            leg.grf_known.len(),
            leg.known_toe_off_strides
        );
        for s in &leg.known_toe_off_strides {
            any_stride = true;
            let slice = leg.trial.slice_frames(s.samples()).unwrap();
            slice.require_complete(&[]).unwrap();
            let frac = s.stance_fraction().unwrap();
            assert!((0.55..0.68).contains(&frac), "stance fraction {frac}");
        }
        // Where the foot is on the floor off the plates the force is unknown (NaN), never zero.
        let fp = leg.trial.force_plate().unwrap();
        for (k, known) in leg.grf_known.iter().enumerate() {
            assert_eq!(*known, fp.fy_n[k].is_finite());
        }
    }
    // Zeni et al. (2008) events from the markers against the file's events (both sides).
    let plane = pig.sagittal().unwrap();
    let mut worst = 0.0f64;
    let mut compared = 0;
    for side in [Side::Left, Side::Right] {
        let tracks = gait_data::c3d::markerset::resolve_leg(&pig, &set, side).unwrap();
        let kin = kinematic_events(&pig, &plane, &tracks.tracks[3], &tracks.tracks[4]).unwrap();
        let file = c3d_events(&pig, side);
        // Only events whose ±0.25 s window lies in the record with the foot markers present.
        let half = (0.25 * pig.frame_rate_hz) as usize;
        let visible = |i: usize| {
            i >= half
                && i + half < pig.len()
                && (i - half..=i + half)
                    .all(|j| [3, 4].iter().all(|&r| tracks.tracks[r].xyz_m[j][0].is_finite()))
        };
        for e in file.events.iter().filter(|e| visible(e.index)) {
            let d = kin
                .events
                .iter()
                .filter(|k| k.kind == e.kind)
                .map(|k| (k.time_s - e.time_s).abs())
                .fold(f64::INFINITY, f64::min);
            println!(
                "  {side:?} {:?} file {:.3} s: nearest kinematic event {d:.3} s away",
                e.kind, e.time_s
            );
            worst = worst.max(d);
            compared += 1;
        }
    }
    assert!(compared >= 7, "{compared} events compared");
    assert!(worst <= 3.0 / pig.frame_rate_hz, "Zeni events {worst} s from the file's");
    // The file's EVENT group has no foot off before either plate stance, so
    // the file's events give no complete toe-off stride around them.
    assert!(!any_stride);
    // Zeni et al. (2008) events from the markers find the toe off before the
    // right foot's plate stance: swing (known, zero) + the plate stance.
    let opts = LegOptions { phases: PhaseSource::Kinematics, ..LegOptions::default() };
    let leg = read_leg(&pig, 70.0, Side::Right, &set, &opts).unwrap();
    println!(
        "kinematic right events {:?}",
        leg.events.events.iter().map(|e| (e.kind, e.time_s)).collect::<Vec<_>>()
    );
    assert_eq!(leg.known_toe_off_strides.len(), 1);
    let s = leg.known_toe_off_strides[0];
    println!(
        "known right stride {:.3} -> {:.3} s, stance fraction {:.3}",
        s.start.time_s,
        s.end.time_s,
        s.stance_fraction().unwrap()
    );
    assert!((0.55..0.68).contains(&s.stance_fraction().unwrap()));
    let slice = leg.trial.slice_frames(s.samples()).unwrap();
    slice.require_complete(&[]).unwrap();
    // The stride's own stance is the plate's: its HS and TO are the plate events.
    let st = leg.plate_stances[0];
    assert!((s.end.time_s - st.toe_off.time_s).abs() < 1e-12);
    assert!((s.inner.unwrap().time_s - st.heel_strike.time_s).abs() < 1e-12);
}

#[test]
fn gait_raw_has_no_dynamic_heel_and_offers_the_foot_frame_substitute() {
    let Some(dir) = samples("gait_raw_has_no_dynamic_heel") else { return };
    let raw = read(&dir, "gait-raw.c3d");
    let set = MarkerSet::plug_in_gait().with_hip_substitute(HipSubstitute::Harrington2007);
    let err = read_leg(&raw, 70.0, Side::Right, &set, &LegOptions::default()).unwrap_err();
    println!("{err}");
    assert!(matches!(err, GaitDataError::MarkerRoleMissing { role: "heel", .. }));
    assert!(err.to_string().contains("RHEE (present, no valid sample)"));
    let set = set.with_heel_substitute(HeelSubstitute::FootFrame { along_m: -0.07, up_m: -0.03 });
    let leg = read_leg(&raw, 70.0, Side::Right, &set, &LegOptions::default()).unwrap();
    assert_eq!(leg.phase_source, PhaseSource::Kinematics);
    println!(
        "raw right events {:?}",
        leg.events.events.iter().map(|e| (e.kind, e.time_s)).collect::<Vec<_>>()
    );
    assert!(matches!(&leg.sources[3], RoleSource::Substitute(_)));
}

#[test]
fn user_marker_map_from_json() {
    let dir = temp_dir("map");
    let path = dir.join("map.json");
    std::fs::write(&path, r#"{"hip": "{S}GT", "knee": ["{S}KNE", "{S}LFE"], "ankle": "{S}ANK", "heel": "{S}HEE", "toe": "{S}TOE"}"#).unwrap();
    let set = MarkerSet::from_json_file(&path).unwrap();
    assert_eq!(set.names[1], vec!["{S}KNE".to_owned(), "{S}LFE".to_owned()]);
    std::fs::write(&path, r#"{"hip": "RGT", "thigh": "RTHI"}"#).unwrap();
    let err = MarkerSet::from_json_file(&path).unwrap_err();
    assert!(matches!(err, GaitDataError::MarkerMap { .. }), "{err}");
    assert!(err.to_string().contains("thigh"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The bundled CSU trial written as C3D with c3dio's writer and read back.
/// C3D stores 32-bit floats, so the expected values are the originals rounded
/// to single precision the way the file stores them (markers in mm); they
/// must come back to 1e-9, and the originals to single-precision rounding.
#[test]
fn csu_trial_round_trips_through_c3d() {
    let original =
        read_trial2d(&data_dirs::bundled_csu_trial(), data_dirs::BUNDLED_CSU_BODY_MASS_KG).unwrap();
    let dir = temp_dir("roundtrip");
    let path = dir.join("csu.c3d");
    c3d::write_trial2d_c3d(&original, &path).unwrap();
    let back = read_trial2d(&path, data_dirs::BUNDLED_CSU_BODY_MASS_KG).unwrap();
    assert_eq!(back.len(), original.len());
    for (t, u) in original.time_s.iter().zip(&back.time_s) {
        assert!((t - u).abs() <= 1e-9, "time {u} vs {t}");
    }
    for (name, m) in &original.markers {
        let b = &back.markers[name];
        for i in 0..original.len() {
            for (v, w) in [(m.x_m[i], b.x_m[i]), (m.y_m[i], b.y_m[i])] {
                if v.is_nan() {
                    assert!(w.is_nan(), "{name}[{i}]: missing sample must stay missing");
                    continue;
                }
                let stored = f64::from((v * 1000.0) as f32) * 1e-3;
                assert!((w - stored).abs() <= 1e-9, "{name}[{i}]: {w} vs {stored}");
                assert!((w - v).abs() <= 1e-7 * v.abs().max(1.0), "{name}[{i}]: {w} vs {v}");
            }
        }
    }
    let (fo, fb) = (original.force_plate().unwrap(), back.force_plate().unwrap());
    for (a, b) in [(&fo.fx_n, &fb.fx_n), (&fo.fy_n, &fb.fy_n), (&fo.mz_nm, &fb.mz_nm)] {
        for (v, w) in a.iter().zip(b) {
            let stored = f64::from(*v as f32);
            assert!((w - stored).abs() <= 1e-9, "{w} vs {stored}");
        }
    }
    // The CSU names through the built-in CSU map, on a treadmill (one plate,
    // one foot; the hip marker is the pelvis reference of the Zeni events):
    // the plate stances are the right foot's, at the README's 50 N events
    // (HS 7.22, 8.42, 9.61 s; TO 7.97, 9.16 s).
    let trial = c3d::read_c3d(&path).unwrap();
    assert_eq!(MarkerSet::detect(&trial), Some(MarkerSet::csu()));
    let leg = read_leg(
        &trial,
        data_dirs::BUNDLED_CSU_BODY_MASS_KG,
        Side::Right,
        &MarkerSet::csu(),
        &LegOptions::default(),
    )
    .unwrap();
    for (k, role) in ["RGTRO", "RLEK", "RLM", "RHEE", "RMT5"].into_iter().enumerate() {
        assert!(matches!(&leg.sources[k], RoleSource::Marker(n) if n == role));
        let (a, b) = (&back.markers[role], &leg.trial.markers[role]);
        for (v, w) in a.x_m.iter().zip(&b.x_m).chain(a.y_m.iter().zip(&b.y_m)) {
            assert!(v.is_nan() && w.is_nan() || (v - w).abs() < 1e-12, "{role}");
        }
    }
    let hs: Vec<f64> = leg.plate_stances.iter().map(|s| s.heel_strike.time_s).collect();
    let to: Vec<f64> = leg.plate_stances.iter().map(|s| s.toe_off.time_s).collect();
    println!("CSU via C3D: plate HS {hs:?}, TO {to:?}");
    assert_eq!(hs.len(), 2, "two complete stances (the record starts and ends in stance)");
    for (got, want) in hs.iter().zip([7.22, 8.42]).chain(to.iter().zip([7.97, 9.16])) {
        assert!((got - want).abs() < 0.01, "{got} vs {want}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn damaged_files_give_typed_errors() {
    let Some(dir) = samples("damaged_files_give_typed_errors") else { return };
    let name = "gait-raw.c3d";
    let bytes = std::fs::read(dir.join(name)).unwrap();
    let tmp = temp_dir("damaged");
    // Truncated: the last 10 000 bytes cut off.
    let p = tmp.join("truncated.c3d");
    std::fs::write(&p, &bytes[..bytes.len() - 10_000]).unwrap();
    let e = c3d::read_c3d(&p).unwrap_err();
    println!("{e}");
    assert!(matches!(e, GaitDataError::C3dTruncated { section: "data section", .. }), "{e}");
    // Cut inside the parameter section.
    std::fs::write(&p, &bytes[..600]).unwrap();
    let e = c3d::read_c3d(&p).unwrap_err();
    assert!(matches!(e, GaitDataError::C3dTruncated { .. }), "{e}");
    // No POINT group: rename the group record "POINT" to "PIINT".
    let mut b = bytes.clone();
    let start = (usize::from(b[0]) - 1) * 512;
    let at = find_group(&b[start..], b"POINT").expect("POINT group record") + start;
    b[at + 1] = b'I';
    let p = tmp.join("nopoint.c3d");
    std::fs::write(&p, &b).unwrap();
    let e = c3d::read_c3d(&p).unwrap_err();
    println!("{e}");
    assert!(matches!(&e, GaitDataError::C3dMissingGroup { group, .. } if group == "POINT"), "{e}");
    // A plate of type 7: FORCE_PLATFORM:TYPE's first value.
    let mut b = bytes.clone();
    let at = find_parameter_data(&b[start..], b"TYPE").expect("TYPE parameter") + start;
    b[at] = 7;
    b[at + 1] = 0;
    let p = tmp.join("badtype.c3d");
    std::fs::write(&p, &b).unwrap();
    let e = c3d::read_c3d(&p).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, GaitDataError::C3dUnsupportedPlateType { plate: 1, plate_type: 7, .. }),
        "{e}"
    );
    std::fs::remove_dir_all(&tmp).unwrap();
}

/// Walk the parameter records (name length, id, name, offset to next) to the group called `name`; returns its name's offset.
fn find_group(s: &[u8], name: &[u8]) -> Option<usize> {
    walk(s).find(|&(i, id, n)| id < 0 && n == name && i > 0).map(|(i, _, _)| i + 2)
}

/// Offset of the first data byte of the int16 parameter `name` in the FORCE_PLATFORM group.
fn find_parameter_data(s: &[u8], name: &[u8]) -> Option<usize> {
    let fp = walk(s).find(|&(_, id, n)| id < 0 && n == b"FORCE_PLATFORM")?.1;
    walk(s).find(|&(_, id, n)| id == -fp && n == name).map(|(i, _, n)| {
        let j = i + 2 + n.len() + 2; // type, ndims, dims
        let nd = s[j + 1] as usize;
        j + 2 + nd
    })
}

fn walk(s: &[u8]) -> impl Iterator<Item = (usize, i8, &[u8])> {
    let mut i = 4usize;
    std::iter::from_fn(move || {
        if i + 2 >= s.len() {
            return None;
        }
        let len = (s[i] as i8).unsigned_abs() as usize;
        let id = s[i + 1] as i8;
        if len == 0 || id == 0 {
            return None;
        }
        let name = &s[i + 2..i + 2 + len];
        let off = u16::from_le_bytes([s[i + 2 + len], s[i + 3 + len]]) as usize;
        let here = i;
        i = if off == 0 { s.len() } else { i + 2 + len + off };
        Some((here, id, name))
    })
}

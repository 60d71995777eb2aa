//! Subject dimensions (2.2)-(2.6) on a real standing trial: the OpenSim
//! subject01 static trial (shared data, `REGEN_LEG_DATA_DIR`).
//!
//! That trial has lateral knee and ankle markers, heel and lateral toe
//! markers, but no greater-trochanter marker, so the thigh (2.1) is not
//! checked. Checks, with the tolerance of each:
//! - standing is still: every dimension varies by less than 1 mm (MAD) over
//!   the 300 frames;
//! - the printed standing forms and the rotation-invariant walking forms
//!   agree on a standing foot up to the marker tilt: l4 differs exactly by
//!   the heel-above-toe height of the markers (0.5 mm), the ankle height by
//!   less than 10 mm (heel and toe markers are not level, which is why the
//!   thesis averages them in (2.6));
//! - the values are anatomically plausible for a 1.80 m subject.

use gait_data::data_dirs::shared_data_dir_or_skip;
use gait_data::readers::trc::{read_trc, trc_to_trial2d};
use gait_data::subject::{LegMarkerFrame, SubjectDimensions};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
fn opensim_static_trial_gives_still_and_consistent_dimensions() {
    let Some(dir) =
        shared_data_dir_or_skip("opensim_static_trial_gives_still_and_consistent_dimensions")
    else {
        return;
    };
    let trc = read_trc(&dir.join("opensim-subject01").join("subject01_static.trc")).unwrap();
    let trial = trc_to_trial2d(&trc, 72.6).unwrap();
    let p = |name: &str, k: usize| {
        let m = &trial.markers[name];
        [m.x_m[k], m.y_m[k]]
    };
    let frames: Vec<LegMarkerFrame> = (0..trial.len())
        .map(|k| LegMarkerFrame {
            // No trochanter marker: the knee stands in, and l2 is not used below.
            gtro: p("R.Knee.Lat", k),
            lek: p("R.Knee.Lat", k),
            lm: p("R.Ankle.Lat", k),
            hee: p("R.Heel", k),
            mt5: p("R.Toe.Lat", k),
        })
        .collect();
    assert_eq!(frames.len(), 300);
    let standing: Vec<[f64; 6]> =
        frames.iter().map(|f| SubjectDimensions::standing_frame(f).as_array()).collect();
    let walking: Vec<[f64; 6]> =
        frames.iter().map(|f| SubjectDimensions::walking_frame(f).as_array()).collect();
    let names = ["l2", "l3", "l4", "aT", "aH", "ah"];
    let mut med = [0.0; 6];
    for j in 1..6 {
        let column: Vec<f64> = standing.iter().map(|d| d[j]).collect();
        med[j] = median(column.clone());
        let mad = median(column.iter().map(|v| (v - med[j]).abs()).collect());
        let walk = median(walking.iter().map(|d| d[j]).collect());
        eprintln!(
            "{}: standing median {:.4} m (MAD {:.5} m), walking form {:.4} m",
            names[j], med[j], mad, walk
        );
        assert!(mad < 1e-3, "{}: MAD {mad}", names[j]);
        match j {
            // l4: the walking form is the heel-toe distance; the printed form its x part.
            // The difference is the marker height difference dz: sqrt(l4^2 + dz^2) - l4.
            2 => {
                let dz = median(frames.iter().map(|f| f.hee[1] - f.mt5[1]).collect());
                let expected = (med[2] * med[2] + dz * dz).sqrt();
                eprintln!("    heel marker {:.1} mm above the toe marker", 1e3 * dz);
                assert!((walk - expected).abs() < 5e-4, "l4: {walk} vs {expected}");
            }
            // ah: perpendicular distance vs. height above the marker average.
            5 => assert!((walk - med[j]).abs() < 0.010, "ah: {walk} vs {}", med[j]),
            // l3, aT, aH are distances in both forms.
            _ => assert!((walk - med[j]).abs() < 1e-12, "{}: {walk} vs {}", names[j], med[j]),
        }
    }
    // 1.80 m adult: shank ~0.25 H ~ 0.43 m (lateral markers), foot markers 0.1-0.3 m apart.
    assert!((0.35..0.5).contains(&med[1]), "l3 {}", med[1]);
    assert!((0.1..0.3).contains(&med[2]), "l4 {}", med[2]);
    assert!(
        med[5] > 0.0 && med[5] < med[4].min(med[3]),
        "ah {} aH {} aT {}",
        med[5],
        med[4],
        med[3]
    );
}

//! Set-up shared by the studies' integration tests: copies of the bundled
//! CSU trial with its hip marker lost, and the trial specification that
//! reads such a copy as the bundled trial is read.

use std::path::{Path, PathBuf};

use studies::trial::TrialSpec;

/// A copy of the bundled trial with RGTRO (columns 4-5) `NaN`, the lab's
/// code for a lost marker, on the frames `start..end` of each
/// `(start, end)` of `gaps`; written as `rawdata.txt` into a fresh
/// temporary folder named by `tag` (remove it with the path's parent). The
/// bundled file is never written.
#[allow(dead_code, reason = "used by some of the test crates that include this module")]
pub(crate) fn trial_with_hip_gap(tag: &str, gaps: &[(usize, usize)]) -> PathBuf {
    let text = std::fs::read_to_string(gait_data::data_dirs::bundled_csu_trial()).unwrap();
    let mut out = String::new();
    for (line, row) in text.lines().enumerate() {
        // Line 1 is the header, frame k is on line k + 2.
        let frame = line.wrapping_sub(1);
        if line > 0 && gaps.iter().any(|&(a, b)| (a..b).contains(&frame)) {
            let mut fields: Vec<&str> = row.split('\t').collect();
            assert!(fields.len() > 4, "a data row: {row}");
            fields[3] = "NaN";
            fields[4] = "NaN";
            out.push_str(&fields.join("\t"));
        } else {
            out.push_str(row);
        }
        out.push('\n');
    }
    let dir = std::env::temp_dir().join(format!("regen-leg-gaps-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("rawdata.txt");
    #[allow(clippy::disallowed_methods, reason = "the test writes its own input file")]
    std::fs::write(&path, out).unwrap();
    path
}

/// The right leg of the CSU-format trial at `path`, at the bundled
/// subject's body mass.
pub(crate) fn bundled_subject_right_leg(path: &Path) -> TrialSpec {
    TrialSpec {
        side: Some("R".into()),
        ..TrialSpec::file(path, gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG)
    }
}

/// A long treadmill trial made of real data: the bundled trial's first
/// heel-strike stride (frames 22-141, its missing samples included)
/// written `repeats` times one after the other at 100 Hz, as `long.txt` in
/// a fresh temporary folder named by `tag` (remove it with the path's
/// parent).
#[allow(dead_code, reason = "used by some of the test crates that include this module")]
pub(crate) fn repeated_stride_trial(tag: &str, repeats: usize) -> PathBuf {
    let text = std::fs::read_to_string(gait_data::data_dirs::bundled_csu_trial()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let stride = &lines[1 + 22..1 + 142];
    let mut out = format!("{}\n", lines[0]);
    let mut k = 0;
    for _ in 0..repeats {
        for row in stride {
            let (_, rest) = row.split_once('\t').expect("a data row");
            out.push_str(&format!("{:.2}\t{rest}\n", k as f64 * 0.01));
            k += 1;
        }
    }
    let dir = std::env::temp_dir().join(format!("regen-leg-long-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("long.txt");
    #[allow(clippy::disallowed_methods, reason = "the test writes its own input file")]
    std::fs::write(&path, out).unwrap();
    path
}

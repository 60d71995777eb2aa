//! The user stride CSV reader: the bundled trial's first knee stride
//! written as a user would (UTF-8 BOM, CRLF line ends, an extra column) reads
//! back exactly, and each kind of bad input is a typed error naming the
//! file, line and column.
#![allow(clippy::disallowed_methods, reason = "the tests write their own input files")]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use studies::knee_stride::{KneeStride, KneeStrideError, knee_stride_from_trial, read_user_csv};
use studies::trial::{TrialSpec, load};

fn bundled_stride() -> KneeStride {
    knee_stride_from_trial(&load(&TrialSpec::bundled()).unwrap(), None).unwrap().0
}

/// The stride as CSV text, `edit(row, fields)` applied to each data row.
fn csv(stride: &KneeStride, edit: impl Fn(usize, &mut Vec<String>)) -> String {
    let mut out = String::from("\u{feff}frame,knee_moment_nm,time_s,knee_angle_rad\r\n");
    for k in 0..stride.time_s.len() {
        let mut f = vec![
            k.to_string(),
            format!("{:?}", stride.knee_moment_nm[k]),
            format!("{:?}", stride.time_s[k]),
            format!("{:?}", stride.knee_angle_rad[k]),
        ];
        edit(k, &mut f);
        let _ = write!(out, "{}\r\n", f.join(","));
    }
    out
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn user_csv_round_trip_and_typed_errors() {
    let dir = std::env::temp_dir().join(format!("regen-leg-knee-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = bundled_stride();

    let back = read_user_csv(&write(&dir, "ok.csv", &csv(&s, |_, _| ()))).unwrap();
    assert_eq!(back.time_s, s.time_s);
    assert_eq!(back.knee_angle_rad, s.knee_angle_rad);
    assert_eq!(back.knee_moment_nm, s.knee_moment_nm);

    // Row 5 is on line 7 (BOM header on line 1, row 0 on line 2).
    let bad = |name: &str, col: usize, value: &str| {
        let text = csv(&s, |k, f| {
            if k == 5 {
                f[col] = value.to_owned();
            }
        });
        read_user_csv(&write(&dir, name, &text)).unwrap_err()
    };
    let e = bad("nan.csv", 3, "NaN");
    assert!(
        matches!(e, KneeStrideError::NotFinite { line: 7, column: 4, name: "knee_angle_rad", .. }),
        "{e}"
    );
    assert!(e.to_string().contains("nan.csv:7:4"), "{e}");
    let e = bad("inf.csv", 1, "inf");
    assert!(matches!(e, KneeStrideError::NotFinite { line: 7, column: 2, .. }), "{e}");
    let e = bad("text.csv", 1, "1.2.3");
    assert!(matches!(e, KneeStrideError::NotANumber { line: 7, column: 2, .. }), "{e}");
    let e = bad("word.csv", 2, "t0");
    assert!(
        matches!(e, KneeStrideError::NotANumber { line: 7, column: 3, name: "time_s", .. }),
        "{e}"
    );
    let late = format!("{:?}", s.time_s[5] + 0.004);
    let e = bad("step.csv", 2, &late);
    assert!(matches!(e, KneeStrideError::NonUniform { line: 7, .. }), "{e}");

    let header_only =
        read_user_csv(&write(&dir, "short.csv", "time_s,knee_angle_rad,knee_moment_nm\n"));
    assert!(matches!(header_only, Err(KneeStrideError::TooShort { samples: 0, .. })));
    let e =
        read_user_csv(&write(&dir, "cols.csv", "time_s,knee_angle_deg,knee_moment_nm\n0,1,2\n"))
            .unwrap_err();
    assert!(
        matches!(e, KneeStrideError::MissingColumn { line: 1, column: "knee_angle_rad", .. }),
        "{e}"
    );
    assert!(matches!(read_user_csv(&dir.join("absent.csv")), Err(KneeStrideError::Io { .. })));

    // A stance phase (the first 30 % of the stride, 0.36 s) is too short for Chapter III.
    let n = s.time_s.len() * 3 / 10;
    let stance = KneeStride {
        time_s: s.time_s[..n].to_vec(),
        knee_angle_rad: s.knee_angle_rad[..n].to_vec(),
        knee_moment_nm: s.knee_moment_nm[..n].to_vec(),
        ..s.clone()
    };
    assert!(matches!(
        stance.reference(16),
        Err(studies::StudyError::KneeStride(KneeStrideError::TooShort { .. }))
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

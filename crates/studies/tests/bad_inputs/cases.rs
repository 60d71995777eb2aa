//! The bad-input corpus: each case's `reproduce` arguments, environment and
//! expected outcome, with the helpers that write its files (edits of the
//! bundled CSU trial) into the run's temporary folder.

use std::path::{Path, PathBuf};

/// What a case must give.
#[derive(Debug, Clone, Copy)]
pub(super) enum Expect {
    /// Exit code 1 or 2 and this text in the error message.
    Error(i32, &'static str),
    /// Exit code 0 and this diagnostic code (`[marker_frozen]`) on stderr.
    Warning(&'static str),
    /// Exit code 0 (and, for `--help`, the usage on stdout).
    Success,
}

pub(super) struct Case {
    pub(super) name: String,
    pub(super) args: Vec<String>,
    pub(super) env: Vec<(&'static str, String)>,
    pub(super) expect: Expect,
}

/// The bundled trial's lines (header first), without line ends.
fn bundled_lines() -> Vec<String> {
    let path = gait_data::data_dirs::bundled_csu_trial();
    std::fs::read_to_string(path).expect("bundled trial").lines().map(str::to_owned).collect()
}

/// Index of column `name` in the CSU header (0 = TimeStamp).
fn column(header: &str, name: &str) -> usize {
    header
        .trim_start_matches('%')
        .trim()
        .split('\t')
        .position(|h| h.trim() == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// `lines` with `f` applied to the tab fields of data rows `rows`.
fn edit_rows(
    lines: &[String],
    rows: std::ops::Range<usize>,
    f: impl Fn(usize, &mut Vec<String>),
) -> Vec<String> {
    let mut out = lines.to_vec();
    for r in rows {
        let mut fields: Vec<String> = out[r + 1].split('\t').map(str::to_owned).collect();
        f(r, &mut fields);
        out[r + 1] = fields.join("\t");
    }
    out
}

fn scale_columns(lines: &[String], names: &[&str], factor: f64) -> Vec<String> {
    let idx: Vec<usize> = names.iter().map(|n| column(&lines[0], n)).collect();
    edit_rows(lines, 0..lines.len() - 1, |_, f| {
        for &k in &idx {
            let v: f64 = f[k].trim().parse().expect("number");
            f[k] = format!("{}", v * factor);
        }
    })
}

fn joined(lines: &[String], end: &str) -> Vec<u8> {
    let mut s = lines.join(end);
    s.push_str(end);
    s.into_bytes()
}

/// The bundled trial as a `.trc` file (mm, X forward, Y up, Z = 0).
fn trc_text(lines: &[String], truncate_last: bool) -> String {
    let header: Vec<&str> = lines[0].trim_start_matches('%').trim().split('\t').collect();
    let markers: Vec<&str> =
        header.iter().filter_map(|h| h.strip_suffix(".PosX")).collect::<Vec<_>>();
    let rows = &lines[1..];
    let t0: f64 = rows[0].split('\t').next().unwrap().trim().parse().unwrap();
    let mut s = String::new();
    s.push_str("PathFileType\t4\t(X/Y/Z)\tbundled.trc\n");
    s.push_str("DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n");
    s.push_str(&format!(
        "100\t100\t{}\t{}\tmm\t100\t1\t{}\n",
        rows.len(),
        markers.len(),
        rows.len()
    ));
    s.push_str("Frame#\tTime");
    for m in &markers {
        s.push_str(&format!("\t{m}\t\t"));
    }
    s.push('\n');
    s.push('\t');
    for k in 0..markers.len() {
        s.push_str(&format!("\tX{0}\tY{0}\tZ{0}", k + 1));
    }
    s.push('\n');
    for (r, row) in rows.iter().enumerate() {
        let f: Vec<&str> = row.split('\t').collect();
        let t: f64 = f[0].trim().parse().unwrap();
        s.push_str(&format!("{}\t{}", r + 1, t - t0));
        for m in &markers {
            let x: f64 = f[column(&lines[0], &format!("{m}.PosX"))].trim().parse().unwrap();
            let y: f64 = f[column(&lines[0], &format!("{m}.PosY"))].trim().parse().unwrap();
            s.push_str(&format!("\t{}\t{}\t0", x * 1000.0, y * 1000.0));
        }
        s.push('\n');
    }
    if truncate_last {
        // Cut inside the last row's last marker: a number cut short.
        let cut = s.trim_end().len() - 9;
        s.truncate(cut);
    }
    s
}

/// A chapter 3 knee-stride CSV of `n` samples at `rate_hz`.
fn knee_csv(n: usize, rate_hz: f64, end: &str) -> String {
    let mut s = format!("time_s,knee_angle_rad,knee_moment_nm{end}");
    for k in 0..n {
        let t = k as f64 / rate_hz;
        let phase = std::f64::consts::TAU * t;
        s.push_str(&format!("{t},{},{}{end}", 0.3 - 0.3 * phase.cos(), 20.0 * phase.sin()));
    }
    s
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| (*x).to_owned()).collect()
}

/// Every case, with its files written into `dir`.
#[allow(clippy::too_many_lines, reason = "one list of cases")]
pub(super) fn corpus(dir: &Path) -> Vec<Case> {
    use Expect::{Error, Success, Warning};
    let bundled_mass = gait_data::data_dirs::BUNDLED_CSU_BODY_MASS_KG.to_string();
    let bundled_mass = bundled_mass.as_str();
    let lines = bundled_lines();
    let n_rows = lines.len() - 1;
    let mut cases: Vec<Case> = Vec::new();
    let file = |name: &str, bytes: Vec<u8>| -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, bytes).expect("write case file");
        p
    };
    let trial = |p: &Path| s(&["chapter2", "--input", p.to_str().unwrap(), "--mass", bundled_mass]);
    let mut add = |name: &str, args: Vec<String>, expect: Expect| {
        cases.push(Case { name: name.to_owned(), args, env: Vec::new(), expect });
    };

    // --- line ends, marks, encodings --------------------------------------
    let lf = joined(&lines, "\n");
    add("lf", trial(&file("lf.txt", lf.clone())), Success);
    add("crlf", trial(&file("crlf.txt", joined(&lines, "\r\n"))), Success);
    add("lone_cr", trial(&file("cr.txt", joined(&lines, "\r"))), Success);
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend(&lf);
    add("bom", trial(&file("bom.txt", bom)), Success);
    let mut bom_crlf = b"\xEF\xBB\xBF".to_vec();
    bom_crlf.extend(joined(&lines, "\r\n"));
    add("bom_crlf", trial(&file("bom_crlf.txt", bom_crlf)), Success);
    add("no_final_newline", trial(&file("nofinal.txt", lines.join("\n").into_bytes())), Success);
    let mut blank_tail = lf.clone();
    blank_tail.extend(b"\n\n\n");
    add("blank_lines_at_end", trial(&file("blank_tail.txt", blank_tail)), Success);
    let trailing_tab: Vec<String> = lines.iter().map(|l| format!("{l}\t")).collect();
    add("trailing_tab", trial(&file("trailing_tab.txt", joined(&trailing_tab, "\n"))), Success);
    let mut latin1 = lf.clone();
    let pos = lines[0].len() + 1 + lines[1].len() + 1 + 3;
    latin1[pos] = 0xE9;
    add("latin1_byte_in_row", trial(&file("latin1.txt", latin1)), Error(1, "not UTF-8"));
    let mut latin1_header = lf.clone();
    latin1_header[4] = 0xB0;
    add("latin1_byte_in_header", trial(&file("latin1h.txt", latin1_header)), Error(1, "byte 4"));
    let mut utf16 = vec![0xFF, 0xFE];
    for b in lines[..5].join("\n").bytes() {
        utf16.extend([b, 0]);
    }
    add("utf16", trial(&file("utf16.txt", utf16)), Error(1, "UTF-16"));
    add("binary_garbage", trial(&file("garbage.txt", (0..=255).collect())), Error(1, "not UTF-8"));

    // --- structure ---------------------------------------------------------
    add("empty_file", trial(&file("empty.txt", Vec::new())), Error(1, "no data rows"));
    add(
        "only_blank_lines",
        trial(&file("blank.txt", b"\n\n \n".to_vec())),
        Error(1, "no data rows"),
    );
    add(
        "header_only",
        trial(&file("header.txt", joined(&lines[..1], "\n"))),
        Error(1, "no data rows"),
    );
    add(
        "one_row",
        trial(&file("one_row.txt", joined(&lines[..2], "\n"))),
        Error(1, "a trial needs at least 2"),
    );
    add("two_rows", trial(&file("two_rows.txt", joined(&lines[..3], "\n"))), Error(1, "stride"));
    add("ten_rows", trial(&file("ten_rows.txt", joined(&lines[..11], "\n"))), Error(1, "stride"));
    let spaces: Vec<String> = lines.iter().map(|l| l.replace('\t', " ")).collect();
    add(
        "space_separated",
        trial(&file("spaces.txt", joined(&spaces, "\n"))),
        Error(1, "separated by spaces"),
    );
    let commas: Vec<String> = lines.iter().map(|l| l.replace('\t', ",")).collect();
    add(
        "comma_separated",
        trial(&file("commas.txt", joined(&commas, "\n"))),
        Error(1, "separated by commas"),
    );
    let semis: Vec<String> = lines.iter().map(|l| l.replace('\t', ";")).collect();
    add(
        "semicolon_separated",
        trial(&file("semis.txt", joined(&semis, "\n"))),
        Error(1, "separated by semicolons"),
    );
    let mut no_time = lines.clone();
    no_time[0] = no_time[0].replace("TimeStamp", "Time");
    add(
        "no_timestamp_column",
        trial(&file("no_time.txt", joined(&no_time, "\n"))),
        Error(1, "missing column `TimeStamp`"),
    );
    let mut dup = lines.clone();
    dup[0] = dup[0].replace("RLM.PosX", "RLEK.PosX");
    add("duplicate_column", trial(&file("dup.txt", joined(&dup, "\n"))), Error(1, "appears twice"));
    let mut no_knee = lines.clone();
    no_knee[0] = no_knee[0].replace("RLEK.", "RXXX.");
    add("no_knee_marker", trial(&file("no_knee.txt", joined(&no_knee, "\n"))), Error(1, "no side"));
    let mut lone_x = lines.clone();
    lone_x[0] = lone_x[0].replace("RLEK.PosY", "RLEK.Other");
    add(
        "marker_without_posy",
        trial(&file("lone_x.txt", joined(&lone_x, "\n"))),
        Error(1, "RLEK.PosY"),
    );
    let fp = column(&lines[0], "FP2.ForX");
    let no_plate: Vec<String> =
        lines.iter().map(|l| l.split('\t').take(fp).collect::<Vec<_>>().join("\t")).collect();
    add("no_force_plate", trial(&file("no_plate.txt", joined(&no_plate, "\n"))), Success);
    let mut two_plates = lines.clone();
    for (k, l) in two_plates.iter_mut().enumerate() {
        let extra: Vec<&str> = l.split('\t').skip(fp).collect();
        let extra = if k == 0 { extra.join("\t").replace("FP2", "FP3") } else { extra.join("\t") };
        l.push('\t');
        l.push_str(&extra);
    }
    add(
        "two_force_plates",
        trial(&file("two_plates.txt", joined(&two_plates, "\n"))),
        Error(1, "several force plates"),
    );
    let mut extra_field = lines.clone();
    extra_field[40].push_str("\t1.0\t2.0");
    add(
        "row_with_extra_fields",
        trial(&file("extra.txt", joined(&extra_field, "\n"))),
        Error(1, "fields, but the header has"),
    );
    let mut short_row = lines.clone();
    let cut: Vec<&str> = short_row[40].split('\t').collect();
    short_row[40] = cut[..cut.len() - 3].join("\t");
    add(
        "row_missing_fields",
        trial(&file("short.txt", joined(&short_row, "\n"))),
        Error(1, "fields, but the header has"),
    );
    let mut cut_last = lines.join("\n");
    let keep = cut_last.len() - 20;
    cut_last.truncate(keep);
    add(
        "file_cut_inside_last_row",
        trial(&file("cut.txt", cut_last.into_bytes())),
        Error(1, "fields, but the header has"),
    );

    // --- cells ---------------------------------------------------------------
    let knee_x = column(&lines[0], "RLEK.PosX");
    let fy = column(&lines[0], "FP2.ForY");
    let set_cell = |row: usize, col: usize, text: &str| {
        edit_rows(&lines, row..row + 1, |_, f| f[col] = text.to_owned())
    };
    for (name, text, expect) in [
        ("cell_abc", "abc", Error(1, "not a number: `abc`")),
        ("cell_inf", "inf", Error(1, "not a number: `inf`")),
        ("cell_minus_inf", "-inf", Error(1, "not a number: `-inf`")),
        ("cell_decimal_comma", "0,83", Error(1, "not a number: `0,83`")),
        ("cell_empty", "", Error(1, "not a number: ``")),
        ("cell_1e300", "1e300", Error(1, "marker coordinate")),
        ("cell_minus_1e300", "-1e300", Error(1, "marker coordinate")),
        ("cell_1e400_overflow", "1e400", Error(1, "not a number")),
        ("cell_nan_one_sample", "NaN", Success),
        ("cell_nan_lowercase", "nan", Success),
        ("cell_decimal_slip", "8.3456", Error(1, "marker speed")),
        ("cell_hex", "0x1F", Error(1, "not a number")),
        ("cell_unicode_minus", "\u{2212}0.83", Error(1, "not a number")),
    ] {
        add(
            name,
            trial(&file(&format!("{name}.txt"), joined(&set_cell(100, knee_x, text), "\n"))),
            expect,
        );
    }
    for (name, text, expect) in [
        ("force_1e300", "1e300", Error(1, "ground reaction")),
        ("force_abc", "x", Error(1, "not a number: `x`")),
        ("force_nan", "NaN", Error(1, "")),
        ("force_1e6", "1e6", Error(1, "ground reaction")),
    ] {
        add(
            name,
            trial(&file(&format!("{name}.txt"), joined(&set_cell(120, fy, text), "\n"))),
            expect,
        );
    }
    let tcol = 0;
    add(
        "time_nan",
        trial(&file("time_nan.txt", joined(&set_cell(50, tcol, "NaN"), "\n"))),
        Error(1, "does not increase"),
    );
    add(
        "time_text",
        trial(&file("time_text.txt", joined(&set_cell(50, tcol, "t"), "\n"))),
        Error(1, "not a number: `t`"),
    );
    add(
        "time_repeated",
        trial(&file(
            "time_rep.txt",
            joined(&set_cell(50, tcol, lines[50].split('\t').next().unwrap()), "\n"),
        )),
        Error(1, "does not increase"),
    );
    let mut swapped = lines.clone();
    swapped.swap(60, 61);
    add(
        "rows_swapped",
        trial(&file("swapped.txt", joined(&swapped, "\n"))),
        Error(1, "does not increase"),
    );
    let mut reversed = lines.clone();
    reversed[1..].reverse();
    add(
        "rows_reversed",
        trial(&file("reversed.txt", joined(&reversed, "\n"))),
        Error(1, "does not increase"),
    );

    // --- units -----------------------------------------------------------------
    add(
        "time_in_ms",
        trial(&file("ms.txt", joined(&scale_columns(&lines, &["TimeStamp"], 1000.0), "\n"))),
        Error(1, "milliseconds"),
    );
    add(
        "time_in_minutes",
        trial(&file("min.txt", joined(&scale_columns(&lines, &["TimeStamp"], 1.0 / 60.0), "\n"))),
        Error(1, "sampling rate"),
    );
    add(
        "time_in_frames",
        trial(&file("frames.txt", joined(&scale_columns(&lines, &["TimeStamp"], 100.0), "\n"))),
        Error(1, "sampling rate"),
    );
    let pos: Vec<String> = lines[0]
        .trim_start_matches('%')
        .trim()
        .split('\t')
        .filter(|h| h.contains(".Pos"))
        .map(str::to_owned)
        .collect();
    let pos: Vec<&str> = pos.iter().map(String::as_str).collect();
    add(
        "markers_in_mm",
        trial(&file("mm.txt", joined(&scale_columns(&lines, &pos, 1000.0), "\n"))),
        Error(1, "marker coordinate"),
    );
    add(
        "markers_in_cm",
        trial(&file("cm.txt", joined(&scale_columns(&lines, &pos, 100.0), "\n"))),
        Error(1, "is outside"),
    );
    add(
        "markers_in_dm",
        trial(&file("dm.txt", joined(&scale_columns(&lines, &pos, 10.0), "\n"))),
        Error(1, "thigh"),
    );
    add(
        "markers_in_km",
        trial(&file("km.txt", joined(&scale_columns(&lines, &pos, 0.001), "\n"))),
        Error(1, "thigh"),
    );
    add(
        "forces_in_mn",
        trial(&file(
            "fmn.txt",
            joined(&scale_columns(&lines, &["FP2.ForX", "FP2.ForY", "FP2.MomZ"], 1000.0), "\n"),
        )),
        Error(1, "ground reaction"),
    );
    add(
        "forces_in_kn",
        trial(&file(
            "fkn.txt",
            joined(&scale_columns(&lines, &["FP2.ForX", "FP2.ForY", "FP2.MomZ"], 0.001), "\n"),
        )),
        Warning("[no_stride_found]"),
    );

    // --- frozen, swapped and missing markers -------------------------------------
    let freeze = |name: &str, rows: std::ops::Range<usize>| {
        let (x, y) = (
            column(&lines[0], &format!("{name}.PosX")),
            column(&lines[0], &format!("{name}.PosY")),
        );
        let first: Vec<String> = lines[rows.start + 1].split('\t').map(str::to_owned).collect();
        edit_rows(&lines, rows, |_, f| {
            f[x].clone_from(&first[x]);
            f[y].clone_from(&first[y]);
        })
    };
    add(
        "frozen_knee_100_frames",
        trial(&file("frozen_knee.txt", joined(&freeze("RLEK", 50..150), "\n"))),
        Warning("[marker_frozen]"),
    );
    add(
        "frozen_knee_whole_trial",
        trial(&file("frozen_all.txt", joined(&freeze("RLEK", 0..n_rows), "\n"))),
        Warning("[ik_residual_high]"),
    );
    add(
        "frozen_ankle_60_frames",
        trial(&file("frozen_ankle.txt", joined(&freeze("RLM", 100..160), "\n"))),
        Error(1, "marker speed"),
    );
    add(
        "frozen_heel_30_frames",
        trial(&file("frozen_heel.txt", joined(&freeze("RHEE", 10..40), "\n"))),
        Warning("[marker_frozen]"),
    );
    add(
        "frozen_knee_5_frames",
        trial(&file("frozen_short.txt", joined(&freeze("RLEK", 50..55), "\n"))),
        Success,
    );
    let mut swap_labels = lines.clone();
    swap_labels[0] =
        swap_labels[0].replace("RLEK.", "TMP.").replace("RLM.", "RLEK.").replace("TMP.", "RLM.");
    add(
        "knee_ankle_labels_swapped",
        trial(&file("swap_labels.txt", joined(&swap_labels, "\n"))),
        Warning("[knee_angle_implausible]"),
    );
    let gap = |rows: std::ops::Range<usize>, text: &'static str| {
        let (x, y) = (knee_x, knee_x + 1);
        edit_rows(&lines, rows, move |_, f| {
            f[x] = text.to_owned();
            f[y] = text.to_owned();
        })
    };
    add("gap_nan_5_frames", trial(&file("gap5.txt", joined(&gap(100..105, "NaN"), "\n"))), Success);
    add("gap_zero_5_frames", trial(&file("gapz5.txt", joined(&gap(100..105, "0"), "\n"))), Success);
    add(
        "gap_nan_60_frames",
        trial(&file("gap60.txt", joined(&gap(150..210, "NaN"), "\n"))),
        Warning("[stride_excluded_gap]"),
    );
    add(
        "gap_nan_60_frames_both_strides",
        trial(&file("gap60b.txt", joined(&gap(100..160, "NaN"), "\n"))),
        Error(1, "no complete stride"),
    );
    add(
        "gap_nan_whole_column",
        trial(&file("gapall.txt", joined(&gap(0..n_rows, "NaN"), "\n"))),
        Error(1, "no complete stride"),
    );
    add("gap_nan_at_start", trial(&file("gapstart.txt", joined(&gap(0..3, "NaN"), "\n"))), Success);

    // --- formats by extension ------------------------------------------------------
    add("mot_file", trial(&file("forces.mot", lf.clone())), Error(1, "unsupported format .mot"));
    add("sto_file", trial(&file("forces.sto", lf.clone())), Error(1, "unsupported format .sto"));
    add(
        "trc_from_bundled",
        trial(&file("bundled.trc", trc_text(&lines, false).into_bytes())),
        Success,
    );
    add(
        "trc_cut_inside_last_row",
        trial(&file("cut.trc", trc_text(&lines, true).into_bytes())),
        Error(1, "the file ends inside this row"),
    );
    let trc_m = trc_text(&lines, false).replacen("\tmm\t", "\tm\t", 1);
    add(
        "trc_mm_values_declared_m",
        trial(&file("mm_as_m.trc", trc_m.into_bytes())),
        Error(1, "marker coordinate"),
    );
    let trc_in = trc_text(&lines, false).replacen("\tmm\t", "\tin\t", 1);
    add("trc_unknown_unit", trial(&file("inch.trc", trc_in.into_bytes())), Error(1, "unit `in`"));
    let trc_frames = trc_text(&lines, false).replacen(&format!("\t{n_rows}\t"), "\t999\t", 1);
    add(
        "trc_numframes_wrong",
        trial(&file("frames.trc", trc_frames.into_bytes())),
        Error(1, "NumFrames"),
    );
    add("trc_empty", trial(&file("empty.trc", Vec::new())), Error(1, "PathFileType"));
    add(
        "trc_crlf",
        trial(&file("crlf.trc", trc_text(&lines, false).replace('\n', "\r\n").into_bytes())),
        Success,
    );
    add(
        "c3d_garbage",
        trial(&file("garbage.c3d", b"not a c3d file at all".to_vec())),
        Error(1, ".c3d"),
    );
    add("c3d_empty", trial(&file("empty.c3d", Vec::new())), Error(1, ".c3d"));
    add("input_missing_file", trial(&dir.join("does-not-exist.txt")), Error(1, "cannot read file"));
    add("input_is_a_folder", trial(dir), Error(1, "cannot read file"));

    // --- options -------------------------------------------------------------------
    let lf_path = dir.join("lf.txt");
    let with = |extra: &[&str]| {
        let mut a = trial(&lf_path);
        a.extend(extra.iter().map(|x| (*x).to_owned()));
        a
    };
    let mass = |m: &str| s(&["chapter2", "--input", lf_path.to_str().unwrap(), "--mass", m]);
    for (name, m, expect) in [
        ("mass_zero", "0", Error(2, "--mass")),
        ("mass_negative", "-67", Error(2, "--mass")),
        ("mass_1e300", "1e300", Error(2, "1e300 kg is not a human body mass")),
        ("mass_1e-300", "1e-300", Error(2, "is not a human body mass")),
        ("mass_nan", "NaN", Error(2, "--mass")),
        ("mass_inf", "inf", Error(2, "--mass")),
        ("mass_text", "heavy", Error(2, "--mass: `heavy` is not a number")),
        ("mass_19_9", "19.9", Error(2, "--mass")),
        ("mass_300_1", "300.1", Error(2, "--mass")),
        ("mass_grams", "67200", Error(2, "--mass")),
        ("mass_20", "20", Success),
        ("mass_300", "300", Success),
    ] {
        add(name, mass(m), expect);
    }
    for (name, extra, expect) in [
        ("strides_2", &["--strides", "2"][..], Success),
        ("strides_1_to_2", &["--strides", "1-2"], Success),
        ("strides_3", &["--strides", "3"], Error(2, "the trial has 2 heel-strike strides")),
        ("strides_0", &["--strides", "0"], Error(2, "--strides")),
        ("strides_text", &["--strides", "two"], Error(2, "--strides")),
        ("strides_reversed_range", &["--strides", "2-1"], Error(2, "--strides")),
        ("decimation_0", &["--decimation", "0"], Error(2, "--decimation")),
        ("decimation_1000", &["--decimation", "1000"], Error(2, "--decimation")),
        ("decimation_20", &["--decimation", "20"], Error(2, "leaves")),
        ("decimation_12", &["--decimation", "12"], Success),
        ("decimation_1", &["--decimation", "1"], Success),
        ("decimation_text", &["--decimation", "x"], Error(2, "--decimation")),
        ("decimation_negative", &["--decimation", "-3"], Error(2, "--decimation")),
        ("side_x", &["--side", "X"], Error(2, "--side")),
        ("side_left_missing", &["--side", "L"], Error(1, "no side")),
        ("markers_two", &["--markers", "A,B"], Error(2, "--markers")),
        (
            "markers_unknown",
            &["--markers", "RGTRO,RLEK,RLM,RHEE,NOPE"],
            Error(1, "no marker `NOPE`"),
        ),
        ("max_gap_text", &["--max-gap", "many"], Error(2, "--max-gap")),
        ("unknown_flag", &["--frobnicate"], Error(2, "unknown argument `--frobnicate`")),
        ("missing_value", &["--decimation"], Error(2, "needs a value")),
        ("marker_map_on_csu", &["--marker-map", "m.json"], Error(2, "--marker-map")),
    ] {
        add(name, with(extra), expect);
    }
    add(
        "input_without_mass",
        s(&["chapter2", "--input", lf_path.to_str().unwrap()]),
        Error(2, "--input needs --mass"),
    );
    add(
        "mass_without_input",
        s(&["chapter2", "--mass", "70"]),
        Error(2, "--mass is only meaningful"),
    );
    for (name, args, expect) in [
        ("help", &["--help"][..], Success),
        ("help_short", &["-h"], Success),
        ("help_word", &["help"], Success),
        ("no_arguments", &[], Error(2, "usage: reproduce")),
        ("unknown_chapter", &["chapter9"], Error(2, "unknown chapter `chapter9`")),
        ("chapter2_help", &["chapter2", "--help"], Success),
        ("chapter3_help", &["chapter3", "--help"], Success),
        ("chapter4_help", &["chapter4", "--help"], Success),
        ("chapter5_help", &["chapter5", "--help"], Success),
        ("sensitivity_help", &["sensitivity", "--help"], Success),
        ("robustness_help", &["robustness", "-h"], Success),
        ("sensitivity_unknown", &["sensitivity", "--x"], Error(2, "unknown argument")),
        ("chapter3_front_help", &["chapter3-front", "--help"], Success),
        ("chapter3_front_unknown", &["chapter3-front", "--x"], Error(2, "unknown argument")),
        ("chapter3_front_seed_text", &["chapter3-front", "--seed", "x"], Error(2, "--seed")),
        ("chapter4_seeds_text", &["chapter4", "--seeds", "x"], Error(2, "--seeds")),
        ("chapter4_mass_alone", &["chapter4", "--mass", "70"], Error(2, "--mass needs --input")),
        (
            "chapter5_mass_scale_negative",
            &["chapter5", "--mass-scale", "-0.5"],
            Error(2, "--mass-scale"),
        ),
        ("chapter5_mass_scale_zero", &["chapter5", "--mass-scale", "0"], Error(2, "--mass-scale")),
        ("chapter5_trials_zero", &["chapter5", "--trials", "0"], Error(2, "--trials")),
        ("chapter5_population_2", &["chapter5", "--population", "2"], Error(2, "--population")),
        ("chapter5_method_unknown", &["chapter5", "--method", "euler"], Error(2, "--method")),
        (
            "chapter5_friction_text",
            &["chapter5", "--friction-smoothing", "x"],
            Error(2, "--friction-smoothing"),
        ),
        ("chapter5_unknown_flag", &["chapter5", "--fast"], Error(2, "unknown argument")),
    ] {
        add(name, s(args), expect);
    }

    // --- chapter 3's knee-stride CSV -------------------------------------------------
    let csv = |p: &Path| s(&["chapter3", "--csv", p.to_str().unwrap(), "--quick"]);
    for (name, text, expect) in [
        ("ch3_two_rows", knee_csv(2, 100.0, "\n"), Error(1, "too short for Chapter III")),
        ("ch3_short_0_1_s", knee_csv(21, 200.0, "\n"), Error(1, "too short for Chapter III")),
        ("ch3_header_only", knee_csv(0, 100.0, "\n"), Error(1, "too short for Chapter III")),
        ("ch3_empty", String::new(), Error(1, "empty file")),
        (
            "ch3_bom_two_rows",
            format!("\u{feff}{}", knee_csv(2, 100.0, "\n")),
            Error(1, "too short"),
        ),
        ("ch3_crlf_two_rows", knee_csv(2, 100.0, "\r\n"), Error(1, "too short")),
        ("ch3_lone_cr_two_rows", knee_csv(2, 100.0, "\r"), Error(1, "too short")),
        (
            "ch3_missing_column",
            knee_csv(60, 60.0, "\n").replace("knee_moment_nm", "moment"),
            Error(1, "no column `knee_moment_nm`"),
        ),
        ("ch3_space_separated", knee_csv(60, 60.0, "\n").replace(',', " "), Error(1, "no column")),
    ] {
        add(name, csv(&file(&format!("{name}.csv"), text.into_bytes())), expect);
    }
    let with_cell = |row: usize, field: usize, text: &str| {
        let mut r: Vec<String> = knee_csv(60, 60.0, "\n").lines().map(str::to_owned).collect();
        let mut f: Vec<String> = r[row].split(',').map(str::to_owned).collect();
        f[field] = text.to_owned();
        r[row] = f.join(",");
        r.join("\n") + "\n"
    };
    for (name, text, expect) in [
        ("ch3_cell_nan", with_cell(10, 1, "NaN"), Error(1, ":11:2:")),
        ("ch3_cell_inf", with_cell(10, 2, "inf"), Error(1, ":11:3:")),
        ("ch3_cell_text", with_cell(12, 0, "t"), Error(1, ":13:1:")),
        ("ch3_cell_1e300_time", with_cell(30, 0, "1e300"), Error(1, "uniformly sampled")),
        ("ch3_extra_field", with_cell(5, 2, "1.0,2.0"), Error(1, "fields, but the header has")),
        (
            "ch3_missing_field",
            {
                let mut r: Vec<String> =
                    knee_csv(60, 60.0, "\n").lines().map(str::to_owned).collect();
                r[7] = "0.1,0.2".into();
                r.join("\n") + "\n"
            },
            Error(1, "no field for column 3"),
        ),
        ("ch3_nonuniform", with_cell(20, 0, "0.3"), Error(1, "uniformly sampled")),
    ] {
        add(name, csv(&file(&format!("{name}.csv"), text.into_bytes())), expect);
    }
    let mut latin = knee_csv(60, 60.0, "\n").into_bytes();
    latin[3] = 0xE9;
    add("ch3_latin1", csv(&file("ch3_latin1.csv", latin)), Error(1, "not UTF-8"));
    add("ch3_missing_file", csv(&dir.join("nope.csv")), Error(1, "cannot read"));
    add(
        "ch3_csv_and_input",
        s(&["chapter3", "--csv", "a.csv", "--input", "b.txt", "--mass", "70"]),
        Error(2, "exclude each other"),
    );
    add(
        "ch3_stride_9",
        s(&[
            "chapter3",
            "--input",
            lf_path.to_str().unwrap(),
            "--mass",
            bundled_mass,
            "--stride",
            "9",
            "--quick",
        ]),
        Error(1, "the trial has 2 heel-strike strides"),
    );
    add("ch3_stride_text", s(&["chapter3", "--stride", "one"]), Error(2, "--stride"));
    add("ch3_seed_text", s(&["chapter3", "--seed", "x"]), Error(2, "--seed"));

    // --- --strides of chapters 3 and 4 -------------------------------------------------
    let lf = lf_path.to_str().unwrap();
    let gap60 = dir.join("gap60.txt");
    let gap60 = gap60.to_str().unwrap();
    let trc = dir.join("bundled.trc");
    let trc = trc.to_str().unwrap();
    let ch3 = |input: &str, extra: &[&str]| {
        let mut a = s(&["chapter3", "--input", input, "--mass", bundled_mass, "--quick"]);
        a.extend(extra.iter().map(|x| (*x).to_owned()));
        a
    };
    let ch4 = |input: &str, extra: &[&str]| {
        let mut a = s(&["chapter4", "--input", input, "--mass", bundled_mass, "--seeds", "1"]);
        a.extend(extra.iter().map(|x| (*x).to_owned()));
        a
    };
    for (name, args, expect) in [
        ("ch3_strides_2", ch3(lf, &["--strides", "2"]), Success),
        ("ch3_strides_bundled", s(&["chapter3", "--strides", "1", "--quick"]), Success),
        (
            "ch3_strides_3",
            ch3(lf, &["--strides", "3"]),
            Error(2, "the trial has 2 heel-strike strides"),
        ),
        (
            "ch3_strides_1_to_3",
            ch3(lf, &["--strides", "1-3"]),
            Error(2, "stride 3: the trial has 2"),
        ),
        ("ch3_strides_0", ch3(lf, &["--strides", "0"]), Error(2, "`--strides`: stride 0")),
        ("ch3_strides_text", ch3(lf, &["--strides", "two"]), Error(2, "--strides: `two`")),
        ("ch3_strides_reversed", ch3(lf, &["--strides", "2-1"]), Error(2, "--strides: `2-1`")),
        ("ch3_strides_empty", ch3(lf, &["--strides", ""]), Error(2, "--strides: ``")),
        ("ch3_strides_trailing_comma", ch3(lf, &["--strides", "1,"]), Error(2, "--strides: `1,`")),
        ("ch3_strides_negative", ch3(lf, &["--strides", "-1"]), Error(2, "--strides: `-1`")),
        (
            "ch3_strides_no_value",
            s(&["chapter3", "--strides"]),
            Error(2, "`--strides` needs a value"),
        ),
        (
            "ch3_strides_and_stride",
            ch3(lf, &["--strides", "1", "--stride", "1"]),
            Error(2, "excludes --csv and --stride"),
        ),
        (
            "ch3_strides_and_csv",
            s(&["chapter3", "--csv", "a.csv", "--strides", "1"]),
            Error(2, "excludes --csv and --stride"),
        ),
        ("ch3_strides_gap_stride", ch3(gap60, &["--strides", "2"]), Error(2, "stride 2: ")),
        ("ch3_strides_gap_other_stride", ch3(gap60, &["--strides", "1"]), Success),
        ("ch3_strides_trc_no_plate", ch3(trc, &["--strides", "1"]), Error(2, "no force plate")),
        (
            "ch3_strides_mot",
            ch3(&dir.join("forces.mot").display().to_string(), &["--strides", "1"]),
            Error(1, "unsupported format .mot"),
        ),
        ("ch4_strides_1", ch4(lf, &["--strides", "1"]), Success),
        (
            "ch4_strides_3",
            ch4(lf, &["--strides", "3"]),
            Error(2, "the trial has 2 heel-strike strides"),
        ),
        ("ch4_strides_0", ch4(lf, &["--strides", "0"]), Error(2, "`--strides`: stride 0")),
        ("ch4_strides_text", ch4(lf, &["--strides", "1;2"]), Error(2, "--strides: `1;2`")),
        ("ch4_strides_reversed", ch4(lf, &["--strides", "5-4"]), Error(2, "--strides: `5-4`")),
        (
            "ch4_strides_no_value",
            s(&["chapter4", "--strides"]),
            Error(2, "`--strides` needs a value"),
        ),
        (
            "ch4_strides_without_input",
            s(&["chapter4", "--strides", "1"]),
            Error(2, "--strides selects strides of --input"),
        ),
        ("ch4_strides_gap_stride", ch4(gap60, &["--strides", "2"]), Error(2, "stride 2: ")),
        ("ch4_strides_trc_no_plate", ch4(trc, &["--strides", "1"]), Error(2, "no force plate")),
    ] {
        add(name, args, expect);
    }

    // --- environment -----------------------------------------------------------------
    cases.push(Case {
        name: "data_dir_missing".into(),
        args: trial(&lf_path),
        env: vec![("REGEN_LEG_DATA_DIR", dir.join("no-such-folder").display().to_string())],
        expect: Error(1, "is set but is not a folder"),
    });
    cases.push(Case {
        name: "data_dir_is_a_file".into(),
        args: s(&["robustness"]),
        env: vec![("REGEN_LEG_DATA_DIR", lf_path.display().to_string())],
        expect: Error(1, "is set but is not a folder"),
    });
    cases
}

//! Tests of the report writers: atomic and staged writes, CSV, SVG and the
//! index page.
#![allow(
    clippy::disallowed_methods,
    reason = "the tests plant stale and hand-made files for the writers to meet"
)]

use super::svg::ticks;
use super::*;

#[test]
fn index_page_shows_every_figure_and_table_and_links_the_data() {
    let dir = std::env::temp_dir().join(format!("regen-leg-index-{}", std::process::id()));
    let svg = LinePlot::new("a", "x", "y").series("s", &[0.0, 1.0], &[0.0, 1.0]).to_svg();
    write_atomic(&dir.join("figure_b.svg"), svg.as_bytes()).expect("svg");
    write_atomic(&dir.join("table.txt"), b"a < b & c").expect("txt");
    write_json(&dir.join("summary.json"), &[1, 2]).expect("json");
    let page = std::fs::read_to_string(write_index_html(&dir, "Chapter X").expect("index"))
        .expect("readable");
    assert!(page.contains("<img src=\"figure_b.svg\""), "{page}");
    assert!(page.contains("<pre>a &lt; b &amp; c</pre>"), "{page}");
    assert!(page.contains("<a href=\"summary.json\">"), "{page}");
    assert!(!page.contains("index.html"), "the page does not list itself: {page}");
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

#[test]
fn csv_round_trips_numbers_exactly() {
    let values = [0.1, 1.0 / 3.0, -2.5e-17, 6726.0];
    let csv = CsvTable::new().column("x_m", &values).expect("one column").to_csv_string();
    let parsed: Vec<f64> = csv.lines().skip(1).map(|l| l.parse().expect("a number")).collect();
    assert_eq!(parsed, values);
}

#[test]
fn csv_rejects_ragged_columns() {
    let res = CsvTable::new().column("a", &[1.0, 2.0]).and_then(|t| t.column("b", &[1.0]));
    assert!(matches!(res, Err(ReportError::ColumnLength { expected: 2, found: 1, .. })));
}

#[test]
fn atomic_write_replaces_and_leaves_no_temporary() {
    let dir = std::env::temp_dir().join(format!("regen-leg-report-{}", std::process::id()));
    let path = dir.join("out.txt");
    write_atomic(&path, b"first").expect("write");
    write_atomic(&path, b"second").expect("rewrite");
    assert_eq!(std::fs::read(&path).expect("read"), b"second");
    let leftovers = std::fs::read_dir(&dir).expect("dir").count();
    assert_eq!(leftovers, 1);
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

#[test]
fn ticks_are_nice_and_cover_the_range() {
    let t = ticks(0.0, 1.0);
    assert_eq!(t.len(), 6);
    assert!(t.iter().all(|v| (0.0..=1.0).contains(v)));
    assert!((t[1] - t[0] - 0.2).abs() < 1e-12);
}

#[test]
fn svg_has_one_path_per_series_and_breaks_at_nan() {
    let x = [0.0, 1.0, 2.0, 3.0];
    let plot = LinePlot::new("t", "x", "y")
        .series("a", &x, &[0.0, 1.0, f64::NAN, 3.0])
        .dashed_series("b", &x, &[1.0, 1.0, 1.0, 1.0]);
    let svg = plot.to_svg();
    assert_eq!(svg.matches("<path").count(), 2);
    assert!(svg.contains("stroke-dasharray"));
    // The NaN lifts the pen: the first path has two M commands.
    let first_path = svg.split("<path d=\"").nth(1).expect("a path");
    assert_eq!(first_path.split('"').next().expect("d").matches('M').count(), 2);
}

#[test]
fn summary_with_nan_or_null_is_refused() {
    let dir = std::env::temp_dir().join(format!("report-null-{}", std::process::id()));
    let path = dir.join("summary.json");
    let e = write_summary_json(&path, &serde_json::json!({"a": [1.0, f64::NAN]})).unwrap_err();
    assert!(matches!(&e, ReportError::NotComputed { pointer, .. } if pointer == "/a/1"), "{e}");
    assert!(!path.exists());
    write_summary_json(&path, &serde_json::json!({"a": not_computed("no plate")})).expect("ok");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn staging_folder_maps_to_its_target() {
    let d = Path::new("/x/out/.chapter2.staging-123");
    assert_eq!(final_dir(d), Path::new("/x/out/chapter2"));
    assert_eq!(final_dir(Path::new("/x/out/chapter2")), Path::new("/x/out/chapter2"));
    assert_eq!(final_dir(Path::new("/x/.a.staging-1b")), Path::new("/x/.a.staging-1b"));
}

#[test]
fn commit_replaces_and_fail_marks_the_target() {
    let root = std::env::temp_dir().join(format!("report-stage-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let target = root.join("chapterX");
    std::fs::create_dir_all(&target).expect("dir");
    std::fs::write(target.join("stale.csv"), "old").expect("write");
    let stage = StagedOutput::begin(&target).expect("begin");
    write_json(&stage.dir().join("summary.json"), &serde_json::json!({"x": 1})).expect("w");
    stamp_summary(stage.dir(), &serde_json::json!({"version": "v"})).expect("stamp");
    stage.commit(serde_json::json!({})).expect("commit");
    assert!(!target.join("stale.csv").exists(), "the earlier run's file stayed");
    let text = std::fs::read_to_string(target.join("summary.json")).expect("summary");
    assert_eq!(text, "{\n  \"x\": 1,\n  \"run\": {\n    \"version\": \"v\"\n  }\n}\n");
    let stage = StagedOutput::begin(&target).expect("begin");
    stage.fail(serde_json::json!({"error": "bad"})).expect("fail");
    assert!(!target.join("summary.json").exists());
    assert!(target.join("previous-summary.json").exists());
    let status = std::fs::read_to_string(target.join("status.json")).expect("status");
    assert!(status.contains("\"failed\"") && status.contains("bad"), "{status}");
    let names: Vec<String> = std::fs::read_dir(&root)
        .expect("list")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["chapterX".to_owned()]);
    let _ = std::fs::remove_dir_all(&root);
}

/// FNV-1a 64 of a file read in blocks: the published values of "" and
/// "a", and a file longer than a block hashed as its bytes at once.
#[test]
fn file_hash_in_blocks() {
    let dir = std::env::temp_dir().join(format!("regen-leg-hash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    for (bytes, want) in [(&b""[..], "cbf29ce484222325"), (b"a", "af63dc4c8601ec8c")] {
        let p = dir.join("small");
        std::fs::write(&p, bytes).expect("write");
        assert_eq!(file_hash(&p).expect("hash"), (want.to_owned(), bytes.len() as u64));
    }
    let long: Vec<u8> = (0..200_003_u32).map(|k| (k * 7 % 251) as u8).collect();
    let p = dir.join("long");
    std::fs::write(&p, &long).expect("write");
    let mut whole = evo_opt::problem::TagHasher::new();
    whole.write_bytes(&long);
    assert_eq!(file_hash(&p).expect("hash"), (whole.finish_hex(), long.len() as u64));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rows written by `CsvRows` read back with their labels (quoted when they
/// hold a comma) and the table's numbers; a table with other headers is
/// refused.
#[test]
fn csv_rows_append_tables_under_labels() {
    let dir = std::env::temp_dir().join(format!("regen-leg-rows-{}", std::process::id()));
    let path = dir.join("rows.csv");
    let t =
        CsvTable::new().column("t_s", &[0.0, 0.5]).unwrap().column("f_N", &[1.5, -2.0]).unwrap();
    let mut rows = CsvRows::create_like(&path, &["fit", "stride"], &t).expect("create");
    rows.append(&["a,b", "3"], &t).expect("append");
    rows.append(&["c", "4"], &t).expect("append");
    let other = CsvTable::new().column("x", &[1.0]).unwrap().column("f_N", &[1.0]).unwrap();
    assert!(matches!(rows.append(&["d", "5"], &other), Err(ReportError::ColumnLength { .. })));
    assert!(matches!(rows.append(&["d"], &t), Err(ReportError::ColumnLength { .. })));
    assert_eq!(rows.rows(), 4);
    assert!(!path.exists(), "written in place only when finished");
    rows.finish().expect("finish");
    let text = std::fs::read_to_string(&path).expect("read");
    assert_eq!(
        text,
        "fit,stride,t_s,f_N\n\"a,b\",3,0,1.5\n\"a,b\",3,0.5,-2\nc,4,0,1.5\nc,4,0.5,-2\n"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

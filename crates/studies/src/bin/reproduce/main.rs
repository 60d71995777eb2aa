//! The `reproduce` binary behind `cargo xtask reproduce chapterN`.
//!
//! Each chapter is one module with a `run(args)` function that parses its
//! arguments into the chapter's `studies::chapterN::Config`, runs the
//! study, writes its report under `target/reproduce/<chapter>/` (atomic
//! files and an `index.html`) and prints its table.

use std::error::Error;
use std::process::ExitCode;

mod chapter2;
mod chapter3;
mod chapter4;
mod chapter5;
mod chapter5_strides;
mod studies_extra;
mod system;

/// The top-level usage, printed by `reproduce --help`.
const USAGE: &str = "usage: reproduce <chapter2|chapter3|chapter4|chapter5|sensitivity|robustness|chapter3-front|chapter5-front|chapter5-strides|system> [ARGS...]
       reproduce <chapter> --help   (the chapter's options)
exit codes: 0 success, 1 the run failed (bad data, a study error), 2 a usage error (unknown or malformed option, option out of range)";

/// `--help` was asked for: the usage text is printed on stdout and the
/// program exits with 0.
#[derive(Debug)]
pub(crate) struct Help(pub(crate) &'static str);

impl std::fmt::Display for Help {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0)
    }
}

impl Error for Help {}

/// A command-line mistake (exit code 2).
#[derive(Debug)]
pub(crate) struct Usage(pub(crate) String);

impl std::fmt::Display for Usage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl Error for Usage {}

/// Marks an argument-parsing error as a usage error (`--help` passes through).
pub(crate) fn usage(e: Box<dyn Error>) -> Box<dyn Error> {
    if e.is::<Help>() || e.is::<Usage>() { e } else { Box::new(Usage(e.to_string())) }
}

/// Exit code of an error: 2 for usage errors (and options out of range),
/// 1 for everything else.
fn exit_code(e: &(dyn Error + 'static)) -> u8 {
    if e.is::<Usage>()
        || matches!(
            e.downcast_ref::<studies::StudyError>(),
            Some(studies::StudyError::Option { .. })
        )
    {
        2
    } else {
        1
    }
}

#[expect(clippy::print_stdout, reason = "--help prints the usage")]
fn main() -> ExitCode {
    match try_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            if let Some(Help(text)) = err.downcast_ref::<Help>() {
                println!("{text}");
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {err}");
            ExitCode::from(exit_code(err.as_ref()))
        }
    }
}

/// Runs `run` into the chapter's output folder without leaving stale
/// results ([`studies::report::StagedOutput`]): the run writes into a
/// staging folder beside it; on success `summary.json` gets a `"run"` key
/// (program version, the command's arguments, each input file with its
/// FNV-1a hash and size) and the folder is renamed into place; on failure
/// the folder's earlier `summary.json` becomes `previous-summary.json` and
/// `status.json` says `failed` with the error. `run` returns the shown
/// folder's table text to print.
#[expect(clippy::print_stdout, reason = "the reproduction prints its table")]
pub(crate) fn staged_run(
    chapter: &str,
    args: &[String],
    inputs: &[std::path::PathBuf],
    run: impl FnOnce(&std::path::Path, &std::path::Path) -> Result<String, Box<dyn Error>>,
) -> Result<(), Box<dyn Error>> {
    let stage = studies::report::StagedOutput::begin(&studies::report::output_dir(chapter))?;
    let provenance = provenance(chapter, args, inputs);
    let target = stage.target().to_owned();
    let result = run(stage.dir(), &target).and_then(|table| {
        studies::report::stamp_summary(stage.dir(), &provenance)?;
        Ok(table)
    });
    match result {
        Ok(table) => {
            stage.commit(serde_json::json!({ "run": provenance }))?;
            print!("{table}");
            Ok(())
        }
        Err(e) => {
            let status = serde_json::json!({ "run": provenance, "error": e.to_string() });
            if let Err(write_err) = stage.fail(status) {
                eprintln!("error: {write_err}");
            }
            Err(e)
        }
    }
}

/// The `"run"` record of a summary: program, version, chapter, arguments
/// and each input file's path, FNV-1a hash and size.
fn provenance(chapter: &str, args: &[String], inputs: &[std::path::PathBuf]) -> serde_json::Value {
    let files: Vec<serde_json::Value> = inputs
        .iter()
        .map(|p| {
            let shown = p.canonicalize().unwrap_or_else(|_| p.clone());
            match studies::report::file_hash(p) {
                Ok((hash, bytes)) => serde_json::json!({
                    "path": shown.display().to_string(),
                    "fnv1a64": hash,
                    "bytes": bytes,
                }),
                Err(e) => serde_json::json!({
                    "path": shown.display().to_string(),
                    "fnv1a64": studies::report::not_computed(&format!("cannot read the file: {e}")),
                }),
            }
        })
        .collect();
    serde_json::json!({
        "program": "reproduce",
        "version": env!("CARGO_PKG_VERSION"),
        "chapter": chapter,
        "arguments": args,
        "inputs": files,
    })
}

/// The files named by the input options in `args` (`--input`, `--csv`,
/// `--marker-map`, `--gains`), or `default` when none is.
pub(crate) fn input_files(
    args: &[String],
    default: Option<std::path::PathBuf>,
) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if matches!(a.as_str(), "--input" | "--csv" | "--marker-map" | "--gains")
            && let Some(v) = it.next()
        {
            out.push(std::path::PathBuf::from(v));
        }
    }
    if out.is_empty() {
        out.extend(default);
    }
    out
}

/// The value of `--strides`: `1-3,7` as `[1, 2, 3, 7]` (numbers and
/// inclusive ranges, comma-separated).
///
/// # Errors
/// The usage message naming `--strides` and the value.
pub(crate) fn parse_stride_list(text: &str) -> Result<Vec<usize>, String> {
    let bad = || format!("--strides: `{text}` is not a list of stride numbers like 1-3,7");
    let mut out = Vec::new();
    for part in text.split(',') {
        let part = part.trim();
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (usize, usize) =
                    (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
                if a > b || b - a > 10_000_000 {
                    return Err(bad());
                }
                out.extend(a..=b);
            }
            None => out.push(part.parse().map_err(|_| bad())?),
        }
    }
    Ok(out)
}

/// The trial options every chapter shares: `--input FILE --mass KG`
/// (both, or neither for the bundled trial), `--side R|L`,
/// `--markers GTRO,LEK,LM,HEE,MT5[,SHO]` and `--max-gap N`; for a C3D
/// file also `--marker-map FILE.json`, `--hip-substitute harrington2007`
/// `--heel-substitute ALONG_M,UP_M` and `--trunk-marker NAME`.
#[derive(Default)]
struct TrialArgs {
    input: Option<std::path::PathBuf>,
    mass_kg: Option<f64>,
    side: Option<String>,
    markers: Option<Vec<String>>,
    max_gap: Option<usize>,
    marker_map: Option<std::path::PathBuf>,
    hip_substitute: Option<studies::trial::HipSubstituteSpec>,
    heel_substitute: Option<studies::trial::HeelOffsets>,
    trunk_marker: Option<String>,
}

impl TrialArgs {
    /// Takes `arg` (and its value from `it`) if it is a trial option.
    fn take(
        &mut self,
        arg: &str,
        it: &mut std::slice::Iter<'_, String>,
    ) -> Result<bool, Box<dyn Error>> {
        let mut value =
            |name: &str| it.next().cloned().ok_or_else(|| format!("`{name}` needs a value"));
        match arg {
            "--input" => self.input = Some(value("--input")?.into()),
            "--mass" => {
                let v = value("--mass")?;
                self.mass_kg =
                    Some(v.parse().map_err(|_| format!("--mass: `{v}` is not a number"))?);
            }
            "--side" => self.side = Some(value("--side")?),
            "--markers" => {
                self.markers =
                    Some(value("--markers")?.split(',').map(|s| s.trim().to_owned()).collect());
            }
            "--max-gap" => {
                let v = value("--max-gap")?;
                self.max_gap =
                    Some(v.parse().map_err(|_| format!("--max-gap: `{v}` is not a whole number"))?);
            }
            "--trunk-marker" => self.trunk_marker = Some(value("--trunk-marker")?),
            "--marker-map" => self.marker_map = Some(value("--marker-map")?.into()),
            "--hip-substitute" => {
                let v = value("--hip-substitute")?;
                self.hip_substitute =
                    Some(studies::trial::HipSubstituteSpec::parse(&v).ok_or_else(|| {
                        format!("--hip-substitute: `{v}`, expected harrington2007")
                    })?);
            }
            "--heel-substitute" => {
                let v = value("--heel-substitute")?;
                self.heel_substitute =
                    Some(studies::trial::HeelOffsets::parse(&v).ok_or_else(|| {
                        format!(
                            "--heel-substitute: `{v}`, expected {}",
                            studies::trial::HEEL_SUBSTITUTE_FORMAT
                        )
                    })?);
            }
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Whether a trial file was named.
    fn has_input(&self) -> bool {
        self.input.is_some() || self.mass_kg.is_some()
    }

    /// The trial spec (validated by the study).
    fn spec(&self) -> Result<studies::trial::TrialSpec, Box<dyn Error>> {
        let mut spec = match (&self.input, self.mass_kg) {
            (None, None) => studies::trial::TrialSpec::bundled(),
            (Some(i), Some(m)) => studies::trial::TrialSpec::file(i, m),
            (Some(_), None) => {
                return Err("--input needs --mass KG (the subject's body mass)".into());
            }
            (None, Some(_)) => return Err("--mass is only meaningful with --input FILE".into()),
        };
        if self.side.is_some() {
            spec.side.clone_from(&self.side);
        }
        spec.markers.clone_from(&self.markers);
        if let Some(g) = self.max_gap {
            spec.max_gap_frames = g;
        }
        spec.marker_map.clone_from(&self.marker_map);
        spec.hip_substitute = self.hip_substitute;
        spec.heel_substitute = self.heel_substitute;
        spec.trunk_marker.clone_from(&self.trunk_marker);
        spec.validate()?;
        Ok(spec)
    }
}

fn try_main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(chapter) = args.first() else {
        return Err(Box::new(Usage(USAGE.into())));
    };
    let rest = &args[1..];
    match chapter.as_str() {
        "-h" | "--help" | "help" => Err(Box::new(Help(USAGE))),
        "chapter2" => chapter2::run(rest),
        "chapter3" => chapter3::run(rest),
        "chapter4" => chapter4::run(rest),
        "chapter5" => chapter5::run(rest),
        "sensitivity" => studies_extra::run_sensitivity(rest),
        "robustness" => studies_extra::run_robustness(rest),
        "chapter3-front" => studies_extra::run_chapter3_front(rest),
        "chapter5-front" => studies_extra::run_chapter5_front(rest),
        "chapter5-strides" => chapter5_strides::run_cli(rest),
        "system" => system::run(rest),
        other => Err(Box::new(Usage(format!("unknown chapter `{other}`; {USAGE}")))),
    }
}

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
mod studies_extra;

fn main() -> ExitCode {
    match try_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::FAILURE
        }
    }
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

/// Creates the chapter's output folder and returns it (canonical).
fn output_folder(chapter: &str) -> Result<std::path::PathBuf, Box<dyn Error>> {
    let out = studies::report::output_dir(chapter);
    std::fs::create_dir_all(&out)?;
    Ok(out.canonicalize().unwrap_or(out))
}

fn try_main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(chapter) = args.first() else {
        return Err("usage: reproduce <chapter2|chapter3|chapter4|chapter5|sensitivity|robustness> [ARGS...]".into());
    };
    let rest = &args[1..];
    match chapter.as_str() {
        "chapter2" => chapter2::run(rest),
        "chapter3" => chapter3::run(rest),
        "chapter4" => chapter4::run(rest),
        "chapter5" => chapter5::run(rest),
        "sensitivity" => studies_extra::run_sensitivity(rest),
        "robustness" => studies_extra::run_robustness(rest),
        other => Err(format!("unknown chapter `{other}`").into()),
    }
}

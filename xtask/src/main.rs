//! `cargo xtask`: project automation.
//!
//! `cargo xtask reproduce chapterN` builds the `regen-leg` reproduction binary
//! in release mode and runs it, so that optimizations run optimized while this
//! crate stays std-only and compiles fast.

use std::env;
use std::error::Error;
use std::path::PathBuf;
use std::process::{Command, ExitCode};

mod tidy;

const HELP: &str = "\
cargo xtask <command>

Commands:
  reproduce <chapter2|chapter3|chapter4|chapter5|sensitivity|robustness|chapter3-front|chapter5-front|chapter5-strides|system|all> [ARGS...]
      Rerun a thesis chapter end to end on the bundled data; results go to
      target/reproduce/<chapter>/. Extra ARGS are passed through
      (e.g. --input FILE --mass KG).
      `all` runs chapters 2-4 in full and chapter 5's baselines
      (`chapter5 --evaluate-only`, seconds); the full chapter-5 optimization
      (five 50 x 200 BBO trials, tens of minutes on 2 cores, checkpointed and
      resumable) is `reproduce chapter5`. `all --full` runs it too.
      `chapter5-front` (the NSGA-II front of the 50 Chapter V gains, CMA-ES
      beside BBO, Morris; about an hour on 2 cores, checkpointed; `--quick`
      is a smoke test) is not part of `all`, like `chapter3-front`.
      `chapter5-strides` (Chapter V gain sets on every stride that can be
      built, gains tuned on several strides; minutes, checkpointed) is not
      part of `all` either.
";

fn main() -> ExitCode {
    match try_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::FAILURE
        }
    }
}

fn try_main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("reproduce") => reproduce(&args[1..]),
        Some("help" | "--help" | "-h") | None => {
            eprint!("{HELP}");
            Ok(())
        }
        Some(other) => Err(format!("unknown command `{other}`\n\n{HELP}").into()),
    }
}

fn reproduce(args: &[String]) -> Result<(), Box<dyn Error>> {
    let Some(chapter) = args.first() else {
        return Err(format!("`reproduce` needs a chapter\n\n{HELP}").into());
    };
    let extra = &args[1..];
    let full = extra.iter().any(|a| a == "--full");
    // Each entry: chapter and the arguments it gets.
    let runs: Vec<(&str, Vec<String>)> = match chapter.as_str() {
        "all" => {
            if extra.iter().any(|a| a != "--full") {
                return Err("`reproduce all` takes no arguments but --full".into());
            }
            let chapter5 = if full { vec![] } else { vec!["--evaluate-only".to_owned()] };
            vec![
                ("chapter2", vec![]),
                ("chapter3", vec![]),
                ("chapter4", vec![]),
                ("chapter5", chapter5),
            ]
        }
        c @ ("chapter2" | "chapter3" | "chapter4" | "chapter5" | "sensitivity" | "robustness"
        | "chapter3-front" | "chapter5-front" | "chapter5-strides" | "system") => {
            vec![(c, extra.to_vec())]
        }
        other => return Err(format!("unknown chapter `{other}`\n\n{HELP}").into()),
    };
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    for (chapter, chapter_args) in runs {
        eprintln!("== reproduce {chapter} {}", chapter_args.join(" "));
        let status = Command::new(&cargo)
            .current_dir(project_root())
            .args(["run", "--release", "--quiet", "-p", "studies", "--bin", "reproduce", "--"])
            .arg(chapter)
            .args(&chapter_args)
            .status()?;
        if !status.success() {
            return Err(format!("reproduce {chapter} failed ({status})").into());
        }
    }
    if chapter == "all" && !full {
        eprintln!(
            "== chapter 5 ran its baselines only; `cargo xtask reproduce chapter5` runs the full optimization"
        );
    }
    Ok(())
}

fn project_root() -> PathBuf {
    let manifest = env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".to_owned());
    PathBuf::from(manifest).parent().map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."))
}

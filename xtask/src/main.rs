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
  reproduce <chapter2|chapter3|chapter4|chapter5|all> [ARGS...]
      Rerun a thesis chapter end to end on the bundled data; results go to
      target/reproduce/<chapter>/. Extra ARGS are passed through
      (e.g. --input FILE --mass KG).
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
    let chapters: Vec<&str> = match chapter.as_str() {
        "all" => vec!["chapter2", "chapter3", "chapter4", "chapter5"],
        c @ ("chapter2" | "chapter3" | "chapter4" | "chapter5") => vec![c],
        other => return Err(format!("unknown chapter `{other}`\n\n{HELP}").into()),
    };
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    for chapter in chapters {
        let status = Command::new(&cargo)
            .current_dir(project_root())
            .args(["run", "--release", "--quiet", "-p", "regen-leg", "--bin", "reproduce", "--"])
            .arg(chapter)
            .args(&args[1..])
            .status()?;
        if !status.success() {
            return Err(format!("reproduce {chapter} failed ({status})").into());
        }
    }
    Ok(())
}

fn project_root() -> PathBuf {
    let manifest = env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".to_owned());
    PathBuf::from(manifest).parent().map(PathBuf::from).unwrap_or_else(|| PathBuf::from("."))
}

//! The `reproduce` binary behind `cargo xtask reproduce chapterN`.
//!
//! Each chapter is one module with a `run(args)` function; outputs go under
//! `target/reproduce/<chapter>/`, written atomically.

use std::error::Error;
use std::process::ExitCode;

mod chapter2;
mod chapter3;
mod chapter4;
mod chapter5;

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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(chapter) = args.first() else {
        return Err("usage: reproduce <chapter2|chapter3|chapter4|chapter5> [ARGS...]".into());
    };
    let rest = &args[1..];
    match chapter.as_str() {
        "chapter2" => chapter2::run(rest),
        "chapter3" => chapter3::run(rest),
        "chapter4" => chapter4::run(rest),
        "chapter5" => chapter5::run(rest),
        other => Err(format!("unknown chapter `{other}`").into()),
    }
}

//! First task: read a walking trial (any format the readers take: CSU
//! tab-separated, OpenSim `.trc`, C3D, Winter's tables), find its gait
//! events and the strides a study can use.
//!
//! `cargo run --release -p regen-leg --example read_trial [FILE MASS_KG]`
//! (the bundled CSU trial without arguments).

use regen_leg::prelude::*;
use regen_leg::studies::trial::{gait_events, usable_strides};

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spec = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let loaded = load(&spec)?;
    println!(
        "{}: {} frames, leg markers {:?}",
        loaded.path.display(),
        loaded.trial.len(),
        loaded.leg_markers
    );
    if let Some(events) = gait_events(&loaded)? {
        let (strides, diagnostics) = usable_strides(&loaded, &events);
        for s in &strides {
            println!(
                "stride {:.3}-{:.3} s ({} samples)",
                s.start.time_s,
                s.end.time_s,
                s.samples().len()
            );
        }
        diagnostics.iter().for_each(|d| println!("{d}"));
    }
    Ok(())
}

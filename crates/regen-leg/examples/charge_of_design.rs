//! Third task: the knee stride of a trial's inverse dynamics, and the
//! supercapacitor charge one actuator design regenerates on it (thesis
//! Ch. III, Table IV design, basic model).
//!
//! `cargo run --release -p regen-leg --example charge_of_design [FILE MASS_KG]`

use regen_leg::prelude::*;

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let trial = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let design = Actuator::basic(DesignParams::table_iv())?;
    let run = charge_of_design(&trial, None, &design)?;
    run.diagnostics.iter().for_each(|d| println!("{d}"));
    let summary = &run.simulation.summary;
    println!(
        "{}: charge gain {:.5} C, capacitor energy {:.3} J",
        run.stride.source, summary.charge_gain_c, summary.capacitor_energy_gain_j
    );
    Ok(())
}

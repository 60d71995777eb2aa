//! Third task: the knee stride of a trial's inverse dynamics, and the
//! supercapacitor charge one actuator design regenerates on it (thesis
//! Ch. III, Table IV design, basic model).
//!
//! `cargo run --release -p regen-leg --example charge_of_design [FILE MASS_KG]`

use regen_leg::prelude::*;
use regen_leg::studies::knee_stride::knee_stride_from_trial;

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spec = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let (stride, left_out) = knee_stride_from_trial(&load(&spec)?, None)?;
    left_out.iter().for_each(|d| println!("{d}"));
    let reference = stride.reference(16)?;
    let actuator = Actuator::basic(DesignParams::table_iv())?;
    let run = simulate_stride(&actuator, &reference)?;
    println!(
        "{}: charge gain {:.5} C, capacitor energy {:.3} J",
        stride.source, run.summary.charge_gain_c, run.summary.capacitor_energy_gain_j
    );
    Ok(())
}

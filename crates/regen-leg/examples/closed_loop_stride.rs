//! Fifth task: the controlled leg of thesis Ch. V on a trial's stride: the
//! hip robot with the fitted contact, tracking the trial's reference with
//! the thesis' Table XVII trial-1 gains, and its cost (5.21) terms.
//!
//! `cargo run --release -p regen-leg --example closed_loop_stride [FILE MASS_KG]`

use regen_leg::controllers::switched::{SwitchedGains, TABLE_XV_HIP, TABLE_XVII};
use regen_leg::prelude::*;
use regen_leg::studies::chapter5::StrideOptions;

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let trial = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let gains = SwitchedGains::new(TABLE_XV_HIP, TABLE_XVII[0])?;
    let (stride, run) = closed_loop_stride(&trial, &StrideOptions::default(), &gains)?;
    let c = run.cost;
    println!(
        "cost {:.4}: q3 RMS {:.4} rad, q4 RMS {:.4} rad, GRF RMS {:.1} N, knee energy {:.3} J (reference {:.3} J), failure {:?}",
        c.cost,
        c.q3_rms_rad,
        c.q4_rms_rad,
        c.grf_rms_n,
        c.delta_e3_j,
        stride.setup.reference_energy_j,
        run.failure
    );
    Ok(())
}

//! Fourth task: the heel/toe contact model of thesis Ch. IV fitted by PSO
//! to the measured vertical GRF of a trial's toe-off to toe-off stride.
//!
//! `cargo run --release -p regen-leg --example contact_fit [FILE MASS_KG]`

use regen_leg::prelude::*;
use regen_leg::studies::chapter5::StrideOptions;

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let trial = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let fit = contact_fit(&trial, &StrideOptions::default())?;
    fit.diagnostics.iter().for_each(|d| println!("{d}"));
    let p = fit.contact_params;
    println!(
        "stride {:.3}-{:.3} s: RMS error {:.1} N; threshold {:.4} m, k_heel {:.0} N/m, k_toe {:.0} N/m, b_heel {:.1}, b_toe {:.1}",
        fit.stride_s.0,
        fit.stride_s.1,
        fit.contact_cost_n,
        p.threshold_m,
        p.k_heel_n_per_m,
        p.k_toe_n_per_m,
        p.b_heel,
        p.b_toe
    );
    Ok(())
}

//! Second task: a trial to the hip-robot reference of thesis Ch. II
//! (subject dimensions, 2-D marker IK, alignment, resampling) and the
//! heel/toe kinematics.
//!
//! `cargo run --release -p regen-leg --example reference_from_trial [FILE MASS_KG]`

use regen_leg::prelude::*;

fn main() -> Result<(), regen_leg::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let trial = match args.as_slice() {
        [path, mass] => TrialSpec::file(path, mass.parse().unwrap_or(f64::NAN)),
        _ => TrialSpec::bundled(),
    };
    let robot = reference(&trial)?;
    let knee = &robot.reference.joints[2].position;
    let (lo, hi) =
        knee.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &q| (a.min(q), b.max(q)));
    println!(
        "{} samples, knee angle q3 {lo:.3}..{hi:.3} rad, thigh {:.3} m, shank {:.3} m, IK RMS {:.4} m",
        robot.reference.time_s.len(),
        robot.leg.thigh_length_m,
        robot.leg.shank_length_m,
        robot.ik.rms_m
    );
    Ok(())
}

//! A fixed amount of cost-path work for instruction-count profiling
//! (`valgrind --tool=callgrind`, repeatable on a loaded machine, unlike
//! wall time): `N` cost evaluations ([`actuator::simulate::charge_gain`])
//! per model on the synthetic 0.9 s stride of `benches/stride.rs` at the
//! BBO's step (432 RK4 steps). Prints the three charge gains so that two
//! builds can be checked for identical results.
//!
//! `cargo run --release -p actuator --example cost_profile -- [N] [MODEL]`
//! (default 200 evaluations of each of `basic`, `complex`, `generalized`).

use actuator::model::Actuator;
use actuator::params::DesignParams;
use actuator::reference::{KneeSample, StrideReference};
use actuator::simulate::charge_gain;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map_or(Ok(200), |s| s.parse())?;
    let only = std::env::args().nth(2);
    let w = 2.0 * std::f64::consts::PI / 0.9;
    let reference = StrideReference::from_fn(0.0, 0.9, 54, 8, |t| KneeSample {
        knee_angle_rad: 0.6 + 0.45 * (w * t).sin(),
        knee_velocity_rad_per_s: 0.45 * w * (w * t).cos(),
        knee_acceleration_rad_per_s2: -0.45 * w * w * (w * t).sin(),
        knee_moment_nm: 35.0 * (w * t + 0.6).sin() - 8.0,
    })?;
    let d = DesignParams { initial_charge_c: 12000.0, ..DesignParams::table_iv() };
    let models = [Actuator::basic(d)?, Actuator::complex(d, 142.1)?, Actuator::generalized(d)?];
    for act in models.iter().filter(|a| only.as_deref().is_none_or(|m| m == a.kind().name())) {
        let mut gain = 0.0;
        for _ in 0..n {
            gain = charge_gain(std::hint::black_box(act), &reference)?;
        }
        println!("{}: {n} evaluations, charge gain {gain:.17e} C", act.kind().name());
    }
    Ok(())
}

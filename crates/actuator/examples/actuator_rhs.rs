//! Evaluates the knee actuator's state derivatives N times, either through
//! the compiled bond graph (`bondgraph::library::actuator_graph` at thesis
//! Table I with the Table IV design) or through the hand-written
//! (3.7)-(3.9): a deterministic cost measurement under
//! `valgrind --tool=callgrind` (instruction counts do not depend on machine
//! load).
//!
//! `cargo run --release -p actuator --example actuator_rhs -- graph 100000`

use std::env;
use std::error::Error;
use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;

use actuator::bond_graph::table_iv_bond_graph_params;
use actuator::params::DesignParams;
use bondgraph::library::{ActuatorInputs, ActuatorParams, ScrewFriction, actuator_graph};
use bondgraph::{Modulus, Source};

/// Table IV crank-slider geometry (c = 0) and initial capacitor charge.
const TABLE_IV: DesignParams = DesignParams::table_iv();

/// `G = dφ_k/db` of the Table IV crank-slider, (3.3)-(3.6).
fn modulus_g(phi_k: f64) -> f64 {
    let (a, d, phi_l) = (TABLE_IV.link_a_m, TABLE_IV.link_d_m, TABLE_IV.phi_l_rad);
    let theta2 = PI - phi_l - phi_k;
    let b = (a * a + d * d - 2.0 * a * d * theta2.cos()).sqrt();
    let arg = (-a * a + b * b - d * d) / (2.0 * a * d);
    b / (a * d * (1.0 - arg * arg).sqrt())
}
fn knee_moment(t: f64) -> f64 {
    40.0 * (2.0 * PI * t).sin()
}
fn duty(t: f64) -> f64 {
    0.3 + 0.5 * (3.0 * t).sin()
}

#[inline(never)]
fn hand(p: &ActuatorParams, t: f64, x: &[f64], dx: &mut [f64]) {
    let (alpha, r, jm, m, l, k, c) = (
        p.motor_constant_nm_per_a,
        p.armature_resistance_ohm,
        p.motor_inertia_kg_m2,
        p.nut_mass_kg,
        p.lead_m_per_rad,
        p.knee_spring_nm_per_rad,
        p.capacitance_f,
    );
    let w = x[1] / jm;
    let g = modulus_g(x[0]);
    let u = duty(t);
    dx[0] = g * l * w;
    dx[1] = jm
        * (l * g * (knee_moment(t) - k * x[0]) - alpha * alpha / r * w
            + alpha * u / (r * c) * x[2])
        / (jm + m * l * l);
    dx[2] = alpha * u / r * w - u * u / (r * c) * x[2];
}

fn run() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("graph");
    let n: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(100_000);
    let params = table_iv_bond_graph_params();
    let inputs = ActuatorInputs {
        knee_moment: Source::function(knee_moment),
        modulus_g: Arc::new(modulus_g),
        converter_u: Modulus::of_time(duty),
    };
    let model = actuator_graph(&params, inputs, ScrewFriction::None)?.graph.compile()?;
    let mut dx = [0.0; 3];
    let mut acc = 0.0;
    for i in 0..n {
        let t = 1e-5 * i as f64;
        let x =
            [0.4 + 1e-6 * i as f64, params.motor_inertia_kg_m2 * 120.0, TABLE_IV.initial_charge_c];
        match mode {
            "hand" => hand(&params, black_box(t), black_box(&x), &mut dx),
            _ => model.derivatives(black_box(t), black_box(&x), &mut dx)?,
        }
        acc += dx[1];
    }
    println!("{mode}: {n} evaluations, checksum {acc:.6e}");
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run()
}

//! Cost of one derivative evaluation of the knee actuator (Thesis Figure 13)
//! as a compiled bond graph (`bondgraph::library::actuator_graph`) versus
//! the hand-written (3.7)-(3.9), and of the generalized-friction variant
//! versus (3.20)-(3.22), at thesis Table I with the Table IV design. Both
//! sides call the same `G(φ_k)`, `M_k(t)` and `u(t)` functions.

use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use actuator::bond_graph::table_iv_bond_graph_params;
use actuator::params::DesignParams;
use bondgraph::library::{ActuatorInputs, ActuatorParams, ScrewFriction, actuator_graph};
use bondgraph::{Modulus, Source};
use criterion::{Criterion, criterion_group, criterion_main};

/// Table IV crank-slider geometry (c = 0).
const A: f64 = DesignParams::table_iv().link_a_m;
const D: f64 = DesignParams::table_iv().link_d_m;
const PHI_L: f64 = DesignParams::table_iv().phi_l_rad;

fn modulus_g(phi_k: f64) -> f64 {
    let theta2 = PI - PHI_L - phi_k;
    let b = (A * A + D * D - 2.0 * A * D * theta2.cos()).sqrt();
    let arg = (-A * A + b * b - D * D) / (2.0 * A * D);
    b / (A * D * (1.0 - arg * arg).sqrt())
}
fn knee_moment(t: f64) -> f64 {
    40.0 * (2.0 * PI * t).sin()
}
fn duty(t: f64) -> f64 {
    0.3 + 0.5 * (3.0 * t).sin()
}

/// (3.7)-(3.9), or (3.20)-(3.22) with `efficiency`, in the graph's states.
#[inline(never)]
fn hand(p: &ActuatorParams, efficiency: Option<f64>, t: f64, x: &[f64], dx: &mut [f64]) {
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
    let force = g * (knee_moment(t) - k * x[0]);
    let electrical = -alpha * alpha / r * w + alpha * u / (r * c) * x[2];
    let eta = match efficiency {
        None => 1.0,
        Some(e) => {
            if (jm * force - m * l * electrical) * w >= 0.0 {
                e
            } else {
                1.0 / e
            }
        }
    };
    dx[0] = g * l * w;
    dx[1] = jm * (eta * l * force + electrical) / (jm + m * l * l * eta);
    dx[2] = alpha * u / r * w - u * u / (r * c) * x[2];
}

fn inputs() -> ActuatorInputs {
    ActuatorInputs {
        knee_moment: Source::function(knee_moment),
        modulus_g: Arc::new(modulus_g),
        converter_u: Modulus::of_time(duty),
    }
}

fn bench(c: &mut Criterion) {
    let params = table_iv_bond_graph_params();
    let x = [0.4, params.motor_inertia_kg_m2 * 120.0, DesignParams::table_iv().initial_charge_c];
    let t = 0.37;
    for (name, friction, eff) in [
        ("basic", ScrewFriction::None, None),
        ("generalized_friction", ScrewFriction::Efficiency { efficiency: 0.9 }, Some(0.9)),
    ] {
        let model = actuator_graph(&params, inputs(), friction).unwrap().graph.compile().unwrap();
        let mut group = c.benchmark_group(format!("actuator_derivative/{name}"));
        let mut dx = [0.0; 3];
        group.bench_function("bond_graph", |b| {
            b.iter(|| {
                model.derivatives(black_box(t), black_box(&x), &mut dx).unwrap();
                black_box(dx[1])
            })
        });
        group.bench_function("hand_written", |b| {
            b.iter(|| {
                hand(&params, eff, black_box(t), black_box(&x), &mut dx);
                black_box(dx[1])
            })
        });
        group.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300))
}

criterion_group! { name = benches; config = config(); targets = bench }
criterion_main!(benches);

//! Simulated strides per second of CPU time, measured from the kernel's
//! per-thread scheduler statistics (`/proc/thread-self/schedstat`, Linux), so
//! that the realtime factor is per core even on a loaded machine where wall
//! time (what criterion reports) includes waiting for a CPU.
//!
//! Run: `cargo run --release -p hiprobot-dynamics --example stride_throughput [strides]`.
//! The stride is the same as in `benches/dynamics.rs`: 1.1 s at a 1 ms RK4
//! step, computed-torque tracking, a spring floor touched for part of the
//! stride, one sample recorded every 10 steps.

use std::error::Error;
use std::time::Instant;

use hiprobot_dynamics::ground::PenaltyGround;
use hiprobot_dynamics::kinematics::{heel_position, toe_position};
use hiprobot_dynamics::simulate::{ControlFn, ControlInput, Simulation, SimulationConfig};
use hiprobot_dynamics::{HipRobotParams, RobotModel, SlideFriction};
use nalgebra::Vector4;

#[path = "../tests/common/smooth_reference.rs"]
mod smooth_reference;
use smooth_reference::{PERIOD_S, reference};

/// CPU time of this thread (s), from `/proc/thread-self/schedstat`.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn run() -> Result<(), Box<dyn Error>> {
    let strides: usize = std::env::args().nth(1).map_or(Ok(500), |s| s.parse())?;
    let params = HipRobotParams::table_x_example();
    let model = RobotModel::new(params, SlideFriction::smoothed_default())?;
    let lowest = (0..1100)
        .map(|i| {
            let q = reference(i as f64 * 1e-3).0;
            heel_position(&params, &q).y.min(toe_position(&params, &q).y)
        })
        .fold(f64::INFINITY, f64::min);
    let floor = PenaltyGround::stiff_floor(lowest + 0.01);
    let ctl = ControlFn(move |i: &ControlInput<'_>| {
        let (q, qd, qdd) = reference(i.t);
        let a = qdd + (qd - i.qd) * 40.0 + (q - i.q) * 400.0;
        model.inverse_dynamics_from_trig(i.trig, i.qd, &a, &-i.external_torque_te())
    });
    let (q0, qd0, _) = reference(0.0);
    eprintln!("computed-torque tracking of a sinusoidal reference (8 trig calls per RHS):");
    measure(Simulation::new(model, floor, ctl), &q0, &qd0, strides)?;
    // Plant cost alone: a PD hold of the initial posture (no reference).
    let pd = ControlFn(move |i: &ControlInput<'_>| {
        let mut u = (q0 - i.q) * 400.0 - i.qd * 40.0;
        u[0] += params.total_mass_kg() * 9.81;
        u
    });
    eprintln!("PD hold (plant, contact law and integrator cost):");
    measure(Simulation::new(model, floor, pd), &q0, &qd0, strides)
}

fn measure<K: hiprobot_dynamics::simulate::ControlLaw>(
    mut sim: Simulation<PenaltyGround, K>,
    q0: &Vector4<f64>,
    qd0: &Vector4<f64>,
    strides: usize,
) -> Result<(), Box<dyn Error>> {
    let cfg = SimulationConfig { step_s: 1e-3, duration_s: PERIOD_S, record_every: 10 };
    let mut contact_samples = 0;
    let wall = Instant::now();
    let cpu0 = thread_cpu_s();
    for _ in 0..strides {
        let rec = sim.run(0.0, q0, qd0, &cfg)?;
        contact_samples += rec.samples.iter().filter(|s| s.heel_contact || s.toe_contact).count();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let simulated = strides as f64 * PERIOD_S;
    eprintln!("  {strides} strides of {PERIOD_S} s, {contact_samples} recorded samples in contact");
    eprintln!("  wall: {:.3} s, {:.0}x realtime", wall_s, simulated / wall_s);
    if let (Some(a), Some(b)) = (cpu0, thread_cpu_s()) {
        let cpu_s = b - a;
        eprintln!(
            "  cpu:  {:.3} s, {:.1} us per stride, {:.0}x realtime per core",
            cpu_s,
            cpu_s / strides as f64 * 1e6,
            simulated / cpu_s
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn Error>> {
    run()
}

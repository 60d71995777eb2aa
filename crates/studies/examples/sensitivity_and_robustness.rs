//! Runs the Chapter III sensitivity study and the nine-stride study once and
//! writes their reports under `target/reproduce/{sensitivity,robustness}/`:
//!
//! ```text
//! REGEN_LEG_DATA_DIR=/path/to/data cargo run --release -p studies --example sensitivity_and_robustness
//! ```
//!
//! Without `REGEN_LEG_DATA_DIR` the sensitivity study runs on the bundled CSU
//! stride and the nine-stride study is skipped.

use studies::report::output_dir;
use studies::{cross_strides, sensitivity};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = sensitivity::Config::default();
    let report = sensitivity::run(&config)?;
    let dir = output_dir("sensitivity");
    report.write(&dir)?;
    println!("sensitivity: {} -> {}", report.stride_source, dir.display());
    for m in &report.models {
        println!("model {}: full BBO gains {:?}", m.model.name(), m.full_bbo.gains_c);
        println!("  reduced BBO (frozen {:?}) gains {:?}", m.frozen, m.reduced_bbo.gains_c);
        for (what, r) in [
            ("feasibility/TableIII", &m.feasibility_sobol),
            ("gain local (C,V0)", &m.local_sobol_voltage),
            ("gain local (C,q0)", &m.local_sobol_charge),
        ] {
            println!(
                "  sobol {what}: rows {} of {}, infeasible evals {}",
                r.used_rows, r.settings.base_samples, r.infeasible_evaluations
            );
            for i in &r.indices {
                println!(
                    "    {:30} S1 {:8.4} [{:8.4}, {:8.4}]  ST {:8.4} [{:8.4}, {:8.4}]",
                    i.name,
                    i.first_order,
                    i.first_order_ci[0],
                    i.first_order_ci[1],
                    i.total,
                    i.total_ci[0],
                    i.total_ci[1]
                );
            }
        }
        for (what, r) in [("(C,V0)", &m.local_morris_voltage), ("(C,q0)", &m.local_morris_charge)] {
            println!(
                "  morris {what}: dropped {} of {}",
                r.dropped_effects,
                r.evaluations - r.settings.trajectories
            );
            for i in &r.indices {
                println!(
                    "    {:30} mu {:10.3e} mu* {:10.3e} sigma {:10.3e} n {}",
                    i.name, i.mu, i.mu_star, i.sigma, i.effects
                );
            }
        }
        for c in &m.capacitance {
            println!(
                "  C x {:4}: gain q0 held {:?} ({:?} J), V0 held {:?} ({:?} J)",
                c.scale, c.gain_q0_held_c, c.energy_q0_held_j, c.gain_v0_held_c, c.energy_v0_held_j
            );
        }
        println!("  best design {:?}", m.full_bbo.best_design);
    }
    let Some(data) = gait_data::data_dirs::shared_data_dir() else {
        println!("REGEN_LEG_DATA_DIR unset: nine-stride study skipped");
        return Ok(());
    };
    let report = cross_strides::run(&cross_strides::Config::new(data))?;
    let dir = output_dir("robustness");
    report.write(&dir)?;
    println!("robustness -> {}", dir.display());
    print!("{:>14}", "design\\stride");
    for s in &report.strides {
        print!("{s:>11}");
    }
    println!();
    for row in report.rows() {
        print!("{:>14}", row.designed_for);
        for g in &row.gains_c {
            match g {
                Some(g) => print!("{g:>11.4}"),
                None => print!("{:>11}", "x"),
            }
        }
        println!("   seeds {:?}", row.seed_costs);
    }
    for row in report.rows() {
        println!("{}: {:?}", row.designed_for, row.design);
    }
    Ok(())
}

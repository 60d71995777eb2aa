//! The files of a Chapter III run: one CSV per simulation and per BBO
//! history, the SVG figures shaped like thesis Figures 16-29, and the
//! `summary.json`, `table.txt` and `index.html` written by [`Report::write`].

use std::path::{Path, PathBuf};

use actuator::simulate::StrideSimulation;
use evo_opt::OptimizationResult;

use super::Report;
use crate::StudyError;
use crate::report::{CsvTable, Figure, LinePlot};

/// A simulation's time series as a table (one row per RK4 step).
pub(super) fn simulation_table(sim: &StrideSimulation) -> Result<CsvTable, StudyError> {
    let r = &sim.record;
    Ok(CsvTable::new()
        .column("time_s", &r.time_s)?
        .column("knee_angle_ref_rad", &r.knee_angle_ref_rad)?
        .column("knee_angle_rad", &r.knee_angle_rad)?
        .column("motor_speed_rad_per_s", &r.motor_speed_rad_per_s)?
        .column("capacitor_charge_C", &r.capacitor_charge_c)?
        .column("capacitor_voltage_V", &r.capacitor_voltage_v)?
        .column("capacitor_current_A", &r.capacitor_current_a)?
        .column("converter_ratio_u", &r.converter_ratio)?
        .column("axial_force_N", &r.axial_force_n)?
        .column("screw_force_N", &r.screw_force_n)?
        .column("eta", &r.eta)?
        .column("power_human_W", &r.power_human_w)?
        .column("power_spring_W", &r.power_spring_w)?
        .column("power_nut_W", &r.power_nut_w)?
        .column("power_motor_inertia_W", &r.power_motor_inertia_w)?
        .column("power_armature_W", &r.power_armature_w)?
        .column("power_friction_W", &r.power_friction_w)?
        .column("power_capacitor_W", &r.power_capacitor_w)?
        .column("energy_human_J", &r.energy_human_j)?
        .column("energy_spring_J", &r.energy_spring_j)?
        .column("energy_nut_J", &r.energy_nut_j)?
        .column("energy_motor_inertia_J", &r.energy_motor_inertia_j)?
        .column("energy_armature_J", &r.energy_armature_j)?
        .column("energy_friction_J", &r.energy_friction_j)?
        .column("energy_capacitor_J", &r.energy_capacitor_j)?
        .column("screw_efficiency", &r.screw_efficiency)?)
}

fn write_simulation(dir: &Path, name: &str, sim: &StrideSimulation) -> Result<(), StudyError> {
    simulation_table(sim)?.write(&dir.join(format!("{name}.csv")))?;
    Ok(())
}

/// Figures like the thesis' per-model set: tracking (17/19/25), electrical
/// (18/20/26), energy (21/27), power (22/28), efficiency (23/29).
fn write_figures(
    dir: &Path,
    name: &str,
    label: &str,
    numbers: [&str; 5],
    sim: &StrideSimulation,
) -> Result<(), StudyError> {
    let r = &sim.record;
    let t = &r.time_s;
    let err: Vec<f64> =
        r.knee_angle_ref_rad.iter().zip(&r.knee_angle_rad).map(|(a, b)| b - a).collect();
    Figure::new(2)
        .panel(
            LinePlot::new(&format!("{label}: tracking"), "time (s)", "knee angle (rad)")
                .dashed_series("reference", t, &r.knee_angle_ref_rad)
                .series("simulated", t, &r.knee_angle_rad),
        )
        .panel(
            LinePlot::new(
                &format!("{label}: tracking error"),
                "time (s)",
                "phi_sim - phi_ref (rad)",
            )
            .series("error", t, &err),
        )
        .write(&dir.join(format!("fig{}_{name}_tracking.svg", numbers[0])))?;
    let dq: Vec<f64> = r.capacitor_charge_c.iter().map(|q| q - r.capacitor_charge_c[0]).collect();
    Figure::new(3)
        .panel(
            LinePlot::new("(a) capacitor charge gained", "time (s)", "q_C - q_C0 (C)")
                .series("charge", t, &dq),
        )
        .panel(LinePlot::new("(b) capacitor voltage", "time (s)", "voltage (V)").series(
            "voltage",
            t,
            &r.capacitor_voltage_v,
        ))
        .panel(LinePlot::new("(c) capacitor current", "time (s)", "current (A)").series(
            "current",
            t,
            &r.capacitor_current_a,
        ))
        .write(&dir.join(format!("fig{}_{name}_electrical.svg", numbers[1])))?;
    // Thesis sign convention for Figures 21/27: a negative change is energy
    // gained by the component; the human's input is plotted as delivered.
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    LinePlot::new(
        &format!("{label}: change in energy per component (negative = gained)"),
        "time (s)",
        "energy (J)",
    )
    .series("human (input)", t, &r.energy_human_j)
    .series("spring", t, &neg(&r.energy_spring_j))
    .series("nut", t, &neg(&r.energy_nut_j))
    .series("motor inertia", t, &neg(&r.energy_motor_inertia_j))
    .series("armature R", t, &neg(&r.energy_armature_j))
    .series("friction", t, &neg(&r.energy_friction_j))
    .series("capacitor", t, &neg(&r.energy_capacitor_j))
    .write(&dir.join(format!("fig{}_{name}_energy.svg", numbers[2])))?;
    LinePlot::new(
        &format!("{label}: power per component (positive = into the bond graph)"),
        "time (s)",
        "power (W)",
    )
    .series("human", t, &r.power_human_w)
    .series("spring", t, &neg(&r.power_spring_w))
    .series("nut", t, &neg(&r.power_nut_w))
    .series("motor inertia", t, &neg(&r.power_motor_inertia_w))
    .series("armature R", t, &neg(&r.power_armature_w))
    .series("friction", t, &neg(&r.power_friction_w))
    .series("capacitor", t, &neg(&r.power_capacitor_w))
    .write(&dir.join(format!("fig{}_{name}_power.svg", numbers[3])))?;
    LinePlot::new(
        &format!("{label}: cumulative ballscrew efficiency"),
        "time (s)",
        "efficiency (-)",
    )
    .series("efficiency", t, &r.screw_efficiency)
    .write(&dir.join(format!("fig{}_{name}_efficiency.svg", numbers[4])))?;
    Ok(())
}

/// A BBO run's history as a table (one row per generation).
pub(super) fn history_table(result: &OptimizationResult) -> Result<CsvTable, StudyError> {
    let g: Vec<f64> = result.history.iter().map(|h| h.generation as f64).collect();
    let best: Vec<f64> = result.history.iter().map(|h| h.best_cost).collect();
    let mean: Vec<f64> = result.history.iter().map(|h| h.mean_cost).collect();
    let infeasible: Vec<f64> = result.history.iter().map(|h| h.infeasible as f64).collect();
    Ok(CsvTable::new()
        .column("generation", &g)?
        .column("best_cost_C", &best)?
        .column("mean_finite_cost_C", &mean)?
        .column("infeasible_count", &infeasible)?)
}

fn write_history(dir: &Path, name: &str, result: &OptimizationResult) -> Result<(), StudyError> {
    history_table(result)?.write(&dir.join(format!("{name}_history.csv")))?;
    Ok(())
}

impl Report {
    /// Every simulation the run reports, by the name of its CSV file
    /// (`<name>.csv` of [`Report::write`]): the thesis designs that are
    /// feasible on the stride, the BBO optima and their polishes.
    pub(super) fn simulations(&self) -> Vec<(String, &StrideSimulation)> {
        let r = &self.runs;
        let mut out = Vec::new();
        for (name, sim) in [
            ("basic_table_iv", &r.basic_iv),
            ("complex_table_iv", &r.complex_iv),
            ("generalized_table_v_trial1", &r.gen_v1),
        ] {
            if let Ok(s) = sim {
                out.push((name.to_owned(), s));
            }
        }
        out.push(("bbo_basic_best".to_owned(), &r.basic_best_sim));
        if let Ok(s) = &r.complex_opt {
            out.push(("complex_at_bbo_basic".to_owned(), s));
        }
        for (k, t) in r.gen_trials.iter().enumerate() {
            let name = format!("bbo_generalized_trial{}", k + 1);
            out.push((format!("{name}_polished"), &t.polished_sim));
            out.push((name, &t.sim));
        }
        for (k, (t, _)) in r.complex_trials.iter().enumerate() {
            let name = format!("bbo_complex_trial{}", k + 1);
            out.push((name.clone(), &t.sim));
            out.push((format!("{name}_polished"), &t.polished_sim));
        }
        out
    }

    /// Every BBO history the run reports, by the name of its CSV file
    /// (`<name>_history.csv`): each trial's, and the best basic trial's as
    /// `bbo_basic`.
    pub(super) fn histories(&self) -> Vec<(String, &OptimizationResult)> {
        let r = &self.runs;
        let mut out: Vec<(String, &OptimizationResult)> = r
            .basic_trials
            .iter()
            .enumerate()
            .map(|(k, (t, _))| (format!("bbo_basic_trial{}", k + 1), &t.run))
            .collect();
        out.push(("bbo_basic".to_owned(), &r.basic_trials[r.best_basic].0.run));
        for (k, t) in r.gen_trials.iter().enumerate() {
            out.push((format!("bbo_generalized_trial{}", k + 1), &t.run));
        }
        for (k, (t, _)) in r.complex_trials.iter().enumerate() {
            out.push((format!("bbo_complex_trial{}", k + 1), &t.run));
        }
        out
    }
}

impl Report {
    /// Writes every file of the run into `dir`: one CSV per simulation and
    /// per BBO history, SVG figures shaped like thesis Figures 16-29,
    /// `summary.json`, `table.txt` ([`Report::table`]) and `index.html`.
    /// Returns the path of `index.html`.
    ///
    /// # Errors
    /// [`crate::report::ReportError`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, StudyError> {
        let r = &self.runs;
        for (name, sim) in self.simulations() {
            write_simulation(dir, &name, sim)?;
        }
        for (name, run) in self.histories() {
            write_history(dir, &name, run)?;
        }
        for (name, sim, numbers) in [
            ("basic_table_iv", &r.basic_iv, ["17", "18", "21b", "22b", "23b"]),
            ("complex_table_iv", &r.complex_iv, ["19", "20", "21", "22", "23"]),
            ("generalized_table_v_trial1", &r.gen_v1, ["25", "26", "27", "28", "29"]),
        ] {
            if let Ok(s) = sim {
                write_figures(dir, name, name, numbers, s)?;
            }
        }
        let mut basic_convergence = LinePlot::new(
            "Figure 16: BBO basic model, best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (trial, _) in &r.basic_trials {
            let (g, c) = convergence(&trial.run);
            basic_convergence = basic_convergence.series(&format!("seed {}", trial.seed), &g, &c);
        }
        basic_convergence.write(&dir.join("fig16_bbo_basic_convergence.svg"))?;
        write_figures(
            dir,
            "bbo_basic_best",
            "BBO basic optimum",
            ["17o", "18o", "21o", "22o", "23o"],
            &r.basic_best_sim,
        )?;
        if let Ok(s) = &r.complex_opt {
            write_figures(
                dir,
                "complex_at_bbo_basic",
                "complex at BBO basic optimum",
                ["19o", "20o", "21o2", "22o2", "23o2"],
                s,
            )?;
        }
        let mut gen_convergence = LinePlot::new(
            "Figure 24: BBO generalized friction, best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (k, t) in r.gen_trials.iter().enumerate() {
            if k == 0 {
                write_figures(
                    dir,
                    &format!("bbo_generalized_trial{}", k + 1),
                    "BBO generalized trial 1",
                    ["25o", "26o", "27o", "28o", "29o"],
                    &t.sim,
                )?;
            }
            let (g, c) = convergence(&t.run);
            gen_convergence = gen_convergence.series(&format!("seed {}", t.seed), &g, &c);
        }
        gen_convergence.write(&dir.join("fig24_bbo_generalized_convergence.svg"))?;
        let mut complex_convergence = LinePlot::new(
            "BBO complex friction (screw sized per candidate), best cost per generation",
            "generation",
            "cost -(q_final - q_initial) (C)",
        );
        for (t, _) in &r.complex_trials {
            let (g, c) = convergence(&t.run);
            complex_convergence = complex_convergence.series(&format!("seed {}", t.seed), &g, &c);
        }
        complex_convergence.write(&dir.join("bbo_complex_convergence.svg"))?;
        crate::report::write_summary_json(&dir.join("summary.json"), &self.summary)?;
        crate::report::write_atomic(
            &dir.join("table.txt"),
            self.table(&crate::report::final_dir(dir)).as_bytes(),
        )?;
        Ok(crate::report::write_index_html(dir, "Chapter III: the regenerative knee actuator")?)
    }
}

/// Generation numbers and best costs of a run's history.
fn convergence(run: &OptimizationResult) -> (Vec<f64>, Vec<f64>) {
    (
        run.history.iter().map(|h| h.generation as f64).collect(),
        run.history.iter().map(|h| h.best_cost).collect(),
    )
}

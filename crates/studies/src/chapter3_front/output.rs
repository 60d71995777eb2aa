//! The study's outputs: CSV, JSON, SVG figures, the text table and
//! `index.html`.

use super::*;

/// A column of a point set.
fn column(points: &[FrontPoint], f: impl Fn(&FrontPoint) -> f64) -> Vec<f64> {
    points.iter().map(f).collect()
}

/// A CSV of points: the design (Table III order) and the objectives.
fn points_csv(points: &[FrontPoint]) -> Result<CsvTable, StudyError> {
    let mut csv = CsvTable::new();
    for (k, name) in VARIABLE_NAMES.iter().enumerate() {
        csv = csv.column(name, &column(points, |p| p.design[k]))?;
    }
    Ok(csv
        .column("charge_gain_C", &column(points, |p| p.objectives.charge_gain_c))?
        .column("peak_axial_force_N", &column(points, |p| p.objectives.peak_axial_force_n))?
        .column("max_abs_u", &column(points, |p| p.objectives.max_abs_converter_ratio))?
        .column("u_margin", &column(points, |p| p.objectives.u_margin()))?)
}

impl ModelFront {
    /// `{model}_history.csv`: both NSGA-II runs' records per generation.
    fn history_csv(&self) -> Result<CsvTable, StudyError> {
        let mut csv = CsvTable::new();
        let (a, b) = (&self.three_objectives.history, &self.charge_force.history);
        let n = a.len().min(b.len());
        csv = csv.column(
            "generation",
            &a[..n].iter().map(|r| r.generation as f64).collect::<Vec<_>>(),
        )?;
        for (tag, h) in [("3obj", a), ("2obj", b)] {
            let col = |f: &dyn Fn(&FrontRecord) -> f64| h[..n].iter().map(f).collect::<Vec<f64>>();
            csv = csv
                .column(&format!("{tag}_evaluations"), &col(&|r| r.evaluations as f64))?
                .column(&format!("{tag}_population_front_size"), &col(&|r| r.front_size as f64))?
                .column(&format!("{tag}_feasible_members"), &col(&|r| r.feasible as f64))?
                .column(&format!("{tag}_infeasible_evaluations"), &col(&|r| r.infeasible as f64))?
                .column(
                    &format!("{tag}_population_front_hypervolume_C_N"),
                    &col(&|r| r.hypervolume.unwrap_or(f64::NAN)),
                )?;
        }
        Ok(csv)
    }

    /// The 2-D projections of the three-objective front with the
    /// charge-force front, the placed designs and the knee, and the
    /// hypervolume of each generation.
    fn figure(&self) -> ScatterFigure {
        let f = &self.three_objectives.front;
        let axis = |o: &Objectives, k: usize| match k {
            0 => o.charge_gain_c,
            1 => o.peak_axial_force_n,
            _ => o.u_margin(),
        };
        let objectives = |set: &[FrontPoint]| set.iter().map(|p| p.objectives).collect::<Vec<_>>();
        let placed = |thesis: bool| {
            self.placed
                .iter()
                .filter(|p| p.name.starts_with("thesis") == thesis)
                .filter_map(|p| match &p.placement {
                    Placement::Feasible { objectives, .. } => Some(*objectives),
                    Placement::Infeasible { .. } => None,
                })
                .collect::<Vec<_>>()
        };
        let (front, stair) = (objectives(f), objectives(&self.charge_force_front));
        let (thesis, bbo) = (placed(true), placed(false));
        let name = self.model.name();
        let labels = ["charge gain (C)", "peak axial force (N)", "u margin 1 - max|u| (-)"];
        let panel = |x: usize, y: usize, title: &str| {
            let xy = |set: &[Objectives]| {
                (
                    set.iter().map(|o| axis(o, x)).collect::<Vec<_>>(),
                    set.iter().map(|o| axis(o, y)).collect::<Vec<_>>(),
                )
            };
            let (fx, fy) = xy(&front);
            let mut plot = ScatterPlot::new(&format!("{name}: {title}"), labels[x], labels[y])
                .with(
                    ScatterSeries::points(
                        &format!("3-objective front ({} designs)", f.len()),
                        &fx,
                        &fy,
                        Marker::Dot,
                    )
                    .colored(0),
                );
            if (x, y) == (0, 1) {
                let (sx, sy) = xy(&stair);
                plot = plot.with(
                    ScatterSeries::joined(
                        &format!("charge-force front ({} designs)", stair.len()),
                        &sx,
                        &sy,
                        Marker::Dot,
                    )
                    .colored(1),
                );
            }
            let (tx, ty) = xy(&thesis);
            let (bx, by) = xy(&bbo);
            let (kx, ky) = xy(&[self.knee.objectives]);
            plot.with(
                ScatterSeries::points("thesis BBO optima (Table IV / V)", &tx, &ty, Marker::Square)
                    .colored(2),
            )
            .with(
                ScatterSeries::points("chapter 3 BBO optima (seeds)", &bx, &by, Marker::Diamond)
                    .colored(3),
            )
            .with(
                ScatterSeries::points("knee of the charge-force front", &kx, &ky, Marker::Circle)
                    .colored(5),
            )
        };
        let mut history = ScatterPlot::new(
            &format!("{name}: population front hypervolume / archive front hypervolume"),
            "generation",
            "relative hypervolume (-)",
        );
        for (label, run) in
            [("3 objectives", &self.three_objectives), ("charge-force", &self.charge_force)]
        {
            let g: Vec<f64> = run.history.iter().map(|r| r.generation as f64).collect();
            let hv: Vec<f64> = run
                .history
                .iter()
                .map(|r| r.hypervolume.unwrap_or(f64::NAN) / run.hypervolume_c_n)
                .collect();
            history = history.with(ScatterSeries::joined(label, &g, &hv, Marker::Dot));
        }
        ScatterFigure {
            panels: vec![
                panel(0, 1, "charge gain vs peak axial force"),
                panel(0, 2, "charge gain vs u margin"),
                panel(1, 2, "peak axial force vs u margin"),
                history,
            ],
            columns: 2,
        }
    }
}

fn objectives_text(o: &Objectives) -> String {
    format!("{:.5} C, {:.0} N, u margin {:.4}", o.charge_gain_c, o.peak_axial_force_n, o.u_margin())
}

impl Report {
    /// The run as text (`table.txt`, printed by `reproduce chapter3-front`).
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let mut t = String::new();
        let c = &self.config;
        let _ = writeln!(t, "Chapter III fronts: charge gain vs peak axial force vs u margin");
        let _ = writeln!(t, "stride: {}", self.stride_source);
        let _ = writeln!(
            t,
            "NSGA-II {} x {} (seed {}) per front, BBO seeds {:?}; RK4 {} steps per data interval; hypervolume reference ({} C, {} N, max|u| {})",
            c.nsga2.population_size,
            c.nsga2.generations,
            c.seed,
            c.bbo_seeds,
            c.substeps,
            -c.reference_point[0],
            c.reference_point[1],
            c.reference_point[2]
        );
        for m in &self.models {
            let _ = writeln!(t, "\n== {} model", m.model.name());
            for (what, r) in [
                ("3-objective", &m.three_objectives),
                ("2-objective (charge, force)", &m.charge_force),
            ] {
                let _ = writeln!(
                    t,
                    "{what} front: {} designs of {} distinct feasible ({} evaluations, {} infeasible); hypervolume {:.4} C N (final population's front: {} designs, {:.4} C N)",
                    r.front_size,
                    r.feasible_designs,
                    r.evaluations,
                    r.infeasible_evaluations,
                    r.hypervolume_c_n,
                    r.final_population_front_size,
                    r.final_population_hypervolume_c_n
                );
            }
            let _ = writeln!(
                t,
                "charge-force front (both runs): {} designs, area {:.4} C N",
                m.charge_force_front_size, m.charge_force_hypervolume_c_n
            );
            for (what, p) in [
                ("largest charge", &m.max_charge),
                ("smallest force", &m.min_force),
                ("largest u margin", &m.max_u_margin),
                ("knee (charge-force)", &m.knee),
            ] {
                let _ = writeln!(t, "  {what:22} {}", objectives_text(&p.objectives));
            }
            let _ =
                writeln!(t, "a u margin costs (3-objective front's best charge at margin >= m):");
            for c in &m.margin_cost {
                let _ = writeln!(
                    t,
                    "  m = {:4}: {} ({:.1} % of the largest)",
                    c.margin,
                    objectives_text(&c.design.objectives),
                    100.0 * c.charge_fraction
                );
            }
            let _ = writeln!(t, "placed designs (BBO: {} evaluations):", m.bbo_evaluations);
            for p in &m.placed {
                match &p.placement {
                    Placement::Feasible {
                        objectives,
                        dominates_front_points,
                        dominates_front_points_charge_force,
                        dominated_by_front,
                        dominated_by_front_charge_force,
                    } => {
                        let _ = writeln!(
                            t,
                            "  {:26} {}; dominates {} of the 3-objective front, {} of the charge-force front; dominated by them: {} / {}",
                            p.name,
                            objectives_text(objectives),
                            dominates_front_points,
                            dominates_front_points_charge_force,
                            dominated_by_front,
                            dominated_by_front_charge_force
                        );
                    }
                    Placement::Infeasible { reason } => {
                        let _ = writeln!(t, "  {:26} {reason}", p.name);
                    }
                }
            }
            let _ = writeln!(
                t,
                "a {:.0} % lighter screw force costs (q*(F): best charge at peak force <= F of the charge-force front and the placed designs):",
                100.0 * c.lighter_screw_fraction
            );
            for l in &m.lighter_screw {
                let _ = writeln!(
                    t,
                    "  from {} ({:.0} N): q* {:.5} C -> {:.0} N: q* {:.5} C, cost {:.5} C ({:.1} %)",
                    l.reference,
                    l.reference_force_n,
                    l.charge_at_reference_c,
                    l.lighter_force_n,
                    l.charge_at_lighter_c,
                    l.charge_cost_c,
                    100.0 * l.charge_cost_fraction
                );
            }
        }
        t
    }

    /// Writes `summary.json`, `table.txt`, per model `{model}_front.csv`
    /// (the three-objective front), `{model}_charge_force_front.csv`,
    /// `{model}_history.csv` and `{model}_front.svg`, and `index.html`, into
    /// `dir` (created).
    ///
    /// # Errors
    /// [`StudyError::Report`] naming the file.
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        std::fs::create_dir_all(dir)
            .map_err(|source| crate::report::ReportError::Io { path: dir.to_owned(), source })?;
        write_summary_json(&dir.join("summary.json"), self)?;
        crate::report::write_atomic(&dir.join("table.txt"), self.table().as_bytes())?;
        for m in &self.models {
            let n = m.model.name();
            points_csv(&m.three_objectives.front)?.write(&dir.join(format!("{n}_front.csv")))?;
            points_csv(&m.charge_force_front)?
                .write(&dir.join(format!("{n}_charge_force_front.csv")))?;
            m.history_csv()?.write(&dir.join(format!("{n}_history.csv")))?;
            m.figure().write(&dir.join(format!("{n}_front.svg")))?;
        }
        write_index_html(dir, "Chapter III fronts: charge gain, peak axial force, u margin")?;
        Ok(())
    }
}

//! One actuator model's part of the study: its three- and two-objective
//! NSGA-II fronts, the designs picked off them, the thesis' and the
//! chapter-3 BBO designs placed on them, and the lighter-screw reading.

use actuator::reference::StrideReference;

use super::*;

/// The study of `model` on the stride `reference`; notes of the placed
/// designs that are infeasible go to `diagnostics`.
pub(super) fn analyse(
    config: &Config,
    reference: &StrideReference,
    bbo: &Bbo,
    model: ActuatorModel,
    diagnostics: &mut Vec<Diagnostic>,
) -> Result<ModelFront, StudyError> {
    let design = DesignProblem::new(reference.clone(), model.friction())?;
    let (three, charge_force) = fronts(config, &design, model)?;
    let front = &three.front;
    let pick = |better: &dyn Fn(&Objectives, &Objectives) -> bool| {
        front
            .iter()
            .fold(&front[0], |b, p| if better(&p.objectives, &b.objectives) { p } else { b })
            .clone()
    };
    let max_charge = pick(&|a, b| a.charge_gain_c > b.charge_gain_c);
    let min_force = pick(&|a, b| a.peak_axial_force_n < b.peak_axial_force_n);
    let max_u_margin = pick(&|a, b| a.max_abs_converter_ratio < b.max_abs_converter_ratio);
    let margin_cost = margin_costs(front, &max_charge);
    // Of the three-objective front only its charge-force non-dominated
    // subset can be on the union's front.
    let mut both = three.front.clone();
    both.extend(charge_force.front.iter().cloned());
    let staircase = &by_increasing_force(non_dominated_front(both, 2));
    let in_plane: Vec<Vec<f64>> =
        staircase.iter().map(|p| p.objectives.minimized()[..2].to_vec()).collect();
    let charge_force_hypervolume_c_n = hypervolume(&in_plane, &config.reference_point[..2])?;
    let (knee_index, knee_distance) = knee(staircase);

    let (placed, bbo_evaluations) = placed_designs(config, bbo, &design, model, front, staircase)?;
    for p in &placed {
        if let Placement::Infeasible { reason } = &p.placement {
            diagnostics.push(Diagnostic::new(
                Severity::Note,
                "design_infeasible",
                format!("{} model, {}: {reason}", model.name(), p.name),
            ));
        }
    }
    let lighter = lighter_screws(config, staircase, &placed);
    Ok(ModelFront {
        model,
        max_charge,
        min_force,
        max_u_margin,
        margin_cost,
        knee: staircase[knee_index].clone(),
        knee_distance,
        charge_force_front: staircase.clone(),
        charge_force_front_size: staircase.len(),
        charge_force_hypervolume_c_n,
        bbo_evaluations,
        placed,
        lighter_screw: lighter,
        three_objectives: three,
        charge_force,
    })
}

/// The three-objective (charge, force, max |u|) and the two-objective
/// (charge, force) NSGA-II fronts of `model`, in that order.
///
/// # Errors
/// [`StudyError::Option`] when a run finds no feasible design that gains
/// charge; the optimizer's errors.
fn fronts(
    config: &Config,
    design: &DesignProblem,
    model: ActuatorModel,
) -> Result<(RunFront, RunFront), StudyError> {
    let mut fronts = Vec::new();
    for objectives in [3, 2] {
        let start = std::time::Instant::now();
        let f = run_front(config, design, objectives)?;
        eprintln!(
            "chapter3-front {}, {objectives} objectives: NSGA-II {} evaluations in {:.1} s, front {} designs, hypervolume {:.3} C N",
            model.name(),
            f.evaluations,
            start.elapsed().as_secs_f64(),
            f.front_size,
            f.hypervolume_c_n
        );
        if f.front.is_empty() {
            return Err(StudyError::Option {
                option: "nsga2",
                reason: format!(
                    "{} model, {objectives} objectives: no feasible design that gains charge in {} evaluations; raise the budget",
                    model.name(),
                    f.evaluations
                ),
            });
        }
        fronts.push(f);
    }
    Ok((fronts.remove(0), fronts.remove(0)))
}

/// For each of [`MARGINS`], the front's largest-charge design with at least
/// that `u` margin and its charge as a fraction of `max_charge`'s.
fn margin_costs(front: &[FrontPoint], max_charge: &FrontPoint) -> Vec<MarginCost> {
    MARGINS
        .iter()
        .filter_map(|&margin| {
            let design = front
                .iter()
                .filter(|p| p.objectives.u_margin() >= margin)
                .fold(None::<&FrontPoint>, |b, p| match b {
                    Some(b) if b.objectives.charge_gain_c >= p.objectives.charge_gain_c => Some(b),
                    _ => Some(p),
                })?
                .clone();
            let charge_fraction =
                design.objectives.charge_gain_c / max_charge.objectives.charge_gain_c;
            Some(MarginCost { margin, design, charge_fraction })
        })
        .collect()
}

/// The thesis' designs of `model` and the optima of the chapter-3 BBO runs
/// (`config.bbo_seeds`) placed on the three-objective `front` and the
/// charge-force `staircase`, with the BBO runs' evaluations.
fn placed_designs(
    config: &Config,
    bbo: &Bbo,
    design: &DesignProblem,
    model: ActuatorModel,
    front: &[FrontPoint],
    staircase: &[FrontPoint],
) -> Result<(Vec<PlacedDesign>, usize), StudyError> {
    let mut named: Vec<(String, Vec<f64>)> =
        thesis_designs(model).into_iter().map(|(name, d)| (name, values_from_design(&d))).collect();
    let mut bbo_evaluations = 0;
    if !config.bbo_seeds.is_empty() {
        let start = std::time::Instant::now();
        let runs =
            multi_start(bbo, design, &MultiStartOptions::with_seeds(config.bbo_seeds.clone()))?;
        eprintln!(
            "chapter3-front {}: {} chapter-3 BBO runs in {:.1} s",
            model.name(),
            runs.trials.len(),
            start.elapsed().as_secs_f64()
        );
        for t in &runs.trials {
            bbo_evaluations += t.result.evaluations;
            named.push((format!("chapter 3 BBO seed {}", t.seed), t.result.best_values.clone()));
        }
    }
    let placed = named
        .into_iter()
        .map(|(name, values)| place(design, front, staircase, name, values))
        .collect();
    Ok((placed, bbo_evaluations))
}

/// The lighter-screw question, read off the best charge-force trade-off
/// known: the `staircase` completed by the `placed` designs, which beat it
/// in places; at the staircase's largest-charge design, then at each
/// feasible placed design.
fn lighter_screws(
    config: &Config,
    staircase: &[FrontPoint],
    placed: &[PlacedDesign],
) -> Vec<LighterScrew> {
    let mut known = staircase.to_vec();
    known.extend(placed.iter().filter_map(|p| match &p.placement {
        Placement::Feasible { objectives, .. } => {
            Some(FrontPoint { design: p.design.clone(), objectives: *objectives })
        }
        Placement::Infeasible { .. } => None,
    }));
    let known = &by_increasing_force(non_dominated_front(known, 2));
    let f = config.lighter_screw_fraction;
    let top = staircase.last().map_or(0.0, |p| p.objectives.peak_axial_force_n);
    let mut lighter =
        vec![lighter_screw(known, "the charge-force front's largest-charge design".into(), top, f)];
    for p in placed {
        if let Placement::Feasible { objectives, .. } = &p.placement {
            lighter.push(lighter_screw(known, p.name.clone(), objectives.peak_axial_force_n, f));
        }
    }
    lighter
}

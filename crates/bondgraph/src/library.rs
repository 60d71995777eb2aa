//! Ready-made graphs: the crank-slider knee actuator of Thesis Figure 13
//! (Appendix B) and its friction variants, Figure 15 / Appendix D (Coulomb
//! friction on the motor shaft) and Appendix E (generalized friction, a
//! lossy screw transformer).
//!
//! The graph takes its parameters ([`ActuatorParams`]) from the caller; this
//! crate holds no thesis table. The thesis' Table I and Table IV are defined
//! once, in the `actuator` crate, which builds [`ActuatorParams`] from them
//! (`actuator::bond_graph::bond_graph_params`,
//! `table_iv_bond_graph_params`) and builds its bond-graph models with
//! [`actuator_graph`]. Its tests check this graph: `tests/bondgraph_library.rs`
//! against (3.7)-(3.9), (3.12)-(3.14) and (3.20)-(3.22) derived by hand at
//! random states to 1e-12, with its causality, energy balance and power per
//! bond, and `tests/bond_graph.rs` against the hand-derived models of
//! `actuator::model`; its bench `bond_graph_derivative` and example
//! `actuator_rhs` measure the graph's derivative cost against the hand-written
//! equations.
//!
//! # Graph (bonds numbered as the thesis, from 1)
//! ```text
//! Se:M_k --1--> 1_knee --3--> MTF:G --4--> 1_nut --6--> TF:l --7--> 1_motor --9--> GY:α --10--> 1_i --12--> MTF:u --13--> C:C
//!                 |                          |                        |      (Coulomb: --10--> R:Φ, GY bonds 9/11, 1_i bonds 11..14)
//!                 2                          5                        8                                 |
//!                 v                          v                        v                                 11
//!               C:1/K                      I:m (derivative)        I:J_m                               R:R_a
//! ```
//! States, in this order: `x = [φ_k (rad), p_m = J_m θ_m' (N m s), q_C (C)]`.
//!
//! Conventions: `G = dφ_k/db` (1/m, positive, the printed (3.6); see
//! docs/thesis-reading.md), with `e4 = G e3` (screw force = G × knee torque) and
//! `f3 = G f4`; the lead `l` in m/rad with `e7 = l e6`, `f6 = l f7`; the
//! converter with `e12 = u e13` and `f13 = u f12`; the motor gyrator
//! `e9 = α f10`, `e10 = α f9`. All half arrows point from the knee to the
//! capacitor (the thesis' through-power convention).

use std::sync::Arc;

use crate::graph::{BondId, ElementId, Modulus, ScalarFn, Source, TfConvention};
use crate::{BondGraph, BondGraphError, Constitutive, Law};

/// Physical parameters of the actuator (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParams {
    /// Motor torque constant α (N m/A).
    pub motor_constant_nm_per_a: f64,
    /// Armature resistance R (Ω).
    pub armature_resistance_ohm: f64,
    /// Motor (plus screw) inertia J_m (kg m²).
    pub motor_inertia_kg_m2: f64,
    /// Ballnut mass m (kg).
    pub nut_mass_kg: f64,
    /// Screw lead l (m/rad): `l_mm_per_rev * 1e-3 / (2π)`.
    pub lead_m_per_rad: f64,
    /// Knee torsion spring K (N m/rad).
    pub knee_spring_nm_per_rad: f64,
    /// Supercapacitor capacitance C (F).
    pub capacitance_f: f64,
}

/// Ballscrew friction model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScrewFriction {
    /// Frictionless screw (Figure 13, (3.7)-(3.9)).
    None,
    /// Coulomb friction torque on the motor shaft, `Φ(θ_m') = τ sign(θ_m')`
    /// (Thesis (3.10)), with one magnitude of (3.11) per sign of the motor
    /// speed; `Φ(0) = 0`. Which sign is the screw's extension depends on
    /// the linkage's geometry, so the caller chooses (the `actuator` crate's
    /// reading: `θ_m' > 0` is compression).
    Coulomb {
        /// |τ_fric| while `θ_m' > 0` (N m).
        positive_speed_torque_nm: f64,
        /// |τ_fric| while `θ_m' < 0` (N m).
        negative_speed_torque_nm: f64,
    },
    /// Generalized friction: the screw transformer carries the efficiency
    /// (Thesis (3.15)-(3.19)): `e7 = η l e6` with `η = efficiency` when
    /// power flows from the nut into the screw (back-driving) and
    /// `1/efficiency` when the motor drives the nut.
    Efficiency {
        /// Screw efficiency in (0, 1] (the thesis uses 0.9).
        efficiency: f64,
    },
}

/// The time- and state-dependent inputs of the actuator.
#[derive(Clone)]
pub struct ActuatorInputs {
    /// Knee moment `M_k(t)` (N m), the Se of bond 1.
    pub knee_moment: Source,
    /// Crank-slider modulus `G(φ_k) = dφ_k/db` (1/m).
    pub modulus_g: ScalarFn,
    /// Converter ratio `u` (dimensionless), as a modulus of state and time.
    pub converter_u: Modulus,
}

/// The actuator graph and the ids a caller needs.
#[derive(Debug, Clone)]
pub struct ActuatorGraph {
    /// The graph (compile it with [`BondGraph::compile`]).
    pub graph: BondGraph,
    /// Knee torsion spring (C), state φ_k.
    pub knee_spring: ElementId,
    /// Ballnut mass (I, derivative causality).
    pub nut_mass: ElementId,
    /// Motor inertia (I), state p_m = J_m θ_m'.
    pub motor_inertia: ElementId,
    /// Armature resistance (R).
    pub armature: ElementId,
    /// Supercapacitor (C), state q_C.
    pub capacitor: ElementId,
    /// Screw transformer (TF or lossy TF).
    pub screw: ElementId,
    /// Coulomb friction R, when present.
    pub friction: Option<ElementId>,
    /// The motor-shaft 1-junction (where the Coulomb friction R sits; the
    /// thesis' ballscrew efficiency is the energy through it, excluding the
    /// friction bond, §3.3.2).
    pub motor_shaft: ElementId,
    /// Bonds in thesis numbering: `bonds[k - 1]` is bond k.
    pub bonds: Vec<BondId>,
}

/// Builds the actuator of Thesis Figure 13 (and Figures 15/48 with
/// friction).
///
/// # Errors
/// [`BondGraphError::InvalidParameter`] for non-positive parameters or an
/// efficiency outside (0, 1].
///
/// # Example
/// ```
/// use std::sync::Arc;
/// use bondgraph::library::{actuator_graph, ActuatorInputs, ActuatorParams, ScrewFriction};
/// use bondgraph::{Modulus, Source};
/// let inputs = ActuatorInputs {
///     knee_moment: Source::function(|t| 10.0 * t.sin()),
///     modulus_g: Arc::new(|_phi_k| 20.0),
///     converter_u: Modulus::Constant(0.5),
/// };
/// let params = ActuatorParams {
///     motor_constant_nm_per_a: 0.05,
///     armature_resistance_ohm: 0.1,
///     motor_inertia_kg_m2: 1e-4,
///     nut_mass_kg: 2.0,
///     lead_m_per_rad: 1e-3,
///     knee_spring_nm_per_rad: 50.0,
///     capacitance_f: 200.0,
/// };
/// let act = actuator_graph(&params, inputs, ScrewFriction::None)?;
/// let model = act.graph.compile()?;
/// assert_eq!(model.dim(), 3);
/// assert!(model.causality().is_derivative(act.nut_mass));
/// # Ok::<(), bondgraph::BondGraphError>(())
/// ```
pub fn actuator_graph(
    params: &ActuatorParams,
    inputs: ActuatorInputs,
    friction: ScrewFriction,
) -> Result<ActuatorGraph, BondGraphError> {
    let p = params;
    let positive = |parameter: &'static str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(BondGraphError::InvalidParameter {
                element: "actuator".into(),
                parameter,
                value,
                reason: "must be finite and > 0",
            })
        }
    };
    positive("motor_constant_nm_per_a", p.motor_constant_nm_per_a)?;
    positive("armature_resistance_ohm", p.armature_resistance_ohm)?;
    positive("motor_inertia_kg_m2", p.motor_inertia_kg_m2)?;
    positive("nut_mass_kg", p.nut_mass_kg)?;
    positive("lead_m_per_rad", p.lead_m_per_rad)?;
    positive("knee_spring_nm_per_rad", p.knee_spring_nm_per_rad)?;
    positive("capacitance_f", p.capacitance_f)?;

    let mut g = BondGraph::new();
    let se = g.add_se("M_k", inputs.knee_moment);
    let knee = g.add_one("knee");
    let spring = g.add_c("K", Constitutive::Linear(1.0 / p.knee_spring_nm_per_rad))?;
    let modulus_g = inputs.modulus_g;
    let crank = g.add_tf(
        "G",
        Modulus::modulated(move |x, _t| modulus_g(x.get(spring))),
        TfConvention::EffortInToOut,
    )?;
    // SCAP assigns storage in creation order: the motor inertia is created
    // before the nut mass so that it is the state (as in the thesis) and
    // the nut mass is in derivative causality.
    let jm = g.add_i("J_m", Constitutive::Linear(p.motor_inertia_kg_m2))?;
    let nut = g.add_one("nut");
    let mass = g.add_i("m", Constitutive::Linear(p.nut_mass_kg))?;
    let lead = Modulus::Constant(p.lead_m_per_rad);
    let screw = match friction {
        ScrewFriction::Efficiency { efficiency } => {
            g.add_lossy_tf("l", lead, TfConvention::EffortInToOut, efficiency)?
        }
        _ => g.add_tf("l", lead, TfConvention::EffortInToOut)?,
    };
    let motor = g.add_one("motor");
    let gy = g.add_gy("alpha", Modulus::Constant(p.motor_constant_nm_per_a))?;
    let fric = match friction {
        ScrewFriction::Coulomb { positive_speed_torque_nm, negative_speed_torque_nm } => {
            let (tau_positive, tau_negative) = (positive_speed_torque_nm, negative_speed_torque_nm);
            let law = Law::new(move |w: f64| {
                if w > 0.0 {
                    tau_positive
                } else if w < 0.0 {
                    -tau_negative
                } else {
                    0.0
                }
            })
            .with_derivative(|_| 0.0);
            Some(g.add_r("Phi_fric", Constitutive::Nonlinear(law))?)
        }
        _ => None,
    };
    let current = g.add_one("i");
    let ra = g.add_r("R_a", Constitutive::Linear(p.armature_resistance_ohm))?;
    let conv = g.add_tf("u", inputs.converter_u, TfConvention::EffortOutToIn)?;
    let cap = g.add_c("C", Constitutive::Linear(p.capacitance_f))?;

    let mut bonds = vec![
        g.bond(se, knee)?,     // 1
        g.bond(knee, spring)?, // 2
        g.bond(knee, crank)?,  // 3
        g.bond(crank, nut)?,   // 4
        g.bond(nut, mass)?,    // 5
        g.bond(nut, screw)?,   // 6
        g.bond(screw, motor)?, // 7
        g.bond(motor, jm)?,    // 8
        g.bond(motor, gy)?,    // 9
    ];
    if let Some(r) = fric {
        bonds.push(g.bond(motor, r)?); // 10 (Appendix D)
    }
    bonds.push(g.bond(gy, current)?); // 10 (11)
    bonds.push(g.bond(current, ra)?); // 11 (12)
    bonds.push(g.bond(current, conv)?); // 12 (13)
    bonds.push(g.bond(conv, cap)?); // 13 (14)
    Ok(ActuatorGraph {
        graph: g,
        knee_spring: spring,
        nut_mass: mass,
        motor_inertia: jm,
        armature: ra,
        capacitor: cap,
        screw,
        friction: fric,
        motor_shaft: motor,
        bonds,
    })
}

/// A closure `G(φ_k)` from a plain function, for [`ActuatorInputs`].
pub fn modulus_fn(g: impl Fn(f64) -> f64 + Send + Sync + 'static) -> ScalarFn {
    Arc::new(g)
}

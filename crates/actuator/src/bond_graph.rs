//! The three actuator models built as bond graphs by
//! [`bondgraph::library::actuator_graph`] (thesis Figures 13, 15 and 48;
//! Appendices B, D, E) from an [`Actuator`]'s parameters, for
//! cross-checking the hand-derived state equations of [`crate::model`].
//!
//! ```text
//! Se:M_k -1-> 1_knee -3-> MTF:G -4-> 1_nut -6-> TF:l -7-> 1_motor -9-> GY:alpha -10-> 1_i -12-> MTF:u -13-> C:C
//!               |                      |                    |   \-> R:Phi (complex)          |
//!               2                      5                    8                                11
//!             C:1/K                  I:m                  I:J_m                            R:R_a
//! ```
//! All half arrows point from the knee to the capacitor (the thesis'
//! through-power convention). `G` modulates with the knee spring's state
//! (the knee angle), `u` with time. The generalized model's screw is a lossy
//! TF (efficiency 0.9 / 1/0.9 chosen by the direction of power through it).
//! States, in creation order: `[phi_k (rad), p_m = J_m theta_m' (N m s),
//! q_C (C)]` (the nut mass is in derivative causality, as in Appendix B).
//!
//! The graph path allocates and is slower than the hand-derived one; it is
//! the independent derivation, not the production path.

use std::sync::Arc;

use bondgraph::library::{ActuatorInputs, ActuatorParams, ScrewFriction, actuator_graph};
use bondgraph::{ElementId, Model, Modulus, Source};

use crate::error::ActuatorError;
use crate::model::{Actuator, Friction};
use crate::params::{DesignParams, FixedParams};

/// The bond-graph parameters ([`ActuatorParams`]) of the fixed parameters
/// `fixed` with the design `design`: the motor constant, armature
/// resistance, motor inertia and nut mass of `fixed`, the spring stiffness
/// and capacitance of `design`, and its lead as the screw transformer's
/// modulus ([`DesignParams::lead_m_per_rad`]). The crank-slider geometry is
/// not a parameter of the graph: it enters through the modulus `G(phi_k)`.
pub fn bond_graph_params(fixed: &FixedParams, design: &DesignParams) -> ActuatorParams {
    ActuatorParams {
        motor_constant_nm_per_a: fixed.motor_constant_nm_per_a,
        armature_resistance_ohm: fixed.armature_resistance_ohm,
        motor_inertia_kg_m2: fixed.motor_inertia_kg_m2,
        nut_mass_kg: fixed.nut_mass_kg,
        lead_m_per_rad: design.lead_m_per_rad(),
        knee_spring_nm_per_rad: design.spring_stiffness_nm_per_rad,
        capacitance_f: design.capacitance_f,
    }
}

/// The bond-graph parameters of thesis Table I ([`FixedParams::table_i`])
/// with the Table IV design ([`DesignParams::table_iv`]): the parameters of
/// `bondgraph::library::actuator_graph` at the thesis' example optimum.
///
/// # Example
/// ```
/// let p = actuator::bond_graph::table_iv_bond_graph_params();
/// assert!((p.capacitance_f - 221.54).abs() < 1e-12);
/// ```
pub fn table_iv_bond_graph_params() -> ActuatorParams {
    bond_graph_params(&FixedParams::table_i(), &DesignParams::table_iv())
}

/// A compiled actuator bond graph and the ids of its storage elements.
#[derive(Debug, Clone)]
pub struct ActuatorBondGraph {
    /// The compiled model (an [`ode::OdeSystem`]).
    pub model: Model,
    /// Knee spring (state phi_k).
    pub knee_spring: ElementId,
    /// Motor inertia (state p_m).
    pub motor_inertia: ElementId,
    /// Supercapacitor (state q_C).
    pub capacitor: ElementId,
    /// Ballnut mass (derivative causality).
    pub nut_mass: ElementId,
}

fn bg(e: bondgraph::BondGraphError) -> ActuatorError {
    ActuatorError::BondGraph(e)
}

/// Build the bond graph of `actuator` with a knee-moment source (N m) and a
/// converter ratio `u(t)`.
///
/// A knee angle where the geometry is infeasible makes the modulus NaN
/// (the graph API has no error channel there); check feasibility with
/// [`Actuator::modulus`] first.
///
/// # Errors
/// [`ActuatorError::InvalidParameter`] for `K = 0` (the spring is a C
/// element of compliance `1/K`); [`ActuatorError::BondGraph`] if the graph
/// does not compile.
pub fn actuator_bond_graph(
    actuator: &Actuator,
    knee_moment_nm: Source,
    converter_u: impl Fn(f64) -> f64 + Send + Sync + 'static,
) -> Result<ActuatorBondGraph, ActuatorError> {
    let d = *actuator.design();
    if d.spring_stiffness_nm_per_rad <= 0.0 {
        return Err(ActuatorError::InvalidParameter {
            parameter: "spring_stiffness_nm_per_rad",
            value: d.spring_stiffness_nm_per_rad,
            reason: "must be > 0 for the bond graph (C element of compliance 1/K)",
        });
    }
    let params = bond_graph_params(actuator.fixed(), &d);
    let geometry = *actuator.geometry();
    let inputs = ActuatorInputs {
        knee_moment: knee_moment_nm,
        modulus_g: Arc::new(move |phi_k| {
            geometry.modulus(phi_k).map_or(f64::NAN, |m| m.g_rad_per_m)
        }),
        converter_u: Modulus::of_time(converter_u),
    };
    let friction = match actuator.friction() {
        Friction::None => ScrewFriction::None,
        // Actuator::friction_torque_nm: theta_m' > 0 is the screw's compression.
        Friction::Complex(_) => ScrewFriction::Coulomb {
            positive_speed_torque_nm: actuator.friction_torque_nm(1.0),
            negative_speed_torque_nm: -actuator.friction_torque_nm(-1.0),
        },
        Friction::Generalized { efficiency } => {
            ScrewFriction::Efficiency { efficiency: *efficiency }
        }
    };
    let act = actuator_graph(&params, inputs, friction).map_err(bg)?;
    let model = act.graph.compile().map_err(bg)?;
    Ok(ActuatorBondGraph {
        model,
        knee_spring: act.knee_spring,
        motor_inertia: act.motor_inertia,
        capacitor: act.capacitor,
        nut_mass: act.nut_mass,
    })
}

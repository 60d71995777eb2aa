//! The three actuator models built as bond graphs with the `bondgraph` API
//! (thesis Figures 13, 15 and 48; Appendices B, D, E), for cross-checking
//! the hand-derived state equations of [`crate::model`].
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

use bondgraph::{BondGraph, Constitutive, ElementId, Law, Model, Modulus, Source, TfConvention};

use crate::error::ActuatorError;
use crate::model::{Actuator, Friction};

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
    let f = *actuator.fixed();
    let d = *actuator.design();
    if d.spring_stiffness_nm_per_rad <= 0.0 {
        return Err(ActuatorError::InvalidParameter {
            parameter: "spring_stiffness_nm_per_rad",
            value: d.spring_stiffness_nm_per_rad,
            reason: "must be > 0 for the bond graph (C element of compliance 1/K)",
        });
    }
    let mut g = BondGraph::new();
    let se = g.add_se("M_k", knee_moment_nm);
    let knee = g.add_one("1_knee");
    let spring =
        g.add_c("C:1/K", Constitutive::Linear(1.0 / d.spring_stiffness_nm_per_rad)).map_err(bg)?;
    let geometry = *actuator.geometry();
    let crank = g
        .add_tf(
            "MTF:G",
            Modulus::modulated(move |x, _t| {
                geometry.modulus(x.get(spring)).map_or(f64::NAN, |m| m.g_rad_per_m)
            }),
            TfConvention::EffortInToOut,
        )
        .map_err(bg)?;
    // Created before the nut mass so that SCAP gives it integral causality.
    let jm = g.add_i("I:J_m", Constitutive::Linear(f.motor_inertia_kg_m2)).map_err(bg)?;
    let nut = g.add_one("1_nut");
    let mass = g.add_i("I:m", Constitutive::Linear(f.nut_mass_kg)).map_err(bg)?;
    let lead = Modulus::Constant(actuator.lead_m_per_rad());
    let screw = match actuator.friction() {
        Friction::Generalized { efficiency } => {
            g.add_lossy_tf("TF:l", lead, TfConvention::EffortInToOut, *efficiency).map_err(bg)?
        }
        _ => g.add_tf("TF:l", lead, TfConvention::EffortInToOut).map_err(bg)?,
    };
    let motor = g.add_one("1_motor");
    let gy = g.add_gy("GY:alpha", Modulus::Constant(f.motor_constant_nm_per_a)).map_err(bg)?;
    let friction = match actuator.friction() {
        Friction::Complex(_) => {
            let act = Arc::new(actuator.clone());
            let law = Law::new(move |w: f64| act.friction_torque_nm(w)).with_derivative(|_| 0.0);
            Some(g.add_r("R:Phi", Constitutive::Nonlinear(law)).map_err(bg)?)
        }
        _ => None,
    };
    let current = g.add_one("1_i");
    let ra = g.add_r("R:R_a", Constitutive::Linear(f.armature_resistance_ohm)).map_err(bg)?;
    let conv = g
        .add_tf("MTF:u", Modulus::of_time(converter_u), TfConvention::EffortOutToIn)
        .map_err(bg)?;
    let cap = g.add_c("C:C", Constitutive::Linear(d.capacitance_f)).map_err(bg)?;
    let mut pairs = vec![
        (se, knee),
        (knee, spring),
        (knee, crank),
        (crank, nut),
        (nut, mass),
        (nut, screw),
        (screw, motor),
        (motor, jm),
        (motor, gy),
    ];
    if let Some(r) = friction {
        pairs.push((motor, r));
    }
    pairs.extend([(gy, current), (current, ra), (current, conv), (conv, cap)]);
    for (a, b) in pairs {
        g.bond(a, b).map_err(bg)?;
    }
    let model = g.compile().map_err(bg)?;
    Ok(ActuatorBondGraph {
        model,
        knee_spring: spring,
        motor_inertia: jm,
        capacitor: cap,
        nut_mass: mass,
    })
}

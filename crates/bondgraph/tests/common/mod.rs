//! The actuator parameters of this crate's tests, benchmark and example.

use bondgraph::library::ActuatorParams;

/// The values of the thesis' Table I motor with its Table IV design
/// (C = 221.54 F, K = 47.64 N m/rad, l = 5.08 mm/rev), as test data for
/// the graph machinery. The thesis tables themselves are defined in the
/// `actuator` crate (`FixedParams::table_i`, `DesignParams::table_iv`),
/// whose test `tests/bond_graph.rs` checks this crate's actuator graph at
/// them.
pub(crate) fn actuator_params() -> ActuatorParams {
    ActuatorParams {
        motor_constant_nm_per_a: 0.054,
        armature_resistance_ohm: 0.0821,
        motor_inertia_kg_m2: 1.29e-4,
        nut_mass_kg: 2.1,
        lead_m_per_rad: 5.08e-3 / (2.0 * std::f64::consts::PI),
        knee_spring_nm_per_rad: 47.64,
        capacitance_f: 221.54,
    }
}

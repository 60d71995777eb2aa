//! `bondgraph`: write a bond graph, let SCAP assign its causality, evaluate
//! its state equations, simulate it, and account for every joule.
//!
//! # Manual
//! 1. **Build** a [`BondGraph`]: sources ([`BondGraph::add_se`],
//!    [`BondGraph::add_sf`]) with time signals ([`Source`]); storage
//!    ([`BondGraph::add_c`], [`BondGraph::add_i`]) and resistors
//!    ([`BondGraph::add_r`]) with linear or nonlinear laws
//!    ([`Constitutive`], [`Law`]); two-ports ([`BondGraph::add_tf`],
//!    [`BondGraph::add_gy`], [`BondGraph::add_lossy_tf`]) with a constant or
//!    modulated [`Modulus`] of state and time; 0- and 1-junctions with any
//!    number of bonds; then bonds with their power direction
//!    ([`BondGraph::bond`]). Conventions: [`graph`] module docs.
//! 2. **Causality**: [`BondGraph::causality`] runs the sequential causality
//!    assignment procedure ([`causality`] module) and reports storage in
//!    derivative causality and algebraic loops ([`CausalityReport`]).
//!    [`BondGraph::to_dot`] draws the graph with its causal strokes.
//! 3. **Compile and evaluate**: [`BondGraph::compile`] turns the causal graph
//!    into an evaluation plan (an ordered list of assignments, built once);
//!    [`Model::derivatives`] evaluates `x' = f(x, t)` without allocating,
//!    solving derivative-causality storage and algebraic loops as described
//!    in [`model`]; [`Model::snapshot`] gives effort, flow and power on every
//!    bond and the stored energies.
//! 4. **Simulate**: [`Model`] is an [`ode::OdeSystem`]; [`WithEnergy`] adds
//!    the energy into every element as extra states, and
//!    [`Model::simulate_rk4`] returns the [`EnergyBalance`] (sources in =
//!    storage change + dissipation, with its residual).
//!
//! The knee actuator of the thesis (Figure 13 and its friction variants) is
//! in [`library`].
//!
//! # Example
//! A series RLC circuit driven by 1 V:
//! ```
//! use bondgraph::{BondGraph, Constitutive, Source};
//! let mut g = BondGraph::new();
//! let v = g.add_se("V", Source::constant(1.0));
//! let loop_i = g.add_one("i");
//! let r = g.add_r("R", Constitutive::Linear(10.0))?;
//! let l = g.add_i("L", Constitutive::Linear(1e-3))?;
//! let c = g.add_c("C", Constitutive::Linear(1e-6))?;
//! for (a, b) in [(v, loop_i), (loop_i, r), (loop_i, l), (loop_i, c)] {
//!     g.bond(a, b)?;
//! }
//! let model = g.compile()?;
//! assert_eq!(model.dim(), 2); // flux linkage of L, charge of C
//! let run = model.simulate_rk4(0.0, &[0.0, 0.0], 1e-3, 1e-7, |_, _| std::ops::ControlFlow::Continue(()))?;
//! assert!(run.balance.relative_residual < 1e-9);
//! # Ok::<(), bondgraph::BondGraphError>(())
//! ```
//!
//! # References
//! - D. C. Karnopp, D. L. Margolis, R. C. Rosenberg, *System Dynamics:
//!   Modeling, Simulation, and Control of Mechatronic Systems*, 5th ed.,
//!   Wiley 2012, ch. 5 (causality, SCAP) and ch. 7 (derivative causality,
//!   algebraic loops).
//! - The thesis, Ch. III §3.1.2 (Figures 13, 15, eqs. (3.7)-(3.22)) and
//!   Appendices A, B, D, E.
#![warn(
    clippy::print_stdout,
    reason = "a library reports through its return values and stderr progress, never stdout"
)]

pub mod causality;
mod dot;
pub mod energy;
mod error;
pub mod graph;
pub mod library;
pub mod model;
mod plan;

pub use causality::{AlgebraicLoop, BondVariable, CausalityReport, LoopCause};
pub use energy::{BondEnergy, ElementEnergy, EnergyBalance, EnergyRun, WithEnergy};
pub use error::BondGraphError;
pub use graph::{
    Bond, BondGraph, BondId, Constitutive, Element, ElementId, ElementKind, Law, Modulus,
    ModulusFn, ScalarFn, Source, StateView, TfConvention,
};
pub use model::{Model, Snapshot};

/// What a typical program building a bond graph writes.
pub mod prelude {
    pub use crate::{
        BondGraph, BondGraphError, Constitutive, EnergyBalance, Law, Model, Modulus, Source,
    };
}

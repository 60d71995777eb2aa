//! Energy bookkeeping: the energy into every element integrated alongside
//! the states, and the balance `supplied = stored change + dissipated`.

use std::ops::ControlFlow;

use crate::graph::{BondId, ElementId, ElementKind};
use crate::{BondGraph, BondGraphError, Model};

/// The model's states followed by the energy into every element (J) and,
/// per bond, the energy carried along and against its half arrow (J), as
/// one [`ode::OdeSystem`]: `E_k' = Σ_bonds s·e·f` for element `k`
/// (`s = +1` for bonds pointing into it), `E_b+' = max(e f, 0)`,
/// `E_b-' = max(-e f, 0)`. Integrating the energies with the same method
/// and step as the states makes the bookkeeping as accurate as the
/// simulation (the half-wave parts lose smoothness where a bond's power
/// changes sign, so their accuracy is that of the step there).
///
/// Layout: `[x (n), element energies (n_elements), (E_b+, E_b-) per bond]`.
#[derive(Debug, Clone, Copy)]
pub struct WithEnergy<'m> {
    model: &'m Model,
}

impl<'m> WithEnergy<'m> {
    /// Wraps `model`.
    pub fn new(model: &'m Model) -> Self {
        Self { model }
    }
    /// The augmented initial state: `x0` followed by zero energies.
    pub fn initial_state(&self, x0: &[f64]) -> Vec<f64> {
        let mut y = x0.to_vec();
        y.resize(ode::OdeSystem::dim(self), 0.0);
        y
    }
}

fn augmented_dim(model: &Model) -> usize {
    model.dim() + model.graph().elements().len() + 2 * model.graph().bonds().len()
}

impl ode::OdeSystem for WithEnergy<'_> {
    fn dim(&self) -> usize {
        augmented_dim(self.model)
    }
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        let n = self.model.dim();
        let (dx, de) = dydt.split_at_mut(n);
        if self.model.energy_rates(t, &y[..n], dx, de).is_err() {
            dydt.fill(f64::NAN);
        }
    }
}

/// Energy through one element over a simulation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ElementEnergy {
    /// The element.
    pub element: ElementId,
    /// Its name.
    pub name: String,
    /// Its kind label (`"Se"`, `"R"`, ...).
    pub kind: &'static str,
    /// Integrated power into the element (J).
    pub energy_in_j: f64,
    /// For storage: change of stored energy computed from the state at the
    /// two ends (J), when the stored energy is known from the state.
    pub stored_change_j: Option<f64>,
}

/// Energy carried by one bond over a simulation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BondEnergy {
    /// The bond.
    pub bond: BondId,
    /// Energy carried along the half arrow (J, ≥ 0).
    pub along_j: f64,
    /// Energy carried against the half arrow (J, ≥ 0).
    pub against_j: f64,
}

/// The energy balance of a simulation.
///
/// `supplied_j = stored_change_j + dissipated_j + residual_j`, where
/// - `supplied_j` is the energy delivered by the sources (minus their
///   integrated input power);
/// - `stored_change_j` is the change of stored energy, from the state at
///   the two ends where the element's energy function is known (linear
///   elements, laws with an energy function, linear storage in derivative
///   causality), else from its integrated power;
/// - `dissipated_j` is the integrated input power of R elements, lossy
///   transformers, and (ideally zero) lossless two-ports and junctions.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EnergyBalance {
    /// Energy delivered by the sources (J).
    pub supplied_j: f64,
    /// Change of stored energy (J).
    pub stored_change_j: f64,
    /// Energy dissipated (J).
    pub dissipated_j: f64,
    /// `supplied - stored change - dissipated` (J).
    pub residual_j: f64,
    /// `|residual| / scale`, with scale the largest of |supplied|,
    /// |stored change|, |dissipated| and the initial stored energy.
    pub relative_residual: f64,
    /// Per element.
    pub elements: Vec<ElementEnergy>,
    /// Per bond.
    pub bonds: Vec<BondEnergy>,
}

impl EnergyBalance {
    /// Energy that entered and left `element` through its bonds, ignoring
    /// the bonds to the elements in `excluding`: `(entering_j, leaving_j)`.
    pub fn through(
        &self,
        graph: &BondGraph,
        element: ElementId,
        excluding: &[ElementId],
    ) -> (f64, f64) {
        let (mut entering, mut leaving) = (0.0, 0.0);
        let Ok(el) = graph.element(element) else { return (0.0, 0.0) };
        for b in el.bonds() {
            let bond = graph.bonds()[b.index()];
            let other = if bond.to == element { bond.from } else { bond.to };
            if excluding.contains(&other) {
                continue;
            }
            let e = self.bonds[b.index()];
            if bond.to == element {
                entering += e.along_j;
                leaving += e.against_j;
            } else {
                entering += e.against_j;
                leaving += e.along_j;
            }
        }
        (entering, leaving)
    }

    /// The efficiency `leaving / entering` of the energy through `element`
    /// ignoring the bonds to `excluding`, as the thesis computes the
    /// ballscrew efficiency around the friction 1-junction (§3.3.2) or the
    /// lossy screw TF (§3.3.3); `None` if no energy entered.
    pub fn through_efficiency(
        &self,
        graph: &BondGraph,
        element: ElementId,
        excluding: &[ElementId],
    ) -> Option<f64> {
        let (entering, leaving) = self.through(graph, element, excluding);
        (entering > 0.0).then(|| leaving / entering)
    }
}

/// The result of [`Model::simulate_rk4`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EnergyRun {
    /// Final time (s).
    pub t_final: f64,
    /// Final state.
    pub x_final: Vec<f64>,
    /// Number of RK4 steps.
    pub steps: usize,
    /// Energy balance over the run.
    pub balance: EnergyBalance,
}

impl Model {
    /// The energy balance between `(t0, x0)` and the end of a run of
    /// [`WithEnergy`] whose final augmented state is `y_final`.
    ///
    /// # Errors
    /// [`BondGraphError::DimensionMismatch`] for wrong lengths; evaluation
    /// errors at either end.
    pub fn energy_balance(
        &self,
        t0: f64,
        x0: &[f64],
        t1: f64,
        y_final: &[f64],
    ) -> Result<EnergyBalance, BondGraphError> {
        let n = self.dim();
        let ne = self.graph().elements().len();
        let expected = augmented_dim(self);
        if y_final.len() != expected {
            return Err(BondGraphError::DimensionMismatch {
                what: "y_final",
                expected,
                found: y_final.len(),
            });
        }
        let s0 = self.snapshot(t0, x0)?;
        let s1 = self.snapshot(t1, &y_final[..n])?;
        let mut supplied = 0.0;
        let mut stored = 0.0;
        let mut dissipated = 0.0;
        let mut initial_stored = 0.0;
        let mut elements = Vec::with_capacity(ne);
        for (i, el) in self.graph().elements().iter().enumerate() {
            let energy_in = y_final[n + i];
            let mut stored_change = None;
            match el.kind {
                ElementKind::Se(_) | ElementKind::Sf(_) => supplied -= energy_in,
                ElementKind::C(_) | ElementKind::I(_) => {
                    if let (Some(a), Some(b)) = (s0.stored_energy[i], s1.stored_energy[i]) {
                        stored_change = Some(b - a);
                        stored += b - a;
                        initial_stored += a.abs();
                    } else {
                        stored += energy_in;
                    }
                }
                _ => dissipated += energy_in,
            }
            elements.push(ElementEnergy {
                element: ElementId(i),
                name: el.name.clone(),
                kind: el.kind.label(),
                energy_in_j: energy_in,
                stored_change_j: stored_change,
            });
        }
        let residual = supplied - stored - dissipated;
        let scale = supplied
            .abs()
            .max(stored.abs())
            .max(dissipated.abs())
            .max(initial_stored)
            .max(f64::MIN_POSITIVE);
        Ok(EnergyBalance {
            supplied_j: supplied,
            stored_change_j: stored,
            dissipated_j: dissipated,
            residual_j: residual,
            relative_residual: residual.abs() / scale,
            elements,
            bonds: y_final[n + ne..]
                .chunks_exact(2)
                .enumerate()
                .map(|(b, pair)| BondEnergy {
                    bond: BondId(b),
                    along_j: pair[0],
                    against_j: pair[1],
                })
                .collect(),
        })
    }

    /// Simulates from `(t0, x0)` to `t_end` with fixed-step RK4 (steps no
    /// longer than `max_step_s`), integrating the energy of every element
    /// alongside; `observe(t, x)` sees the states after every step and may
    /// stop the run.
    ///
    /// # Errors
    /// [`BondGraphError::Ode`] from the integrator (a failed evaluation shows
    /// up as a non-finite state), and those of [`Model::energy_balance`].
    ///
    /// # Example
    /// ```
    /// use bondgraph::{BondGraph, Constitutive, Source};
    /// // A capacitor discharging through a resistor: all energy dissipated.
    /// let mut g = BondGraph::new();
    /// let node = g.add_zero("v");
    /// let cap = g.add_c("C", Constitutive::Linear(1e-3))?;
    /// let res = g.add_r("R", Constitutive::Linear(100.0))?;
    /// g.bond(node, cap)?;
    /// g.bond(node, res)?;
    /// let model = g.compile()?;
    /// let run = model.simulate_rk4(0.0, &[1e-3], 1.0, 1e-3, |_, _| std::ops::ControlFlow::Continue(()))?;
    /// assert!(run.balance.relative_residual < 1e-9);
    /// # Ok::<(), bondgraph::BondGraphError>(())
    /// ```
    pub fn simulate_rk4<O>(
        &self,
        t0: f64,
        x0: &[f64],
        t_end: f64,
        max_step_s: f64,
        mut observe: O,
    ) -> Result<EnergyRun, BondGraphError>
    where
        O: FnMut(f64, &[f64]) -> ControlFlow<()>,
    {
        let n = self.dim();
        if x0.len() != n {
            return Err(BondGraphError::DimensionMismatch {
                what: "x0",
                expected: n,
                found: x0.len(),
            });
        }
        let system = WithEnergy::new(self);
        let y0 = system.initial_state(x0);
        let run =
            ode::integrate_rk4(&system, t0, &y0, t_end, max_step_s, |t, y| observe(t, &y[..n]))?;
        let balance = self.energy_balance(t0, x0, run.t_final, &run.y_final)?;
        Ok(EnergyRun {
            t_final: run.t_final,
            x_final: run.y_final[..n].to_vec(),
            steps: run.steps,
            balance,
        })
    }
}

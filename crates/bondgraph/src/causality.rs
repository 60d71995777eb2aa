//! Sequential causality assignment procedure (SCAP).
//!
//! Order (Karnopp, Margolis & Rosenberg, *System Dynamics*, §5.2):
//! 1. sources get their fixed causality, and each assignment is propagated
//!    through junctions, TF and GY;
//! 2. each storage element still unassigned, **in creation order**, gets
//!    integral causality (C imposes effort, I imposes flow), propagated (so
//!    when two storage elements compete, as the motor inertia and the
//!    ballnut mass of Appendix B, the one created first becomes the state);
//! 3. each R still unassigned gets an arbitrary causality (resistance: flow
//!    in, effort out), propagated; every such choice signals an algebraic
//!    loop;
//! 4. any bond still unassigned (junction to junction) gets an arbitrary
//!    causality, also reported.
//!
//! Storage elements whose causality was imposed by propagation the other way
//! are in derivative causality. Both are reported in [`CausalityReport`]
//! together with the algebraic loops the evaluation plan had to tear.

use std::collections::VecDeque;

use crate::graph::{BondGraph, BondId, ElementId, ElementKind};
use crate::{BondGraphError, Constitutive};

/// Which variable of a bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub enum BondVariable {
    /// Effort `e`.
    Effort,
    /// Flow `f`.
    Flow,
    /// Time derivative of the effort (needed by a C in derivative causality).
    EffortRate,
    /// Time derivative of the flow (needed by an I in derivative causality).
    FlowRate,
}

/// Why an algebraic loop exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum LoopCause {
    /// A storage element in derivative causality: its effort (I) or flow (C)
    /// depends on the rates of the states it depends on.
    DerivativeCausality,
    /// Resistive elements with arbitrary causality (zero-order loop).
    Resistive,
}

/// One algebraic loop: the variable the plan tears (solves for) and the
/// bonds whose variables lie on the cycle.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AlgebraicLoop {
    /// The torn bond.
    pub tear_bond: BondId,
    /// The torn variable.
    pub tear_variable: BondVariable,
    /// Bonds on the cycle, in dependency order from the tear.
    pub bonds: Vec<BondId>,
    /// Why it exists.
    pub cause: LoopCause,
}

/// The result of SCAP on a graph.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CausalityReport {
    /// For each bond, the element that imposes the effort on it (the other
    /// end imposes the flow; the causal stroke sits at the other end).
    pub effort_setter: Vec<ElementId>,
    /// Storage elements in integral causality, in creation order: these are
    /// the states.
    pub integral_storage: Vec<ElementId>,
    /// Storage elements in derivative causality.
    pub derivative_storage: Vec<ElementId>,
    /// R elements whose causality was chosen arbitrarily (step 3).
    pub arbitrary_resistors: Vec<ElementId>,
    /// Bonds whose causality was chosen arbitrarily (step 4).
    pub arbitrary_bonds: Vec<BondId>,
    /// Algebraic loops found (and solved) by the evaluation plan.
    pub algebraic_loops: Vec<AlgebraicLoop>,
}

impl CausalityReport {
    /// The element imposing the effort on `bond`.
    pub fn effort_setter(&self, bond: BondId) -> ElementId {
        self.effort_setter[bond.0]
    }
    /// Whether `element` is a storage element in derivative causality.
    pub fn is_derivative(&self, element: ElementId) -> bool {
        self.derivative_storage.contains(&element)
    }
    /// Whether the graph has any algebraic loop (resistive or from
    /// derivative causality).
    pub fn has_algebraic_loop(&self) -> bool {
        !self.algebraic_loops.is_empty()
    }
}

struct Scap<'g> {
    g: &'g BondGraph,
    setter: Vec<Option<usize>>,
    queue: VecDeque<usize>,
}

impl Scap<'_> {
    fn conflict(&self, el: usize, detail: String) -> BondGraphError {
        BondGraphError::CausalConflict { element: self.g.elements[el].name.clone(), detail }
    }

    /// Imposes "element `who` sets the effort on bond `b`"; `at` names the
    /// element whose constraint asked for it (for messages).
    fn set(&mut self, b: usize, who: usize, at: usize) -> Result<(), BondGraphError> {
        match self.setter[b] {
            Some(s) if s == who => Ok(()),
            Some(s) => Err(self.conflict(
                at,
                format!(
                    "bond {b} needs its effort from `{}` but it already comes from `{}`",
                    self.g.elements[who].name, self.g.elements[s].name
                ),
            )),
            None => {
                self.setter[b] = Some(who);
                let bond = self.g.bonds[b];
                self.queue.push_back(bond.from.0);
                self.queue.push_back(bond.to.0);
                Ok(())
            }
        }
    }

    fn propagate(&mut self) -> Result<(), BondGraphError> {
        while let Some(el) = self.queue.pop_front() {
            self.constrain(el)?;
        }
        Ok(())
    }

    fn constrain(&mut self, el: usize) -> Result<(), BondGraphError> {
        let g = self.g;
        let bonds = &g.elements[el].bonds;
        match g.elements[el].kind {
            ElementKind::Zero | ElementKind::One => {
                // 0: exactly one bond brings the effort in (setter = other end).
                // 1: exactly one bond gets its effort from the junction.
                let zero = matches!(g.elements[el].kind, ElementKind::Zero);
                let special = |s: usize| if zero { s != el } else { s == el };
                let n_special =
                    bonds.iter().filter(|&&b| self.setter[b].is_some_and(special)).count();
                let unassigned: Vec<usize> =
                    bonds.iter().copied().filter(|&b| self.setter[b].is_none()).collect();
                if n_special > 1 {
                    let what = if zero {
                        "two bonds impose the common effort"
                    } else {
                        "two bonds impose the common flow"
                    };
                    return Err(self.conflict(el, what.to_owned()));
                }
                if n_special == 1 {
                    for b in unassigned {
                        let who = if zero { el } else { g.other_end(b, el) };
                        self.set(b, who, el)?;
                    }
                } else if unassigned.len() == 1 {
                    let b = unassigned[0];
                    let who = if zero { g.other_end(b, el) } else { el };
                    self.set(b, who, el)?;
                } else if unassigned.is_empty() {
                    let what = if zero {
                        "no bond imposes the common effort"
                    } else {
                        "no bond imposes the common flow"
                    };
                    return Err(self.conflict(el, what.to_owned()));
                }
            }
            ElementKind::Tf { .. } | ElementKind::LossyTf { .. } => {
                let (a, b) = (bonds[0], bonds[1]);
                match (self.setter[a], self.setter[b]) {
                    (Some(sa), None) => {
                        let who = if sa == el { g.other_end(b, el) } else { el };
                        self.set(b, who, el)?;
                    }
                    (None, Some(sb)) => {
                        let who = if sb == el { g.other_end(a, el) } else { el };
                        self.set(a, who, el)?;
                    }
                    (Some(sa), Some(sb)) if (sa == el) == (sb == el) => {
                        return Err(
                            self.conflict(el, "a transformer must pass the effort through".into())
                        );
                    }
                    _ => {}
                }
            }
            ElementKind::Gy { .. } => {
                let (a, b) = (bonds[0], bonds[1]);
                match (self.setter[a], self.setter[b]) {
                    (Some(sa), None) => {
                        let who = if sa == el { el } else { g.other_end(b, el) };
                        self.set(b, who, el)?;
                    }
                    (None, Some(sb)) => {
                        let who = if sb == el { el } else { g.other_end(a, el) };
                        self.set(a, who, el)?;
                    }
                    (Some(sa), Some(sb)) if (sa == el) != (sb == el) => {
                        return Err(self
                            .conflict(el, "a gyrator must set both efforts or both flows".into()));
                    }
                    _ => {}
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// Runs SCAP. Returns the effort setter per bond and a report without
/// algebraic loops (the plan fills them in).
pub(crate) fn assign(g: &BondGraph) -> Result<CausalityReport, BondGraphError> {
    g.validate()?;
    let mut s = Scap { g, setter: vec![None; g.bonds.len()], queue: VecDeque::new() };
    // 1. Sources.
    for (i, el) in g.elements.iter().enumerate() {
        let b = el.bonds[0];
        match el.kind {
            ElementKind::Se(_) => s.set(b, i, i)?,
            ElementKind::Sf(_) => s.set(b, g.other_end(b, i), i)?,
            _ => continue,
        }
        s.propagate()?;
    }
    // 2. Storage, preferred integral causality.
    for (i, el) in g.elements.iter().enumerate() {
        if !el.kind.is_storage() || s.setter[el.bonds[0]].is_some() {
            continue;
        }
        let b = el.bonds[0];
        let who = if matches!(el.kind, ElementKind::C(_)) { i } else { g.other_end(b, i) };
        s.set(b, who, i)?;
        s.propagate()?;
    }
    // 3. Resistors, arbitrary (resistance causality: R sets the effort).
    let mut arbitrary_resistors = Vec::new();
    for (i, el) in g.elements.iter().enumerate() {
        if matches!(el.kind, ElementKind::R(_)) && s.setter[el.bonds[0]].is_none() {
            arbitrary_resistors.push(ElementId(i));
            s.set(el.bonds[0], i, i)?;
            s.propagate()?;
        }
    }
    // 4. Remaining bonds.
    let mut arbitrary_bonds = Vec::new();
    for b in 0..g.bonds.len() {
        if s.setter[b].is_none() {
            arbitrary_bonds.push(BondId(b));
            let from = g.bonds[b].from.0;
            s.set(b, from, from)?;
            s.propagate()?;
        }
    }
    // Re-check every junction and two-port now that everything is assigned.
    for i in 0..g.elements.len() {
        s.constrain(i)?;
    }
    let effort_setter: Vec<ElementId> =
        s.setter.iter().map(|o| ElementId(o.unwrap_or(usize::MAX))).collect();
    let mut integral_storage = Vec::new();
    let mut derivative_storage = Vec::new();
    for (i, el) in g.elements.iter().enumerate() {
        let setter = effort_setter[el.bonds[0]].0;
        match &el.kind {
            ElementKind::C(_) => {
                if setter == i {
                    integral_storage.push(ElementId(i))
                } else {
                    derivative_storage.push(ElementId(i))
                }
            }
            ElementKind::I(_) => {
                if setter == i {
                    derivative_storage.push(ElementId(i))
                } else {
                    integral_storage.push(ElementId(i))
                }
            }
            ElementKind::R(law) => {
                let conductance = setter != i;
                if conductance {
                    match law {
                        Constitutive::Nonlinear(l) if l.inverse.is_none() => {
                            return Err(BondGraphError::MissingInverseLaw {
                                element: el.name.clone(),
                            });
                        }
                        Constitutive::Linear(r) if *r <= 0.0 => {
                            return Err(BondGraphError::InvalidParameter {
                                element: el.name.clone(),
                                parameter: "resistance",
                                value: *r,
                                reason: "must be > 0 in conductance causality",
                            });
                        }
                        _ => {}
                    }
                }
            }
            _ => {}
        }
    }
    Ok(CausalityReport {
        effort_setter,
        integral_storage,
        derivative_storage,
        arbitrary_resistors,
        arbitrary_bonds,
        algebraic_loops: Vec::new(),
    })
}

//! Evaluation of a compiled bond graph: state derivatives, bond variables,
//! and the solution of algebraic loops.
//!
//! # What is solved, and how
//! - **Explicit part.** Most bond variables are straight assignments in the
//!   plan order (no allocation, no dynamic dispatch except for user
//!   closures).
//! - **Storage in derivative causality.** An I in derivative causality gets
//!   `e = I · df/dt` (a C: `f = C · de/dt`), where the rate is obtained by
//!   differentiating the flow (effort) assignments that feed it, down to the
//!   states whose rates are the efforts (flows) of the integral storage
//!   elements. That closes a loop (the ballnut mass of Appendix B: `e5`
//!   depends on `p8'`, which depends on `e5`); it is torn and solved like any
//!   algebraic loop, which reproduces `J_m + m l²` of (B.6) exactly instead
//!   of adding a fake compliance. Supported chains: junctions, constant TF,
//!   GY and lossy TF, linear derivative-causality storage, and any
//!   integral storage, source or R law (nonlinear ones through `Φ'`).
//!   Modulated two-ports inside such a chain are rejected with
//!   [`BondGraphError::Unsupported`].
//! - **Algebraic loops** (torn variables `z`): Newton's method on
//!   `r(z) = computed(z) - z`, with the Jacobian from a forward tangent sweep
//!   of the ops that depend on `z`. If those ops are linear, one step from
//!   any guess is exact; otherwise the iteration stops when
//!   `|r_j| <= 1e-12 (1 + |z_j|)` for every tear (at most 50 iterations,
//!   [`BondGraphError::LoopNotConverged`] beyond), warm-started from the
//!   previous evaluation's solution.
//! - **Lossy transformers** (Thesis (3.15)-(3.19)): the efficiency depends
//!   on the direction of the power through the element, which may itself
//!   depend on the efficiency (the generalized-friction loop of (3.21)). The
//!   rule: solve with the branch of the previous evaluation; if the power
//!   direction found contradicts it, solve with the other branch; if still
//!   inconsistent, try every combination; if none is consistent (a sliding
//!   point where the power changes sign with the branch), use `η = 1` for
//!   every lossy transformer at that instant and count it
//!   ([`Model::mode_conflicts`]). With one lossy transformer in the
//!   actuator the power direction is `sign((J A - m l B) ω)`, independent of
//!   η, so a consistent branch always exists.

use std::cell::RefCell;
use std::fmt;
use std::sync::Arc;

use crate::graph::{BondId, ElementId, ElementKind, Modulus, StateView};
use crate::plan::{Op, Plan};
use crate::{BondGraph, BondGraphError, CausalityReport, Constitutive};

const MAX_NEWTON: usize = 50;
const NEWTON_TOL: f64 = 1e-12;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Mode {
    Forward,
    Backward,
    Neutral,
}

#[derive(Clone)]
struct Scratch {
    v: Vec<f64>,
    tan: Vec<f64>,
    dcache: Vec<f64>,
    z: Vec<f64>,
    r: Vec<f64>,
    jac: Vec<f64>,
    modes: Vec<Mode>,
    bad: Vec<bool>,
    mode_conflicts: u64,
}

impl Scratch {
    fn new(plan: &Plan) -> Self {
        let nz = plan.tears.len();
        Self {
            v: vec![0.0; plan.n_slots],
            tan: vec![0.0; plan.n_slots * plan.tears.len().max(1)],
            dcache: vec![0.0; plan.cone_ops.len()],
            z: vec![0.0; nz],
            r: vec![0.0; nz],
            jac: vec![0.0; nz * nz],
            modes: vec![Mode::Forward; plan.lossy.len()],
            bad: vec![false; plan.lossy.len()],
            mode_conflicts: 0,
        }
    }
}

/// A compiled bond graph: evaluates `x' = f(x, t)` and every bond variable.
///
/// The state vector holds the energy variable (`p` of an I, `q` of a C) of
/// every storage element in integral causality, in element-creation order
/// ([`Model::state_elements`]).
///
/// A `Model` owns its work buffers behind a `RefCell` so that
/// [`ode::OdeSystem::rhs`] (which takes `&self`) does not allocate; it is
/// therefore `Send` but not `Sync`: clone it (cheap: the plan is shared) for
/// each thread.
pub struct Model {
    plan: Arc<Plan>,
    scratch: RefCell<Scratch>,
}

impl Clone for Model {
    fn clone(&self) -> Self {
        Self { plan: Arc::clone(&self.plan), scratch: RefCell::new(Scratch::new(&self.plan)) }
    }
}

impl fmt::Debug for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Model")
            .field("states", &self.plan.states.len())
            .field("bonds", &self.plan.n_bonds)
            .field("ops", &(self.plan.pre_ops.len() + self.plan.cone_ops.len()))
            .field("tears", &self.plan.tears.len())
            .finish()
    }
}

/// Every bond variable at one instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Snapshot {
    /// Time (s).
    pub t: f64,
    /// Effort per bond.
    pub effort: Vec<f64>,
    /// Flow per bond.
    pub flow: Vec<f64>,
    /// Power per bond (W), positive along the half arrow.
    pub power: Vec<f64>,
    /// Power into each element (W), summed over its bonds: positive for a
    /// storage element charging, an R dissipating, a source absorbing.
    pub element_power_in: Vec<f64>,
    /// Stored energy (J) of each storage element when it is known from the
    /// state (linear, or a law with an energy function); `None` otherwise
    /// and for non-storage elements.
    pub stored_energy: Vec<Option<f64>>,
    /// The state derivative `x'`.
    pub state_derivative: Vec<f64>,
}

impl Snapshot {
    /// Effort on `bond`.
    pub fn effort(&self, bond: BondId) -> f64 {
        self.effort[bond.0]
    }
    /// Flow on `bond`.
    pub fn flow(&self, bond: BondId) -> f64 {
        self.flow[bond.0]
    }
    /// Power on `bond` (W).
    pub fn power(&self, bond: BondId) -> f64 {
        self.power[bond.0]
    }
}

impl BondGraph {
    /// Assigns causality (SCAP) and compiles the evaluation plan.
    ///
    /// # Errors
    /// Port-count and orientation errors, [`BondGraphError::CausalConflict`],
    /// [`BondGraphError::MissingInverseLaw`], [`BondGraphError::Unsupported`]
    /// for derivative-causality chains the evaluator cannot differentiate.
    pub fn compile(&self) -> Result<Model, BondGraphError> {
        let plan = Arc::new(crate::plan::compile(self)?);
        let scratch = RefCell::new(Scratch::new(&plan));
        Ok(Model { plan, scratch })
    }

    /// Runs SCAP and reports the causality, derivative-causality storage
    /// and algebraic loops (the loops are those the evaluation plan tears).
    ///
    /// # Errors
    /// As [`BondGraph::compile`].
    pub fn causality(&self) -> Result<CausalityReport, BondGraphError> {
        Ok(crate::plan::compile(self)?.report)
    }
}

#[inline(always)]
fn run_value(op: &Op, v: &mut [f64], terms: &[(f64, u32)], plan: &Plan) -> f64 {
    match *op {
        Op::Lin { dst, start, len } => {
            let mut acc = 0.0;
            for &(c, s) in &terms[start as usize..(start + len) as usize] {
                acc += c * v[s as usize];
            }
            v[dst as usize] = acc;
            0.0
        }
        Op::Scale { dst, src, coef } => {
            v[dst as usize] = coef * v[src as usize];
            0.0
        }
        Op::Lin2 { dst, a, b, ca, cb } => {
            v[dst as usize] = ca * v[a as usize] + cb * v[b as usize];
            0.0
        }
        Op::Mul { dst, src, factor, coef } => {
            v[dst as usize] = coef * v[factor as usize] * v[src as usize];
            0.0
        }
        Op::Div { dst, src, factor, coef } => {
            v[dst as usize] = coef * v[src as usize] / v[factor as usize];
            0.0
        }
        Op::Law { dst, src, law, cin, cout } => {
            let l = &plan.laws[law as usize];
            let arg = cin * v[src as usize];
            v[dst as usize] = cout * (l.phi)(arg);
            cout * cin
        }
        Op::LawRate { dst, at, rate, law, cin, cout } => {
            let l = &plan.laws[law as usize];
            let k = cout * l.derivative(cin * v[at as usize]) * cin;
            v[dst as usize] = k * v[rate as usize];
            k
        }
    }
}

/// Tangent of `op`'s output in the lane starting at `base` of `tan`;
/// `k` is what [`run_value`] returned for the op (`cout·cin` for a law, the
/// frozen factor for a law rate).
#[inline(always)]
fn tangent(op: &Op, tan: &[f64], base: usize, v: &[f64], k: f64, plan: &Plan) -> f64 {
    let tv = |s: u32| tan[base + s as usize];
    match *op {
        Op::Lin { start, len, .. } => {
            let mut acc = 0.0;
            for &(c, s) in &plan.terms[start as usize..(start + len) as usize] {
                acc += c * tv(s);
            }
            acc
        }
        Op::Scale { src, coef, .. } => coef * tv(src),
        Op::Lin2 { a, b, ca, cb, .. } => ca * tv(a) + cb * tv(b),
        Op::Mul { src, factor, coef, .. } => coef * v[factor as usize] * tv(src),
        Op::Div { src, factor, coef, .. } => coef * tv(src) / v[factor as usize],
        Op::Law { src, law, cin, .. } => {
            k * plan.laws[law as usize].derivative(cin * v[src as usize]) * tv(src)
        }
        Op::LawRate { rate, .. } => k * tv(rate),
    }
}

impl Model {
    /// Number of states.
    pub fn dim(&self) -> usize {
        self.plan.states.len()
    }
    /// The storage element of each state, in state order.
    pub fn state_elements(&self) -> &[ElementId] {
        &self.plan.states
    }
    /// The state index of `element`, if it is a storage element in integral
    /// causality.
    pub fn state_index(&self, element: ElementId) -> Option<usize> {
        match self.plan.state_of.get(element.0) {
            Some(&i) if i != u32::MAX => Some(i as usize),
            _ => None,
        }
    }
    /// The graph this model was compiled from.
    pub fn graph(&self) -> &BondGraph {
        &self.plan.graph
    }
    /// Causality, derivative-causality storage and algebraic loops.
    pub fn causality(&self) -> &CausalityReport {
        &self.plan.report
    }
    /// Number of evaluations so far where no lossy-transformer branch was
    /// consistent (see the module docs).
    pub fn mode_conflicts(&self) -> u64 {
        self.scratch.borrow().mode_conflicts
    }
    /// Number of assignments in the compiled plan (explicit, loop).
    pub fn plan_size(&self) -> (usize, usize) {
        (self.plan.pre_ops.len(), self.plan.cone_ops.len())
    }

    fn check_len(&self, what: &'static str, found: usize) -> Result<(), BondGraphError> {
        let expected = self.dim();
        if found == expected {
            Ok(())
        } else {
            Err(BondGraphError::DimensionMismatch { what, expected, found })
        }
    }

    /// Evaluates every bond variable into the scratch slots.
    fn evaluate(&self, sc: &mut Scratch, t: f64, x: &[f64]) -> Result<(), BondGraphError> {
        let plan = &*self.plan;
        let v = &mut sc.v;
        v[plan.x_base..plan.x_base + x.len()].copy_from_slice(x);
        for s in &plan.sources {
            v[s.value_slot as usize] = (s.source.value)(t);
            if s.rate_used {
                v[s.rate_slot as usize] = match &s.source.derivative {
                    Some(d) => d(t),
                    None => {
                        let h = 1e-6 * t.abs().max(1.0);
                        ((s.source.value)(t + h) - (s.source.value)(t - h)) / (2.0 * h)
                    }
                };
            }
        }
        let view = StateView { x, index_of: &plan.state_of };
        for m in &plan.moduli {
            v[m.slot as usize] = match &m.modulus {
                Modulus::Constant(c) => *c,
                Modulus::Modulated(f) => f(&view, t),
            };
        }
        if plan.lossy.is_empty() {
            return self.run_once(sc, t);
        }
        // Branch selection for lossy transformers (module docs).
        self.run_once(sc, t)?;
        if self.modes_consistent(sc) {
            return Ok(());
        }
        for k in 0..plan.lossy.len() {
            if sc.bad[k] {
                sc.modes[k] =
                    if sc.modes[k] == Mode::Forward { Mode::Backward } else { Mode::Forward };
            }
        }
        self.run_once(sc, t)?;
        if self.modes_consistent(sc) {
            return Ok(());
        }
        let nl = plan.lossy.len();
        if nl <= 12 {
            for mask in 0u32..(1u32 << nl) {
                for k in 0..nl {
                    sc.modes[k] = if mask & (1 << k) == 0 { Mode::Forward } else { Mode::Backward };
                }
                self.run_once(sc, t)?;
                if self.modes_consistent(sc) {
                    return Ok(());
                }
            }
        }
        for m in &mut sc.modes {
            *m = Mode::Neutral;
        }
        sc.mode_conflicts += 1;
        self.run_once(sc, t)?;
        for m in &mut sc.modes {
            *m = Mode::Forward;
        }
        Ok(())
    }

    fn modes_consistent(&self, sc: &mut Scratch) -> bool {
        let mut ok = true;
        for (k, l) in self.plan.lossy.iter().enumerate() {
            let p = l.sigma * sc.v[l.e_from as usize] * sc.v[l.f_from as usize];
            let bad = match sc.modes[k] {
                Mode::Forward => p < 0.0,
                Mode::Backward => p > 0.0,
                Mode::Neutral => false,
            };
            sc.bad[k] = bad;
            ok &= !bad;
        }
        ok
    }

    fn run_once(&self, sc: &mut Scratch, t: f64) -> Result<(), BondGraphError> {
        let plan = &*self.plan;
        for (k, l) in plan.lossy.iter().enumerate() {
            let eta = match sc.modes[k] {
                Mode::Forward => l.efficiency,
                Mode::Backward => 1.0 / l.efficiency,
                Mode::Neutral => 1.0,
            };
            sc.v[l.eff_slot as usize] = eta * sc.v[l.mod_slot as usize];
        }
        for op in &plan.pre_ops {
            run_value(op, &mut sc.v, &plan.terms, plan);
        }
        if plan.tears.is_empty() {
            return Ok(());
        }
        self.solve_loops(sc, t)
    }

    fn cone_values(&self, sc: &mut Scratch) {
        let plan = &*self.plan;
        for (j, tear) in plan.tears.iter().enumerate() {
            sc.v[tear.guess as usize] = sc.z[j];
        }
        for (i, op) in plan.cone_ops.iter().enumerate() {
            sc.dcache[i] = run_value(op, &mut sc.v, &plan.terms, plan);
        }
    }

    fn solve_loops(&self, sc: &mut Scratch, t: f64) -> Result<(), BondGraphError> {
        if self.plan.cone_linear {
            return self.solve_linear_loops(sc, t);
        }
        let plan = &*self.plan;
        let nz = plan.tears.len();
        let mut worst = f64::NAN;
        for _ in 0..MAX_NEWTON {
            self.cone_values(sc);
            worst = 0.0;
            for (j, tear) in plan.tears.iter().enumerate() {
                let r = sc.v[tear.var as usize] - sc.z[j];
                sc.r[j] = r;
                worst = f64::max(worst, r.abs() / (1.0 + sc.z[j].abs()));
            }
            if !worst.is_finite() {
                // Non-finite inputs (e.g. a NaN modulus): leave them to show
                // up in the derivatives.
                return Ok(());
            }
            if worst <= NEWTON_TOL {
                return Ok(());
            }
            // Jacobian of computed(z) by tangent sweeps, one lane at a time.
            for lane in 0..nz {
                for (j, tear) in plan.tears.iter().enumerate() {
                    sc.tan[tear.guess as usize] = if j == lane { 1.0 } else { 0.0 };
                }
                for (i, op) in plan.cone_ops.iter().enumerate() {
                    let d = tangent(op, &sc.tan, 0, &sc.v, sc.dcache[i], plan);
                    sc.tan[op.dst() as usize] = d;
                }
                for (j, tear) in plan.tears.iter().enumerate() {
                    sc.jac[j * nz + lane] =
                        sc.tan[tear.var as usize] - if j == lane { 1.0 } else { 0.0 };
                }
            }
            for r in sc.r.iter_mut() {
                *r = -*r;
            }
            if !solve_small(&mut sc.jac, &mut sc.r, nz) {
                return Err(BondGraphError::SingularLoop { t });
            }
            for j in 0..nz {
                sc.z[j] += sc.r[j];
            }
        }
        Err(BondGraphError::LoopNotConverged { t, iterations: MAX_NEWTON, residual: worst })
    }

    /// Linear loops: one fused value-and-tangent sweep at `z = 0` gives
    /// `computed(z) = a + B z`; solve `(I - B) z = a` and update the loop
    /// variables as `v(z) = v(0) + Σ z_k ∂v/∂z_k` (exact, since every op in
    /// the cone is linear in the guesses).
    fn solve_linear_loops(&self, sc: &mut Scratch, t: f64) -> Result<(), BondGraphError> {
        let plan = &*self.plan;
        let nz = plan.tears.len();
        let ns = plan.n_slots;
        for (j, tear) in plan.tears.iter().enumerate() {
            sc.v[tear.guess as usize] = 0.0;
            for lane in 0..nz {
                sc.tan[lane * ns + tear.guess as usize] = if j == lane { 1.0 } else { 0.0 };
            }
        }
        for (i, op) in plan.cone_ops.iter().enumerate() {
            let k = run_value(op, &mut sc.v, &plan.terms, plan);
            sc.dcache[i] = k;
            for lane in 0..nz {
                let d = tangent(op, &sc.tan, lane * ns, &sc.v, k, plan);
                sc.tan[lane * ns + op.dst() as usize] = d;
            }
        }
        for (j, tear) in plan.tears.iter().enumerate() {
            sc.r[j] = -sc.v[tear.var as usize];
            for lane in 0..nz {
                let delta = if j == lane { 1.0 } else { 0.0 };
                sc.jac[j * nz + lane] = sc.tan[lane * ns + tear.var as usize] - delta;
            }
        }
        if !solve_small(&mut sc.jac, &mut sc.r, nz) {
            return Err(BondGraphError::SingularLoop { t });
        }
        for (j, tear) in plan.tears.iter().enumerate() {
            sc.z[j] = sc.r[j];
            sc.v[tear.guess as usize] = sc.r[j];
        }
        for op in &plan.cone_ops {
            let dst = op.dst() as usize;
            let mut acc = sc.v[dst];
            for lane in 0..nz {
                acc += sc.z[lane] * sc.tan[lane * ns + dst];
            }
            sc.v[dst] = acc;
        }
        Ok(())
    }

    /// Runs the aliased copies so that every bond variable slot is filled.
    fn materialize(&self, sc: &mut Scratch) {
        for &(dst, src) in &self.plan.copies {
            sc.v[dst as usize] = sc.v[src as usize];
        }
    }

    /// Writes `x' = f(x, t)` into `dx`.
    ///
    /// # Errors
    /// [`BondGraphError::DimensionMismatch`] for wrong lengths, loop-solve
    /// errors, and [`BondGraphError::NonFiniteDerivative`] when a derivative
    /// is NaN or infinite.
    pub fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), BondGraphError> {
        self.check_len("x", x.len())?;
        self.check_len("dx", dx.len())?;
        let mut sc = self.scratch.borrow_mut();
        self.evaluate(&mut sc, t, x)?;
        for (d, o) in dx.iter_mut().zip(&self.plan.outputs) {
            *d = o.coef * sc.v[o.slot as usize];
        }
        match dx.iter().position(|d| !d.is_finite()) {
            Some(index) => Err(BondGraphError::NonFiniteDerivative { t, index }),
            None => Ok(()),
        }
    }

    /// Every bond variable, power and stored energy at `(t, x)`.
    ///
    /// # Errors
    /// As [`Model::derivatives`].
    pub fn snapshot(&self, t: f64, x: &[f64]) -> Result<Snapshot, BondGraphError> {
        let mut dx = vec![0.0; self.dim()];
        self.derivatives(t, x, &mut dx)?;
        let mut sc = self.scratch.borrow_mut();
        self.materialize(&mut sc);
        let nb = self.plan.n_bonds;
        let effort = sc.v[..nb].to_vec();
        let flow = sc.v[nb..2 * nb].to_vec();
        let power: Vec<f64> = effort.iter().zip(&flow).map(|(e, f)| e * f).collect();
        let element_power_in = self
            .plan
            .ports
            .iter()
            .map(|ports| ports.iter().map(|&(b, s)| s * power[b]).sum())
            .collect();
        let g = &self.plan.graph;
        let stored_energy = g
            .elements
            .iter()
            .enumerate()
            .map(|(i, el)| {
                let b = el.bonds.first().copied()?;
                let state = self.state_index(ElementId(i)).map(|k| x[k]);
                match (&el.kind, state) {
                    (ElementKind::C(Constitutive::Linear(c)), Some(q)) => Some(q * q / (2.0 * c)),
                    (ElementKind::I(Constitutive::Linear(m)), Some(p)) => Some(p * p / (2.0 * m)),
                    (ElementKind::C(Constitutive::Nonlinear(l)), Some(q)) => {
                        l.energy.as_ref().map(|e| e(q))
                    }
                    (ElementKind::I(Constitutive::Nonlinear(l)), Some(p)) => {
                        l.energy.as_ref().map(|e| e(p))
                    }
                    // Derivative causality, linear: q = C e_el, p = I f.
                    (ElementKind::C(Constitutive::Linear(c)), None) => {
                        Some(0.5 * c * effort[b] * effort[b])
                    }
                    (ElementKind::I(Constitutive::Linear(m)), None) => {
                        Some(0.5 * m * flow[b] * flow[b])
                    }
                    _ => None,
                }
            })
            .collect();
        Ok(Snapshot {
            t,
            effort,
            flow,
            power,
            element_power_in,
            stored_energy,
            state_derivative: dx,
        })
    }

    /// Power into every element at `(t, x)` (W), written into `out` (one
    /// entry per element) after `x'` into `dx`: the hot-path form used by
    /// the energy-augmented system.
    ///
    /// # Errors
    /// As [`Model::derivatives`], plus a length check of `out`.
    pub fn derivatives_and_power(
        &self,
        t: f64,
        x: &[f64],
        dx: &mut [f64],
        out: &mut [f64],
    ) -> Result<(), BondGraphError> {
        let ne = self.plan.ports.len();
        if out.len() != ne {
            return Err(BondGraphError::DimensionMismatch {
                what: "out",
                expected: ne,
                found: out.len(),
            });
        }
        self.derivatives(t, x, dx)?;
        let mut sc = self.scratch.borrow_mut();
        self.materialize(&mut sc);
        let nb = self.plan.n_bonds;
        for (o, ports) in out.iter_mut().zip(&self.plan.ports) {
            let mut p = 0.0;
            for &(b, s) in ports {
                p += s * sc.v[b] * sc.v[nb + b];
            }
            *o = p;
        }
        Ok(())
    }
}

impl Model {
    /// The energy rates integrated by [`crate::WithEnergy`]: the power into
    /// every element, then for every bond the positive and negative parts of
    /// its power, `max(P, 0)` and `max(-P, 0)`.
    pub(crate) fn energy_rates(
        &self,
        t: f64,
        x: &[f64],
        dx: &mut [f64],
        rates: &mut [f64],
    ) -> Result<(), BondGraphError> {
        let ne = self.plan.ports.len();
        let nb = self.plan.n_bonds;
        self.derivatives(t, x, dx)?;
        let mut sc = self.scratch.borrow_mut();
        self.materialize(&mut sc);
        let (el, bonds) = rates.split_at_mut(ne);
        for (o, ports) in el.iter_mut().zip(&self.plan.ports) {
            let mut p = 0.0;
            for &(b, s) in ports {
                p += s * sc.v[b] * sc.v[nb + b];
            }
            *o = p;
        }
        for (b, pair) in bonds.chunks_exact_mut(2).enumerate() {
            let p = sc.v[b] * sc.v[nb + b];
            pair[0] = p.max(0.0);
            pair[1] = (-p).max(0.0);
        }
        Ok(())
    }
}

impl ode::OdeSystem for Model {
    fn dim(&self) -> usize {
        self.plan.states.len()
    }
    /// On an evaluation error the derivatives are set to NaN, which the
    /// integrator reports as [`ode::OdeError::NonFiniteState`]; call
    /// [`Model::derivatives`] to see the error itself.
    fn rhs(&self, t: f64, y: &[f64], dydt: &mut [f64]) {
        if self.derivatives(t, y, dydt).is_err() {
            dydt.fill(f64::NAN);
        }
    }
}

/// Solves `a x = b` for small dense `n × n` `a` (row-major) by Gaussian
/// elimination with partial pivoting, in place (`b` becomes `x`). Returns
/// `false` if `a` is singular.
fn solve_small(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    if n == 1 {
        if a[0] == 0.0 || !a[0].is_finite() {
            return false;
        }
        b[0] /= a[0];
        return true;
    }
    for col in 0..n {
        let mut piv = col;
        for row in col + 1..n {
            if a[row * n + col].abs() > a[piv * n + col].abs() {
                piv = row;
            }
        }
        if a[piv * n + col] == 0.0 {
            return false;
        }
        if piv != col {
            for k in 0..n {
                a.swap(col * n + k, piv * n + k);
            }
            b.swap(col, piv);
        }
        for row in col + 1..n {
            let factor = a[row * n + col] / a[col * n + col];
            for k in col..n {
                a[row * n + k] -= factor * a[col * n + k];
            }
            b[row] -= factor * b[col];
        }
    }
    for col in (0..n).rev() {
        let mut acc = b[col];
        for k in col + 1..n {
            acc -= a[col * n + k] * b[k];
        }
        b[col] = acc / a[col * n + col];
    }
    true
}

//! Compilation of a causal bond graph into an evaluation plan: an ordered
//! list of assignments over a flat array of slots.
//!
//! Slots: the effort, flow, effort rate and flow rate of every bond, then
//! the states, the source values (and rates), the two-port moduli, and the
//! guesses of torn variables. Every bond variable is defined by the element
//! that imposes it (its causality); rates are defined by differentiating
//! those definitions, and are created only where a storage element in
//! derivative causality asks for them.
//!
//! The plan is ordered by a depth-first search from every bond variable.
//! A dependency on a variable still being defined closes a cycle: that
//! variable is *torn*. Its readers read a guess slot, and the loop is solved
//! in [`crate::model`] by Newton's method on `computed(guess) - guess = 0`,
//! with the Jacobian from a forward tangent sweep through the ops that depend
//! on the guesses (the "cone"). When the cone holds only linear ops one
//! Newton step from any guess is exact.

use crate::causality::{AlgebraicLoop, BondVariable, CausalityReport, LoopCause};
use crate::graph::{
    BondGraph, BondId, ElementId, ElementKind, Modulus, ScalarFn, Source, TfConvention,
};
use crate::{BondGraphError, Constitutive};

mod define;

/// One assignment.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Op {
    /// `v[dst] = Σ c_k v[s_k]` over `terms[start..start+len]`.
    Lin { dst: u32, start: u32, len: u32 },
    /// `v[dst] = coef · v[src]`.
    Scale { dst: u32, src: u32, coef: f64 },
    /// `v[dst] = ca · v[a] + cb · v[b]` (a 3-port junction sum).
    Lin2 { dst: u32, a: u32, b: u32, ca: f64, cb: f64 },
    /// `v[dst] = coef · v[factor] · v[src]`.
    Mul { dst: u32, src: u32, factor: u32, coef: f64 },
    /// `v[dst] = coef · v[src] / v[factor]`.
    Div { dst: u32, src: u32, factor: u32, coef: f64 },
    /// `v[dst] = cout · Φ(cin · v[src])`.
    Law { dst: u32, src: u32, law: u32, cin: f64, cout: f64 },
    /// `v[dst] = cout · Φ'(cin · v[at]) · cin · v[rate]`.
    LawRate { dst: u32, at: u32, rate: u32, law: u32, cin: f64, cout: f64 },
}

impl Op {
    pub(crate) fn dst(&self) -> u32 {
        match *self {
            Op::Lin { dst, .. }
            | Op::Scale { dst, .. }
            | Op::Lin2 { dst, .. }
            | Op::Mul { dst, .. }
            | Op::Div { dst, .. }
            | Op::Law { dst, .. }
            | Op::LawRate { dst, .. } => dst,
        }
    }
}

/// A law function and its derivative.
#[derive(Clone)]
pub(crate) struct LawFn {
    pub(crate) phi: ScalarFn,
    pub(crate) dphi: Option<ScalarFn>,
}

impl LawFn {
    #[inline]
    pub(crate) fn derivative(&self, x: f64) -> f64 {
        match &self.dphi {
            Some(d) => d(x),
            None => {
                let h = 1e-6 * x.abs().max(1.0);
                ((self.phi)(x + h) - (self.phi)(x - h)) / (2.0 * h)
            }
        }
    }
}

pub(crate) struct PreSource {
    pub(crate) source: Source,
    pub(crate) value_slot: u32,
    pub(crate) rate_slot: u32,
    pub(crate) rate_used: bool,
}

pub(crate) struct PreModulus {
    pub(crate) modulus: Modulus,
    pub(crate) slot: u32,
}

/// A lossy transformer's switching data.
pub(crate) struct Lossy {
    pub(crate) mod_slot: u32,
    pub(crate) eff_slot: u32,
    pub(crate) efficiency: f64,
    /// Slots of `e_from` and `f_from`.
    pub(crate) e_from: u32,
    pub(crate) f_from: u32,
    /// `+1` if the "from" bond points into the TF.
    pub(crate) sigma: f64,
}

pub(crate) struct Tear {
    pub(crate) var: u32,
    pub(crate) guess: u32,
}

/// State derivative `dx[i] = coef · v[slot]`.
pub(crate) struct Output {
    pub(crate) slot: u32,
    pub(crate) coef: f64,
}

/// The compiled plan.
pub(crate) struct Plan {
    pub(crate) graph: BondGraph,
    pub(crate) report: CausalityReport,
    pub(crate) n_bonds: usize,
    pub(crate) n_slots: usize,
    pub(crate) x_base: usize,
    /// Element index → state index or `u32::MAX`.
    pub(crate) state_of: Vec<u32>,
    pub(crate) states: Vec<ElementId>,
    pub(crate) sources: Vec<PreSource>,
    pub(crate) moduli: Vec<PreModulus>,
    pub(crate) lossy: Vec<Lossy>,
    pub(crate) laws: Vec<LawFn>,
    pub(crate) terms: Vec<(f64, u32)>,
    /// Ops that do not depend on a guess, in order.
    pub(crate) pre_ops: Vec<Op>,
    /// Ops that depend on a guess, in order.
    pub(crate) cone_ops: Vec<Op>,
    pub(crate) cone_linear: bool,
    pub(crate) tears: Vec<Tear>,
    pub(crate) outputs: Vec<Output>,
    /// Aliased copies `(dst, src)`, run only when every bond variable is
    /// read (snapshots, power).
    pub(crate) copies: Vec<(u32, u32)>,
    /// Per element, `(bond, sign into element)` for power accounting.
    pub(crate) ports: Vec<Vec<(usize, f64)>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mark {
    New,
    Active,
    Done,
}

/// Op under construction (dependencies rewritable).
struct BOp {
    op: Op,
    terms: Vec<(f64, u32)>,
}

struct Builder<'g> {
    g: &'g BondGraph,
    setter: Vec<usize>,
    nb: usize,
    x_base: u32,
    state_of: Vec<u32>,
    source_of: Vec<usize>,
    modulus_of: Vec<usize>,
    lossy_of: Vec<usize>,
    sources: Vec<PreSource>,
    moduli: Vec<PreModulus>,
    lossy: Vec<Lossy>,
    laws: Vec<LawFn>,
    law_of: Vec<(u32, u32)>,
    n_slots: u32,
    marks: Vec<Mark>,
    stack: Vec<u32>,
    ops: Vec<BOp>,
    guess_of: Vec<u32>,
    tears: Vec<Tear>,
    loops: Vec<AlgebraicLoop>,
}

const NONE: u32 = u32::MAX;

fn lin(dst: u32, terms: Vec<(f64, u32)>) -> BOp {
    BOp { op: Op::Lin { dst, start: 0, len: terms.len() as u32 }, terms }
}
fn single(op: Op) -> BOp {
    BOp { op, terms: Vec::new() }
}

impl Builder<'_> {
    fn name(&self, el: usize) -> String {
        self.g.elements[el].name.clone()
    }
    fn e(&self, b: usize) -> u32 {
        b as u32
    }
    fn f(&self, b: usize) -> u32 {
        (self.nb + b) as u32
    }
    fn de(&self, b: usize) -> u32 {
        (2 * self.nb + b) as u32
    }
    fn df(&self, b: usize) -> u32 {
        (3 * self.nb + b) as u32
    }
    fn x(&self, el: usize) -> u32 {
        self.x_base + self.state_of[el]
    }
    fn unsupported(&self, el: usize, reason: &'static str) -> BondGraphError {
        BondGraphError::Unsupported { element: self.name(el), reason }
    }
    fn law_index(&mut self, el: usize, inverse: bool) -> u32 {
        let (direct, inv) = self.law_of[el];
        if inverse { inv } else { direct }
    }

    fn deps(op: &BOp) -> Vec<u32> {
        match op.op {
            Op::Lin { .. } => op.terms.iter().map(|t| t.1).collect(),
            Op::Lin2 { .. } => unreachable!("only built after the search"),
            Op::Scale { src, .. }
            | Op::Mul { src, .. }
            | Op::Div { src, .. }
            | Op::Law { src, .. } => vec![src],
            Op::LawRate { at, rate, .. } => vec![at, rate],
        }
    }

    fn rewrite(op: &mut BOp, from: u32, to: u32) {
        match &mut op.op {
            Op::Lin { .. } => {
                for t in &mut op.terms {
                    if t.1 == from {
                        t.1 = to;
                    }
                }
            }
            Op::Scale { src, .. }
            | Op::Mul { src, .. }
            | Op::Div { src, .. }
            | Op::Law { src, .. } => {
                if *src == from {
                    *src = to;
                }
            }
            Op::Lin2 { .. } => unreachable!("only built after the search"),
            Op::LawRate { at, rate, .. } => {
                if *at == from {
                    *at = to;
                }
                if *rate == from {
                    *rate = to;
                }
            }
        }
    }

    fn tear(&mut self, var: u32) -> u32 {
        if self.guess_of[var as usize] != NONE {
            return self.guess_of[var as usize];
        }
        let guess = self.n_slots;
        self.n_slots += 1;
        self.guess_of[var as usize] = guess;
        self.tears.push(Tear { var, guess });
        let pos = self.stack.iter().position(|&v| v == var).unwrap_or(0);
        let cycle = &self.stack[pos..];
        let nb = self.nb as u32;
        let mut bonds: Vec<BondId> = Vec::new();
        for &v in cycle {
            let b = BondId((v % nb) as usize);
            if !bonds.contains(&b) {
                bonds.push(b);
            }
        }
        let cause = if cycle.iter().any(|&v| v / nb >= 2) {
            LoopCause::DerivativeCausality
        } else {
            LoopCause::Resistive
        };
        let tear_variable = match var / nb {
            0 => BondVariable::Effort,
            1 => BondVariable::Flow,
            2 => BondVariable::EffortRate,
            _ => BondVariable::FlowRate,
        };
        self.loops.push(AlgebraicLoop {
            tear_bond: BondId((var % nb) as usize),
            tear_variable,
            bonds,
            cause,
        });
        guess
    }

    fn visit(&mut self, var: u32) -> Result<(), BondGraphError> {
        if self.marks[var as usize] != Mark::New {
            return Ok(());
        }
        self.marks[var as usize] = Mark::Active;
        self.stack.push(var);
        let mut op = self.define(var)?;
        let deps = Self::deps(&op);
        let var_slots = 4 * self.nb as u32;
        for &d in &deps {
            if d < var_slots && self.marks[d as usize] == Mark::New {
                self.visit(d)?;
            }
        }
        for &d in &deps {
            if d < var_slots && self.marks[d as usize] == Mark::Active {
                let guess = self.tear(d);
                Self::rewrite(&mut op, d, guess);
            }
        }
        self.stack.pop();
        self.marks[var as usize] = Mark::Done;
        self.ops.push(op);
        Ok(())
    }
}

/// Runs SCAP and builds the plan.
pub(crate) fn compile(graph: &BondGraph) -> Result<Plan, BondGraphError> {
    let mut report = crate::causality::assign(graph)?;
    let g = graph;
    let nb = g.bonds.len();
    let ne = g.elements.len();
    let mut state_of = vec![NONE; ne];
    for (i, id) in report.integral_storage.iter().enumerate() {
        state_of[id.0] = i as u32;
    }
    let x_base = 4 * nb;
    let mut bld = builder(g, &report, state_of.clone(), x_base);
    for b in 0..nb {
        bld.visit(b as u32)?;
        bld.visit((nb + b) as u32)?;
    }
    let mut outputs = state_outputs(g, &report);
    let n_slots = bld.n_slots as usize;
    let Lowered { alias, copies, terms, pre_ops, cone_ops, cone_linear } = lower(&mut bld, n_slots);
    for t in &mut bld.tears {
        t.var = alias[t.var as usize];
    }
    for o in &mut outputs {
        o.slot = alias[o.slot as usize];
    }
    for l in &mut bld.lossy {
        l.e_from = alias[l.e_from as usize];
        l.f_from = alias[l.f_from as usize];
    }
    report.algebraic_loops = std::mem::take(&mut bld.loops);
    Ok(Plan {
        graph: g.clone(),
        n_bonds: nb,
        n_slots,
        x_base,
        states: report.integral_storage.clone(),
        report,
        state_of,
        sources: bld.sources,
        moduli: bld.moduli,
        lossy: bld.lossy,
        laws: bld.laws,
        terms,
        pre_ops,
        cone_ops,
        cone_linear,
        tears: bld.tears,
        outputs,
        copies,
        ports: ports(g),
    })
}

/// The plan builder of `g` with its parameter slots allocated after the
/// bond variables and the states (from `x_base`): per source its value and
/// rate, per two-port its modulus (and a lossy TF's efficiency), per
/// nonlinear law its direct and inverse functions.
fn builder<'g>(
    g: &'g BondGraph,
    report: &CausalityReport,
    state_of: Vec<u32>,
    x_base: usize,
) -> Builder<'g> {
    let nb = g.bonds.len();
    let ne = g.elements.len();
    let mut n_slots = (x_base + report.integral_storage.len()) as u32;
    let mut sources = Vec::new();
    let mut moduli = Vec::new();
    let mut lossy = Vec::new();
    let mut laws = Vec::new();
    let mut source_of = vec![usize::MAX; ne];
    let mut modulus_of = vec![usize::MAX; ne];
    let mut lossy_of = vec![usize::MAX; ne];
    let mut law_of = vec![(NONE, NONE); ne];
    for (i, el) in g.elements.iter().enumerate() {
        match &el.kind {
            ElementKind::Se(src) | ElementKind::Sf(src) => {
                source_of[i] = sources.len();
                sources.push(PreSource {
                    source: src.clone(),
                    value_slot: n_slots,
                    rate_slot: n_slots + 1,
                    rate_used: false,
                });
                n_slots += 2;
            }
            ElementKind::Tf { modulus, .. } | ElementKind::Gy { modulus } => {
                modulus_of[i] = moduli.len();
                moduli.push(PreModulus { modulus: modulus.clone(), slot: n_slots });
                n_slots += 1;
            }
            ElementKind::LossyTf { modulus, convention, efficiency } => {
                modulus_of[i] = moduli.len();
                moduli.push(PreModulus { modulus: modulus.clone(), slot: n_slots });
                let (inb, outb) = g.two_port_in_out(i);
                let from = match convention {
                    TfConvention::EffortInToOut => inb,
                    TfConvention::EffortOutToIn => outb,
                };
                lossy_of[i] = lossy.len();
                lossy.push(Lossy {
                    mod_slot: n_slots,
                    eff_slot: n_slots + 1,
                    efficiency: *efficiency,
                    e_from: from as u32,
                    f_from: (nb + from) as u32,
                    sigma: g.sign_into(from, i),
                });
                n_slots += 2;
            }
            ElementKind::C(Constitutive::Nonlinear(law))
            | ElementKind::I(Constitutive::Nonlinear(law))
            | ElementKind::R(Constitutive::Nonlinear(law)) => {
                let direct = laws.len() as u32;
                laws.push(LawFn { phi: law.phi.clone(), dphi: law.derivative.clone() });
                let mut inv = NONE;
                if let Some(inverse) = &law.inverse {
                    inv = laws.len() as u32;
                    laws.push(LawFn { phi: inverse.clone(), dphi: law.inverse_derivative.clone() });
                }
                law_of[i] = (direct, inv);
            }
            _ => {}
        }
    }
    let setter: Vec<usize> = report.effort_setter.iter().map(|e| e.0).collect();
    Builder {
        g,
        setter,
        nb,
        x_base: x_base as u32,
        state_of,
        source_of,
        modulus_of,
        lossy_of,
        sources,
        moduli,
        lossy,
        laws,
        law_of,
        n_slots,
        marks: vec![Mark::New; 4 * nb],
        stack: Vec::new(),
        ops: Vec::new(),
        guess_of: vec![NONE; 4 * nb],
        tears: Vec::new(),
        loops: Vec::new(),
    }
}

/// The state derivatives: `p' = s e` (I), `q' = f` (C).
fn state_outputs(g: &BondGraph, report: &CausalityReport) -> Vec<Output> {
    let nb = g.bonds.len();
    let mut outputs = Vec::with_capacity(report.integral_storage.len());
    for id in &report.integral_storage {
        let b = g.elements[id.0].bonds[0];
        match g.elements[id.0].kind {
            ElementKind::I(_) => {
                outputs.push(Output { slot: b as u32, coef: g.sign_into(b, id.0) })
            }
            _ => outputs.push(Output { slot: (nb + b) as u32, coef: 1.0 }),
        }
    }
    outputs
}

/// The ops of a builder in their final form, and the slot aliases.
struct Lowered {
    /// Slot read in place of each slot (itself unless a pure copy).
    alias: Vec<u32>,
    copies: Vec<(u32, u32)>,
    terms: Vec<(f64, u32)>,
    pre_ops: Vec<Op>,
    cone_ops: Vec<Op>,
    cone_linear: bool,
}

/// Aliases pure copies (`v[dst] = v[src]`, junction flows and efforts),
/// turns single terms into scalings, splits the ops into pre and cone ops,
/// and flattens the terms.
fn lower(bld: &mut Builder<'_>, n_slots: usize) -> Lowered {
    let mut alias: Vec<u32> = (0..n_slots as u32).collect();
    let mut copies = Vec::new();
    let mut in_cone = vec![false; n_slots];
    for t in &bld.tears {
        in_cone[t.guess as usize] = true;
    }
    let mut terms = Vec::new();
    let mut pre_ops = Vec::new();
    let mut cone_ops = Vec::new();
    let mut cone_linear = true;
    for bop in &mut bld.ops {
        for d in Builder::deps(bop) {
            let a = alias[d as usize];
            if a != d {
                Builder::rewrite(bop, d, a);
            }
        }
        let dst = bop.op.dst();
        let op = match bop.op {
            Op::Lin { .. } if bop.terms.len() == 1 => {
                let (coef, src) = bop.terms[0];
                if coef.to_bits() == 1.0f64.to_bits() {
                    alias[dst as usize] = src;
                    copies.push((dst, src));
                    continue;
                }
                Op::Scale { dst, src, coef }
            }
            Op::Lin { .. } if bop.terms.len() == 2 => {
                let ((ca, a), (cb, b)) = (bop.terms[0], bop.terms[1]);
                Op::Lin2 { dst, a, b, ca, cb }
            }
            Op::Lin { .. } => {
                let start = terms.len() as u32;
                terms.extend_from_slice(&bop.terms);
                Op::Lin { dst, start, len: bop.terms.len() as u32 }
            }
            op => op,
        };
        let deps: Vec<u32> = match op {
            Op::Lin { start, len, .. } => {
                terms[start as usize..(start + len) as usize].iter().map(|t| t.1).collect()
            }
            Op::Lin2 { a, b, .. } => vec![a, b],
            Op::Scale { src, .. }
            | Op::Mul { src, .. }
            | Op::Div { src, .. }
            | Op::Law { src, .. } => vec![src],
            Op::LawRate { at, rate, .. } => vec![at, rate],
        };
        if deps.iter().any(|&d| in_cone[d as usize]) {
            in_cone[dst as usize] = true;
            match op {
                Op::Law { .. } => cone_linear = false,
                Op::LawRate { at, .. } if in_cone[at as usize] => cone_linear = false,
                _ => {}
            }
            cone_ops.push(op);
        } else {
            pre_ops.push(op);
        }
    }
    Lowered { alias, copies, terms, pre_ops, cone_ops, cone_linear }
}

/// Per element, `(bond, sign into element)` for power accounting.
fn ports(g: &BondGraph) -> Vec<Vec<(usize, f64)>> {
    let mut ports = vec![Vec::new(); g.elements.len()];
    for (i, el) in g.elements.iter().enumerate() {
        for &b in &el.bonds {
            ports[i].push((b, g.sign_into(b, i)));
        }
    }
    ports
}

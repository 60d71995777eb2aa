//! The equation of each bond variable: the element whose causality
//! imposes it defines it, one helper per element kind.

use super::{BOp, Builder, NONE, Op, lin, single};
use crate::graph::{ElementKind, Modulus, TfConvention};
use crate::{BondGraphError, Constitutive};

/// The bond variable an op defines and the element that imposes it.
#[derive(Clone, Copy)]
struct Target {
    /// Its slot.
    var: u32,
    /// 0 effort, 1 flow, 2 effort rate, 3 flow rate.
    kind: usize,
    /// Its bond.
    bond: usize,
    /// The element whose causality defines it.
    el: usize,
    /// `+1` if the bond points into `el`, else `-1`.
    sign: f64,
}

impl Target {
    fn effort_side(self) -> bool {
        self.kind == 0 || self.kind == 2
    }
    fn rate(self) -> bool {
        self.kind >= 2
    }
}

impl Builder<'_> {
    /// The op defining slot `var`: the element that imposes the variable
    /// (its causality) gives the equation.
    pub(super) fn define(&mut self, var: u32) -> Result<BOp, BondGraphError> {
        let nb = self.nb;
        let kind = var as usize / nb; // 0 e, 1 f, 2 de, 3 df
        let b = var as usize % nb;
        let g = self.g;
        let effort_side = kind == 0 || kind == 2;
        let el = if effort_side { self.setter[b] } else { g.other_end(b, self.setter[b]) };
        let t = Target { var, kind, bond: b, el, sign: g.sign_into(b, el) };
        match &g.elements[el].kind {
            ElementKind::Se(_) | ElementKind::Sf(_) => Ok(self.define_source(t)),
            ElementKind::Zero | ElementKind::One => Ok(self.define_junction(t)),
            ElementKind::Tf { modulus, convention }
            | ElementKind::LossyTf { modulus, convention, .. } => {
                self.define_tf(t, modulus, convention)
            }
            ElementKind::Gy { modulus } => self.define_gy(t, modulus),
            ElementKind::C(law) => self.define_c(t, law),
            ElementKind::I(law) => self.define_i(t, law),
            ElementKind::R(law) => self.define_r(t, law),
        }
    }

    /// A source's variable (or its rate): the source value slot.
    fn define_source(&mut self, t: Target) -> BOp {
        let Target { var, el, .. } = t;
        let rate = t.rate();
        let k = self.source_of[el];
        if rate {
            self.sources[k].rate_used = true;
            lin(var, vec![(1.0, self.sources[k].rate_slot)])
        } else {
            lin(var, vec![(1.0, self.sources[k].value_slot)])
        }
    }

    /// A junction's variable: the signed sum of the other bonds' for the
    /// variable the junction sums, else the common variable, copied from
    /// the bond that imposes it.
    fn define_junction(&self, t: Target) -> BOp {
        let Target { var, bond: b, el, sign: s, .. } = t;
        let g = self.g;
        let effort_side = t.effort_side();
        let bonds = &g.elements[el].bonds;
        let same = |bb: usize| self.same_kind(t, bb);
        let zero = matches!(g.elements[el].kind, ElementKind::Zero);
        // The bond whose variable is a sum: for 0 the flow of the
        // effort-in bond, for 1 the effort of the flow-in bond.
        let is_sum = effort_side != zero;
        if is_sum {
            let terms = bonds
                .iter()
                .filter(|&&i| i != b)
                .map(|&i| (-s * g.sign_into(i, el), same(i)))
                .collect();
            lin(var, terms)
        } else {
            let k = *bonds
                .iter()
                .find(|&&i| if zero { self.setter[i] != el } else { self.setter[i] == el })
                .expect("junction causality was checked by SCAP");
            lin(var, vec![(1.0, same(k))])
        }
    }

    /// A transformer's variable (plain or lossy): `e_to = m e_from`,
    /// `f_from = m f_to`, constant moduli folded into a scaling.
    fn define_tf(
        &self,
        t: Target,
        modulus: &Modulus,
        convention: &TfConvention,
    ) -> Result<BOp, BondGraphError> {
        let Target { var, bond: b, el, .. } = t;
        let g = self.g;
        let (effort_side, rate) = (t.effort_side(), t.rate());
        let same = |bb: usize| self.same_kind(t, bb);
        if rate && !modulus.is_constant() {
            return Err(self.unsupported(
                el,
                "a modulated transformer between a storage in derivative causality and the states",
            ));
        }
        let (inb, outb) = g.two_port_in_out(el);
        let (from, to) = match convention {
            TfConvention::EffortInToOut => (inb, outb),
            TfConvention::EffortOutToIn => (outb, inb),
        };
        let pm = &self.moduli[self.modulus_of[el]];
        let mod_slot = pm.slot;
        if let Modulus::Constant(m) = pm.modulus
            && m == 0.0
        {
            let divides = (effort_side && b == from) || (!effort_side && b == to);
            if divides {
                return Err(BondGraphError::InvalidParameter {
                    element: self.name(el),
                    parameter: "modulus",
                    value: 0.0,
                    reason: "zero, but the causality divides by it",
                });
            }
        }
        let factor = if effort_side && matches!(g.elements[el].kind, ElementKind::LossyTf { .. }) {
            self.lossy[self.lossy_of[el]].eff_slot
        } else {
            mod_slot
        };
        // Effort: e_to = k e_from. Flow: f_from = m f_to.
        let (mul_dst, mul_src) = if effort_side { (to, from) } else { (from, to) };
        let constant = match pm.modulus {
            Modulus::Constant(m) if factor == mod_slot => Some(m),
            _ => None,
        };
        Ok(match (b == mul_dst, constant) {
            // Constant moduli are folded into a scaling (or a copy).
            (true, Some(m)) => lin(var, vec![(m, same(mul_src))]),
            (false, Some(m)) => lin(var, vec![(1.0 / m, same(mul_dst))]),
            (true, None) => single(Op::Mul { dst: var, src: same(mul_src), factor, coef: 1.0 }),
            (false, None) => single(Op::Div { dst: var, src: same(mul_dst), factor, coef: 1.0 }),
        })
    }

    /// A gyrator's variable: `e_b = m f_o`, `f_b = e_o / m` (rates alike).
    fn define_gy(&self, t: Target, modulus: &Modulus) -> Result<BOp, BondGraphError> {
        let Target { var, kind, bond: b, el, .. } = t;
        let nb = self.nb;
        let (effort_side, rate) = (t.effort_side(), t.rate());
        let bonds = &self.g.elements[el].bonds;
        if rate && !modulus.is_constant() {
            return Err(self.unsupported(
                el,
                "a modulated gyrator between a storage in derivative causality and the states",
            ));
        }
        let o = if bonds[0] == b { bonds[1] } else { bonds[0] };
        let factor = self.moduli[self.modulus_of[el]].slot;
        if let Modulus::Constant(m) = self.moduli[self.modulus_of[el]].modulus
            && m == 0.0
            && !effort_side
        {
            return Err(BondGraphError::InvalidParameter {
                element: self.name(el),
                parameter: "modulus",
                value: 0.0,
                reason: "zero, but the causality divides by it",
            });
        }
        // e_b = m f_o ; f_b = e_o / m (rates alike).
        let other = |k: usize| -> u32 { (k * nb + o) as u32 };
        if let Modulus::Constant(m) = self.moduli[self.modulus_of[el]].modulus {
            return Ok(match kind {
                0 => lin(var, vec![(m, other(1))]),
                1 => lin(var, vec![(1.0 / m, other(0))]),
                2 => lin(var, vec![(m, other(3))]),
                _ => lin(var, vec![(1.0 / m, other(2))]),
            });
        }
        Ok(match kind {
            0 => single(Op::Mul { dst: var, src: other(1), factor, coef: 1.0 }),
            1 => single(Op::Div { dst: var, src: other(0), factor, coef: 1.0 }),
            2 => single(Op::Mul { dst: var, src: other(3), factor, coef: 1.0 }),
            _ => single(Op::Div { dst: var, src: other(2), factor, coef: 1.0 }),
        })
    }

    /// A C element's variable, in integral causality (effort from the
    /// stored charge) or derivative causality (flow from the effort rate).
    fn define_c(&mut self, t: Target, law: &Constitutive) -> Result<BOp, BondGraphError> {
        let Target { var, kind, bond: b, el, sign: s } = t;
        let x = self.state_of[el];
        Ok(match (kind, law) {
            // Integral: e_el = q/C, e = s e_el.
            (0, Constitutive::Linear(c)) => lin(var, vec![(s / c, self.x(el))]),
            (0, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, false);
                single(Op::Law { dst: var, src: self.x(el), law, cin: 1.0, cout: s })
            }
            (2, Constitutive::Linear(c)) if x != NONE => lin(var, vec![(s / c, self.f(b))]),
            (2, Constitutive::Nonlinear(_)) if x != NONE => {
                let law = self.law_index(el, false);
                single(Op::LawRate {
                    dst: var,
                    at: self.x(el),
                    rate: self.f(b),
                    law,
                    cin: 1.0,
                    cout: s,
                })
            }
            // Derivative: q = C s e, f = q' = s C e'.
            (1, Constitutive::Linear(c)) => lin(var, vec![(s * c, self.de(b))]),
            (1, Constitutive::Nonlinear(_)) => {
                return Err(self.unsupported(el, "a nonlinear C in derivative causality"));
            }
            _ => {
                return Err(
                    self.unsupported(el, "a chain of two storage elements in derivative causality")
                );
            }
        })
    }

    /// An I element's variable, in integral causality (flow from the
    /// stored momentum) or derivative causality (effort from the flow rate).
    fn define_i(&mut self, t: Target, law: &Constitutive) -> Result<BOp, BondGraphError> {
        let Target { var, kind, bond: b, el, sign: s } = t;
        let x = self.state_of[el];
        Ok(match (kind, law) {
            // Integral: f = p/I, p' = s e.
            (1, Constitutive::Linear(i)) => lin(var, vec![(1.0 / i, self.x(el))]),
            (1, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, false);
                single(Op::Law { dst: var, src: self.x(el), law, cin: 1.0, cout: 1.0 })
            }
            (3, Constitutive::Linear(i)) if x != NONE => lin(var, vec![(s / i, self.e(b))]),
            (3, Constitutive::Nonlinear(_)) if x != NONE => {
                let law = self.law_index(el, false);
                single(Op::LawRate {
                    dst: var,
                    at: self.x(el),
                    rate: self.e(b),
                    law,
                    cin: 1.0,
                    cout: s,
                })
            }
            // Derivative: p = I f, s e = p' = I f'.
            (0, Constitutive::Linear(i)) => lin(var, vec![(s * i, self.df(b))]),
            (0, Constitutive::Nonlinear(_)) => {
                return Err(self.unsupported(el, "a nonlinear I in derivative causality"));
            }
            _ => {
                return Err(
                    self.unsupported(el, "a chain of two storage elements in derivative causality")
                );
            }
        })
    }

    /// An R element's variable, as a resistance (effort from flow) or a
    /// conductance (flow from effort), and their rates.
    fn define_r(&mut self, t: Target, law: &Constitutive) -> Result<BOp, BondGraphError> {
        let Target { var, kind, bond: b, el, sign: s } = t;
        Ok(match (kind, law) {
            // Resistance: s e = Φ(f).
            (0, Constitutive::Linear(r)) => lin(var, vec![(s * r, self.f(b))]),
            (2, Constitutive::Linear(r)) => lin(var, vec![(s * r, self.df(b))]),
            (0, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, false);
                single(Op::Law { dst: var, src: self.f(b), law, cin: 1.0, cout: s })
            }
            (2, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, false);
                single(Op::LawRate {
                    dst: var,
                    at: self.f(b),
                    rate: self.df(b),
                    law,
                    cin: 1.0,
                    cout: s,
                })
            }
            // Conductance: f = Φ⁻¹(s e).
            (1, Constitutive::Linear(r)) => lin(var, vec![(s / r, self.e(b))]),
            (3, Constitutive::Linear(r)) => lin(var, vec![(s / r, self.de(b))]),
            (1, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, true);
                single(Op::Law { dst: var, src: self.e(b), law, cin: s, cout: 1.0 })
            }
            (_, Constitutive::Nonlinear(_)) => {
                let law = self.law_index(el, true);
                single(Op::LawRate {
                    dst: var,
                    at: self.e(b),
                    rate: self.de(b),
                    law,
                    cin: s,
                    cout: 1.0,
                })
            }
            _ => unreachable!("kind is 0..4"),
        })
    }

    /// Slot of the variable of the same kind as `t`'s on bond `bond`.
    fn same_kind(&self, t: Target, bond: usize) -> u32 {
        (t.kind * self.nb + bond) as u32
    }
}

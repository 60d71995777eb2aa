//! The graph a user writes: elements, their constitutive laws, and bonds.
//!
//! Sign and modulus conventions (pinned by the tests):
//! - A bond's half arrow points `from → to`; its power `e·f` is positive when
//!   power flows that way.
//! - One-port passive elements (C, I, R) see the effort `s·e` and the flow
//!   `f`, where `s = +1` when the bond points into the element and `-1`
//!   otherwise, so their laws are always written with power *into* the
//!   element: `C: e_el = Φ(q), q' = f`; `I: f = Φ(p), p' = e_el`;
//!   `R: e_el = Φ(f)`.
//! - Sources impose the bond variable itself (`e = Se(t)`, `f = Sf(t)`); the
//!   power they deliver to the graph is `e·f` when the bond points away
//!   from them.
//! - Two-ports need through power (one bond in, one out). A transformer's
//!   [`TfConvention`] says on which side the modulus multiplies the effort;
//!   a gyrator relates `e_in = m f_out`, `e_out = m f_in`.

use std::fmt;
use std::sync::Arc;

use crate::BondGraphError;

/// A scalar function of one variable, shared and thread-safe.
pub type ScalarFn = Arc<dyn Fn(f64) -> f64 + Send + Sync>;

/// A modulus as a function of the state and the time: `m(x, t)`.
pub type ModulusFn = Arc<dyn Fn(&StateView<'_>, f64) -> f64 + Send + Sync>;

/// Identifies an element of one [`BondGraph`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub struct ElementId(pub(crate) usize);

impl ElementId {
    /// Position of the element in creation order (0-based).
    pub fn index(self) -> usize {
        self.0
    }
}

/// Identifies a bond of one [`BondGraph`]. Bonds are numbered in creation
/// order from 0 (the thesis numbers them from 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub struct BondId(pub(crate) usize);

impl BondId {
    /// Position of the bond in creation order (0-based).
    pub fn index(self) -> usize {
        self.0
    }
}

/// The values of the states during one evaluation, seen by a modulus
/// closure.
#[derive(Debug, Clone, Copy)]
pub struct StateView<'a> {
    pub(crate) x: &'a [f64],
    pub(crate) index_of: &'a [u32],
}

impl StateView<'_> {
    /// The energy variable (`q` of a C, `p` of an I) of `element`, or NaN
    /// when `element` is not a storage element in integral causality (so a
    /// wrong index shows up as a non-finite derivative, not as a silent
    /// number).
    pub fn get(&self, element: ElementId) -> f64 {
        match self.index_of.get(element.0) {
            Some(&i) if i != u32::MAX => self.x[i as usize],
            _ => f64::NAN,
        }
    }

    /// The whole state vector, ordered as [`crate::Model::state_elements`].
    pub fn as_slice(&self) -> &[f64] {
        self.x
    }
}

/// A nonlinear constitutive law `y = Φ(x)`, with optional inverse,
/// derivative and stored-energy function.
///
/// - C: `e = Φ(q)`; energy `E(q)`.
/// - I: `f = Φ(p)`; energy `E(p)`.
/// - R: `e = Φ(f)`; the inverse `f = Φ⁻¹(e)` is needed in conductance
///   causality.
///
/// Without an explicit derivative, `Φ'` is a central difference with step
/// `1e-7·max(1, |x|)` (used only inside Newton solves of algebraic loops and
/// in derivative-causality chains).
#[derive(Clone)]
pub struct Law {
    pub(crate) phi: ScalarFn,
    pub(crate) inverse: Option<ScalarFn>,
    pub(crate) derivative: Option<ScalarFn>,
    pub(crate) inverse_derivative: Option<ScalarFn>,
    pub(crate) energy: Option<ScalarFn>,
}

impl fmt::Debug for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Law")
            .field("inverse", &self.inverse.is_some())
            .field("derivative", &self.derivative.is_some())
            .field("energy", &self.energy.is_some())
            .finish()
    }
}

impl Law {
    /// A law `y = phi(x)`.
    ///
    /// # Example
    /// ```
    /// use bondgraph::Law;
    /// // Coulomb friction of 0.2 N m with sign(0) = 0, as (3.10).
    /// let coulomb = Law::new(|w: f64| if w == 0.0 { 0.0 } else { 0.2 * w.signum() });
    /// # let _ = coulomb;
    /// ```
    pub fn new(phi: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        Self {
            phi: Arc::new(phi),
            inverse: None,
            derivative: None,
            inverse_derivative: None,
            energy: None,
        }
    }
    /// Adds the inverse `x = Φ⁻¹(y)`.
    pub fn with_inverse(mut self, inverse: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        self.inverse = Some(Arc::new(inverse));
        self
    }
    /// Adds the exact derivative `Φ'(x)`.
    pub fn with_derivative(mut self, d: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        self.derivative = Some(Arc::new(d));
        self
    }
    /// Adds the exact derivative of the inverse, `(Φ⁻¹)'(y)`.
    pub fn with_inverse_derivative(
        mut self,
        d: impl Fn(f64) -> f64 + Send + Sync + 'static,
    ) -> Self {
        self.inverse_derivative = Some(Arc::new(d));
        self
    }
    /// Adds the stored energy as a function of the energy variable (J), for
    /// C and I laws; without it the energy balance uses the integrated port
    /// power of the element.
    pub fn with_energy(mut self, energy: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        self.energy = Some(Arc::new(energy));
        self
    }
}

/// Linear or nonlinear constitutive relation of a C, I or R element.
#[derive(Debug, Clone)]
pub enum Constitutive {
    /// Linear: capacitance or compliance `C` (`e = q/C`), inertance `I`
    /// (`f = p/I`), or resistance `R` (`e = R f`), in SI units.
    Linear(f64),
    /// Nonlinear law.
    Nonlinear(Law),
}

/// A time signal for a source.
#[derive(Clone)]
pub struct Source {
    pub(crate) value: ScalarFn,
    pub(crate) derivative: Option<ScalarFn>,
}

impl fmt::Debug for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Source").field("derivative", &self.derivative.is_some()).finish()
    }
}

impl Source {
    /// A constant source.
    pub fn constant(value: f64) -> Self {
        Self { value: Arc::new(move |_| value), derivative: Some(Arc::new(|_| 0.0)) }
    }
    /// A source `s(t)`.
    pub fn function(s: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        Self { value: Arc::new(s), derivative: None }
    }
    /// Adds `ds/dt`, used only when the source feeds a storage element in
    /// derivative causality (otherwise a central difference is used).
    pub fn with_derivative(mut self, ds: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        self.derivative = Some(Arc::new(ds));
        self
    }
}

/// The modulus of a TF or GY.
#[derive(Clone)]
pub enum Modulus {
    /// A constant modulus (TF, GY).
    Constant(f64),
    /// A modulus `m(x, t)` (MTF, MGY), e.g. the crank-slider `G(φ_k)` or the
    /// converter ratio `u(t)`. It is evaluated once per derivative
    /// evaluation, before the bond variables.
    Modulated(ModulusFn),
}

impl fmt::Debug for Modulus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Constant(m) => write!(f, "Constant({m})"),
            Self::Modulated(_) => write!(f, "Modulated(..)"),
        }
    }
}

impl Modulus {
    /// A modulated modulus from a closure of the state and time.
    pub fn modulated(m: impl Fn(&StateView<'_>, f64) -> f64 + Send + Sync + 'static) -> Self {
        Self::Modulated(Arc::new(m))
    }
    /// A modulus depending on time only.
    pub fn of_time(m: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        Self::Modulated(Arc::new(move |_, t| m(t)))
    }
    pub(crate) fn is_constant(&self) -> bool {
        matches!(self, Self::Constant(_))
    }
}

/// Which effort a transformer's modulus multiplies. "in" is the bond
/// pointing into the TF, "out" the bond pointing out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TfConvention {
    /// `e_out = m e_in`, `f_in = m f_out` (the thesis' G and l, Appendix B:
    /// `e4 = G e3`, `f3 = G f4`).
    EffortInToOut,
    /// `e_in = m e_out`, `f_out = m f_in` (the thesis' converter u,
    /// Appendix B: `e12 = u e13`, `f13 = u f12`).
    EffortOutToIn,
}

/// The kind of an element and its parameters.
#[derive(Debug, Clone)]
pub enum ElementKind {
    /// Effort source.
    Se(Source),
    /// Flow source.
    Sf(Source),
    /// Capacitive storage; state `q`.
    C(Constitutive),
    /// Inertial storage; state `p`.
    I(Constitutive),
    /// Resistor.
    R(Constitutive),
    /// Transformer (MTF when the modulus is modulated).
    Tf {
        /// Modulus.
        modulus: Modulus,
        /// Which side the modulus multiplies.
        convention: TfConvention,
    },
    /// A lossy transformer whose effort relation carries an efficiency that
    /// switches with the direction of the power through it (Thesis eqs.
    /// (3.15)-(3.19)). With "from"/"to" the sides of the convention
    /// (`EffortInToOut`: from = in), the relations are
    /// `e_to = η m e_from`, `f_from = m f_to`, with `η = efficiency` when power
    /// flows from→to and `η = 1/efficiency` when it flows to→from; either way
    /// the power leaving is `efficiency` times the power entering.
    LossyTf {
        /// Modulus.
        modulus: Modulus,
        /// Which side the modulus multiplies.
        convention: TfConvention,
        /// Efficiency in (0, 1].
        efficiency: f64,
    },
    /// Gyrator (MGY when modulated): `e_in = m f_out`, `e_out = m f_in`.
    Gy {
        /// Modulus.
        modulus: Modulus,
    },
    /// 0-junction (common effort), any number of bonds ≥ 2.
    Zero,
    /// 1-junction (common flow), any number of bonds ≥ 2.
    One,
}

impl ElementKind {
    /// Short name: `"Se"`, `"C"`, `"MTF"`, ...
    pub fn label(&self) -> &'static str {
        match self {
            Self::Se(_) => "Se",
            Self::Sf(_) => "Sf",
            Self::C(_) => "C",
            Self::I(_) => "I",
            Self::R(_) => "R",
            Self::Tf { modulus, .. } => {
                if modulus.is_constant() {
                    "TF"
                } else {
                    "MTF"
                }
            }
            Self::LossyTf { .. } => "lossy TF",
            Self::Gy { modulus } => {
                if modulus.is_constant() {
                    "GY"
                } else {
                    "MGY"
                }
            }
            Self::Zero => "0",
            Self::One => "1",
        }
    }
    pub(crate) fn is_storage(&self) -> bool {
        matches!(self, Self::C(_) | Self::I(_))
    }
}

/// One element: a name (for messages and the dot output), its kind, and
/// the bonds attached to it in attachment order.
#[derive(Debug, Clone)]
pub struct Element {
    /// User-given name.
    pub name: String,
    /// Kind and parameters.
    pub kind: ElementKind,
    pub(crate) bonds: Vec<usize>,
}

impl Element {
    /// Bonds attached to this element, in attachment order.
    pub fn bonds(&self) -> impl Iterator<Item = BondId> + '_ {
        self.bonds.iter().map(|&b| BondId(b))
    }
}

/// A power bond, half arrow `from → to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bond {
    /// Element at the tail.
    pub from: ElementId,
    /// Element at the half-arrow head.
    pub to: ElementId,
}

/// A bond graph under construction.
///
/// # Example
/// A mass `m` pushed by a constant force through a damper to ground:
/// ```
/// use bondgraph::{BondGraph, Constitutive, Source};
/// let mut g = BondGraph::new();
/// let force = g.add_se("F", Source::constant(2.0));
/// let v = g.add_one("v");
/// let mass = g.add_i("m", Constitutive::Linear(0.5))?;
/// let damper = g.add_r("b", Constitutive::Linear(4.0))?;
/// g.bond(force, v)?;
/// g.bond(v, mass)?;
/// g.bond(v, damper)?;
/// let model = g.compile()?;
/// let mut dp = [0.0];
/// model.derivatives(0.0, &[0.25], &mut dp)?; // p = 0.25, v = 0.5 m/s
/// assert!((dp[0] - (2.0 - 4.0 * 0.5)).abs() < 1e-15);
/// # Ok::<(), bondgraph::BondGraphError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct BondGraph {
    pub(crate) elements: Vec<Element>,
    pub(crate) bonds: Vec<Bond>,
}

fn check_positive(name: &str, parameter: &'static str, value: f64) -> Result<(), BondGraphError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BondGraphError::InvalidParameter {
            element: name.to_owned(),
            parameter,
            value,
            reason: "must be finite and > 0",
        })
    }
}

fn check_modulus(name: &str, modulus: &Modulus) -> Result<(), BondGraphError> {
    match modulus {
        Modulus::Constant(m) if !m.is_finite() => Err(BondGraphError::InvalidParameter {
            element: name.to_owned(),
            parameter: "modulus",
            value: *m,
            reason: "must be finite",
        }),
        _ => Ok(()),
    }
}

impl BondGraph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, name: &str, kind: ElementKind) -> ElementId {
        self.elements.push(Element { name: name.to_owned(), kind, bonds: Vec::new() });
        ElementId(self.elements.len() - 1)
    }

    /// Adds an effort source.
    pub fn add_se(&mut self, name: &str, source: Source) -> ElementId {
        self.push(name, ElementKind::Se(source))
    }
    /// Adds a flow source.
    pub fn add_sf(&mut self, name: &str, source: Source) -> ElementId {
        self.push(name, ElementKind::Sf(source))
    }
    /// Adds a C element (linear: compliance/capacitance, > 0).
    ///
    /// # Errors
    /// [`BondGraphError::InvalidParameter`] for a linear parameter that is
    /// not finite and positive.
    pub fn add_c(&mut self, name: &str, law: Constitutive) -> Result<ElementId, BondGraphError> {
        if let Constitutive::Linear(c) = law {
            check_positive(name, "capacitance", c)?;
        }
        Ok(self.push(name, ElementKind::C(law)))
    }
    /// Adds an I element (linear: inertance, > 0).
    ///
    /// # Errors
    /// As [`BondGraph::add_c`].
    pub fn add_i(&mut self, name: &str, law: Constitutive) -> Result<ElementId, BondGraphError> {
        if let Constitutive::Linear(i) = law {
            check_positive(name, "inertance", i)?;
        }
        Ok(self.push(name, ElementKind::I(law)))
    }
    /// Adds an R element (linear: resistance, finite, ≥ 0; it must be > 0
    /// if SCAP puts it in conductance causality).
    ///
    /// # Errors
    /// [`BondGraphError::InvalidParameter`] for a negative or non-finite
    /// resistance.
    pub fn add_r(&mut self, name: &str, law: Constitutive) -> Result<ElementId, BondGraphError> {
        if let Constitutive::Linear(r) = law
            && !(r.is_finite() && r >= 0.0)
        {
            return Err(BondGraphError::InvalidParameter {
                element: name.to_owned(),
                parameter: "resistance",
                value: r,
                reason: "must be finite and >= 0",
            });
        }
        Ok(self.push(name, ElementKind::R(law)))
    }
    /// Adds a transformer (an MTF when `modulus` is modulated).
    ///
    /// # Errors
    /// [`BondGraphError::InvalidParameter`] for a non-finite constant modulus.
    pub fn add_tf(
        &mut self,
        name: &str,
        modulus: Modulus,
        convention: TfConvention,
    ) -> Result<ElementId, BondGraphError> {
        check_modulus(name, &modulus)?;
        Ok(self.push(name, ElementKind::Tf { modulus, convention }))
    }
    /// Adds a lossy transformer with the given efficiency in (0, 1]; see
    /// [`ElementKind::LossyTf`].
    ///
    /// # Errors
    /// [`BondGraphError::InvalidParameter`] for an efficiency outside (0, 1]
    /// or a non-finite constant modulus.
    pub fn add_lossy_tf(
        &mut self,
        name: &str,
        modulus: Modulus,
        convention: TfConvention,
        efficiency: f64,
    ) -> Result<ElementId, BondGraphError> {
        check_modulus(name, &modulus)?;
        if !(efficiency > 0.0 && efficiency <= 1.0) {
            return Err(BondGraphError::InvalidParameter {
                element: name.to_owned(),
                parameter: "efficiency",
                value: efficiency,
                reason: "must be in (0, 1]",
            });
        }
        Ok(self.push(name, ElementKind::LossyTf { modulus, convention, efficiency }))
    }
    /// Adds a gyrator (an MGY when `modulus` is modulated).
    ///
    /// # Errors
    /// [`BondGraphError::InvalidParameter`] for a non-finite constant modulus.
    pub fn add_gy(&mut self, name: &str, modulus: Modulus) -> Result<ElementId, BondGraphError> {
        check_modulus(name, &modulus)?;
        Ok(self.push(name, ElementKind::Gy { modulus }))
    }
    /// Adds a 0-junction (common effort).
    pub fn add_zero(&mut self, name: &str) -> ElementId {
        self.push(name, ElementKind::Zero)
    }
    /// Adds a 1-junction (common flow).
    pub fn add_one(&mut self, name: &str) -> ElementId {
        self.push(name, ElementKind::One)
    }

    /// Adds a bond with its half arrow pointing `from → to`.
    ///
    /// # Errors
    /// [`BondGraphError::UnknownElement`] for an id of another graph,
    /// [`BondGraphError::SelfBond`] when `from == to`.
    pub fn bond(&mut self, from: ElementId, to: ElementId) -> Result<BondId, BondGraphError> {
        let count = self.elements.len();
        for id in [from, to] {
            if id.0 >= count {
                return Err(BondGraphError::UnknownElement { index: id.0, count });
            }
        }
        if from == to {
            return Err(BondGraphError::SelfBond { element: self.elements[from.0].name.clone() });
        }
        let b = self.bonds.len();
        self.bonds.push(Bond { from, to });
        self.elements[from.0].bonds.push(b);
        self.elements[to.0].bonds.push(b);
        Ok(BondId(b))
    }

    /// All elements, indexed by [`ElementId::index`].
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }
    /// One element.
    ///
    /// # Errors
    /// [`BondGraphError::UnknownElement`] for an id of another graph.
    pub fn element(&self, id: ElementId) -> Result<&Element, BondGraphError> {
        self.elements
            .get(id.0)
            .ok_or(BondGraphError::UnknownElement { index: id.0, count: self.elements.len() })
    }
    /// All bonds, indexed by [`BondId::index`].
    pub fn bonds(&self) -> &[Bond] {
        &self.bonds
    }

    /// `+1` if bond `b` points into element `el`, `-1` if it points out.
    pub(crate) fn sign_into(&self, b: usize, el: usize) -> f64 {
        if self.bonds[b].to.0 == el { 1.0 } else { -1.0 }
    }
    /// The element at the other end of bond `b` from `el`.
    pub(crate) fn other_end(&self, b: usize, el: usize) -> usize {
        let bond = self.bonds[b];
        if bond.from.0 == el { bond.to.0 } else { bond.from.0 }
    }

    /// Checks port counts and two-port orientation.
    pub(crate) fn validate(&self) -> Result<(), BondGraphError> {
        for (i, el) in self.elements.iter().enumerate() {
            let n = el.bonds.len();
            let err = |expected| BondGraphError::PortCount {
                element: el.name.clone(),
                kind: el.kind.label(),
                expected,
                found: n,
            };
            match el.kind {
                ElementKind::Se(_)
                | ElementKind::Sf(_)
                | ElementKind::C(_)
                | ElementKind::I(_)
                | ElementKind::R(_) => {
                    if n != 1 {
                        return Err(err("exactly 1"));
                    }
                }
                ElementKind::Tf { .. } | ElementKind::LossyTf { .. } | ElementKind::Gy { .. } => {
                    if n != 2 {
                        return Err(err("exactly 2"));
                    }
                    let ins = el.bonds.iter().filter(|&&b| self.bonds[b].to.0 == i).count();
                    if ins != 1 {
                        return Err(BondGraphError::TwoPortOrientation {
                            element: el.name.clone(),
                        });
                    }
                }
                ElementKind::Zero | ElementKind::One => {
                    if n < 2 {
                        return Err(err("at least 2"));
                    }
                }
            }
        }
        Ok(())
    }

    /// `(in, out)` bonds of a two-port.
    pub(crate) fn two_port_in_out(&self, el: usize) -> (usize, usize) {
        let bs = &self.elements[el].bonds;
        if self.bonds[bs[0]].to.0 == el { (bs[0], bs[1]) } else { (bs[1], bs[0]) }
    }
}

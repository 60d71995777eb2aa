//! The error type of the `bondgraph` crate.

/// Everything that can go wrong while building, analysing or evaluating a
/// bond graph. Variants name the offending element (by its user-given name)
/// or parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BondGraphError {
    /// An element id that does not belong to this graph.
    #[error("element id {index} does not belong to this graph ({count} elements)")]
    UnknownElement {
        /// The offending index.
        index: usize,
        /// Number of elements in the graph.
        count: usize,
    },
    /// A bond from an element to itself.
    #[error("element `{element}`: a bond cannot join an element to itself")]
    SelfBond {
        /// Element name.
        element: String,
    },
    /// A parameter out of its valid range.
    #[error("element `{element}`: parameter `{parameter}` = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Element name.
        element: String,
        /// Parameter name.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// An element with the wrong number of bonds.
    #[error("element `{element}` ({kind}) has {found} bonds, expected {expected}")]
    PortCount {
        /// Element name.
        element: String,
        /// Element kind (`"C"`, `"TF"`, ...).
        kind: &'static str,
        /// Expected number, in words.
        expected: &'static str,
        /// Number found.
        found: usize,
    },
    /// A two-port whose bonds do not run through it (one in, one out).
    #[error("two-port `{element}` needs one bond pointing in and one pointing out (through power)")]
    TwoPortOrientation {
        /// Element name.
        element: String,
    },
    /// The causality constraints cannot all be met (e.g. two effort sources
    /// on one 0-junction).
    #[error("causal conflict at `{element}`: {detail}")]
    CausalConflict {
        /// Element where the conflict was detected.
        element: String,
        /// What clashed.
        detail: String,
    },
    /// A nonlinear R element needs conductance causality (effort in, flow
    /// out) but its law has no inverse.
    #[error(
        "R element `{element}` is in conductance causality but its nonlinear law has no inverse"
    )]
    MissingInverseLaw {
        /// Element name.
        element: String,
    },
    /// A causality the evaluator does not support (documented in
    /// [`crate::model`]).
    #[error("element `{element}`: unsupported: {reason}")]
    Unsupported {
        /// Element name.
        element: String,
        /// What is not supported.
        reason: &'static str,
    },
    /// The Newton solve of an algebraic loop did not converge.
    #[error(
        "algebraic loop did not converge at t = {t} s after {iterations} iterations (residual {residual})"
    )]
    LoopNotConverged {
        /// Time (s).
        t: f64,
        /// Iterations spent.
        iterations: usize,
        /// Largest residual left.
        residual: f64,
    },
    /// The Jacobian of an algebraic loop is singular.
    #[error("algebraic loop is singular at t = {t} s")]
    SingularLoop {
        /// Time (s).
        t: f64,
    },
    /// A state derivative came out NaN or infinite.
    #[error("state derivative {index} is not finite at t = {t} s")]
    NonFiniteDerivative {
        /// Time (s).
        t: f64,
        /// Index of the first non-finite derivative.
        index: usize,
    },
    /// A vector of the wrong length.
    #[error("`{what}` has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Length passed.
        found: usize,
    },
    /// An integration failed.
    #[error(transparent)]
    Ode(#[from] ode::OdeError),
}

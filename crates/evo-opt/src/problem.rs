//! The optimization problem trait and a closure adapter.

use std::convert::Infallible;

use crate::SearchSpace;

/// A minimisation problem.
///
/// `cost` returns `Ok(c)`: lower is better; `f64::INFINITY` marks an infeasible
/// or diverged candidate (the thesis' penalty, §3.3.1 and §5.5) and the run
/// goes on; a NaN cost is treated as `+inf` and counted in the history.
/// `Err(e)` means the evaluation itself is broken (for example a missing data
/// file) and aborts the run with [`crate::EvoOptError::Cost`], which keeps the
/// error as its [`std::error::Error::source`]. Map a simulation that diverges
/// to `Ok(f64::INFINITY)`, not to `Err`.
///
/// The optimizers evaluate candidates in parallel, so `cost` takes `&self`
/// and the problem is `Sync`. For runs that are reproducible whatever the
/// thread count, `cost` must be a pure function of its argument.
pub trait Problem: Sync {
    /// The typed parameter the cost is computed from.
    type Param;
    /// The error of a broken evaluation.
    type Error: std::error::Error + Send + Sync + 'static;

    /// The search space (bounds and discrete sets).
    fn space(&self) -> &SearchSpace;

    /// Builds the parameter from values in problem units, one per variable of
    /// [`Problem::space`], discrete values already resolved.
    fn param(&self, values: &[f64]) -> Self::Param;

    /// Cost of a parameter (lower is better).
    ///
    /// # Errors
    /// Whatever makes the evaluation impossible; see the trait documentation.
    fn cost(&self, param: &Self::Param) -> Result<f64, Self::Error>;

    /// A tag of everything that changes the cost: the problem's kind and its
    /// data (for example a hash of the stride and the model settings).
    ///
    /// A [`crate::Checkpoint`] stores it and a run refuses to resume a
    /// checkpoint whose tag differs
    /// ([`crate::EvoOptError::ProblemTagMismatch`]), so that a changed cost
    /// cannot silently continue an old run. The default is the problem's type
    /// name, which tells problem types apart but not two instances of one
    /// type: a problem built from data should override it, for example with
    /// [`TagHasher`].
    fn tag(&self) -> String {
        std::any::type_name::<Self>().to_owned()
    }
}

/// A 64-bit FNV-1a hash for [`Problem::tag`]: stable across platforms,
/// compiler versions and runs (unlike `std`'s `DefaultHasher`), and exact on
/// floating-point data (it hashes the bits).
///
/// # Example
/// ```
/// use evo_opt::TagHasher;
/// let mut h = TagHasher::new();
/// h.write_str("contact-fit novel");
/// h.write_f64s(&[0.05, -3.0e4]);
/// let tag = h.finish_hex();
/// assert_eq!(tag.len(), 16);
/// let mut again = TagHasher::new();
/// again.write_str("contact-fit novel");
/// again.write_f64s(&[0.05, -3.0e4]);
/// assert_eq!(again.finish_hex(), tag);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TagHasher {
    state: u64,
}

impl Default for TagHasher {
    fn default() -> Self {
        Self::new()
    }
}

impl TagHasher {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// An empty hash.
    #[must_use]
    pub fn new() -> Self {
        Self { state: Self::OFFSET }
    }

    /// Hashes raw bytes.
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.state ^= u64::from(b);
            self.state = self.state.wrapping_mul(Self::PRIME);
        }
    }

    /// Hashes a string and its length (so that `"ab", "c"` and `"a", "bc"` differ).
    pub fn write_str(&mut self, s: &str) {
        self.write_u64(s.len() as u64);
        self.write_bytes(s.as_bytes());
    }

    /// Hashes an integer (little-endian bytes).
    pub fn write_u64(&mut self, x: u64) {
        self.write_bytes(&x.to_le_bytes());
    }

    /// Hashes the bit patterns of a slice and its length.
    pub fn write_f64s(&mut self, xs: &[f64]) {
        self.write_u64(xs.len() as u64);
        for x in xs {
            self.write_u64(x.to_bits());
        }
    }

    /// The hash.
    #[must_use]
    pub fn finish(&self) -> u64 {
        self.state
    }

    /// The hash as 16 lowercase hex digits.
    #[must_use]
    pub fn finish_hex(&self) -> String {
        format!("{:016x}", self.state)
    }
}

/// A [`Problem`] from a search space and a closure over the decoded values.
///
/// # Example
/// ```
/// use evo_opt::{FnProblem, Problem, SearchSpace};
/// let sphere = FnProblem::new(SearchSpace::uniform(3, -5.0, 5.0)?, |x: &[f64]| x.iter().map(|v| v * v).sum());
/// assert_eq!(sphere.cost(&vec![1.0, 2.0, 0.0]), Ok(5.0));
/// # Ok::<(), evo_opt::EvoOptError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FnProblem<F> {
    space: SearchSpace,
    f: F,
    tag: Option<String>,
}

impl<F: Fn(&[f64]) -> f64 + Sync> FnProblem<F> {
    /// Wraps `f`, which receives the decoded values.
    pub fn new(space: SearchSpace, f: F) -> Self {
        Self { space, f, tag: None }
    }

    /// The same problem with `tag` as its [`Problem::tag`] (instead of the
    /// closure's type name).
    #[must_use]
    pub fn with_tag(self, tag: impl Into<String>) -> Self {
        Self { tag: Some(tag.into()), ..self }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for FnProblem<F> {
    type Param = Vec<f64>;
    type Error = Infallible;

    fn space(&self) -> &SearchSpace {
        &self.space
    }

    fn param(&self, values: &[f64]) -> Vec<f64> {
        values.to_vec()
    }

    fn cost(&self, param: &Vec<f64>) -> Result<f64, Infallible> {
        Ok((self.f)(param))
    }

    fn tag(&self) -> String {
        self.tag.clone().unwrap_or_else(|| std::any::type_name::<Self>().to_owned())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FNV-1a 64 reference values (the published test vectors: "" and "a").
    #[test]
    fn tag_hasher_is_fnv1a() {
        assert_eq!(TagHasher::new().finish(), 0xcbf2_9ce4_8422_2325);
        let mut h = TagHasher::new();
        h.write_bytes(b"a");
        assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
        let mut h = TagHasher::new();
        h.write_bytes(b"foobar");
        assert_eq!(h.finish(), 0x8594_4171_f739_67e8);
    }
}

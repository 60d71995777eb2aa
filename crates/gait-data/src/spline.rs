//! Cubic interpolating splines equal to MATLAB's `spline` (not-a-knot end
//! conditions), held in piecewise-polynomial ("pp") form, with derivatives
//! taken by the coefficient-matrix product of thesis §2.1.
//!
//! # The pp form
//! A [`PiecewisePolynomial`] has `m + 1` strictly increasing breaks
//! `b_0 < … < b_m` and one row of four coefficients `[c3, c2, c1, c0]` per
//! piece, highest power first (MATLAB's `pp.coefs` layout):
//!
//! ```text
//! p_i(t) = c3 (t - b_i)^3 + c2 (t - b_i)^2 + c1 (t - b_i) + c0,  b_i <= t < b_{i+1}
//! ```
//!
//! Pieces of lower order (MATLAB builds a straight line for 2 data points and
//! a parabola for 3) are stored with leading zero coefficients, so every
//! polynomial here has four columns and the derivative matrix of §2.1 applies
//! to all of them. Outside `[b_0, b_m]` the first and last pieces are
//! extrapolated, as MATLAB's `ppval` does; the last break belongs to the last
//! piece.
//!
//! # Derivatives (thesis §2.1)
//! "Multiplying this matrix \[of coefficients\] by D yields the coefficients of
//! the first derivative", with
//!
//! ```text
//!     | 0 3 0 0 |
//! D = | 0 0 2 0 |      [c3 c2 c1 c0] · D = [0, 3 c3, 2 c2, c1]
//!     | 0 0 0 1 |
//!     | 0 0 0 0 |
//! ```
//!
//! [`PiecewisePolynomial::derivative`] is exactly this product
//! ([`DERIVATIVE_MATRIX`]); applying it twice gives the acceleration spline.
//!
//! # Example
//! ```
//! use gait_data::spline::spline;
//! # fn main() -> Result<(), gait_data::error::GaitDataError> {
//! let t = [0.0, 0.5, 1.0, 1.5, 2.0];
//! let y: Vec<f64> = t.iter().map(|t| t * t * t).collect();
//! let position = spline(&t, &y)?;
//! let velocity = position.derivative();
//! // A cubic is reproduced exactly by the not-a-knot spline.
//! assert!((position.evaluate(0.7) - 0.343).abs() < 1e-12);
//! assert!((velocity.evaluate(0.7) - 3.0 * 0.49).abs() < 1e-12);
//! # Ok(())
//! # }
//! ```
//!
//! # References
//! - Thesis §2.1 (Cleveland Clinic data processing: MATLAB `spline`, the
//!   derivative coefficient matrix).
//! - C. de Boor, *A Practical Guide to Splines* (Springer, 1978), ch. IV:
//!   the not-a-knot end condition, which MATLAB's `spline` implements.

use crate::error::GaitDataError;

/// The derivative coefficient matrix of thesis §2.1: a row of cubic
/// coefficients `[c3, c2, c1, c0]` times this matrix gives the coefficients
/// of the first derivative, `[0, 3 c3, 2 c2, c1]`.
pub const DERIVATIVE_MATRIX: [[f64; 4]; 4] =
    [[0.0, 3.0, 0.0, 0.0], [0.0, 0.0, 2.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0]];

/// A piecewise cubic polynomial in MATLAB's pp form (see the module docs).
///
/// Built by [`spline`] (or [`PiecewisePolynomial::new`] from explicit
/// breaks and coefficients); differentiated by
/// [`PiecewisePolynomial::derivative`].
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewisePolynomial {
    breaks: Vec<f64>,
    coefficients: Vec<[f64; 4]>,
}

impl PiecewisePolynomial {
    /// A pp form from `breaks` (strictly increasing, at least 2) and one row
    /// `[c3, c2, c1, c0]` per piece (local variable `t - breaks[i]`).
    ///
    /// # Errors
    /// [`GaitDataError::TooFewSamples`] for fewer than 2 breaks,
    /// [`GaitDataError::LengthMismatch`] when there is not exactly one row
    /// per piece, [`GaitDataError::NonFiniteValue`] for a NaN or infinite
    /// break or coefficient and [`GaitDataError::NonIncreasingKnots`] when
    /// the breaks do not strictly increase.
    ///
    /// # Example
    /// ```
    /// use gait_data::spline::PiecewisePolynomial;
    /// # fn main() -> Result<(), gait_data::error::GaitDataError> {
    /// // p(t) = 2 (t - 1) + 5 on [1, 3].
    /// let pp = PiecewisePolynomial::new(vec![1.0, 3.0], vec![[0.0, 0.0, 2.0, 5.0]])?;
    /// assert!((pp.evaluate(2.0) - 7.0).abs() < 1e-15);
    /// # Ok(())
    /// # }
    /// ```
    pub fn new(breaks: Vec<f64>, coefficients: Vec<[f64; 4]>) -> Result<Self, GaitDataError> {
        check_knots("breaks", &breaks, 2)?;
        if coefficients.len() + 1 != breaks.len() {
            return Err(GaitDataError::LengthMismatch {
                what: "coefficients (one row per piece)".into(),
                expected: breaks.len() - 1,
                found: coefficients.len(),
            });
        }
        for (row, coefs) in coefficients.iter().enumerate() {
            if let Some(column) = coefs.iter().position(|c| !c.is_finite()) {
                return Err(GaitDataError::NonFiniteValue {
                    what: "coefficients".into(),
                    index: 4 * row + column,
                    value: coefs[column],
                });
            }
        }
        Ok(Self { breaks, coefficients })
    }

    /// The breaks `b_0 < … < b_m` (s, or whatever unit the abscissa has).
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// The coefficient matrix, one row `[c3, c2, c1, c0]` per piece (the
    /// `(m) x 4` matrix of thesis §2.1; `54 x 4` for the 55-sample CC stride).
    pub fn coefficients(&self) -> &[[f64; 4]] {
        &self.coefficients
    }

    /// Number of polynomial pieces (`breaks().len() - 1`).
    pub fn pieces(&self) -> usize {
        self.coefficients.len()
    }

    /// The interval `[b_0, b_m]` on which the polynomial interpolates.
    pub fn domain(&self) -> (f64, f64) {
        (self.breaks[0], self.breaks[self.breaks.len() - 1])
    }

    /// The first derivative, by the coefficient-matrix product of thesis
    /// §2.1: `coefs · D` with `D` = [`DERIVATIVE_MATRIX`].
    pub fn derivative(&self) -> Self {
        let coefficients = self
            .coefficients
            .iter()
            .map(|row| {
                let mut out = [0.0; 4];
                for (j, out_j) in out.iter_mut().enumerate() {
                    *out_j = (0..4).map(|k| row[k] * DERIVATIVE_MATRIX[k][j]).sum();
                }
                out
            })
            .collect();
        Self { breaks: self.breaks.clone(), coefficients }
    }

    /// Index of the piece that holds `t` (MATLAB `ppval` rule: pieces are
    /// closed on the left, the last break belongs to the last piece, and
    /// points outside the breaks use the first or last piece).
    pub fn piece_index(&self, t: f64) -> usize {
        // Interior breaks b_1 .. b_{m-1}: count how many are <= t.
        let interior = &self.breaks[1..self.breaks.len() - 1];
        interior.partition_point(|&b| b <= t)
    }

    /// The value at `t` (extrapolating outside the breaks). NaN in, NaN out.
    pub fn evaluate(&self, t: f64) -> f64 {
        let i = self.piece_index(t);
        horner(&self.coefficients[i], t - self.breaks[i])
    }

    /// The values at many times `t` (any order).
    pub fn evaluate_many(&self, t: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; t.len()];
        self.evaluate_into(t, &mut out);
        out
    }

    /// Writes the values at `t[k]` into `out[k]`, reusing the piece found
    /// for the previous time when the times are sorted (no search then).
    ///
    /// # Panics
    /// When `t` and `out` differ in length (a programming error).
    pub fn evaluate_into(&self, t: &[f64], out: &mut [f64]) {
        assert_eq!(t.len(), out.len(), "evaluate_into: t and out lengths differ");
        let last = self.pieces() - 1;
        let mut i = 0;
        for (&tk, yk) in t.iter().zip(out.iter_mut()) {
            // Fast path for ascending times: stay or step forward.
            let fits = |i: usize| {
                (i == 0 || tk >= self.breaks[i]) && (i == last || tk < self.breaks[i + 1])
            };
            if !fits(i) {
                i = if i < last && fits(i + 1) { i + 1 } else { self.piece_index(tk) };
            }
            *yk = horner(&self.coefficients[i], tk - self.breaks[i]);
        }
    }
}

/// `c3 h^3 + c2 h^2 + c1 h + c0` by Horner's rule.
fn horner(c: &[f64; 4], h: f64) -> f64 {
    ((c[0] * h + c[1]) * h + c[2]) * h + c[3]
}

/// Checks that `values` has at least `minimum` finite, strictly increasing
/// entries.
fn check_knots(
    parameter: &'static str,
    values: &[f64],
    minimum: usize,
) -> Result<(), GaitDataError> {
    if values.len() < minimum {
        return Err(GaitDataError::TooFewSamples {
            what: parameter.into(),
            required: minimum,
            found: values.len(),
        });
    }
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(GaitDataError::NonFiniteValue {
            what: parameter.into(),
            index,
            value: values[index],
        });
    }
    if let Some(k) = values.windows(2).position(|w| w[1] <= w[0]) {
        return Err(GaitDataError::NonIncreasingKnots {
            what: parameter.into(),
            index: k + 1,
            previous: values[k],
            value: values[k + 1],
        });
    }
    Ok(())
}

/// The cubic spline interpolant of `(x, y)` with MATLAB's `spline` end
/// conditions, in pp form (thesis §2.1).
///
/// - `n >= 4` points: not-a-knot cubic spline (third derivative continuous
///   across the second and the next-to-last data sites); `n - 1` pieces.
/// - `n = 3`: the parabola through the three points, as **one** piece on
///   `[x_0, x_2]` (MATLAB's breaks are `x([1 3])`).
/// - `n = 2`: the straight line, one piece.
///
/// Unlike MATLAB, unsorted sites are an error rather than silently sorted,
/// and NaN data are an error rather than silently dropped: a gait pipeline
/// should fill gaps on purpose (see `gaps`), not here.
///
/// # Errors
/// [`GaitDataError::TooFewSamples`] for fewer than 2 points,
/// [`GaitDataError::LengthMismatch`] when `x` and `y` differ in length,
/// [`GaitDataError::NonFiniteValue`] for a NaN or infinite site or value,
/// [`GaitDataError::NonIncreasingKnots`] when `x` does not strictly
/// increase (the error names the first offending index).
///
/// # Example
/// ```
/// use gait_data::{error::GaitDataError, spline::spline};
/// let err = spline(&[0.0, 1.0, 1.0, 2.0], &[0.0; 4]).unwrap_err();
/// assert!(matches!(err, GaitDataError::NonIncreasingKnots { index: 2, .. }));
/// ```
pub fn spline(x: &[f64], y: &[f64]) -> Result<PiecewisePolynomial, GaitDataError> {
    check_knots("x", x, 2)?;
    if y.len() != x.len() {
        return Err(GaitDataError::LengthMismatch {
            what: "y".into(),
            expected: x.len(),
            found: y.len(),
        });
    }
    if let Some(index) = y.iter().position(|v| !v.is_finite()) {
        return Err(GaitDataError::NonFiniteValue { what: "y".into(), index, value: y[index] });
    }
    let n = x.len();
    let dx: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let divdif: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / dx[i]).collect();

    if n == 2 {
        // The straight line (MATLAB: mkpp(x, [divdif y(1)])).
        return Ok(PiecewisePolynomial {
            breaks: x.to_vec(),
            coefficients: vec![[0.0, 0.0, divdif[0], y[0]]],
        });
    }
    if n == 3 {
        // The parabola through the three points, one piece on [x0, x2].
        let c2 = (divdif[1] - divdif[0]) / (x[2] - x[0]);
        let c1 = divdif[0] - c2 * dx[0];
        return Ok(PiecewisePolynomial {
            breaks: vec![x[0], x[2]],
            coefficients: vec![[0.0, c2, c1, y[0]]],
        });
    }

    // Slopes s_i at the sites from the tridiagonal system (de Boor ch. IV;
    // the same rows as MATLAB's spline.m). Interior rows (i = 1..n-2):
    //   dx_i s_{i-1} + 2 (dx_{i-1} + dx_i) s_i + dx_{i-1} s_{i+1}
    //     = 3 (dx_i divdif_{i-1} + dx_{i-1} divdif_i)
    // Not-a-knot first row:  dx_1 s_0 + x31 s_1 = rhs_0, x31 = x_2 - x_0.
    // Not-a-knot last row:   xn s_{n-2} + dx_{n-3} s_{n-1} = rhs_{n-1}.
    let mut sub = vec![0.0; n]; // sub[i] multiplies s_{i-1} in row i
    let mut diag = vec![0.0; n];
    let mut sup = vec![0.0; n]; // sup[i] multiplies s_{i+1} in row i
    let mut rhs = vec![0.0; n];
    let x31 = x[2] - x[0];
    let xn = x[n - 1] - x[n - 3];
    diag[0] = dx[1];
    sup[0] = x31;
    rhs[0] = ((dx[0] + 2.0 * x31) * dx[1] * divdif[0] + dx[0] * dx[0] * divdif[1]) / x31;
    for i in 1..n - 1 {
        sub[i] = dx[i];
        diag[i] = 2.0 * (dx[i - 1] + dx[i]);
        sup[i] = dx[i - 1];
        rhs[i] = 3.0 * (dx[i] * divdif[i - 1] + dx[i - 1] * divdif[i]);
    }
    sub[n - 1] = xn;
    diag[n - 1] = dx[n - 3];
    rhs[n - 1] = (dx[n - 2] * dx[n - 2] * divdif[n - 3]
        + (2.0 * xn + dx[n - 2]) * dx[n - 3] * divdif[n - 2])
        / xn;
    let slopes = solve_tridiagonal(&sub, &diag, &sup, rhs);

    // Cubic Hermite pieces from values and slopes (MATLAB's pwch).
    let coefficients = (0..n - 1)
        .map(|i| {
            let h = dx[i];
            let dzzdx = (divdif[i] - slopes[i]) / h;
            let dzdxdx = (slopes[i + 1] - divdif[i]) / h;
            [(dzdxdx - dzzdx) / h, 2.0 * dzzdx - dzdxdx, slopes[i], y[i]]
        })
        .collect();
    Ok(PiecewisePolynomial { breaks: x.to_vec(), coefficients })
}

/// Solves a tridiagonal system by Gaussian elimination without pivoting
/// (the Thomas algorithm). For the spline system the pivots stay positive:
/// the first elimination step turns the not-a-knot row pair into a
/// diagonally dominant one (pivot `dx_0 + dx_1`), and the interior rows are
/// strictly diagonally dominant.
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], mut rhs: Vec<f64>) -> Vec<f64> {
    let n = diag.len();
    let mut c_prime = vec![0.0; n];
    let mut pivot = diag[0];
    c_prime[0] = sup[0] / pivot;
    rhs[0] /= pivot;
    for i in 1..n {
        pivot = diag[i] - sub[i] * c_prime[i - 1];
        c_prime[i] = sup[i] / pivot;
        rhs[i] = (rhs[i] - sub[i] * rhs[i - 1]) / pivot;
    }
    for i in (0..n - 1).rev() {
        rhs[i] -= c_prime[i] * rhs[i + 1];
    }
    rhs
}

/// Position, velocity and acceleration splines of one signal, evaluated
/// together (thesis §2.1 and §2.2.4).
#[derive(Debug, Clone, PartialEq)]
pub struct SplineDerivatives {
    /// The interpolating spline of the signal.
    pub position: PiecewisePolynomial,
    /// Its first derivative (`position · D`).
    pub velocity: PiecewisePolynomial,
    /// Its second derivative (`position · D · D`).
    pub acceleration: PiecewisePolynomial,
}

impl SplineDerivatives {
    /// Fits [`spline`] to `(x, y)` and derives velocity and acceleration by
    /// the coefficient-matrix product of thesis §2.1.
    ///
    /// # Errors
    /// Those of [`spline`].
    pub fn fit(x: &[f64], y: &[f64]) -> Result<Self, GaitDataError> {
        let position = spline(x, y)?;
        let velocity = position.derivative();
        let acceleration = velocity.derivative();
        Ok(Self { position, velocity, acceleration })
    }
}

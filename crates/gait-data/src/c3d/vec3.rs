//! Small 3-vector and 3x3-matrix helpers of the C3D reader (lab-frame
//! vectors as `[f64; 3]`, matrices by their columns).

pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(super) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(super) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(super) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub(super) fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

pub(super) fn unit(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| scale(a, 1.0 / n))
}

/// `R v` for a matrix given by its columns.
pub(super) fn mat_vec(cols: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    add(add(scale(cols[0], v[0]), scale(cols[1], v[1])), scale(cols[2], v[2]))
}

/// `Rᵀ v` for a matrix given by its columns.
pub(super) fn mat_t_vec(cols: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [dot(cols[0], v), dot(cols[1], v), dot(cols[2], v)]
}

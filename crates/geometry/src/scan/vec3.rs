//! The few 3-vector operations the scan modules need, on plain `[f64; 3]` like [`Mesh`].
//!
//! [`Mesh`]: crate::mesh::Mesh

pub(crate) type V3 = [f64; 3];

pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// `a / |a|`, or `a` unchanged when it is zero.
pub(crate) fn normalize(a: V3) -> V3 {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { a }
}

/// Two unit vectors completing `a` (unit) to a right-handed orthonormal basis `(e1, e2, a)`.
pub(crate) fn perpendicular_basis(a: V3) -> (V3, V3) {
    let helper = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = normalize(sub(helper, scale(a, dot(helper, a))));
    let e2 = cross(a, e1);
    (e1, e2)
}

/// Twice the area vector of triangle `(p, q, r)`: its direction is the normal.
pub(crate) fn triangle_cross(p: V3, q: V3, r: V3) -> V3 {
    cross(sub(q, p), sub(r, p))
}

//! Plane polygons (closed, vertices in order, no repeated last vertex): area, perimeter and
//! convex clipping, shared by the valve's overlap windows and the gerotor's commutation areas.

/// Shoelace area, positive counter-clockwise.
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    let mut s = 0.0;
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        s += a[0] * b[1] - b[0] * a[1];
    }
    s / 2.0
}

/// Boundary length of a closed polygon.
pub fn perimeter(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .sum()
}

/// Whether a counter-clockwise polygon is convex; the tolerance is relative to the edge
/// lengths, so it holds in any unit.
pub fn is_convex(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    (0..n).all(|i| {
        let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
        let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - b[0], c[1] - b[1]]);
        let cross = u[0] * v[1] - u[1] * v[0];
        cross >= -1e-9 * (u[0].hypot(u[1]) * v[0].hypot(v[1]))
    })
}

/// Sutherland-Hodgman: `subject` (any simple polygon) clipped by the convex counter-clockwise
/// polygon `clip`. Exact for a convex subject, and several times faster than a general boolean.
pub fn clip_convex(subject: &[[f64; 2]], clip: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = subject.to_vec();
    let mut input: Vec<[f64; 2]> = Vec::with_capacity(subject.len() + clip.len());
    let m = clip.len();
    for i in 0..m {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip[i], clip[(i + 1) % m]);
        let side = |p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        // An edge that leaves everything inside cuts nothing: skip the copy.
        if out.iter().all(|&p| side(p) >= 0.0) {
            continue;
        }
        std::mem::swap(&mut out, &mut input);
        out.clear();
        let n = input.len();
        for j in 0..n {
            let (p, q) = (input[j], input[(j + 1) % n]);
            let (sp, sq) = (side(p), side(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                let t = sp / (sp - sq);
                out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_by_hand() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(signed_area(&sq), 1.0);
        let cw: Vec<[f64; 2]> = sq.iter().rev().copied().collect();
        assert_eq!(signed_area(&cw), -1.0);
        assert_eq!(perimeter(&sq), 4.0);
        assert!(is_convex(&sq));
        assert!(!is_convex(&[
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.2],
            [1.0, 2.0]
        ]));
    }

    #[test]
    fn square_overlap_is_exact_and_disjoint_is_empty() {
        let a = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
        let b = [[1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]];
        let c = clip_convex(&a, &b);
        assert!((signed_area(&c) - 1.0).abs() < 1e-12);
        assert!((perimeter(&c) - 4.0).abs() < 1e-12);
        assert!(clip_convex(&a, &[[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]]).len() < 3);
        // a subject inside the clip comes back whole
        let inner = [[1.2, 1.2], [1.5, 1.2], [1.5, 1.5]];
        assert_eq!(clip_convex(&inner, &b), inner.to_vec());
    }
}

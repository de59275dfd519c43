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

/// Whether a closed polygon is simple: no two edges meet except consecutive ones at their
/// shared vertex. An edge that doubles back along its predecessor (a fold: turning by 180°,
/// which [`is_convex`] accepts because the cross product vanishes) counts as a crossing.
/// Edges are swept in order of their lowest x, so the cost is about n·log n for the outlines
/// of valve openings (few edges share an x range with many others).
pub fn is_simple(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    if n < 3 {
        return false;
    }
    let edge = |i: usize| (p[i], p[(i + 1) % n]);
    let mut order: Vec<usize> = (0..n).collect();
    let lo = |i: usize| p[i][0].min(p[(i + 1) % n][0]);
    let hi = |i: usize| p[i][0].max(p[(i + 1) % n][0]);
    order.sort_by(|&a, &b| lo(a).total_cmp(&lo(b)));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let on_segment = |a: [f64; 2], b: [f64; 2], x: [f64; 2]| {
        x[0] >= a[0].min(b[0])
            && x[0] <= a[0].max(b[0])
            && x[1] >= a[1].min(b[1])
            && x[1] <= a[1].max(b[1])
    };
    for (k, &i) in order.iter().enumerate() {
        let (a, b) = edge(i);
        let (zl, zh) = (a[1].min(b[1]), a[1].max(b[1]));
        for &j in &order[k + 1..] {
            if lo(j) > hi(i) {
                break;
            }
            let (c, d) = edge(j);
            if c[1].max(d[1]) < zl || c[1].min(d[1]) > zh {
                continue;
            }
            let adjacent_after = j == (i + 1) % n;
            let adjacent_before = i == (j + 1) % n;
            if adjacent_after || adjacent_before {
                // Consecutive edges share one vertex; they must not run back along each
                // other (collinear and pointing apart from the shared vertex's far side).
                let (u0, shared, w0) = if adjacent_after { (a, b, d) } else { (c, d, b) };
                let (u, w) = (
                    [u0[0] - shared[0], u0[1] - shared[1]],
                    [w0[0] - shared[0], w0[1] - shared[1]],
                );
                let (lu, lw) = (u[0].hypot(u[1]), w[0].hypot(w[1]));
                let c2 = u[0] * w[1] - u[1] * w[0];
                let d2 = u[0] * w[0] + u[1] * w[1];
                if lu > 0.0 && lw > 0.0 && c2.abs() <= 1e-9 * lu * lw && d2 > 0.0 {
                    return false;
                }
                continue;
            }
            let (d1, d2) = (cross(c, d, a), cross(c, d, b));
            let (d3, d4) = (cross(a, b, c), cross(a, b, d));
            if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
                && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
            {
                return false;
            }
            if (d1 == 0.0 && on_segment(c, d, a))
                || (d2 == 0.0 && on_segment(c, d, b))
                || (d3 == 0.0 && on_segment(a, b, c))
                || (d4 == 0.0 && on_segment(a, b, d))
            {
                return false;
            }
        }
    }
    true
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
    #[test]
    fn simple_polygons_and_folds() {
        use super::is_simple;
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(is_simple(&square));
        // A bow tie crosses itself.
        assert!(!is_simple(&[
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, 0.0],
            [0.0, 1.0]
        ]));
        // A spike that runs up the right side and back down over itself (the fold the
        // outline fit once made at a misplaced corner).
        let fold = [
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 0.6],
            [1.0, 0.3],
            [1.0, 1.0],
            [0.0, 1.0],
        ];
        assert!(!is_simple(&fold));
        // A collinear vertex in the middle of a side is simple.
        let mid = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [1.0, 1.0], [0.0, 1.0]];
        assert!(is_simple(&mid));
        // A non-adjacent vertex touching an edge is not.
        let touch = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.0], [0.0, 2.0]];
        assert!(!is_simple(&touch));
    }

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

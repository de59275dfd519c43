//! In-plane denoising of an opening's outline: the polyline where the slicing cylinder cuts
//! the opening's walls, fitted by least squares to a chain of line and arc primitives.
//!
//! Snapping ([`snap_to_interface`](super::snap_to_interface)) removes the radial part of a
//! scan's noise. The rim vertices also move *in the plane* of the interface (their normals
//! are mostly the walls'), by about σ each, and the outline follows them: the most
//! protruding rim vertex then opens an overlap early and a straight edge is ragged by ±σ.
//! The machined edges of a valve are lines and circular arcs (milled sides, drilled holes,
//! slot ends), so the outline is replaced by the best chain of such primitives:
//!
//! 1. **Segmentation** (dynamic programming over the closed polyline, started at its sharpest
//!    corner): each run of consecutive points is a line (total least squares) or an arc
//!    (algebraic circle fit), at cost Σd²/σ² plus a penalty per primitive
//!    (`PENALTY_PER_PARAMETER · ln n` per parameter, the Bayesian information criterion).
//!    Every sum is a difference of prefix sums, so a run costs O(1) and the whole
//!    segmentation O(n²).
//! 2. **Refit** of each run: lines by total least squares, arcs by geometric Gauss–Newton
//!    from the algebraic fit; points beyond `OUTLIER_SIGMAS`·σ of the first fit are left
//!    out of the second (a spike of a defect does not pull the edge).
//! 3. **Outline**: every point is projected onto its primitive, in order along it; where two
//!    primitives meet at an angle (not tangent), their intersection becomes the corner.
//!
//! The **tolerance band** is ±`OUTLIER_SIGMAS`·σ about each primitive: a deviation of the
//! outline smaller than that (and spanning fewer points than a primitive's penalty pays for)
//! is taken as noise. A real feature of the edge that small (a chamfer of a few σ) is lost,
//! which is the resolution of a scan of that noise. A noise-free outline (σ below
//! `SIGMA_FLOOR` of its size) is fitted exactly: its points already lie on lines and arcs
//! and the projection does not move them.

/// Penalty per fitted parameter, in units of ln(number of points) (BIC).
const PENALTY_PER_PARAMETER: f64 = 2.0;
/// Points farther than this many σ from the first fit of their primitive are outliers.
const OUTLIER_SIGMAS: f64 = 4.0;
/// Smallest σ used, relative to the outline's size (noise-free meshes).
const SIGMA_FLOOR: f64 = 1e-6;
/// Two primitives meeting at less than this angle (radians) are tangent: no corner.
const TANGENT_ANGLE: f64 = 0.15;

/// One primitive of a fitted outline (same coordinates as the outline).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Primitive {
    /// The line through `point` along the unit vector `dir`.
    Line {
        /// A point on the line.
        point: [f64; 2],
        /// Unit direction, in the outline's direction of travel.
        dir: [f64; 2],
    },
    /// The circle of `radius` about `centre`.
    Arc {
        /// Centre.
        centre: [f64; 2],
        /// Radius.
        radius: f64,
    },
}

/// A fitted outline.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlineFit {
    /// The denoised closed polygon (same orientation as the input, not repeated at the end).
    pub polygon: Vec<[f64; 2]>,
    /// The primitives, in order along the outline.
    pub primitives: Vec<Primitive>,
    /// RMS distance of the input points from their primitives.
    pub residual_rms: f64,
    /// Input points farther than the tolerance band from their primitive.
    pub outliers: usize,
    /// The noise σ the segmentation used: the larger of the caller's and the outline's own
    /// ([`outline_noise`]).
    pub sigma: f64,
    /// True if the fit moved the outline's area by more than 2σ·perimeter, or its outline
    /// was not simple (a fold or a crossing), and the raw outline was kept instead
    /// (`primitives` is then empty).
    pub fell_back: bool,
    /// Points per independent noise sample along the outline (τ ≥ 1, from the residuals of
    /// a first segmentation); the segmentation's data term was taken at σ²·τ when τ > 1.5.
    pub correlation: f64,
}

/// Prefix sums of 1, x, y, xx, xy, yy, xz, yz, zz (z = x² + y²) over normalised points.
struct Moments {
    s: Vec<[f64; 9]>,
}

impl Moments {
    fn new(q: &[[f64; 2]]) -> Moments {
        let mut s = Vec::with_capacity(q.len() + 1);
        let mut acc = [0.0; 9];
        s.push(acc);
        for p in q {
            let (x, y) = (p[0], p[1]);
            let z = x * x + y * y;
            let t = [1.0, x, y, x * x, x * y, y * y, x * z, y * z, z * z];
            for k in 0..9 {
                acc[k] += t[k];
            }
            s.push(acc);
        }
        Moments { s }
    }

    /// Sums over points a..b (b exclusive).
    fn range(&self, a: usize, b: usize) -> [f64; 9] {
        let mut r = [0.0; 9];
        for (k, v) in r.iter_mut().enumerate() {
            *v = self.s[b][k] - self.s[a][k];
        }
        r
    }
}

/// Sum of squared distances to the total-least-squares line.
fn line_sse(m: &[f64; 9]) -> f64 {
    let n = m[0];
    let (sx, sy) = (m[1], m[2]);
    let sxx = m[3] - sx * sx / n;
    let sxy = m[4] - sx * sy / n;
    let syy = m[5] - sy * sy / n;
    let tr = sxx + syy;
    let disc = ((sxx - syy).powi(2) + 4.0 * sxy * sxy).sqrt();
    ((tr - disc) / 2.0).max(0.0)
}

/// Algebraic (Kåsa) circle: centre, radius and approximate sum of squared distances.
fn circle_kasa(m: &[f64; 9]) -> Option<([f64; 2], f64, f64)> {
    let n = m[0];
    let (sx, sy, sxx, sxy, syy) = (m[1], m[2], m[3], m[4], m[5]);
    let sz = sxx + syy;
    let a = [[sxx, sxy, sx], [sxy, syy, sy], [sx, sy, n]];
    let b = [m[6], m[7], sz];
    let s = solve3(a, [-b[0], -b[1], -b[2]])?;
    let (d, e, f) = (s[0], s[1], s[2]);
    let r2 = (d * d + e * e) / 4.0 - f;
    if !(r2 > 0.0 && r2.is_finite()) {
        return None;
    }
    let sse_alg = (m[8] + s[0] * b[0] + s[1] * b[1] + s[2] * b[2]).max(0.0);
    Some(([-d / 2.0, -e / 2.0], r2.sqrt(), sse_alg / (4.0 * r2)))
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

/// Kind chosen for a run by the segmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Line,
    Arc,
}

/// Fit `poly` (a closed outline, any orientation) to lines and arcs. `sigma` is the noise of
/// the outline points (same unit), e.g. the fitted surface noise of the part.
pub fn fit_outline(poly: &[[f64; 2]], sigma: f64) -> OutlineFit {
    let n = poly.len();
    let identity = || OutlineFit {
        polygon: poly.to_vec(),
        primitives: Vec::new(),
        residual_rms: 0.0,
        outliers: 0,
        sigma: 0.0,
        fell_back: false,
        correlation: 1.0,
    };
    if n < 6 {
        return identity();
    }
    // Normalise: centred, unit size (the prefix sums stay well conditioned).
    let mut c = [0.0, 0.0];
    for p in poly {
        c[0] += p[0] / n as f64;
        c[1] += p[1] / n as f64;
    }
    let size = poly
        .iter()
        .map(|p| (p[0] - c[0]).abs().max((p[1] - c[1]).abs()))
        .fold(0.0, f64::max);
    if size <= 0.0 || !size.is_finite() {
        return identity();
    }
    // The outline's own noise: the surface σ of a part can be far from its rims' in-plane
    // noise (rim vertices move along their normals, which are mostly the walls').
    let own = outline_noise(poly) / size;
    let sig = own.max(sigma / size).max(SIGMA_FLOOR);
    // Start at the sharpest corner so that a primitive rarely straddles the start.
    let start = sharpest_corner(poly);
    let mut q: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let p = poly[(start + k) % n];
            [(p[0] - c[0]) / size, (p[1] - c[1]) / size]
        })
        .collect();
    // Neighbouring points of a dense scan's outline share their noise (the slice crosses
    // several wall triangles around each rim vertex, and all of those crossings follow that
    // vertex), so n points carry only about n/τ independent samples. Weighing each point as
    // if it were independent lets the segmentation pay for a primitive per cluster of
    // points (a fold at a misplaced corner once came of it). So: segment at σ, measure τ
    // from the residuals along the runs found, and when τ is above 1.5 segment again with
    // the data term at σ²·τ (the effective sample size).
    let segment_both = |q: &mut Vec<[f64; 2]>, s: f64| {
        let (mut runs, cost) = segment(q, s);
        if runs.len() >= 2 {
            // The start may have cut a primitive in two (the last and first runs): try
            // again from the first junction found, and keep the cheaper segmentation.
            let shift = runs[0].1;
            let mut r = q.clone();
            r.rotate_left(shift);
            let (runs2, cost2) = segment(&r, s);
            if cost2 < cost {
                *q = r;
                runs = runs2;
            }
        }
        runs
    };
    let q0 = q.clone();
    let mut runs = segment_both(&mut q, sig);
    let tau = residual_correlation(&q, &runs, sig);
    if tau > 1.5 {
        q = q0;
        runs = segment_both(&mut q, sig * tau.sqrt());
    }
    // Refit every run, project its points, join the primitives.
    let mut prims: Vec<Primitive> = Vec::with_capacity(runs.len());
    let mut projected: Vec<Vec<[f64; 2]>> = Vec::with_capacity(runs.len());
    let mut sse = 0.0;
    let mut outliers = 0;
    for &(a, b, kind) in &runs {
        let pts = &q[a..b];
        let (prim, out) = refit(pts, kind, sig);
        outliers += out;
        sse += pts.iter().map(|p| distance(&prim, *p).powi(2)).sum::<f64>();
        projected.push(project_in_order(&prim, pts));
        prims.push(prim);
    }
    let m = prims.len();
    // corners[k]: where primitive k hands over to primitive k + 1.
    let corners: Vec<Option<[f64; 2]>> = (0..m)
        .map(|k| {
            let next = (k + 1) % m;
            if m < 2 {
                return None;
            }
            corner(
                &prims[k],
                &prims[next],
                &projected[k],
                &projected[next],
                sig,
            )
        })
        .collect();
    let mut ring: Vec<[f64; 2]> = Vec::with_capacity(n + runs.len());
    for k in 0..m {
        let mut pts = projected[k].clone();
        let before = corners[(k + m - 1) % m];
        if let Some(x) = before {
            trim_before(&prims[k], &mut pts, x, 8.0 * sig);
            ring.push(x);
        }
        if let Some(x) = corners[k] {
            trim_after(&prims[k], &mut pts, x, 8.0 * sig);
        }
        ring.extend(pts);
    }
    // A fit that moves the outline as a whole by more than 2σ (its area by more than
    // 2σ·perimeter), or that curls (total turning not one turn), has gone wrong (a
    // primitive across a feature, a corner misplaced): the raw outline is kept, noisy but
    // not wrong.
    let area = |p: &[[f64; 2]]| crate::polygon::signed_area(p);
    let perim = crate::polygon::perimeter(&q);
    if (area(&ring) - area(&q)).abs() > 2.0 * sig * perim
        || ring.len() < 3
        || !crate::polygon::is_simple(&ring)
        || (turning(&ring).abs() - std::f64::consts::TAU).abs() > 0.5
    {
        let mut f = identity();
        f.sigma = sig * size;
        f.fell_back = true;
        f.correlation = tau;
        return f;
    }
    // Back to the input's coordinates and starting point.
    let polygon: Vec<[f64; 2]> = ring
        .iter()
        .map(|p| [p[0] * size + c[0], p[1] * size + c[1]])
        .collect();
    let primitives = prims
        .iter()
        .map(|p| match *p {
            Primitive::Line { point, dir } => Primitive::Line {
                point: [point[0] * size + c[0], point[1] * size + c[1]],
                dir,
            },
            Primitive::Arc { centre, radius } => Primitive::Arc {
                centre: [centre[0] * size + c[0], centre[1] * size + c[1]],
                radius: radius * size,
            },
        })
        .collect();
    OutlineFit {
        polygon,
        primitives,
        residual_rms: (sse / n as f64).sqrt() * size,
        outliers,
        sigma: sig * size,
        fell_back: false,
        correlation: tau,
    }
}

/// Robust in-plane noise of a closed outline's points: 1.4826·MAD of each point's signed
/// distance from the chord between the points three places before and after it, over √1.5 (the chord's own ends are noisy
/// too). The MAD is taken about the median, so a constant curvature (a hole's) cancels,
/// and the few corners do not move it.
pub fn outline_noise(p: &[[f64; 2]]) -> f64 {
    const STRIDE: usize = 3;
    let n = p.len();
    if n < 4 * STRIDE {
        return 0.0;
    }
    let mut h: Vec<f64> = (0..n)
        .map(|i| {
            // Neighbours STRIDE points away: the crossings of a wall's triangle pair both
            // follow the same rim vertex, so adjacent points share their noise.
            let (a, b, c) = (p[(i + n - STRIDE) % n], p[i], p[(i + STRIDE) % n]);
            let u = [c[0] - a[0], c[1] - a[1]];
            let l = u[0].hypot(u[1]);
            if l == 0.0 {
                return 0.0;
            }
            ((b[0] - a[0]) * u[1] - (b[1] - a[1]) * u[0]) / l
        })
        .collect();
    h.sort_by(f64::total_cmp);
    let med = h[n / 2];
    let mut dev: Vec<f64> = h.iter().map(|x| (x - med).abs()).collect();
    dev.sort_by(f64::total_cmp);
    1.4826 * dev[n / 2] / 1.5f64.sqrt()
}

/// How many consecutive outline points share one noise sample: the integrated
/// autocorrelation time τ = 1 + 2·Σρ_k of the signed residuals of the points from the
/// primitives of a first segmentation (lags 1 to 10, summed up to the first lag whose
/// correlation is not positive), at least 1. Only pairs within one run count, the 3 points
/// at each end of a run (near corners) are left out, and residuals beyond 4σ are clipped.
fn residual_correlation(q: &[[f64; 2]], runs: &[(usize, usize, Kind)], sig: f64) -> f64 {
    const MAX_LAG: usize = 10;
    const END: usize = 3;
    let mut res: Vec<Vec<f64>> = Vec::new();
    for &(a, b, kind) in runs {
        if b - a < 2 * END + MAX_LAG + 2 {
            continue;
        }
        let pts = &q[a..b];
        let prim = fit_kind(pts, kind);
        res.push(
            pts[END..pts.len() - END]
                .iter()
                .map(|p| signed_distance(&prim, *p).clamp(-4.0 * sig, 4.0 * sig))
                .collect(),
        );
    }
    let var_n: f64 = res.iter().flatten().map(|x| x * x).sum();
    let count = res.iter().map(|r| r.len()).sum::<usize>();
    if count < 40 || var_n <= 0.0 {
        return 1.0;
    }
    let var = var_n / count as f64;
    let mut tau = 1.0;
    for k in 1..=MAX_LAG {
        let (mut sum, mut pairs) = (0.0, 0usize);
        for r in &res {
            for i in 0..r.len().saturating_sub(k) {
                sum += r[i] * r[i + k];
                pairs += 1;
            }
        }
        if pairs == 0 {
            break;
        }
        let rho = sum / pairs as f64 / var;
        if rho <= 0.0 {
            break;
        }
        tau += 2.0 * rho;
    }
    tau
}

/// Total turning of a closed polygon, radians (±2π for a simple one); zero-length edges
/// are skipped.
fn turning(p: &[[f64; 2]]) -> f64 {
    let mut e: Vec<[f64; 2]> = Vec::with_capacity(p.len());
    let n = p.len();
    for i in 0..n {
        let (a, b) = (p[i], p[(i + 1) % n]);
        let d = [b[0] - a[0], b[1] - a[1]];
        if d[0] != 0.0 || d[1] != 0.0 {
            e.push(d);
        }
    }
    let m = e.len();
    (0..m)
        .map(|i| {
            let (u, v) = (e[i], e[(i + 1) % m]);
            (u[0] * v[1] - u[1] * v[0]).atan2(u[0] * v[0] + u[1] * v[1])
        })
        .sum()
}

/// Index of the point where the outline turns most, measured over a few points each side.
fn sharpest_corner(p: &[[f64; 2]]) -> usize {
    let n = p.len();
    let w = (n / 40).clamp(2, 8);
    let mut best = (0, -1.0);
    for i in 0..n {
        let a = p[(i + n - w) % n];
        let b = p[i];
        let c = p[(i + w) % n];
        let u = [b[0] - a[0], b[1] - a[1]];
        let v = [c[0] - b[0], c[1] - b[1]];
        let turn = (u[0] * v[1] - u[1] * v[0])
            .atan2(u[0] * v[0] + u[1] * v[1])
            .abs();
        if turn > best.1 {
            best = (i, turn);
        }
    }
    best.0
}

/// Most points the segmentation looks at: a longer outline is segmented on every k-th
/// point (each standing for its k − 1 neighbours, so σ shrinks by √k) and the runs are
/// refitted on all points; the dynamic programme stays O(MAX_SEGMENTED²).
const MAX_SEGMENTED: usize = 600;

/// Optimal partition of the points 0..n into runs, each a line or an arc (decimated first
/// when the outline has more than [`MAX_SEGMENTED`] points).
fn segment(q: &[[f64; 2]], sig: f64) -> (Vec<(usize, usize, Kind)>, f64) {
    let n = q.len();
    if n <= MAX_SEGMENTED {
        return segment_all(q, sig);
    }
    let k = n.div_ceil(MAX_SEGMENTED);
    // Each kept point is the mean of its k neighbours (noise σ/√k).
    let m = n / k;
    let means: Vec<[f64; 2]> = (0..m)
        .map(|j| {
            let pts = &q[j * k..((j + 1) * k).min(n)];
            let w = pts.len() as f64;
            let s = pts
                .iter()
                .fold([0.0, 0.0], |a, p| [a[0] + p[0], a[1] + p[1]]);
            [s[0] / w, s[1] / w]
        })
        .collect();
    let (runs, cost) = segment_all(&means, sig / (k as f64).sqrt());
    let last = runs.len() - 1;
    let runs = runs
        .into_iter()
        .enumerate()
        .map(|(i, (a, b, kind))| (a * k, if i == last { n } else { b * k }, kind))
        .collect();
    (runs, cost)
}

fn segment_all(q: &[[f64; 2]], sig: f64) -> (Vec<(usize, usize, Kind)>, f64) {
    let n = q.len();
    let mom = Moments::new(q);
    let ln = (n as f64).ln().max(1.0);
    // A line has 2 parameters, an arc 3; each run also has its end point.
    let pen_line = 3.0 * PENALTY_PER_PARAMETER * ln;
    let pen_arc = 4.0 * PENALTY_PER_PARAMETER * ln;
    let s2 = sig * sig;
    let mut best = vec![f64::INFINITY; n + 1];
    let mut from = vec![(0usize, Kind::Line); n + 1];
    best[0] = 0.0;
    for b in 2..=n {
        for a in 0..=b - 2 {
            if !best[a].is_finite() {
                continue;
            }
            let m = mom.range(a, b);
            let mut cost = best[a] + line_sse(&m) / s2 + pen_line;
            let mut kind = Kind::Line;
            if b - a >= 5
                && let Some((_, r, sse)) = circle_kasa(&m)
                && r < 50.0
            {
                let c = best[a] + sse / s2 + pen_arc;
                if c < cost {
                    cost = c;
                    kind = Kind::Arc;
                }
            }
            if cost < best[b] {
                best[b] = cost;
                from[b] = (a, kind);
            }
        }
    }
    let mut runs = Vec::new();
    let mut b = n;
    while b > 0 {
        let (a, kind) = from[b];
        runs.push((a, b, kind));
        b = a;
    }
    runs.reverse();
    (runs, best[n])
}

/// Signed distance: left of a line's direction positive, outside an arc positive.
fn signed_distance(p: &Primitive, x: [f64; 2]) -> f64 {
    match *p {
        Primitive::Line { point, dir } => (x[0] - point[0]) * dir[1] - (x[1] - point[1]) * dir[0],
        Primitive::Arc { centre, radius } => (x[0] - centre[0]).hypot(x[1] - centre[1]) - radius,
    }
}

fn distance(p: &Primitive, x: [f64; 2]) -> f64 {
    signed_distance(p, x).abs()
}

/// Line or arc through `pts`; returns it and the number of outliers left out of the refit.
fn refit(pts: &[[f64; 2]], kind: Kind, sig: f64) -> (Primitive, usize) {
    let first = fit_kind(pts, kind);
    let kept: Vec<[f64; 2]> = pts
        .iter()
        .copied()
        .filter(|&p| distance(&first, p) <= OUTLIER_SIGMAS * sig)
        .collect();
    let out = pts.len() - kept.len();
    if out == 0 || kept.len() < pts.len() / 2 || kept.len() < 3 {
        return (first, 0);
    }
    (fit_kind_directed(&kept, kind, pts), out)
}

fn fit_kind(pts: &[[f64; 2]], kind: Kind) -> Primitive {
    fit_kind_directed(pts, kind, pts)
}

/// Fit `pts`; a line's direction follows the travel from `travel`'s first to last point.
fn fit_kind_directed(pts: &[[f64; 2]], kind: Kind, travel: &[[f64; 2]]) -> Primitive {
    let line = || {
        let n = pts.len() as f64;
        let (mut cx, mut cy) = (0.0, 0.0);
        for p in pts {
            cx += p[0] / n;
            cy += p[1] / n;
        }
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in pts {
            let (x, y) = (p[0] - cx, p[1] - cy);
            sxx += x * x;
            sxy += x * y;
            syy += y * y;
        }
        // Major axis of the scatter.
        let ang = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        let mut dir = [ang.cos(), ang.sin()];
        let (f, l) = (travel[0], travel[travel.len() - 1]);
        if (l[0] - f[0]) * dir[0] + (l[1] - f[1]) * dir[1] < 0.0 {
            dir = [-dir[0], -dir[1]];
        }
        Primitive::Line {
            point: [cx, cy],
            dir,
        }
    };
    if kind == Kind::Line {
        return line();
    }
    let mom = Moments::new(pts);
    let Some((mut c, mut r, _)) = circle_kasa(&mom.range(0, pts.len())) else {
        return line();
    };
    // Geometric Gauss–Newton (the algebraic fit is biased on short noisy arcs).
    for _ in 0..8 {
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        for p in pts {
            let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
            let d = dx.hypot(dy);
            if d == 0.0 {
                continue;
            }
            let res = d - r;
            let j = [-dx / d, -dy / d, -1.0];
            for a in 0..3 {
                jtr[a] += j[a] * res;
                for b in 0..3 {
                    jtj[a][b] += j[a] * j[b];
                }
            }
        }
        let Some(step) = solve3(jtj, [-jtr[0], -jtr[1], -jtr[2]]) else {
            break;
        };
        c = [c[0] + step[0], c[1] + step[1]];
        r += step[2];
        if step.iter().map(|s| s.abs()).fold(0.0, f64::max) < 1e-12 {
            break;
        }
    }
    if !(r > 0.0 && r.is_finite()) {
        return line();
    }
    Primitive::Arc {
        centre: c,
        radius: r,
    }
}

/// Parameter of `x` along the primitive (arc length for a line, angle for an arc).
fn parameter(p: &Primitive, x: [f64; 2]) -> f64 {
    match *p {
        Primitive::Line { point, dir } => (x[0] - point[0]) * dir[0] + (x[1] - point[1]) * dir[1],
        Primitive::Arc { centre, .. } => (x[1] - centre[1]).atan2(x[0] - centre[0]),
    }
}

fn project(p: &Primitive, x: [f64; 2]) -> [f64; 2] {
    match *p {
        Primitive::Line { point, dir } => {
            let t = parameter(p, x);
            [point[0] + t * dir[0], point[1] + t * dir[1]]
        }
        Primitive::Arc { centre, radius } => {
            let (dx, dy) = (x[0] - centre[0], x[1] - centre[1]);
            let d = dx.hypot(dy);
            if d == 0.0 {
                return x;
            }
            [centre[0] + dx / d * radius, centre[1] + dy / d * radius]
        }
    }
}

/// The points projected onto the primitive, sorted along the direction of travel (noise
/// can swap neighbours; the outline must not fold back).
fn project_in_order(p: &Primitive, pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut t: Vec<(f64, [f64; 2])> = Vec::with_capacity(pts.len());
    match *p {
        Primitive::Line { .. } => {
            for &x in pts {
                t.push((parameter(p, x), project(p, x)));
            }
            t.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        Primitive::Arc { .. } => {
            // Unwrapped angles, then the sense of travel from the majority of steps.
            let mut prev = parameter(p, pts[0]);
            let mut acc = prev;
            for &x in pts {
                let a = parameter(p, x);
                let mut d = a - prev;
                d -= std::f64::consts::TAU * (d / std::f64::consts::TAU).round();
                acc += d;
                prev = a;
                t.push((acc, project(p, x)));
            }
            let up = t.windows(2).filter(|w| w[1].0 > w[0].0).count();
            let sense = if 2 * up >= t.len().saturating_sub(1) {
                1.0
            } else {
                -1.0
            };
            t.sort_by(|a, b| (sense * a.0).total_cmp(&(sense * b.0)));
        }
    }
    t.into_iter().map(|(_, x)| x).collect()
}

/// Unit tangent of the primitive at `x`, in the direction of travel given by `pts`.
fn tangent(p: &Primitive, x: [f64; 2], pts: &[[f64; 2]]) -> [f64; 2] {
    let t = match *p {
        Primitive::Line { dir, .. } => dir,
        Primitive::Arc { centre, .. } => {
            let (dx, dy) = (x[0] - centre[0], x[1] - centre[1]);
            let d = dx.hypot(dy).max(1e-300);
            [-dy / d, dx / d]
        }
    };
    if pts.len() >= 2 {
        let (f, l) = (pts[0], pts[pts.len() - 1]);
        // Local travel near x: from the nearer end's neighbour.
        let chord = [l[0] - f[0], l[1] - f[1]];
        let along = chord[0] * t[0] + chord[1] * t[1];
        if along < 0.0 {
            return [-t[0], -t[1]];
        }
    }
    t
}

/// Intersections of two primitives.
fn intersections(a: &Primitive, b: &Primitive) -> Vec<[f64; 2]> {
    match (*a, *b) {
        (Primitive::Line { point: p, dir: u }, Primitive::Line { point: q, dir: v }) => {
            let den = u[0] * v[1] - u[1] * v[0];
            if den.abs() < 1e-12 {
                return Vec::new();
            }
            let t = ((q[0] - p[0]) * v[1] - (q[1] - p[1]) * v[0]) / den;
            vec![[p[0] + t * u[0], p[1] + t * u[1]]]
        }
        (Primitive::Line { point, dir }, Primitive::Arc { centre, radius })
        | (Primitive::Arc { centre, radius }, Primitive::Line { point, dir }) => {
            let f = [point[0] - centre[0], point[1] - centre[1]];
            let b = f[0] * dir[0] + f[1] * dir[1];
            let c = f[0] * f[0] + f[1] * f[1] - radius * radius;
            let disc = b * b - c;
            if disc < 0.0 {
                return Vec::new();
            }
            let s = disc.sqrt();
            [-b - s, -b + s]
                .iter()
                .map(|t| [point[0] + t * dir[0], point[1] + t * dir[1]])
                .collect()
        }
        (
            Primitive::Arc {
                centre: c0,
                radius: r0,
            },
            Primitive::Arc {
                centre: c1,
                radius: r1,
            },
        ) => {
            let d = (c1[0] - c0[0]).hypot(c1[1] - c0[1]);
            if d == 0.0 || d > r0 + r1 || d < (r0 - r1).abs() {
                return Vec::new();
            }
            let a = (r0 * r0 - r1 * r1 + d * d) / (2.0 * d);
            let h = (r0 * r0 - a * a).max(0.0).sqrt();
            let e = [(c1[0] - c0[0]) / d, (c1[1] - c0[1]) / d];
            let m = [c0[0] + a * e[0], c0[1] + a * e[1]];
            vec![
                [m[0] - h * e[1], m[1] + h * e[0]],
                [m[0] + h * e[1], m[1] - h * e[0]],
            ]
        }
    }
}

/// The corner where primitive `a` (points `pa`) hands over to `b` (points `pb`), if they
/// meet at an angle near the hand-over.
fn corner(
    a: &Primitive,
    b: &Primitive,
    pa: &[[f64; 2]],
    pb: &[[f64; 2]],
    sig: f64,
) -> Option<[f64; 2]> {
    let (ea, sb) = (*pa.last()?, *pb.first()?);
    let mid = [(ea[0] + sb[0]) / 2.0, (ea[1] + sb[1]) / 2.0];
    let gap = (ea[0] - sb[0]).hypot(ea[1] - sb[1]);
    let x = intersections(a, b).into_iter().min_by(|p, q| {
        let dp = (p[0] - mid[0]).hypot(p[1] - mid[1]);
        let dq = (q[0] - mid[0]).hypot(q[1] - mid[1]);
        dp.total_cmp(&dq)
    })?;
    if (x[0] - mid[0]).hypot(x[1] - mid[1]) > 2.0 * gap + 6.0 * sig {
        return None;
    }
    let (ta, tb) = (tangent(a, x, pa), tangent(b, x, pb));
    let turn = (ta[0] * tb[1] - ta[1] * tb[0])
        .atan2(ta[0] * tb[0] + ta[1] * tb[1])
        .abs();
    (turn > TANGENT_ANGLE).then_some(x)
}

/// Drop the first points of a run that lie before the corner `x` along the run (noise
/// pushes the last few points of a side past the corner; only points within `reach` of it
/// are looked at).
fn trim_before(p: &Primitive, pts: &mut Vec<[f64; 2]>, x: [f64; 2], reach: f64) {
    let t = tangent(p, x, pts);
    let k = pts
        .iter()
        .take_while(|q| {
            (q[0] - x[0]).hypot(q[1] - x[1]) <= reach
                && (q[0] - x[0]) * t[0] + (q[1] - x[1]) * t[1] <= 0.0
        })
        .count();
    pts.drain(..k.min(pts.len().saturating_sub(1)));
}

/// Drop the last points of a run that lie beyond the corner `x` along the run.
fn trim_after(p: &Primitive, pts: &mut Vec<[f64; 2]>, x: [f64; 2], reach: f64) {
    let t = tangent(p, x, pts);
    let k = pts
        .iter()
        .rev()
        .take_while(|q| {
            (q[0] - x[0]).hypot(q[1] - x[1]) <= reach
                && (q[0] - x[0]) * t[0] + (q[1] - x[1]) * t[1] >= 0.0
        })
        .count();
    let keep = pts.len().saturating_sub(k).max(1);
    pts.truncate(keep);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polygon::signed_area;
    use crate::scan::prng::SplitMix64;

    fn rect(w: f64, h: f64, step: f64) -> Vec<[f64; 2]> {
        let mut p = Vec::new();
        let side = |p: &mut Vec<[f64; 2]>, a: [f64; 2], b: [f64; 2]| {
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            let n = (l / step).ceil() as usize;
            for k in 0..n {
                let t = k as f64 / n as f64;
                p.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        };
        side(&mut p, [0.0, 0.0], [w, 0.0]);
        side(&mut p, [w, 0.0], [w, h]);
        side(&mut p, [w, h], [0.0, h]);
        side(&mut p, [0.0, h], [0.0, 0.0]);
        p
    }

    fn circle(r: f64, n: usize) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                [1.0 + r * t.cos(), 2.0 + r * t.sin()]
            })
            .collect()
    }

    fn noisy(p: &[[f64; 2]], sigma: f64, seed: u64) -> Vec<[f64; 2]> {
        let mut g = SplitMix64::new(seed);
        p.iter()
            .map(|q| [q[0] + sigma * g.normal(), q[1] + sigma * g.normal()])
            .collect()
    }

    #[test]
    fn noise_free_outlines_are_left_as_they_are() {
        for p in [rect(3.0, 1.0, 0.1), circle(1.25, 80)] {
            let f = fit_outline(&p, 0.0);
            let (a0, a1) = (signed_area(&p), signed_area(&f.polygon));
            assert!((a1 - a0).abs() < 1e-9 * a0.abs(), "{a0} {a1}");
            for q in &p {
                let d = f
                    .polygon
                    .iter()
                    .map(|x| (x[0] - q[0]).hypot(x[1] - q[1]))
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 1e-9, "{d}");
            }
        }
        assert_eq!(fit_outline(&rect(3.0, 1.0, 0.1), 0.0).primitives.len(), 4);
        assert_eq!(fit_outline(&circle(1.25, 80), 0.0).primitives.len(), 1);
    }

    /// A dense scan's outline: clusters of 7 consecutive points share one noise sample (the
    /// slice's crossings around one rim vertex). Counted as independent points, clusters pay
    /// for primitives of their own; with the correlation measured, the slot's four sides come
    /// back as four lines and the outline stays simple.
    #[test]
    fn clustered_noise_is_counted_once_per_cluster() {
        // A 4.4 × 3.1 mm slot, points every 12 µm, σ = 20 µm shared by runs of 7 points.
        let clean = rect(4.4, 3.1, 0.012);
        let mut g = SplitMix64::new(11);
        let mut shared = [0.0, 0.0];
        let p: Vec<[f64; 2]> = clean
            .iter()
            .enumerate()
            .map(|(i, q)| {
                if i % 7 == 0 {
                    shared = [0.020 * g.normal(), 0.020 * g.normal()];
                }
                [q[0] + shared[0], q[1] + shared[1]]
            })
            .collect();
        let f = fit_outline(&p, 0.020);
        println!(
            "τ {:.2}, {} primitives, raw kept {}",
            f.correlation,
            f.primitives.len(),
            f.fell_back
        );
        assert!(f.correlation > 3.0, "τ {}", f.correlation);
        assert!(!f.fell_back);
        assert_eq!(f.primitives.len(), 4, "{:?}", f.primitives);
        assert!(crate::polygon::is_simple(&f.polygon));
        let (a0, a1) = (signed_area(&clean), signed_area(&f.polygon));
        assert!((a1 - a0).abs() < 0.05, "{a0} {a1}");
    }

    #[test]
    fn a_noisy_rectangle_gets_its_corners_and_area_back() {
        // 3 × 1 mm, points every 0.1 mm, σ = 20 µm in the plane.
        let clean = rect(3.0, 1.0, 0.1);
        let p = noisy(&clean, 0.02, 5);
        let f = fit_outline(&p, 0.02);
        assert_eq!(f.primitives.len(), 4, "{:?}", f.primitives);
        // The area is linear in the edge offsets, so the fit cannot beat the noise's own
        // average over each side: σ/√(points) per side, about 0.018 mm² here.
        let fit_err = (signed_area(&f.polygon) - 3.0).abs();
        assert!(fit_err < 0.04, "{fit_err}");
        for c in [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [0.0, 1.0]] {
            let d = f
                .polygon
                .iter()
                .map(|x| (x[0] - c[0]).hypot(x[1] - c[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 0.03, "corner {c:?} at {d}");
        }
        // The extreme point (what times an overlap) moves far less than the noise's.
        let max_x = |q: &[[f64; 2]]| q.iter().map(|x| x[0]).fold(f64::MIN, f64::max);
        let (fit_x, raw_x) = ((max_x(&f.polygon) - 3.0).abs(), (max_x(&p) - 3.0).abs());
        assert!(fit_x < 0.025 && fit_x < raw_x, "{fit_x} vs raw {raw_x}");
    }

    #[test]
    fn a_long_outline_is_segmented_on_a_decimated_copy() {
        // 8 000 points (more than MAX_SEGMENTED): still four sides, found quickly.
        let clean = rect(3.0, 1.0, 0.001);
        assert!(clean.len() > 4 * MAX_SEGMENTED);
        let p = noisy(&clean, 0.02, 11);
        let t = std::time::Instant::now();
        let f = fit_outline(&p, 0.02);
        assert_eq!(f.primitives.len(), 4, "{:?}", f.primitives);
        assert!((signed_area(&f.polygon) - 3.0).abs() < 0.01);
        assert!(t.elapsed().as_secs_f64() < 2.0);
    }

    #[test]
    fn a_noisy_circle_is_one_arc_near_the_true_one() {
        let clean = circle(0.4, 46);
        let p = noisy(&clean, 0.02, 9);
        let f = fit_outline(&p, 0.02);
        assert_eq!(f.primitives.len(), 1, "{:?}", f.primitives);
        let Primitive::Arc { centre, radius } = f.primitives[0] else {
            panic!("{:?}", f.primitives[0]);
        };
        assert!(
            (centre[0] - 1.0).hypot(centre[1] - 2.0) < 0.012,
            "{centre:?}"
        );
        assert!((radius - 0.4).abs() < 0.01, "{radius}");
        assert!((f.residual_rms - 0.02).abs() < 0.008, "{}", f.residual_rms);
    }
}

//! The openings of a part at the spool-sleeve interface: closed loops where a cylinder
//! r = s (just inside the part's wall) cuts the mesh, unrolled to the plane
//! (x = R·θ, z) with R the manifest's interface radius.
//!
//! Each edge crossing is computed from the edge's endpoints in index order and keyed by the
//! edge, so the two triangles sharing an edge produce the same point and segments chain into
//! loops by key, with no coordinate tolerance. Loops that wind around the axis are the part's
//! ends (or annular grooves) and are not openings. Using θ (not arc length at s) for x makes a
//! radial wall give the same footprint at any slice radius.

use crate::error::{GeometryError, Result};
use crate::mesh::Mesh;
use crate::polygon::{perimeter, signed_area};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};
use std::path::Path;

/// A closed polygon in the unrolled plane (x = R·θ, z), metres, counter-clockwise.
#[derive(Debug, Clone, PartialEq)]
pub struct Opening {
    /// Vertices, counter-clockwise, not repeated at the end.
    pub polygon: Vec<[f64; 2]>,
    /// Bounding box: (x_min, z_min, x_max, z_max).
    pub bbox: [f64; 4],
    /// Area, m².
    pub area: f64,
    /// Perimeter, m.
    pub perimeter: f64,
}

impl Opening {
    /// Build from a closed polygon (either orientation).
    pub fn new(mut polygon: Vec<[f64; 2]>) -> Opening {
        let a = signed_area(&polygon);
        if a < 0.0 {
            polygon.reverse();
        }
        let mut bbox = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &polygon {
            bbox[0] = bbox[0].min(p[0]);
            bbox[1] = bbox[1].min(p[1]);
            bbox[2] = bbox[2].max(p[0]);
            bbox[3] = bbox[3].max(p[1]);
        }
        let perimeter = perimeter(&polygon);
        Opening {
            polygon,
            bbox,
            area: a.abs(),
            perimeter,
        }
    }

    /// Centre of the bounding box (x, z).
    pub fn centre(&self) -> [f64; 2] {
        [
            (self.bbox[0] + self.bbox[2]) / 2.0,
            (self.bbox[1] + self.bbox[3]) / 2.0,
        ]
    }
}

/// Key of a crossing: the edge (lower, higher vertex index) and which root along it.
type Key = (u32, u32, u8);

/// The slice of a mesh by the cylinder r = `s`, as loops of 3D points.
struct Slice {
    loops: Vec<Vec<[f64; 3]>>,
}

/// Crossings of the edge a→b (a < b) with the cylinder: 0, 1 or 2 parameters in (0, 1).
fn edge_roots(pa: [f64; 3], pb: [f64; 3], s2: f64) -> ([f64; 2], usize) {
    let d = [pb[0] - pa[0], pb[1] - pa[1]];
    let a = d[0] * d[0] + d[1] * d[1];
    if a == 0.0 {
        return ([0.0; 2], 0);
    }
    let b = 2.0 * (pa[0] * d[0] + pa[1] * d[1]);
    let c = pa[0] * pa[0] + pa[1] * pa[1] - s2;
    let disc = b * b - 4.0 * a * c;
    if disc <= 0.0 {
        return ([0.0; 2], 0);
    }
    let sq = disc.sqrt();
    // Numerically stable roots.
    let q = -0.5 * (b + b.signum() * sq);
    let (mut t1, mut t2) = (q / a, if q != 0.0 { c / q } else { -b / (2.0 * a) });
    if t1 > t2 {
        std::mem::swap(&mut t1, &mut t2);
    }
    let mut out = [0.0; 2];
    let mut n = 0;
    for t in [t1, t2] {
        if t > 0.0 && t < 1.0 {
            out[n] = t;
            n += 1;
        }
    }
    (out, n)
}

fn slice_mesh(mesh: &Mesh, s: f64, path: &Path) -> Result<Slice> {
    let s2 = s * s;
    let v = &mesh.vertices;
    let inside = |i: u32| {
        let p = v[i as usize];
        p[0] * p[0] + p[1] * p[1] < s2
    };
    // Only the few triangles that cross the cylinder make segments: find them first, with
    // no allocation per triangle.
    let crossing: Vec<[u32; 3]> = mesh
        .triangles
        .par_iter()
        .filter(|t| {
            (0..3).any(|k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                edge_roots(v[lo as usize], v[hi as usize], s2).1 > 0
            })
        })
        .copied()
        .collect();
    // Segments: pairs of crossing keys, with their points.
    let segments: Vec<(Key, [f64; 3], Key, [f64; 3])> = crossing
        .par_iter()
        .flat_map_iter(|t| {
            let mut cross: Vec<(Key, [f64; 3])> = Vec::new();
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                let (pl, ph) = (v[lo as usize], v[hi as usize]);
                let (roots, n) = edge_roots(pl, ph, s2);
                let mut found: Vec<(Key, [f64; 3])> = (0..n)
                    .map(|r| {
                        let t = roots[r];
                        let p = [
                            pl[0] + t * (ph[0] - pl[0]),
                            pl[1] + t * (ph[1] - pl[1]),
                            pl[2] + t * (ph[2] - pl[2]),
                        ];
                        ((lo, hi, r as u8), p)
                    })
                    .collect();
                if a > b {
                    found.reverse();
                }
                cross.extend(found);
            }
            let mut out = Vec::new();
            if cross.len() >= 2 {
                // Walk the boundary from corner 0; pair each exit (in→out) with the next entry.
                let mut state = inside(t[0]);
                let mut exits = Vec::new();
                let mut order = Vec::new();
                for (idx, _) in cross.iter().enumerate() {
                    state = !state;
                    order.push((idx, state)); // state after the crossing: true = inside
                    if !state {
                        exits.push(idx);
                    }
                }
                let n = cross.len();
                for &e in &exits {
                    let next = (1..n)
                        .map(|d| (e + d) % n)
                        .find(|&j| order[j].1)
                        .unwrap_or(e);
                    out.push((cross[e].0, cross[e].1, cross[next].0, cross[next].1));
                }
            }
            out
        })
        .collect();
    // Chain by key: sort the (key, segment) pairs; each key must appear exactly twice.
    // Vertex indices below 2^31 (checked by the caller) pack with the root into 64 bits.
    let pack = |k: Key| ((k.0 as u64) << 32 | k.1 as u64) << 1 | k.2 as u64;
    let mut by_key: Vec<(u64, u32)> = segments
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, seg)| [(pack(seg.0), i as u32), (pack(seg.2), i as u32)])
        .collect();
    by_key.par_sort_unstable();
    // For each segment, its neighbour at end 0 and at end 1.
    let mut next = vec![[u32::MAX; 2]; segments.len()];
    let mut i = 0;
    while i < by_key.len() {
        let mut j = i + 1;
        while j < by_key.len() && by_key[j].0 == by_key[i].0 {
            j += 1;
        }
        let seg = by_key[i].1 as usize;
        let point = if pack(segments[seg].0) == by_key[i].0 {
            segments[seg].1
        } else {
            segments[seg].3
        };
        match j - i {
            2 => {
                let (x, y) = (by_key[i].1, by_key[i + 1].1);
                for (me, other) in [(x, y), (y, x)] {
                    let end = if pack(segments[me as usize].0) == by_key[i].0 {
                        0
                    } else {
                        1
                    };
                    next[me as usize][end] = other;
                }
            }
            1 => return Err(open_error(path, s, point, "the mesh has a gap here")),
            _ => {
                return Err(open_error(
                    path,
                    s,
                    point,
                    "more than two triangles meet at an edge",
                ));
            }
        }
        i = j;
    }
    let mut used = vec![false; segments.len()];
    let mut loops = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        let mut pts = Vec::new();
        let mut cur = start;
        let mut from_end = 0usize; // the end of `cur` we arrived at
        loop {
            used[cur] = true;
            let seg = &segments[cur];
            pts.push(if from_end == 0 { seg.1 } else { seg.3 });
            let out_end = 1 - from_end;
            let nxt = next[cur][out_end] as usize;
            if nxt == start || used[nxt] {
                break;
            }
            // Which end of `nxt` touches `cur`'s exit key?
            let exit_key = if out_end == 0 { seg.0 } else { seg.2 };
            from_end = if segments[nxt].0 == exit_key { 0 } else { 1 };
            cur = nxt;
        }
        loops.push(pts);
    }
    Ok(Slice { loops })
}

fn open_error(path: &Path, s: f64, p: [f64; 3], what: &str) -> GeometryError {
    GeometryError::InvalidGeometry {
        path: path.into(),
        message: format!(
            "{what}: slicing at radius {:.4} mm (the spool-sleeve interface) ends at \
             θ = {:.3}°, z = {:.4} mm (valve frame). Repair the mesh there or re-export it as a closed solid.",
            s * 1e3,
            p[1].atan2(p[0]).to_degrees(),
            p[2] * 1e3
        ),
    }
}

/// The openings of `mesh` (valve frame, metres) on the cylinder r = `s`, unrolled with
/// x = `r_unroll`·θ and simplified with tolerance `tol` (metres). Returns the openings and
/// the number of loops around the axis (part ends) that were skipped.
pub fn openings(
    mesh: &Mesh,
    s: f64,
    r_unroll: f64,
    tol: f64,
    path: &Path,
) -> Result<(Vec<Opening>, usize)> {
    if mesh.vertices.len() >= 1 << 31 {
        return Err(GeometryError::InvalidGeometry {
            path: path.into(),
            message: "more than 2^31 vertices: decimate the mesh".into(),
        });
    }
    // A vertex exactly on the cylinder would make crossings ambiguous: nudge the radius.
    let mut s = s;
    let on = |s: f64| {
        mesh.vertices
            .par_iter()
            .any(|p| p[0] * p[0] + p[1] * p[1] == s * s)
    };
    while on(s) {
        s *= 1.0 + 1e-9;
    }
    let slice = slice_mesh(mesh, s, path)?;
    let mut out = Vec::new();
    let mut around = 0;
    for l in slice.loops {
        if l.len() < 3 {
            continue;
        }
        let mut th = Vec::with_capacity(l.len());
        let mut prev = l[0][1].atan2(l[0][0]);
        let mut acc = prev;
        for p in &l {
            let t = p[1].atan2(p[0]);
            let mut d = t - prev;
            if d > PI {
                d -= TAU;
            } else if d < -PI {
                d += TAU;
            }
            acc += d;
            prev = t;
            th.push(acc);
        }
        let closing = {
            let mut d = th[0] - acc;
            d = (d + PI).rem_euclid(TAU) - PI;
            acc + d
        };
        let winding = ((closing - th[0]) / TAU).round() as i64;
        if winding != 0 {
            around += 1;
            continue;
        }
        let mean = th.iter().sum::<f64>() / th.len() as f64;
        let shift = TAU * (mean / TAU).floor();
        let poly: Vec<[f64; 2]> = th
            .iter()
            .zip(&l)
            .map(|(t, p)| [(t - shift) * r_unroll, p[2]])
            .collect();
        let poly = simplify(&poly, tol);
        if poly.len() >= 3 {
            out.push(Opening::new(poly));
        }
    }
    Ok((out, around))
}

/// Douglas-Peucker simplification of a closed polygon with tolerance `tol`.
pub fn simplify(p: &[[f64; 2]], tol: f64) -> Vec<[f64; 2]> {
    let n = p.len();
    if n < 4 || tol <= 0.0 {
        return p.to_vec();
    }
    // Split at the vertex farthest from vertex 0.
    let far = (1..n)
        .max_by(|&a, &b| dist2(p[0], p[a]).total_cmp(&dist2(p[0], p[b])))
        .unwrap();
    let mut keep = vec![false; n + 1];
    keep[0] = true;
    keep[far] = true;
    keep[n] = true;
    let ring: Vec<[f64; 2]> = p.iter().copied().chain(std::iter::once(p[0])).collect();
    let mut stack = vec![(0usize, far), (far, n)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (mut best, mut dmax) = (a, 0.0);
        for i in a + 1..b {
            let d = seg_dist(ring[i], ring[a], ring[b]);
            if d > dmax {
                dmax = d;
                best = i;
            }
        }
        if dmax > tol {
            keep[best] = true;
            stack.push((a, best));
            stack.push((best, b));
        }
    }
    (0..n).filter(|&i| keep[i]).map(|i| p[i]).collect()
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    if l2 == 0.0 {
        return dist2(p, a).sqrt();
    }
    let t = (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0);
    dist2(p, [a[0] + t * d[0], a[1] + t * d[1]]).sqrt()
}

/// Point strictly inside a polygon (even-odd).
pub fn contains(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > q[1]) != (b[1] > q[1]) {
            let x = a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if x > q[0] {
                inside = !inside;
            }
        }
    }
    inside
}

/// For each spool opening, whether it leads straight to the bore: a radial ray from a point
/// inside it (at radius `s`, unrolled with `r_unroll`) reaches the axis without meeting the
/// mesh. Grooves have a bottom; tank drillings do not.
pub fn reaches_bore(mesh: &Mesh, ops: &[Opening], s: f64, r_unroll: f64) -> Vec<bool> {
    // Sample points: the centre and points halfway to each of 8 spread-out vertices.
    let mut rays: Vec<(usize, [f64; 3])> = Vec::new();
    for (k, o) in ops.iter().enumerate() {
        let c = o.centre();
        let mut samples = vec![c];
        let n = o.polygon.len();
        for j in 0..8 {
            let v = o.polygon[j * n / 8];
            samples.push([(c[0] + v[0]) / 2.0, (c[1] + v[1]) / 2.0]);
        }
        for q in samples.into_iter().filter(|&q| contains(&o.polygon, q)) {
            let th = q[0] / r_unroll;
            rays.push((k, [s * th.cos(), s * th.sin(), q[1]]));
        }
    }
    rays.sort_by(|a, b| a.1[2].total_cmp(&b.1[2]));
    let zs: Vec<f64> = rays.iter().map(|r| r.1[2]).collect();
    let ray_theta: Vec<f64> = rays.iter().map(|r| r.1[1].atan2(r.1[0])).collect();
    let vertex_theta: Vec<f64> = mesh.vertices.par_iter().map(|p| p[1].atan2(p[0])).collect();
    let wrap = |d: f64| {
        if d > PI {
            d - TAU
        } else if d < -PI {
            d + TAU
        } else {
            d
        }
    };
    let blocked: Vec<bool> = mesh
        .triangles
        .par_iter()
        .fold(
            || vec![false; rays.len()],
            |mut acc, t| {
                let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
                let zmin = a[2].min(b[2]).min(c[2]);
                let zmax = a[2].max(b[2]).max(c[2]);
                let from = zs.partition_point(|&z| z < zmin);
                let to = zs.partition_point(|&z| z <= zmax);
                if from == to {
                    return acc;
                }
                // Angular range of the triangle about the axis (all rays if it is wide).
                let ta = vertex_theta[t[0] as usize];
                let (db, dc) = (
                    wrap(vertex_theta[t[1] as usize] - ta),
                    wrap(vertex_theta[t[2] as usize] - ta),
                );
                let (lo, hi) = (db.min(dc).min(0.0) - 1e-9, db.max(dc).max(0.0) + 1e-9);
                let wide = hi - lo > PI;
                for r in from..to {
                    if !wide && !(lo..=hi).contains(&wrap(ray_theta[r] - ta)) {
                        continue;
                    }
                    if !acc[r] && segment_hits(rays[r].1, [0.0, 0.0, rays[r].1[2]], a, b, c) {
                        acc[r] = true;
                    }
                }
                acc
            },
        )
        .reduce(
            || vec![false; rays.len()],
            |mut x, y| {
                for (p, q) in x.iter_mut().zip(y) {
                    *p |= q;
                }
                x
            },
        );
    let mut free = vec![false; ops.len()];
    for (r, (k, _)) in rays.iter().enumerate() {
        if !blocked[r] {
            free[*k] = true;
        }
    }
    free
}

/// Möller–Trumbore: does the segment p→q cross triangle abc?
fn segment_hits(p: [f64; 3], q: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    let sub = |u: [f64; 3], v: [f64; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    };
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let d = sub(q, p);
    let (e1, e2) = (sub(b, a), sub(c, a));
    let h = cross(d, e2);
    let det = dot(e1, h);
    if det.abs() < 1e-30 {
        return false;
    }
    let f = 1.0 / det;
    let s = sub(p, a);
    let u = f * dot(s, h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = cross(s, e1);
    let v = f * dot(d, qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = f * dot(e2, qv);
    (0.0..=1.0).contains(&t)
}

//! Noise-tolerant openings at the spool-sleeve interface: snapping the interface surface
//! onto its fitted cylinder, and the outlines of the openings on a slicing cylinder.
//!
//! # Tolerance band
//! On a scan, the interface surface (spool lands, sleeve bore) is the fitted cylinder of
//! radius `R` plus noise of standard deviation σ along the normal. Sliced at `R ∓ δ` with
//! `δ` of the order of σ, the noise pokes through the slicing cylinder and makes spurious
//! slivers; sliced further away, the radial walls of the openings are cut away from the
//! interface, and the openings' angular widths are scaled by `(R ∓ δ)/R`. Instead,
//! [`snap_to_interface`] moves every vertex whose radius lies within `R ± band` (the band
//! is `6σ`, [`recommended_band`](super::valve_frame::recommended_band)) radially onto `r = R`: the
//! lands become exact again, and wall vertices near the rim keep their angle and axial
//! position (a radial move changes neither), so the opening outline is the same. After
//! snapping the part can be sliced at `R ∓ δ` with `δ` just above the chord sagitta
//! ([`max_sagitta`]) instead of above the noise.
//!
//! Effect on the areas: for radial walls, none beyond the wall noise, which averages out
//! along an outline (see docs/scan.md for the measured figures). A chamfer or a round edge
//! of slope `α` to the interface is moved outwards by up to `band / tan α`: the band must
//! be kept well below the chamfer size.
//!
//! # Outlines
//! [`interface_outline`] intersects a mesh in the valve frame (axis = z) with the cylinder
//! `r = r_slice`: each crossing triangle gives a segment between the crossing points of its
//! two crossing edges (linear in `r` along the edge), directed so that the material-side
//! normal points to its right in the unrolled view `(s = r·θ, z)` seen from outside. The
//! segments chain through shared edges into loops; a crossing edge with one triangle (a hole
//! in the mesh on an opening's edge) or more than two (a non-manifold seam or duplicate)
//! makes the outline ambiguous, and its location is reported.

use super::vec3::{add, scale, sub};
use crate::fast_hash::{FastMap, edge_key};
use crate::mesh::Mesh;
use rayon::prelude::*;

/// Move every vertex whose distance to the z axis lies within `radius ± band` radially onto
/// `r = radius`. The mesh must be in the valve frame. Returns the number of vertices moved.
pub fn snap_to_interface(mesh: &mut Mesh, radius: f64, band: f64) -> usize {
    mesh.vertices
        .par_iter_mut()
        .map(|v| {
            let rho = (v[0] * v[0] + v[1] * v[1]).sqrt();
            if rho > 0.0 && (rho - radius).abs() <= band {
                let f = radius / rho;
                v[0] *= f;
                v[1] *= f;
                1
            } else {
                0
            }
        })
        .sum()
}

/// The largest chord sagitta `R − √(R² − c²/4)` (c the chord across the axis, ≈ c²/8R)
/// over the edges with both ends on the cylinder
/// `r = radius` (to within `1e-9·R`): the slicing offset must exceed it, or the chords of
/// the interface surface dip through the slicing cylinder.
pub fn max_sagitta(mesh: &Mesh, radius: f64) -> f64 {
    // Once a vertex rather than twice an edge (six square roots a triangle).
    let on: Vec<bool> = mesh
        .vertices
        .par_iter()
        .map(|v| ((v[0] * v[0] + v[1] * v[1]).sqrt() - radius).abs() <= 1e-9 * radius)
        .collect();
    mesh.triangles
        .par_iter()
        .map(|t| {
            let mut s: f64 = 0.0;
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                if on[i] && on[j] {
                    // The chord's lowest radius depends on its angular extent only (an axial
                    // edge has none): R − R·cos(Δθ/2), with the chord across the axis.
                    let d = sub(mesh.vertices[i], mesh.vertices[j]);
                    let c2 = (d[0] * d[0] + d[1] * d[1]).min(4.0 * radius * radius);
                    s = s.max(radius - (radius * radius - c2 / 4.0).sqrt());
                }
            }
            s
        })
        .reduce(|| 0.0, f64::max)
}

/// One outline on the slicing cylinder.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OutlineLoop {
    /// Points `(θ in degrees, unwrapped along the loop, z)`.
    pub points: Vec<[f64; 2]>,
    /// The chain closed on itself.
    pub closed: bool,
    /// The loop goes once around the axis (the rim of a circumferential groove).
    pub wraps: bool,
    /// `∮ z ds` with `s = r·θ`: for a closed loop, the area of the opening it bounds
    /// (positive for an opening, negative for an island of material); for wrapping loops
    /// only the sum over the loops of a band is meaningful. Unit²; 0 for an open chain.
    pub area: f64,
    /// Length in `(s, z)`.
    pub perimeter: f64,
    /// Centroid `(θ in degrees in (-180, 180], z)` of the enclosed region (closed loops) or
    /// of the points.
    pub centroid: [f64; 2],
}

/// A place where the outline cannot be followed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Ambiguity {
    /// Angle of the place, degrees in (-180, 180].
    pub theta_deg: f64,
    /// Axial position.
    pub z: f64,
    /// Triangles sharing the crossing edge (1: a hole in the mesh; 3 or more: non-manifold).
    pub triangles_on_edge: usize,
}

/// All outlines of a mesh on one slicing cylinder.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InterfaceOutline {
    /// Radius of the slicing cylinder.
    pub radius: f64,
    /// Closed loops and open chains.
    pub loops: Vec<OutlineLoop>,
    /// Where the outline is ambiguous (empty for a usable mesh).
    pub ambiguities: Vec<Ambiguity>,
}

impl InterfaceOutline {
    /// Closed, non-wrapping loops of positive area: the openings.
    pub fn openings(&self) -> impl Iterator<Item = &OutlineLoop> {
        self.loops
            .iter()
            .filter(|l| l.closed && !l.wraps && l.area > 0.0)
    }
}

struct Seg {
    from: u64,
    to: u64,
}

/// Outlines of `mesh` (in the valve frame) on the cylinder `r = r_slice`; see the module doc.
pub fn interface_outline(mesh: &Mesh, r_slice: f64) -> InterfaceOutline {
    let f: Vec<f64> = mesh
        .vertices
        .par_iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1]).sqrt() - r_slice)
        .collect();
    let pos = |i: u32| f[i as usize] >= 0.0;
    let segs: Vec<Seg> = mesh
        .triangles
        .par_iter()
        .filter_map(|t| {
            let s = [pos(t[0]), pos(t[1]), pos(t[2])];
            if s[0] == s[1] && s[1] == s[2] {
                return None;
            }
            let (mut from, mut to) = (0, 0);
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if s[k] && !s[(k + 1) % 3] {
                    from = edge_key(a, b);
                } else if !s[k] && s[(k + 1) % 3] {
                    to = edge_key(a, b);
                }
            }
            Some(Seg { from, to })
        })
        .collect();
    let crossing = |key: u64| -> [f64; 3] {
        let (a, b) = ((key >> 32) as usize, (key & 0xffff_ffff) as usize);
        let (fa, fb) = (f[a], f[b]);
        let (pa, pb) = (mesh.vertices[a], mesh.vertices[b]);
        add(pa, scale(sub(pb, pa), fa / (fa - fb)))
    };
    let mut starts: FastMap<u64, Vec<usize>> = FastMap::default();
    let mut ends: FastMap<u64, Vec<usize>> = FastMap::default();
    for (i, s) in segs.iter().enumerate() {
        starts.entry(s.from).or_default().push(i);
        ends.entry(s.to).or_default().push(i);
    }
    let theta_z = |p: [f64; 3]| [p[1].atan2(p[0]).to_degrees(), p[2]];
    let mut ambiguities = Vec::new();
    let mut seen_amb: FastMap<u64, ()> = FastMap::default();
    for key in starts.keys().chain(ends.keys()) {
        let n = starts.get(key).map_or(0, |v| v.len()) + ends.get(key).map_or(0, |v| v.len());
        let balanced = starts.get(key).map_or(0, |v| v.len()) == 1
            && ends.get(key).map_or(0, |v| v.len()) == 1;
        if !balanced && seen_amb.insert(*key, ()).is_none() {
            let tz = theta_z(crossing(*key));
            ambiguities.push(Ambiguity {
                theta_deg: tz[0],
                z: tz[1],
                triangles_on_edge: n,
            });
        }
    }
    ambiguities.sort_by(|a, b| {
        a.theta_deg
            .total_cmp(&b.theta_deg)
            .then(a.z.total_cmp(&b.z))
    });
    let mut used = vec![false; segs.len()];
    let mut loops = Vec::new();
    let next_of = |i: usize, used: &[bool]| -> Option<usize> {
        starts
            .get(&segs[i].to)
            .and_then(|c| c.iter().copied().find(|&j| !used[j]))
    };
    let prev_of = |i: usize, used: &[bool]| -> Option<usize> {
        ends.get(&segs[i].from)
            .and_then(|c| c.iter().copied().find(|&j| !used[j]))
    };
    for first in 0..segs.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut chain = std::collections::VecDeque::from([first]);
        let mut closed = false;
        let mut at = first;
        while let Some(j) = next_of(at, &used) {
            used[j] = true;
            chain.push_back(j);
            at = j;
        }
        if segs[at].to == segs[first].from {
            closed = true;
        } else {
            let mut at = first;
            while let Some(j) = prev_of(at, &used) {
                used[j] = true;
                chain.push_front(j);
                at = j;
            }
        }
        // Points: the start crossing of each segment, plus the last end for an open chain.
        let mut keys: Vec<u64> = chain.iter().map(|&i| segs[i].from).collect();
        if !closed {
            keys.push(segs[*chain.back().unwrap_or(&first)].to);
        }
        let mut pts: Vec<[f64; 2]> = Vec::with_capacity(keys.len());
        for k in keys {
            let mut tz = theta_z(crossing(k));
            if let Some(last) = pts.last() {
                while tz[0] - last[0] > 180.0 {
                    tz[0] -= 360.0;
                }
                while tz[0] - last[0] < -180.0 {
                    tz[0] += 360.0;
                }
            }
            pts.push(tz);
        }
        loops.push(summarise(pts, closed, r_slice));
    }
    InterfaceOutline {
        radius: r_slice,
        loops,
        ambiguities,
    }
}

fn summarise(points: Vec<[f64; 2]>, closed: bool, r: f64) -> OutlineLoop {
    let n = points.len();
    let s = |p: [f64; 2]| p[0].to_radians() * r;
    let mut wraps = false;
    let mut area = 0.0;
    let mut perimeter = 0.0;
    let (mut cs, mut cz, mut a2) = (0.0, 0.0, 0.0);
    let segs = if closed { n } else { n.saturating_sub(1) };
    for i in 0..segs {
        let (p, q) = (points[i], points[(i + 1) % n]);
        let mut qs = s(q);
        if closed && i + 1 == n {
            // Closing segment: unwrapping may leave the last point one turn away.
            let turn = std::f64::consts::TAU * r;
            let d = qs - s(p);
            if d.abs() > 0.5 * turn {
                wraps = true;
                qs -= turn * (d / turn).round();
            }
        }
        let (ps, pz, qz) = (s(p), p[1], q[1]);
        perimeter += ((qs - ps).powi(2) + (qz - pz).powi(2)).sqrt();
        area += 0.5 * (pz + qz) * (qs - ps);
        let cr = ps * qz - qs * pz;
        a2 += cr;
        cs += (ps + qs) * cr;
        cz += (pz + qz) * cr;
    }
    let centroid = if closed && !wraps && a2.abs() > 0.0 {
        [(cs / (3.0 * a2) / r).to_degrees(), cz / (3.0 * a2)]
    } else {
        let m = points
            .iter()
            .fold([0.0, 0.0], |m, p| [m[0] + p[0], m[1] + p[1]]);
        [m[0] / n.max(1) as f64, m[1] / n.max(1) as f64]
    };
    let mut ct = centroid[0] % 360.0;
    if ct > 180.0 {
        ct -= 360.0;
    } else if ct <= -180.0 {
        ct += 360.0;
    }
    OutlineLoop {
        points,
        closed,
        wraps,
        area: if closed { area } else { 0.0 },
        perimeter,
        centroid: [ct, centroid[1]],
    }
}

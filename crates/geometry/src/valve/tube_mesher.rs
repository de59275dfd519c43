//! A watertight triangle mesh of a tube (inner radius `r_in`, outer radius `r_out`, axial
//! extent `z0..z1`, axis = z) with cuts through its wall or into its outer surface.
//!
//! A cut has a footprint in the unrolled plane (θ, z), a circle or a rectangle, and is
//! extruded *radially*: its wall is made of radial segments, so its footprint in θ is the
//! same at every radius. At the interface radius `r_ref` a circle cut of radius `a` is
//! therefore exactly a circle of radius `a` in the arc-length coordinates (x = r_ref·θ, z),
//! which is what makes closed-form flow areas possible. (A drilled hole has parallel walls
//! instead; for a 2 mm hole in a 35 mm spool the two differ by well under 0.1 % in area at the
//! interface, and the tool measures whatever the mesh has.)
//!
//! Method: the circumference is cut into columns by meridian lines θ_i: a uniform set fine
//! enough for the requested chord error on the outer radius, plus every θ where a cut has a
//! vertex (a circle of radius `a` is sampled as a regular `m`-gon, `m` from the chord error,
//! so its vertices lie on meridians; rectangles have their two sides on meridians). Inside a
//! column every cut present spans the whole column, so the surface in a column is a stack of
//! trapezoids, each triangulated by zipping its left and right vertex chains. Vertices are
//! keyed by (meridian, z bits, radius level), so neighbouring faces share vertices exactly and
//! the mesh is closed and consistently oriented by construction (checked in the tests).

use crate::error::{GeometryError, Result};
use crate::mesh::Mesh;
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

/// The shape of a cut in the unrolled plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    /// A circle of radius `radius` (arc length at `r_ref`, metres) centred at (`theta`, `z`).
    Circle {
        /// Centre angle, radians.
        theta: f64,
        /// Centre axial position, metres.
        z: f64,
        /// Radius, metres (arc length at the reference radius in the θ direction).
        radius: f64,
    },
    /// The rectangle `theta0..theta1` × `z0..z1` (radians, metres).
    Rect {
        /// Start angle, radians.
        theta0: f64,
        /// End angle, radians.
        theta1: f64,
        /// Start axial position, metres.
        z0: f64,
        /// End axial position, metres.
        z1: f64,
    },
}

/// How deep a cut goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Depth {
    /// Through the whole wall, from `r_in` to `r_out`.
    Through,
    /// From the outer surface down to `bottom_radius` (metres), which lies between the radii.
    Groove {
        /// Radius of the groove bottom, metres.
        bottom_radius: f64,
    },
}

/// One cut: a footprint and a depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cut {
    /// Shape in the unrolled plane.
    pub footprint: Footprint,
    /// How deep.
    pub depth: Depth,
}

/// The tube and its resolution.
#[derive(Debug, Clone, PartialEq)]
pub struct TubeSpec {
    /// Inner (bore) radius, metres.
    pub r_in: f64,
    /// Outer radius, metres.
    pub r_out: f64,
    /// Axial start, metres.
    pub z0: f64,
    /// Axial end, metres.
    pub z1: f64,
    /// Radius at which circle footprints are true circles in arc length, metres.
    pub r_ref: f64,
    /// Largest allowed distance between a true surface and its facets, metres.
    pub chord_error: f64,
    /// At least this many uniform meridians (0: from the chord error alone).
    pub min_meridians: usize,
    /// Largest spacing of the vertices along the axial sides of rectangular cuts, metres
    /// (0: only their corners). A CAD export needs no vertex along a straight side; a scan
    /// samples every rim densely, and the scan-like test meshes need that density to show
    /// what the tool does with a scan's noise (`docs/scan.md`).
    pub rim_spacing: f64,
}

/// Number of sides of the polygon approximating a circle of radius `a` within `chord_error`.
pub fn circle_sides(a: f64, chord_error: f64) -> usize {
    let half = (1.0 - (chord_error / a).min(1.0)).acos().max(1e-9);
    let m = (PI / half).ceil() as usize;
    (m.max(8) + 1) & !1
}

/// Uniform meridians needed on radius `r` for `chord_error`.
pub fn uniform_meridians(r: f64, chord_error: f64) -> usize {
    let half = (1.0 - (chord_error / r).min(1.0)).acos().max(1e-9);
    ((TAU / (2.0 * half)).ceil() as usize).max(8)
}

struct CutLines {
    /// Meridian indices (into the global sorted list) this cut spans, ascending.
    first: usize,
    last: usize,
    /// (z_lo, z_hi) at each spanned meridian, in order.
    z: Vec<(f64, f64)>,
    level_bottom: u8,
    through: bool,
}

const LEVEL_IN: u8 = 0;
const LEVEL_OUT: u8 = 1;

/// Build the mesh (coordinates in metres, axis z through the origin).
pub fn tube_mesh(spec: &TubeSpec, cuts: &[Cut]) -> Result<Mesh> {
    tube_mesh_named(spec, cuts, &|k| format!("cut {k}"))
}

/// [`tube_mesh`], with `name(k)` naming cut k in the messages (the generator gives the
/// parameter file's entry, so that the user knows which feature to move).
pub fn tube_mesh_named(
    spec: &TubeSpec,
    cuts: &[Cut],
    name: &dyn Fn(usize) -> String,
) -> Result<Mesh> {
    let bad = |message: String| GeometryError::InvalidGeometry {
        path: "generator".into(),
        message,
    };
    if !(spec.r_in > 0.0 && spec.r_out > spec.r_in && spec.z1 > spec.z0) {
        return Err(bad(format!(
            "tube radii {:.4} mm < {:.4} mm and length {:.3} mm .. {:.3} mm are not a tube",
            spec.r_in * 1e3,
            spec.r_out * 1e3,
            spec.z0 * 1e3,
            spec.z1 * 1e3
        )));
    }
    // Put the mesh seam (θ' = 0) in a gap between cuts, mesh in θ' and rotate back.
    let seam = seam_angle(cuts, spec.r_ref);
    let shifted: Vec<Cut> = cuts
        .iter()
        .map(|c| shift_cut(c, seam, spec.r_ref))
        .collect();
    let cuts = &shifted[..];
    // Meridians of each cut.
    let mut cut_thetas: Vec<Vec<f64>> = Vec::with_capacity(cuts.len());
    let mut radii_levels: Vec<f64> = vec![spec.r_in, spec.r_out];
    for (k, cut) in cuts.iter().enumerate() {
        let thetas = match cut.footprint {
            Footprint::Circle {
                theta, radius, z, ..
            } => {
                let m = circle_sides(radius, spec.chord_error);
                if z - radius <= spec.z0 || z + radius >= spec.z1 {
                    return Err(bad(format!(
                        "{} reaches an end of the part (z {:.3} mm .. {:.3} mm)",
                        name(k),
                        spec.z0 * 1e3,
                        spec.z1 * 1e3
                    )));
                }
                (0..=m / 2)
                    .rev()
                    .map(|j| theta + radius / spec.r_ref * (TAU * j as f64 / m as f64).cos())
                    .collect()
            }
            Footprint::Rect {
                theta0,
                theta1,
                z0,
                z1,
            } => {
                if !(theta1 > theta0 && z1 > z0) || z0 <= spec.z0 || z1 >= spec.z1 {
                    return Err(bad(format!(
                        "{}: rectangle is empty or reaches an end of the part (z {:.3} mm .. \
                         {:.3} mm)",
                        name(k),
                        spec.z0 * 1e3,
                        spec.z1 * 1e3
                    )));
                }
                vec![theta0, theta1]
            }
        };
        if thetas[0] < 0.0 || *thetas.last().unwrap() >= TAU {
            return Err(bad(format!(
                "{} crosses the seam θ = 0: move the pattern so that no feature crosses it",
                name(k)
            )));
        }
        if let Depth::Groove { bottom_radius } = cut.depth {
            if !(bottom_radius > spec.r_in && bottom_radius < spec.r_out) {
                return Err(bad(format!(
                    "{}: groove bottom radius {:.4} mm is not inside the wall",
                    name(k),
                    bottom_radius * 1e3
                )));
            }
            if !radii_levels.contains(&bottom_radius) {
                radii_levels.push(bottom_radius);
            }
        }
        cut_thetas.push(thetas);
    }
    // Global meridians: uniform ones that are not too close to a cut's, plus the cuts'.
    let n_uniform = uniform_meridians(spec.r_out, spec.chord_error).max(spec.min_meridians);
    let mut feature: Vec<f64> = cut_thetas.iter().flatten().copied().collect();
    feature.sort_by(f64::total_cmp);
    feature.dedup();
    let spacing = TAU / n_uniform as f64;
    let mut lines: Vec<f64> = feature.clone();
    for j in 0..n_uniform {
        let t = spacing * j as f64;
        let pos = feature.partition_point(|&f| f < t);
        let near = [pos.wrapping_sub(1), pos]
            .iter()
            .filter_map(|&p| feature.get(p))
            .any(|&f| (f - t).abs() < 0.05 * spacing);
        if !near {
            lines.push(t);
        }
    }
    lines.sort_by(f64::total_cmp);
    lines.dedup();
    let index_of = |t: f64| {
        lines
            .binary_search_by(|x| x.total_cmp(&t))
            .expect("cut meridian")
    };

    // z extents of every cut at every meridian it spans.
    let mut cl: Vec<CutLines> = Vec::with_capacity(cuts.len());
    for (k, cut) in cuts.iter().enumerate() {
        let th = &cut_thetas[k];
        let first = index_of(th[0]);
        let last = index_of(*th.last().unwrap());
        let mut z = Vec::with_capacity(last - first + 1);
        for (i, &t) in lines.iter().enumerate().take(last + 1).skip(first) {
            let pair = match cut.footprint {
                Footprint::Circle {
                    theta,
                    z: zc,
                    radius,
                } => {
                    let m = circle_sides(radius, spec.chord_error);
                    // Own vertices use the exact polygon value; others lie on the circle.
                    let own = th.iter().position(|&x| x == t);
                    let h = match own {
                        Some(p) if p == 0 || p == th.len() - 1 => 0.0,
                        Some(p) => {
                            let j = m / 2 - p;
                            radius * (TAU * j as f64 / m as f64).sin()
                        }
                        None => {
                            let u = ((t - theta) * spec.r_ref / radius).clamp(-1.0, 1.0);
                            radius * (1.0 - u * u).max(0.0).sqrt()
                        }
                    };
                    let _ = i;
                    (zc - h, zc + h)
                }
                Footprint::Rect { z0, z1, .. } => (z0, z1),
            };
            z.push(pair);
        }
        let level_bottom = match cut.depth {
            Depth::Through => LEVEL_IN,
            Depth::Groove { bottom_radius } => radii_levels
                .iter()
                .position(|&r| r == bottom_radius)
                .unwrap() as u8,
        };
        cl.push(CutLines {
            first,
            last,
            z,
            level_bottom,
            through: matches!(cut.depth, Depth::Through),
        });
    }
    // Overlap check: cuts that share a meridian must be disjoint in z there.
    let n_lines = lines.len();
    let mut at_line: Vec<Vec<usize>> = vec![Vec::new(); n_lines];
    for (k, c) in cl.iter().enumerate() {
        for ks in &mut at_line[c.first..=c.last] {
            ks.push(k);
        }
    }
    let zr = |k: usize, i: usize| cl[k].z[i - cl[k].first];
    for (i, ks) in at_line.iter_mut().enumerate() {
        ks.sort_by(|&a, &b| zr(a, i).0.total_cmp(&zr(b, i).0));
        for w in ks.windows(2) {
            if zr(w[0], i).1 >= zr(w[1], i).0 {
                return Err(bad(format!(
                    "{} and {} overlap at θ = {:.4}°: features must not touch",
                    name(w[0]),
                    name(w[1]),
                    lines[i].to_degrees()
                )));
            }
        }
    }

    // Vertices along the axial sides of rectangles (z strictly between the corners), shared
    // by the land beside the side, the wall and (grooves) the bottom.
    let rim_grid = |k: usize, i: usize| -> Vec<f64> {
        let side = i == cl[k].first || i == cl[k].last;
        if spec.rim_spacing <= 0.0 || !side || !matches!(cuts[k].footprint, Footprint::Rect { .. })
        {
            return Vec::new();
        }
        let (lo, hi) = zr(k, i);
        let n = ((hi - lo) / spec.rim_spacing).ceil().max(1.0) as usize;
        (1..n)
            .map(|m| lo + (hi - lo) * m as f64 / n as f64)
            .collect()
    };
    let mut b = Builder {
        lines: &lines,
        radii: &radii_levels,
        map: HashMap::new(),
        mesh: Mesh::default(),
    };
    // Points on each meridian at the outer and inner levels.
    let points_on = |i: usize, through_only: bool| -> Vec<f64> {
        let mut v = vec![spec.z0, spec.z1];
        for &k in &at_line[i] {
            if !through_only || cl[k].through {
                let (lo, hi) = zr(k, i);
                v.push(lo);
                v.push(hi);
                v.extend(rim_grid(k, i));
            }
        }
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let outer_pts: Vec<Vec<f64>> = (0..n_lines).map(|i| points_on(i, false)).collect();
    let inner_pts: Vec<Vec<f64>> = (0..n_lines).map(|i| points_on(i, true)).collect();

    for c in 0..n_lines {
        let (i, j) = (c, (c + 1) % n_lines);
        let (ta, tb) = (lines[i], if j == 0 { TAU } else { lines[j] });
        let active: Vec<usize> = at_line[i]
            .iter()
            .copied()
            .filter(|&k| cl[k].last > i && cl[k].first <= i)
            .collect();
        for (level, pts, through_only, outward) in [
            (LEVEL_OUT, &outer_pts, false, true),
            (LEVEL_IN, &inner_pts, true, false),
        ] {
            let act: Vec<usize> = active
                .iter()
                .copied()
                .filter(|&k| !through_only || cl[k].through)
                .collect();
            let mut lo_l = spec.z0;
            let mut lo_r = spec.z0;
            for idx in 0..=act.len() {
                let (hi_l, hi_r, next) = match act.get(idx) {
                    Some(&k) => (zr(k, i).0, zr(k, j).0, Some(k)),
                    None => (spec.z1, spec.z1, None),
                };
                let left: Vec<f64> = pts[i]
                    .iter()
                    .copied()
                    .filter(|&z| z >= lo_l && z <= hi_l)
                    .collect();
                let right: Vec<f64> = pts[j]
                    .iter()
                    .copied()
                    .filter(|&z| z >= lo_r && z <= hi_r)
                    .collect();
                b.zip(i, ta, &left, j, tb, &right, level, outward);
                if let Some(k) = next {
                    lo_l = zr(k, i).1;
                    lo_r = zr(k, j).1;
                }
            }
        }
        // Groove bottoms.
        for &k in &active {
            if !cl[k].through {
                let (l, r) = (zr(k, i), zr(k, j));
                let with_rim = |p: (f64, f64), line: usize| {
                    let mut v = dedup2(p);
                    v.extend(rim_grid(k, line));
                    v.sort_by(f64::total_cmp);
                    v
                };
                let left = with_rim(l, i);
                let right = with_rim(r, j);
                b.zip(i, ta, &left, j, tb, &right, cl[k].level_bottom, true);
            }
        }
        // End caps.
        for (z, dir) in [(spec.z0, -1.0), (spec.z1, 1.0)] {
            let q = [
                b.vertex(i, z, LEVEL_IN),
                b.vertex(j, z, LEVEL_IN),
                b.vertex(j, z, LEVEL_OUT),
                b.vertex(i, z, LEVEL_OUT),
            ];
            let mid = (ta + tb) / 2.0;
            let want = [0.0, 0.0, dir];
            let _ = mid;
            b.quad(q, want);
        }
    }
    // Walls.
    for (k, c) in cl.iter().enumerate() {
        let mut boundary: Vec<(usize, f64)> = Vec::new();
        for i in c.first..=c.last {
            boundary.push((i, c.z[i - c.first].0));
        }
        boundary.extend(rim_grid(k, c.last).into_iter().map(|z| (c.last, z)));
        for i in (c.first..=c.last).rev() {
            boundary.push((i, c.z[i - c.first].1));
        }
        boundary.extend(rim_grid(k, c.first).into_iter().rev().map(|z| (c.first, z)));
        boundary.dedup();
        if boundary.first() == boundary.last() {
            boundary.pop();
        }
        let (lo_level, hi_level) = (c.level_bottom, LEVEL_OUT);
        let nb = boundary.len();
        // Centre of the footprint, to orient walls toward the void.
        let tc = (lines[c.first] + lines[c.last]) / 2.0;
        let zc = c.z.iter().map(|p| (p.0 + p.1) / 2.0).sum::<f64>() / c.z.len() as f64;
        for e in 0..nb {
            let (p, q) = (boundary[e], boundary[(e + 1) % nb]);
            let quad = [
                b.vertex(p.0, p.1, lo_level),
                b.vertex(q.0, q.1, lo_level),
                b.vertex(q.0, q.1, hi_level),
                b.vertex(p.0, p.1, hi_level),
            ];
            let tm = (lines[p.0] + lines[q.0]) / 2.0;
            let zm = (p.1 + q.1) / 2.0;
            // Direction from the edge toward the footprint centre, in 3D at the edge.
            let rm = spec.r_ref;
            let dt = (tc - tm) * rm;
            let want = [-tm.sin() * dt, tm.cos() * dt, zc - zm];
            b.quad(quad, want);
        }
    }
    let mut mesh = b.mesh;
    let (c, sn) = (seam.cos(), seam.sin());
    mesh.transform(|v| [c * v[0] - sn * v[1], sn * v[0] + c * v[1], v[2]]);
    Ok(mesh)
}

fn theta_range(c: &Cut, r_ref: f64) -> (f64, f64) {
    match c.footprint {
        Footprint::Circle { theta, radius, .. } => (theta - radius / r_ref, theta + radius / r_ref),
        Footprint::Rect { theta0, theta1, .. } => (theta0, theta1),
    }
}

/// The middle of the widest angular gap between cuts (0 when there are none).
fn seam_angle(cuts: &[Cut], r_ref: f64) -> f64 {
    let mut iv: Vec<(f64, f64)> = Vec::new();
    for c in cuts {
        let (a, b) = theta_range(c, r_ref);
        let a2 = a.rem_euclid(TAU);
        let b2 = a2 + (b - a);
        if b2 > TAU {
            iv.push((a2, TAU));
            iv.push((0.0, b2 - TAU));
        } else {
            iv.push((a2, b2));
        }
    }
    if iv.is_empty() {
        return 0.0;
    }
    iv.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for (a, b) in iv {
        match merged.last_mut() {
            Some(m) if a <= m.1 => m.1 = m.1.max(b),
            _ => merged.push((a, b)),
        }
    }
    let mut best = (0.0, 0.0);
    for k in 0..merged.len() {
        let end = merged[k].1;
        let next = if k + 1 < merged.len() {
            merged[k + 1].0
        } else {
            merged[0].0 + TAU
        };
        if next - end > best.0 {
            best = (next - end, (end + next) / 2.0);
        }
    }
    best.1.rem_euclid(TAU)
}

fn shift_cut(c: &Cut, seam: f64, r_ref: f64) -> Cut {
    let (a, _) = theta_range(c, r_ref);
    let d = (a - seam).rem_euclid(TAU) - a;
    let footprint = match c.footprint {
        Footprint::Circle { theta, z, radius } => Footprint::Circle {
            theta: theta + d,
            z,
            radius,
        },
        Footprint::Rect {
            theta0,
            theta1,
            z0,
            z1,
        } => Footprint::Rect {
            theta0: theta0 + d,
            theta1: theta1 + d,
            z0,
            z1,
        },
    };
    Cut {
        footprint,
        depth: c.depth,
    }
}

fn dedup2(p: (f64, f64)) -> Vec<f64> {
    if p.0 == p.1 {
        vec![p.0]
    } else {
        vec![p.0, p.1]
    }
}

struct Builder<'a> {
    lines: &'a [f64],
    radii: &'a [f64],
    map: HashMap<(u32, u64, u8), u32>,
    mesh: Mesh,
}

impl Builder<'_> {
    fn vertex(&mut self, line: usize, z: f64, level: u8) -> u32 {
        let key = (line as u32, z.to_bits(), level);
        if let Some(&v) = self.map.get(&key) {
            return v;
        }
        let (t, r) = (self.lines[line], self.radii[level as usize]);
        self.mesh.vertices.push([r * t.cos(), r * t.sin(), z]);
        let v = (self.mesh.vertices.len() - 1) as u32;
        self.map.insert(key, v);
        v
    }

    fn push(&mut self, t: [u32; 3], want: [f64; 3]) {
        let [a, b, c] = t.map(|i| self.mesh.vertices[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let d = n[0] * want[0] + n[1] * want[1] + n[2] * want[2];
        self.mesh
            .triangles
            .push(if d < 0.0 { [t[0], t[2], t[1]] } else { t });
    }

    fn quad(&mut self, q: [u32; 4], want: [f64; 3]) {
        self.push([q[0], q[1], q[2]], want);
        self.push([q[0], q[2], q[3]], want);
    }

    /// Triangulate the strip between the chain `left` on meridian `i` and `right` on `j`
    /// (both ascending in z), on radius level `level`, facing out (or in, toward the axis).
    #[allow(clippy::too_many_arguments)]
    fn zip(
        &mut self,
        i: usize,
        ta: f64,
        left: &[f64],
        j: usize,
        tb: f64,
        right: &[f64],
        level: u8,
        outward: bool,
    ) {
        if left.is_empty() || right.is_empty() {
            return;
        }
        // In (θ, z) the zipper's triangles are counter-clockwise, which is outward on the
        // cylinder; inner surfaces get the reverse.
        let l: Vec<u32> = left.iter().map(|&z| self.vertex(i, z, level)).collect();
        let r: Vec<u32> = right.iter().map(|&z| self.vertex(j, z, level)).collect();
        let _ = (ta, tb);
        let (mut a, mut b) = (0usize, 0usize);
        while a + 1 < l.len() || b + 1 < r.len() {
            let take_left = b + 1 >= r.len() || (a + 1 < l.len() && left[a + 1] <= right[b + 1]);
            let t = if take_left {
                a += 1;
                [l[a - 1], r[b], l[a]]
            } else {
                b += 1;
                [l[a], r[b - 1], r[b]]
            };
            self.mesh
                .triangles
                .push(if outward { t } else { [t[0], t[2], t[1]] });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every directed edge must have its reverse exactly once: closed and oriented.
    pub(crate) fn closed_and_oriented(m: &Mesh) -> bool {
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a, b)).or_default() += 1;
            }
        }
        edges
            .iter()
            .all(|(&(a, b), &n)| n == 1 && edges.get(&(b, a)) == Some(&1))
    }

    fn spec() -> TubeSpec {
        TubeSpec {
            r_in: 10e-3,
            r_out: 17.5e-3,
            z0: 0.0,
            z1: 40e-3,
            r_ref: 17.5e-3,
            chord_error: 5e-6,
            min_meridians: 0,
            rim_spacing: 0.0,
        }
    }

    #[test]
    fn plain_tube_is_closed_with_the_annulus_volume() {
        let s = spec();
        let m = tube_mesh(&s, &[]).unwrap();
        assert!(closed_and_oriented(&m));
        let exact = PI * (s.r_out.powi(2) - s.r_in.powi(2)) * (s.z1 - s.z0);
        let rel = (m.signed_volume() - exact) / exact;
        assert!(rel < 0.0 && rel > -1e-3, "{rel}");
    }

    #[test]
    fn tube_with_holes_and_grooves_is_closed_and_loses_their_volume() {
        // Fine facets: a cut adds meridians along the whole part, which shrinks the facet sag
        // there; at 0.2 µm that and the polygon's deficit are far below the tolerance.
        let s = TubeSpec {
            chord_error: 0.2e-6,
            ..spec()
        };
        let cuts = [
            Cut {
                footprint: Footprint::Circle {
                    theta: 1.0,
                    z: 10e-3,
                    radius: 1e-3,
                },
                depth: Depth::Through,
            },
            Cut {
                footprint: Footprint::Rect {
                    theta0: 0.9,
                    theta1: 1.3,
                    z0: 14e-3,
                    z1: 20e-3,
                },
                depth: Depth::Groove {
                    bottom_radius: 16e-3,
                },
            },
            Cut {
                footprint: Footprint::Rect {
                    theta0: 1.3,
                    theta1: 1.5,
                    z0: 22e-3,
                    z1: 24e-3,
                },
                depth: Depth::Through,
            },
        ];
        let m = tube_mesh(&s, &cuts).unwrap();
        assert!(closed_and_oriented(&m));
        // Rims sampled densely (scan-like test meshes): still closed, same solid.
        let dense = TubeSpec {
            rim_spacing: 0.3e-3,
            ..s.clone()
        };
        let md = tube_mesh(&dense, &cuts).unwrap();
        assert!(closed_and_oriented(&md));
        assert!(md.vertices.len() > m.vertices.len() + 4 * 18);
        let dv = (md.signed_volume() - m.signed_volume()).abs() / m.signed_volume();
        assert!(dv < 1e-12, "{dv}");
        let plain = tube_mesh(&s, &[]).unwrap().signed_volume();
        // Radial extrusion: a footprint of area A at r_ref covers angle-area A/r_ref, so the
        // removed volume is (A / r_ref) · (r_b² − r_a²) / 2.
        let removed = |area: f64, ra: f64, rb: f64| area / s.r_ref * (rb * rb - ra * ra) / 2.0;
        let expected = removed(PI * 1e-6, s.r_in, s.r_out)
            + removed(0.4 * s.r_ref * 6e-3, 16e-3, s.r_out)
            + removed(0.2 * s.r_ref * 2e-3, s.r_in, s.r_out);
        let got = plain - m.signed_volume();
        assert!(
            (got - expected).abs() / expected < 2e-3,
            "{got} vs {expected}"
        );
    }

    #[test]
    fn overlapping_cuts_are_refused() {
        let c = Cut {
            footprint: Footprint::Circle {
                theta: 1.0,
                z: 10e-3,
                radius: 1e-3,
            },
            depth: Depth::Through,
        };
        let mut d = c;
        d.footprint = Footprint::Circle {
            theta: 1.05,
            z: 10.5e-3,
            radius: 1e-3,
        };
        assert!(tube_mesh(&spec(), &[c, d]).is_err());
    }
}

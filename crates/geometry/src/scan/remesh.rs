//! Isotropic, feature-preserving remeshing of a closed triangle mesh (the density step of
//! [`scan_like`](super::scan_like)).
//!
//! A CAD export of a valve part is made of long thin strips: the tube mesher cuts the
//! circumference into columns at every meridian where a cut has a vertex, so some columns are
//! a few µm wide, and midpoint refinement keeps their shape. [`remesh`] makes the triangles
//! isotropic with the loop of Botsch and Kobbelt ("A remeshing approach to multiresolution
//! modeling", 2004). With `h = 0.75·max_edge` the target edge length:
//!
//! 1. **split** every edge longer than `4/3·h = max_edge` at its midpoint, longest first
//!    (feature edges: longer than `max_edge / 2`, so that rims are sampled at about half the
//!    spacing across them, as a scan samples them at its point spacing);
//! 2. **collapse** every edge shorter than `4/5·h` (feature edges `2/5·h`) where safe (below);
//! 3. **flip** every edge that is not locally Delaunay (opposite angles adding up to more than
//!    180°), only between near-coplanar triangles (normals within 30°);
//! 4. **relax**: each movable vertex goes to the centroid of its neighbours, projected onto its
//!    tangent plane and then onto the *original* surface.
//!
//! Before the `iterations` rounds at `max_edge`, split, collapse and flip run at `2^k·max_edge`
//! from the longest input edge down: a 58 mm long strip split straight to 0.3 mm makes
//! hundreds of slivers for the collapses to remove, level by level the widths go early and
//! each level's work is proportional to its size. A last split and flip pass follows, so no
//! edge is longer than `max_edge`.
//!
//! **What does not move.** An edge whose dihedral angle exceeds `feature_angle_deg` (30° by
//! default; the valve's rims are 90°, the facets of its cylinders under 5°) is a feature edge.
//! Every original vertex on a feature edge is fixed: never moved, never collapsed, so feature
//! lines keep all their original vertices (a rim sampled every 0.05 mm keeps that density) and
//! their corners. A vertex made by splitting a feature edge lies on that original straight
//! segment and moves, or is collapsed, only along it, between the segment's fixed ends.
//! Feature edges are never flipped. Every other vertex stays on the original surface: after
//! each move it is projected onto the nearest original triangle of its own smooth patch
//! (reached by walking across non-feature edges), and a move whose projection lands farther
//! than `max_deviation` from the tangent-plane target (off the patch) is not made. One
//! exception: a split whose projected midpoint lands near an end of its edge (the walk did
//! not reach the triangle under it) keeps the chord's midpoint, off the surface by the
//! chord's sagitta, until a relaxation moves it (on the reference valve at 0.4 mm every vertex
//! ends within 1e-9 mm of the surface).
//!
//! **Safety.** The mesh stays closed, manifold, consistently oriented and of the same genus: a
//! collapse needs the link condition (the edge's ends share exactly the two opposite
//! vertices), neither opposite vertex may drop below valence 3, no new edge may exceed
//! `max_edge` and no triangle around it may turn by more than 20° or become degenerate; a
//! flip needs both ends at valence ≥ 4, the new edge absent and both new triangles facing the
//! old normal. Between the vertices the surface changes too (a triangle spanning a crease of a
//! faceted cylinder cuts a chord under it): a collapse or a move is refused when the centroid
//! of a new triangle lies farther than `max_deviation` from the original surface, a flip when
//! the old and the new diagonal pass farther apart than that. The default is
//! `max_edge / 200` (2 µm at 0.4 mm). The size is uniform: the walls of small holes (radius
//! `R` with `h²/(8R)` above `max_deviation`) keep narrower triangles along their facets.
//! A split pass stops after 8 splits per triangle (a guard against a needle whose other side
//! would be split again and again).
//!
//! Everything is deterministic: the passes visit edges and vertices in index (or length)
//! order and the moves are applied one vertex at a time.

use super::scanlike::compact;
use super::vec3::{add, cross, dot, norm, normalize, scale, sub, triangle_cross};
use crate::mesh::Mesh;

type V3 = [f64; 3];
const NONE: u32 = u32::MAX;

/// What [`remesh`] aims at.
#[derive(Debug, Clone, PartialEq)]
pub struct RemeshOptions {
    /// Longest edge of the result, mesh unit; the target length is `0.75·max_edge`.
    pub max_edge: f64,
    /// Dihedral angle above which an edge is a feature, degrees.
    pub feature_angle_deg: f64,
    /// Largest distance of a new triangle's centroid (collapse, move) or of the new
    /// diagonal (flip) from the original surface, mesh unit.
    pub max_deviation: f64,
    /// Rounds of split, collapse, flip and relax.
    pub iterations: usize,
}

impl RemeshOptions {
    /// The defaults for `max_edge`: features above 30°, deviation `max_edge / 200`, 5 rounds.
    pub fn new(max_edge: f64) -> Self {
        RemeshOptions {
            max_edge,
            feature_angle_deg: 30.0,
            max_deviation: max_edge / 200.0,
            iterations: 5,
        }
    }
}

/// Why a mesh cannot be remeshed.
#[derive(Debug, Clone, PartialEq)]
pub struct NotClosedManifold(pub String);

impl std::fmt::Display for NotClosedManifold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "not a closed, oriented 2-manifold: {}", self.0)
    }
}

/// An isotropic remesh of the closed mesh `mesh`; see the module documentation.
pub fn remesh(mesh: &Mesh, options: &RemeshOptions) -> Result<Mesh, NotClosedManifold> {
    assert!(options.max_edge > 0.0, "max_edge must be positive");
    let orig = Original::new(mesh, options)?;
    let mut w = Work::new(&orig, options);
    // Coarse to fine: a CAD strip 58 mm long and 10 µm wide split straight to 0.3 mm makes
    // hundreds of slivers that the collapses then remove; at twice the length per level the
    // collapses remove the widths early and every level does work in proportion to its size.
    let longest = (0..w.topo.opp.len() as u32)
        .map(|h| w.len2(h))
        .fold(0.0, f64::max)
        .sqrt();
    let mut levels = vec![options.max_edge];
    while levels.last().is_some_and(|&e| 2.0 * e < longest) && levels.len() < 12 {
        levels.push(2.0 * levels.last().copied().unwrap_or(0.0));
    }
    for &e in levels.iter().rev().skip(1) {
        w.set_edge(e);
        w.split_pass();
        w.collapse_pass();
        w.flip_pass();
    }
    w.set_edge(options.max_edge);
    for _ in 0..options.iterations {
        w.split_pass();
        w.collapse_pass();
        w.flip_pass();
        w.relax_pass();
    }
    w.split_pass();
    w.flip_pass();
    Ok(w.into_mesh())
}

fn next(h: u32) -> u32 {
    if h % 3 == 2 { h - 2 } else { h + 1 }
}

fn prev(h: u32) -> u32 {
    if h.is_multiple_of(3) { h + 2 } else { h - 1 }
}

/// Half-edge `3t + k` runs from corner `k` of triangle `t` to corner `k + 1`.
struct Topology {
    tri: Vec<[u32; 3]>,
    opp: Vec<u32>,
    /// One outgoing half-edge per vertex (`NONE` once the vertex is gone).
    vhe: Vec<u32>,
}

impl Topology {
    fn build(mesh: &Mesh) -> Result<Self, NotClosedManifold> {
        let nv = mesh.vertices.len();
        let tri = mesh.triangles.clone();
        let nh = tri.len() * 3;
        if tri.is_empty() {
            return Err(NotClosedManifold("no triangles".into()));
        }
        // Outgoing half-edges of each vertex (counting sort by origin).
        let mut start = vec![0u32; nv + 1];
        for t in &tri {
            for &v in t {
                if v as usize >= nv {
                    return Err(NotClosedManifold(format!("vertex index {v} out of range")));
                }
                start[v as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut out = vec![0u32; nh];
        for (t, tr) in tri.iter().enumerate() {
            for (k, &v) in tr.iter().enumerate() {
                let v = v as usize;
                out[fill[v] as usize] = (3 * t + k) as u32;
                fill[v] += 1;
            }
        }
        let dst = |h: u32| tri[h as usize / 3][(h as usize % 3 + 1) % 3];
        let org = |h: u32| tri[h as usize / 3][h as usize % 3];
        let mut opp = vec![NONE; nh];
        for h in 0..nh as u32 {
            let (a, b) = (org(h), dst(h));
            if a == b {
                return Err(NotClosedManifold(format!(
                    "triangle {} repeats a vertex",
                    h / 3
                )));
            }
            let mut found = NONE;
            let mut same = 0;
            for &g in &out[start[a as usize] as usize..start[a as usize + 1] as usize] {
                if dst(g) == b {
                    same += 1;
                }
            }
            for &g in &out[start[b as usize] as usize..start[b as usize + 1] as usize] {
                if dst(g) == a {
                    if found != NONE {
                        found = NONE - 1;
                        break;
                    }
                    found = g;
                }
            }
            if found == NONE || found == NONE - 1 || same != 1 {
                return Err(NotClosedManifold(format!(
                    "edge {a}-{b} is open, non-manifold or inconsistently oriented"
                )));
            }
            opp[h as usize] = found;
        }
        let mut vhe = vec![NONE; nv];
        for v in 0..nv {
            if start[v] < start[v + 1] {
                vhe[v] = out[start[v] as usize];
            }
        }
        let topo = Topology { tri, opp, vhe };
        // Each vertex must have a single fan.
        for v in 0..nv {
            if topo.vhe[v] == NONE {
                continue;
            }
            let n = (start[v + 1] - start[v]) as usize;
            let mut h = topo.vhe[v];
            let mut count = 0;
            loop {
                count += 1;
                h = topo.opp[prev(h) as usize];
                if h == topo.vhe[v] || count > n {
                    break;
                }
            }
            if count != n {
                return Err(NotClosedManifold(format!("vertex {v} is non-manifold")));
            }
        }
        Ok(topo)
    }

    fn org(&self, h: u32) -> u32 {
        self.tri[h as usize / 3][h as usize % 3]
    }

    fn dst(&self, h: u32) -> u32 {
        self.tri[h as usize / 3][(h as usize % 3 + 1) % 3]
    }

    /// The outgoing half-edges of `v`, in fan order.
    fn outgoing(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        let h0 = self.vhe[v as usize];
        let mut h = h0;
        loop {
            out.push(h);
            h = self.opp[prev(h) as usize];
            if h == h0 || out.len() > 100_000 {
                break;
            }
        }
    }
}

/// The input surface, kept for projection.
struct Original {
    pos: Vec<V3>,
    topo: Topology,
    feat: Vec<bool>,
    n_vertices: usize,
}

impl Original {
    fn new(mesh: &Mesh, o: &RemeshOptions) -> Result<Self, NotClosedManifold> {
        let feature_angle_deg = o.feature_angle_deg;
        let topo = Topology::build(mesh)?;
        let pos = mesh.vertices.clone();
        let normals: Vec<V3> = topo
            .tri
            .iter()
            .map(|t| triangle_cross(pos[t[0] as usize], pos[t[1] as usize], pos[t[2] as usize]))
            .collect();
        let cos_f = feature_angle_deg.to_radians().cos();
        let feat: Vec<bool> = (0..topo.opp.len())
            .map(|h| {
                let (n0, n1) = (normals[h / 3], normals[topo.opp[h] as usize / 3]);
                let l = norm(n0) * norm(n1);
                // A degenerate triangle has no normal: its edges are kept as they are.
                l.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || dot(n0, n1) < cos_f * l
            })
            .collect();
        Ok(Original {
            pos,
            topo,
            feat,
            n_vertices: mesh.vertices.len(),
        })
    }

    fn corners(&self, f: u32) -> [V3; 3] {
        let t = self.topo.tri[f as usize];
        [
            self.pos[t[0] as usize],
            self.pos[t[1] as usize],
            self.pos[t[2] as usize],
        ]
    }

    /// Every original triangle around original vertex `v`.
    fn fan(&self, v: u32, out: &mut Vec<u32>) {
        let h0 = self.topo.vhe[v as usize];
        if h0 == NONE {
            return;
        }
        let mut h = h0;
        loop {
            out.push(h / 3);
            h = self.topo.opp[prev(h) as usize];
            if h == h0 {
                break;
            }
        }
    }

    /// The point of the original surface nearest `p`, starting from the nearest of `start`
    /// and walking across non-feature edges while that gets nearer; with its triangle.
    fn project(&self, p: V3, start: &[u32]) -> (V3, u32) {
        let mut best = (f64::INFINITY, [0.0; 3], NONE, [0.0; 3]);
        for &f in start {
            let (q, bary) = closest_on_triangle(p, self.corners(f));
            let d = dist2(p, q);
            if d < best.0 {
                best = (d, q, f, bary);
            }
        }
        let mut cand: Vec<u32> = Vec::with_capacity(16);
        for _ in 0..256 {
            let (d0, _, f, bary) = best;
            cand.clear();
            for k in 0..3u32 {
                // Edge k runs from corner k to k+1; the point is on it when the barycentric
                // coordinate of the opposite corner (k+2) is zero.
                if bary[((k + 2) % 3) as usize] <= 0.0 {
                    let h = 3 * f + k;
                    if !self.feat[h as usize] {
                        cand.push(self.topo.opp[h as usize] / 3);
                    }
                }
                // At corner k: the fan around it within the patch.
                if bary[k as usize] >= 1.0 {
                    self.patch_fan(3 * f + k, &mut cand);
                }
            }
            let mut moved = false;
            for &g in &cand {
                let (q, b) = closest_on_triangle(p, self.corners(g));
                let d = dist2(p, q);
                if d < best.0 && d < d0 * (1.0 - 1e-12) {
                    best = (d, q, g, b);
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
        (best.1, best.2)
    }

    /// Triangles around the origin of half-edge `h0`, turning both ways until a feature edge.
    fn patch_fan(&self, h0: u32, out: &mut Vec<u32>) {
        let t = &self.topo;
        let mut h = h0;
        for _ in 0..10_000 {
            let p = prev(h);
            if self.feat[p as usize] {
                break;
            }
            h = t.opp[p as usize];
            if h == h0 {
                return;
            }
            out.push(h / 3);
        }
        let mut h = h0;
        for _ in 0..10_000 {
            if self.feat[h as usize] {
                break;
            }
            h = next(t.opp[h as usize]);
            if h == h0 {
                return;
            }
            out.push(h / 3);
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// An original vertex on a feature edge: never moves.
    Fixed,
    /// On the original feature segment with this index, between its fixed ends.
    Line(u32),
    /// In a smooth patch, on the original triangle `oface`.
    Free,
}

struct Work<'o> {
    orig: &'o Original,
    pos: Vec<V3>,
    topo: Topology,
    feat: Vec<bool>,
    kind: Vec<Kind>,
    /// Original triangle a free vertex lies on; original feature half-edge a line vertex
    /// lies on.
    oface: Vec<u32>,
    /// Original feature segments (ends are fixed original vertices).
    segs: Vec<[u32; 2]>,
    /// Longest edge of the current level (coarse to fine).
    level: f64,
    eps: f64,
    ring: Vec<u32>,
    ring2: Vec<u32>,
    faces: Vec<u32>,
}

const COS_TURN: f64 = 0.939_692_620_785_908_4; // cos 20°
const COS_FLIP_DIHEDRAL: f64 = 0.866_025_403_784_438_6; // cos 30°

impl<'o> Work<'o> {
    fn new(orig: &'o Original, o: &RemeshOptions) -> Self {
        let topo = Topology {
            tri: orig.topo.tri.clone(),
            opp: orig.topo.opp.clone(),
            vhe: orig.topo.vhe.clone(),
        };
        let nv = orig.n_vertices;
        let mut kind = vec![Kind::Free; nv];
        let mut oface = vec![NONE; nv];
        for (h, &f) in orig.feat.iter().enumerate() {
            let v = topo.org(h as u32) as usize;
            oface[v] = (h / 3) as u32;
            if f {
                kind[v] = Kind::Fixed;
            }
        }
        let segs = Vec::new();
        // A line vertex's `oface` is the original feature half-edge it lies on.
        for h in 0..orig.feat.len() as u32 {
            let v = topo.org(h) as usize;
            if orig.feat[h as usize] && matches!(kind[v], Kind::Line(_)) {
                oface[v] = h;
            }
        }
        Work {
            orig,
            pos: orig.pos.clone(),
            feat: orig.feat.clone(),
            topo,
            kind,
            oface,
            segs,
            level: o.max_edge,
            eps: o.max_deviation,
            ring: Vec::new(),
            ring2: Vec::new(),
            faces: Vec::new(),
        }
    }

    fn set_edge(&mut self, max_edge: f64) {
        self.level = max_edge;
    }

    /// Longest wanted length of the edge of `h`, squared: feature lines are sampled at half
    /// the edge length, as a scan samples a rim at its point spacing across it.
    fn edge_target2(&self, h: u32) -> f64 {
        let t = self.level * self.level;
        if self.feat[h as usize] { 0.25 * t } else { t }
    }

    fn too_long(&self, h: u32) -> bool {
        self.len2(h) > self.edge_target2(h)
    }

    fn alive(&self, t: usize) -> bool {
        self.topo.tri[t][0] != NONE
    }

    fn len2(&self, h: u32) -> f64 {
        dist2(
            self.pos[self.topo.org(h) as usize],
            self.pos[self.topo.dst(h) as usize],
        )
    }

    fn link(&mut self, x: u32, y: u32, f: bool) {
        self.topo.opp[x as usize] = y;
        self.topo.opp[y as usize] = x;
        self.feat[x as usize] = f;
        self.feat[y as usize] = f;
    }

    /// Original triangles to start a projection from near vertex `v`.
    fn start_faces(&self, v: u32, out: &mut Vec<u32>) {
        match self.kind[v as usize] {
            Kind::Free => out.push(self.oface[v as usize]),
            Kind::Fixed => self.orig.fan(v, out),
            Kind::Line(_) => {
                let h = self.oface[v as usize];
                out.push(h / 3);
                out.push(self.orig.topo.opp[h as usize] / 3);
            }
        }
    }

    /// The original feature half-edge that holds `m`, on the feature line from `a` towards
    /// `b` (`m` lies between them on it).
    fn feature_edge_at(&self, a: u32, b: u32, m: V3) -> u32 {
        let dir = sub(self.pos[b as usize], self.pos[a as usize]);
        let start = match self.kind[a as usize] {
            Kind::Line(_) => self.oface[a as usize],
            _ => self.feature_out(a, dir),
        };
        self.walk_line(start, dir, m)
    }

    /// The original feature half-edge out of original vertex `w` that points most along
    /// `dir` (`NONE` if none).
    fn feature_out(&self, w: u32, dir: V3) -> u32 {
        let o = self.orig;
        let h0 = o.topo.vhe[w as usize];
        let (mut h, mut best, mut best_dot) = (h0, NONE, f64::NEG_INFINITY);
        loop {
            if o.feat[h as usize] {
                let d = sub(o.pos[o.topo.dst(h) as usize], o.pos[w as usize]);
                let c = dot(d, dir) / norm(d);
                if c > best_dot {
                    (best, best_dot) = (h, c);
                }
            }
            h = o.topo.opp[prev(h) as usize];
            if h == h0 {
                return best;
            }
        }
    }

    /// From original feature half-edge `e`, along the line in direction `dir`, the original
    /// edge that holds `m`.
    fn walk_line(&self, mut e: u32, dir: V3, m: V3) -> u32 {
        let o = self.orig;
        let along = |w: u32| self.feature_out(w, dir);
        for _ in 0..1_000_000 {
            let (p, q) = (o.pos[o.topo.org(e) as usize], o.pos[o.topo.dst(e) as usize]);
            let pq = sub(q, p);
            let u = dot(sub(m, p), pq) / dot(pq, pq);
            if (0.0..=1.0).contains(&u) {
                return e;
            }
            // Step to the next original edge of the line, in the direction `dir`.
            let w = if dot(pq, dir) > 0.0 {
                o.topo.dst(e)
            } else {
                o.topo.org(e)
            };
            let n = along(w);
            if n == NONE || n == e || n == o.topo.opp[e as usize] {
                return e;
            }
            e = n;
        }
        e
    }

    /// Distance of the centroid of `(p, q, r)` from the original surface, starting near the
    /// vertices `vs`.
    fn centroid_deviation(&mut self, p: [V3; 3], vs: [u32; 3]) -> f64 {
        let c = scale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
        let mut faces = std::mem::take(&mut self.faces);
        faces.clear();
        // A free vertex's own triangle is the cheapest start; fans only when there is none.
        for &v in &vs {
            if self.kind[v as usize] == Kind::Free {
                faces.push(self.oface[v as usize]);
            }
        }
        if faces.is_empty() {
            self.start_faces(vs[0], &mut faces);
        }
        let (q, _) = self.orig.project(c, &faces);
        self.faces = faces;
        norm(sub(c, q))
    }

    /// Split the edges longer than `max_edge`, longest first (longest-edge bisection keeps
    /// the shapes: splitting in index order fans long edges out of one vertex).
    fn split_pass(&mut self) {
        use std::collections::BinaryHeap;
        let mut heap: BinaryHeap<(u64, std::cmp::Reverse<u32>)> = BinaryHeap::new();
        for h in 0..(self.topo.tri.len() * 3) as u32 {
            if self.alive(h as usize / 3) && h < self.topo.opp[h as usize] && self.too_long(h) {
                heap.push((self.len2(h).to_bits(), std::cmp::Reverse(h)));
            }
        }
        // Safety net: a needle whose split is refused (its opposite vertex on the edge) can
        // have its other side split again and again; no level needs more than 8 splits per
        // triangle it starts with.
        let budget = 8 * self.topo.tri.len() + 1000;
        let mut splits = 0usize;
        while let Some((bits, std::cmp::Reverse(h))) = heap.pop() {
            if splits > budget {
                break;
            }
            // Stale entries (the edge was split or rewritten) are skipped.
            if !self.alive(h as usize / 3) || self.len2(h).to_bits() != bits {
                continue;
            }
            if !self.too_long(h) || !self.split(h) {
                continue;
            }
            splits += 1;
            let m = (self.pos.len() - 1) as u32;
            let mut ring = std::mem::take(&mut self.ring);
            self.topo.outgoing(m, &mut ring);
            for &e in &ring {
                for x in [e, next(e)] {
                    if self.too_long(x) {
                        let x = x.min(self.topo.opp[x as usize]);
                        heap.push((self.len2(x).to_bits(), std::cmp::Reverse(x)));
                    }
                }
            }
            self.ring = ring;
        }
    }

    fn split(&mut self, h: u32) -> bool {
        let t = &self.topo;
        let g = t.opp[h as usize];
        let (t0, t1) = (h / 3, g / 3);
        let (a, b, c) = (t.org(h), t.dst(h), t.dst(next(h)));
        let d = t.dst(next(g));
        if c == d {
            return false;
        }
        let (h_bc, h_ca) = (next(h), prev(h));
        let (g_ad, g_db) = (next(g), prev(g));
        let (o_bc, o_ca, o_ad, o_db) = (
            t.opp[h_bc as usize],
            t.opp[h_ca as usize],
            t.opp[g_ad as usize],
            t.opp[g_db as usize],
        );
        let f = &self.feat;
        let (f_ab, f_bc, f_ca, f_ad, f_db) = (
            f[h as usize],
            f[h_bc as usize],
            f[h_ca as usize],
            f[g_ad as usize],
            f[g_db as usize],
        );
        let mid = scale(add(self.pos[a as usize], self.pos[b as usize]), 0.5);
        let m = self.pos.len() as u32;
        let (kind, p, face) = if f_ab {
            let seg = match (self.kind[a as usize], self.kind[b as usize]) {
                (Kind::Line(s), _) | (_, Kind::Line(s)) => s,
                _ => {
                    self.segs.push([a, b]);
                    (self.segs.len() - 1) as u32
                }
            };
            (Kind::Line(seg), mid, self.feature_edge_at(a, b, mid))
        } else {
            let mut faces = std::mem::take(&mut self.faces);
            faces.clear();
            // A free end knows its patch; feature ends only offer their whole fans.
            let free = |v: u32| self.kind[v as usize] == Kind::Free;
            if free(a) || !free(b) {
                self.start_faces(a, &mut faces);
            }
            if free(b) || !free(a) {
                self.start_faces(b, &mut faces);
            }
            let (q, face) = self.orig.project(mid, &faces);
            self.faces = faces;
            // The projection of the midpoint can land on (or next to) one of the ends, when
            // the patch walk from a rim vertex's fan does not reach the triangle under the
            // midpoint. Such a split makes a zero-length edge and leaves the other half as
            // long as the whole: the level at 0.58 mm of the reference spool split one edge
            // two million times. The midpoint itself is kept then (on the chord, off the
            // surface by its sagitta); the relaxation projects it again later.
            let half = 0.5 * dist2(self.pos[a as usize], self.pos[b as usize]).sqrt();
            let q = if dist2(q, mid).sqrt() > 0.5 * half {
                mid
            } else {
                q
            };
            (Kind::Free, q, face)
        };
        self.pos.push(p);
        self.kind.push(kind);
        self.oface.push(face);
        self.topo.vhe.push(NONE);
        let t2 = self.topo.tri.len() as u32;
        let t3 = t2 + 1;
        self.topo.tri.push([NONE; 3]);
        self.topo.tri.push([NONE; 3]);
        self.topo.opp.extend([NONE; 6]);
        self.feat.extend([false; 6]);
        let tri = &mut self.topo.tri;
        tri[t0 as usize] = [a, m, c];
        tri[t2 as usize] = [m, b, c];
        tri[t1 as usize] = [b, m, d];
        tri[t3 as usize] = [m, a, d];
        self.link(3 * t0, 3 * t3, f_ab);
        self.link(3 * t0 + 1, 3 * t2 + 2, false);
        self.link(3 * t2, 3 * t1, f_ab);
        self.link(3 * t1 + 1, 3 * t3 + 2, false);
        self.link(3 * t0 + 2, o_ca, f_ca);
        self.link(3 * t2 + 1, o_bc, f_bc);
        self.link(3 * t1 + 2, o_db, f_db);
        self.link(3 * t3 + 1, o_ad, f_ad);
        let vhe = &mut self.topo.vhe;
        vhe[a as usize] = 3 * t0;
        vhe[m as usize] = 3 * t0 + 1;
        vhe[c as usize] = 3 * t0 + 2;
        vhe[b as usize] = 3 * t2 + 1;
        vhe[d as usize] = 3 * t1 + 2;
        true
    }

    fn collapse_pass(&mut self) {
        let mut h = 0u32;
        while (h as usize) < self.topo.tri.len() * 3 {
            if self.alive(h as usize / 3) {
                let g = self.topo.opp[h as usize];
                let short = 0.36 * self.edge_target2(h);
                if h < g && self.len2(h) < short && !self.collapse(h) {
                    self.collapse(g);
                }
            }
            h += 1;
        }
    }

    /// Collapse half-edge `h` (a → b): `a` goes, `b` stays where it is. `false` when unsafe.
    fn collapse(&mut self, h: u32) -> bool {
        let (a, b) = (self.topo.org(h), self.topo.dst(h));
        match self.kind[a as usize] {
            Kind::Fixed => return false,
            Kind::Line(s) => {
                let on_line =
                    self.kind[b as usize] == Kind::Line(s) || self.segs[s as usize].contains(&b);
                if !self.feat[h as usize] || !on_line {
                    return false;
                }
            }
            Kind::Free => {}
        }
        let g = self.topo.opp[h as usize];
        let (t0, t1) = (h / 3, g / 3);
        let c = self.topo.dst(next(h));
        let d = self.topo.dst(next(g));
        let (h_bc, h_ca, g_ad, g_db) = (next(h), prev(h), next(g), prev(g));
        // Only the ends' own feature edges may meet the removed triangles along a line.
        if self.feat[h_ca as usize] || self.feat[g_ad as usize] {
            return false;
        }
        let mut ring = std::mem::take(&mut self.ring);
        let mut ring2 = std::mem::take(&mut self.ring2);
        self.topo.outgoing(a, &mut ring);
        self.topo.outgoing(b, &mut ring2);
        let ok = self.collapse_is_safe(a, b, c, d, t0, t1, &ring, &ring2);
        if ok {
            let t = &self.topo;
            let (x1, x2) = (t.opp[h_bc as usize], t.opp[h_ca as usize]);
            let (y1, y2) = (t.opp[g_ad as usize], t.opp[g_db as usize]);
            let fx = self.feat[h_bc as usize] || self.feat[h_ca as usize];
            let fy = self.feat[g_ad as usize] || self.feat[g_db as usize];
            for &e in &ring {
                let f = e / 3;
                if f != t0 && f != t1 {
                    self.topo.tri[f as usize][(e % 3) as usize] = b;
                }
            }
            self.link(x1, x2, fx);
            self.link(y1, y2, fy);
            for t in [t0, t1] {
                self.topo.tri[t as usize] = [NONE; 3];
                for k in 0..3 {
                    self.topo.opp[(3 * t + k) as usize] = NONE;
                }
            }
            let vhe = &mut self.topo.vhe;
            vhe[a as usize] = NONE;
            vhe[b as usize] = x2;
            vhe[c as usize] = x1;
            vhe[d as usize] = y1;
        }
        self.ring = ring;
        self.ring2 = ring2;
        ok
    }

    #[allow(clippy::too_many_arguments)]
    fn collapse_is_safe(
        &mut self,
        a: u32,
        b: u32,
        c: u32,
        d: u32,
        t0: u32,
        t1: u32,
        ring_a: &[u32],
        ring_b: &[u32],
    ) -> bool {
        let t = &self.topo;
        // Link condition: a and b share exactly the neighbours c and d.
        let shared = ring_a
            .iter()
            .map(|&e| t.dst(e))
            .filter(|&u| ring_b.iter().any(|&e| t.dst(e) == u))
            .count();
        if shared != 2 || self.valence(c) <= 3 || self.valence(d) <= 3 {
            return false;
        }
        let pb = self.pos[b as usize];
        for &e in ring_a {
            let u = t.dst(e);
            if u != b && dist2(pb, self.pos[u as usize]) > self.level * self.level {
                return false;
            }
        }
        let mut checks: Vec<([V3; 3], [u32; 3])> = Vec::with_capacity(ring_a.len());
        for &e in ring_a {
            let f = e / 3;
            if f == t0 || f == t1 {
                continue;
            }
            let vs = t.tri[f as usize];
            let old = vs.map(|v| self.pos[v as usize]);
            let nvs = vs.map(|v| if v == a { b } else { v });
            let new = nvs.map(|v| self.pos[v as usize]);
            if !turns_little(&old, &new, COS_TURN) {
                return false;
            }
            checks.push((new, nvs));
        }
        checks
            .into_iter()
            .all(|(p, vs)| self.centroid_deviation(p, vs) <= self.eps)
    }

    fn valence(&self, v: u32) -> usize {
        let h0 = self.topo.vhe[v as usize];
        let mut h = h0;
        let mut n = 0;
        loop {
            n += 1;
            h = self.topo.opp[prev(h) as usize];
            if h == h0 || n > 100_000 {
                return n;
            }
        }
    }

    /// Flip every edge that is not locally Delaunay and may be flipped; the edges of a
    /// flipped pair's quad are looked at again (at most 10 times the edge count in all).
    fn flip_pass(&mut self) {
        let mut work: std::collections::VecDeque<u32> = (0..(self.topo.tri.len() * 3) as u32)
            .filter(|&h| self.alive(h as usize / 3) && h < self.topo.opp[h as usize])
            .collect();
        let mut budget = 10 * work.len();
        while let Some(h) = work.pop_front() {
            if budget == 0 {
                break;
            }
            budget -= 1;
            if !self.alive(h as usize / 3) || self.feat[h as usize] || !self.flip(h) {
                continue;
            }
            // h's slot now holds c→a of the new pair; its quad's outer edges may have become
            // non-Delaunay.
            let (t0, t1) = (h / 3 * 3, self.topo.opp[(h / 3 * 3 + 2) as usize] / 3 * 3);
            work.extend([t0, t0 + 1, t1, t1 + 1]);
        }
    }

    /// Flip the edge of `h` when it is not locally Delaunay and the flip is safe.
    fn flip(&mut self, h: u32) -> bool {
        let t = &self.topo;
        let g = t.opp[h as usize];
        let (a, b, c) = (t.org(h), t.dst(h), t.dst(next(h)));
        let d = t.dst(next(g));
        let p = |v: u32| self.pos[v as usize];
        let (pa, pb, pc, pd) = (p(a), p(b), p(c), p(d));
        // Locally Delaunay when the opposite angles add up to at most 180°, i.e. when
        // cot γ + cot δ ≥ 0 (with a small margin against flipping back and forth).
        if cot(pc, pa, pb) + cot(pd, pa, pb) >= -1e-9 {
            return false;
        }
        if dist2(pc, pd) > self.level * self.level {
            return false;
        }
        if c == d || self.valence(a) <= 3 || self.valence(b) <= 3 {
            return false;
        }
        let (n0, n1) = (triangle_cross(pa, pb, pc), triangle_cross(pb, pa, pd));
        let (l0, l1) = (norm(n0), norm(n1));
        if !(l0 > 0.0 && l1 > 0.0) || dot(n0, n1) < COS_FLIP_DIHEDRAL * l0 * l1 {
            return false;
        }
        let nav = add(scale(n0, 1.0 / l0), scale(n1, 1.0 / l1));
        let (m0, m1) = (triangle_cross(pc, pa, pd), triangle_cross(pd, pb, pc));
        let tiny = 1e-12 * dist2(pc, pd);
        if dot(m0, nav) <= tiny || dot(m1, nav) <= tiny {
            return false;
        }
        if segment_distance(pa, pb, pc, pd) > self.eps {
            return false;
        }
        let mut ring = std::mem::take(&mut self.ring);
        self.topo.outgoing(c, &mut ring);
        let exists = ring.iter().any(|&e| self.topo.dst(e) == d);
        self.ring = ring;
        if exists {
            return false;
        }
        let t = &self.topo;
        let (t0, t1) = (h / 3, g / 3);
        let (h_bc, h_ca, g_ad, g_db) = (next(h), prev(h), next(g), prev(g));
        let (o_bc, o_ca, o_ad, o_db) = (
            t.opp[h_bc as usize],
            t.opp[h_ca as usize],
            t.opp[g_ad as usize],
            t.opp[g_db as usize],
        );
        let f = &self.feat;
        let (f_bc, f_ca, f_ad, f_db) = (
            f[h_bc as usize],
            f[h_ca as usize],
            f[g_ad as usize],
            f[g_db as usize],
        );
        self.topo.tri[t0 as usize] = [c, a, d];
        self.topo.tri[t1 as usize] = [d, b, c];
        self.link(3 * t0, o_ca, f_ca);
        self.link(3 * t0 + 1, o_ad, f_ad);
        self.link(3 * t1, o_db, f_db);
        self.link(3 * t1 + 1, o_bc, f_bc);
        self.link(3 * t0 + 2, 3 * t1 + 2, false);
        let vhe = &mut self.topo.vhe;
        vhe[a as usize] = 3 * t0 + 1;
        vhe[b as usize] = 3 * t1 + 1;
        vhe[c as usize] = 3 * t0;
        vhe[d as usize] = 3 * t1;
        true
    }

    fn relax_pass(&mut self) {
        let mut ring = std::mem::take(&mut self.ring);
        for v in 0..self.pos.len() as u32 {
            if self.topo.vhe[v as usize] == NONE || self.kind[v as usize] == Kind::Fixed {
                continue;
            }
            self.topo.outgoing(v, &mut ring);
            if let Some((p, face)) = self.relaxed_position(v, &ring)
                && self.move_is_safe(v, p, &ring)
            {
                self.pos[v as usize] = p;
                self.oface[v as usize] = face;
            }
        }
        self.ring = ring;
    }

    /// Where `v` goes: the neighbours' centroid, in the tangent plane and back on the
    /// original surface (free), or the middle of its two neighbours on its segment (line).
    fn relaxed_position(&self, v: u32, ring: &[u32]) -> Option<(V3, u32)> {
        let t = &self.topo;
        let p = self.pos[v as usize];
        match self.kind[v as usize] {
            Kind::Fixed => None,
            Kind::Line(s) => {
                let ends: Vec<u32> = ring
                    .iter()
                    .filter(|&&e| self.feat[e as usize])
                    .map(|&e| t.dst(e))
                    .collect();
                if ends.len() != 2 {
                    return None;
                }
                let [sa, sb] = self.segs[s as usize];
                let (pa, pb) = (self.pos[sa as usize], self.pos[sb as usize]);
                let target = scale(
                    add(self.pos[ends[0] as usize], self.pos[ends[1] as usize]),
                    0.5,
                );
                let ab = sub(pb, pa);
                let u = (dot(sub(target, pa), ab) / dot(ab, ab)).clamp(1e-9, 1.0 - 1e-9);
                let q = add(pa, scale(ab, u));
                Some((q, self.walk_line(self.oface[v as usize], sub(q, p), q)))
            }
            Kind::Free => {
                let mut q = [0.0; 3];
                let mut n = [0.0; 3];
                for &e in ring {
                    let u = self.pos[t.dst(e) as usize];
                    let w = self.pos[t.dst(next(e)) as usize];
                    q = add(q, u);
                    n = add(n, triangle_cross(p, u, w));
                }
                let q = scale(q, 1.0 / ring.len() as f64);
                let n = normalize(n);
                let dq = sub(q, p);
                let target = sub(add(p, dq), scale(n, dot(dq, n)));
                let (q, face) = self.orig.project(target, &[self.oface[v as usize]]);
                // A target off the patch (beyond a feature line) would put the vertex on
                // the line, where it does not belong: stay.
                if norm(sub(q, target)) > self.eps {
                    return None;
                }
                Some((q, face))
            }
        }
    }

    fn move_is_safe(&mut self, v: u32, p: V3, ring: &[u32]) -> bool {
        let old_p = self.pos[v as usize];
        let mut news: Vec<([V3; 3], [u32; 3])> = Vec::with_capacity(ring.len());
        for &e in ring {
            let f = e / 3;
            let vs = self.topo.tri[f as usize];
            let old = vs.map(|u| self.pos[u as usize]);
            let new = vs.map(|u| if u == v { p } else { self.pos[u as usize] });
            if !turns_little(&old, &new, COS_TURN) {
                return false;
            }
            news.push((new, vs));
        }
        self.pos[v as usize] = p;
        let ok = news
            .into_iter()
            .all(|(q, vs)| self.centroid_deviation(q, vs) <= self.eps);
        self.pos[v as usize] = old_p;
        ok
    }

    fn into_mesh(self) -> Mesh {
        let tris: Vec<[u32; 3]> = self.topo.tri.into_iter().filter(|t| t[0] != NONE).collect();
        compact(&self.pos, tris)
    }
}

/// `true` when the triangle `new` is not degenerate and its normal is within the angle of
/// `cos` of the normal of `old`.
fn turns_little(old: &[V3; 3], new: &[V3; 3], cos: f64) -> bool {
    let n0 = triangle_cross(old[0], old[1], old[2]);
    let n1 = triangle_cross(new[0], new[1], new[2]);
    let (l0, l1) = (norm(n0), norm(n1));
    let scale2 = dist2(new[0], new[1])
        .max(dist2(new[1], new[2]))
        .max(dist2(new[2], new[0]));
    l1 > 1e-12 * scale2 && dot(n0, n1) >= cos * l0 * l1
}

fn dist2(a: V3, b: V3) -> f64 {
    let d = sub(a, b);
    dot(d, d)
}

/// The cotangent of the angle at `p` of the triangle `(p, a, b)` (±∞ when degenerate).
fn cot(p: V3, a: V3, b: V3) -> f64 {
    let (u, v) = (sub(a, p), sub(b, p));
    dot(u, v) / norm(cross(u, v))
}

/// Nearest point of triangle `t` to `p` and its barycentric coordinates (Ericson, Real-Time
/// Collision Detection §5.1.5); a coordinate is exactly 0 on the opposite edge, exactly 1 at
/// its corner.
fn closest_on_triangle(p: V3, t: [V3; 3]) -> (V3, V3) {
    let [a, b, c] = t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0]);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0]);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (add(a, scale(ab, v)), [1.0 - v, v, 0.0]);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0]);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (add(a, scale(ac, w)), [1.0 - w, 0.0, w]);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (add(b, scale(sub(c, b), w)), [0.0, 1.0 - w, w]);
    }
    let denom = va + vb + vc;
    if denom == 0.0 || denom.is_nan() {
        return (a, [1.0, 0.0, 0.0]);
    }
    let (v, w) = (vb / denom, vc / denom);
    (add(a, add(scale(ab, v), scale(ac, w))), [1.0 - v - w, v, w])
}

/// Shortest distance between the segments `p1q1` and `p2q2` (Ericson §5.1.9).
fn segment_distance(p1: V3, q1: V3, p2: V3, q2: V3) -> f64 {
    let (d1, d2, r) = (sub(q1, p1), sub(q2, p2), sub(p1, p2));
    let (a, e, f) = (dot(d1, d1), dot(d2, d2), dot(d2, r));
    let (s, t);
    if a <= 0.0 && e <= 0.0 {
        return norm(r);
    }
    if a <= 0.0 {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = dot(d1, r);
        if e <= 0.0 {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = dot(d1, d2);
            let denom = a * e - b * b;
            let mut ss = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut tt = (b * ss + f) / e;
            if tt < 0.0 {
                tt = 0.0;
                ss = (-c / a).clamp(0.0, 1.0);
            } else if tt > 1.0 {
                tt = 1.0;
                ss = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = ss;
            t = tt;
        }
    }
    norm(sub(add(p1, scale(d1, s)), add(p2, scale(d2, t))))
}

#[cfg(test)]
impl Work<'_> {
    fn check(&self, what: &str) {
        let t = &self.topo;
        for h in 0..(t.tri.len() * 3) as u32 {
            if t.tri[h as usize / 3][0] == NONE {
                continue;
            }
            let g = t.opp[h as usize];
            assert_eq!(t.opp[g as usize], h, "opp of {h}");
            assert_eq!(t.org(g), t.dst(h), "org of opp {h}");
            assert_eq!(t.dst(g), t.org(h), "dst of opp {h}");
            assert_eq!(self.feat[h as usize], self.feat[g as usize]);
            let tr = t.tri[h as usize / 3];
            assert!(
                tr[0] != tr[1] && tr[1] != tr[2] && tr[2] != tr[0],
                "{what}: triangle {} {tr:?}",
                h / 3
            );
        }
        for (v, &h) in t.vhe.iter().enumerate() {
            if h != NONE {
                assert_eq!(t.org(h), v as u32, "vhe of {v}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::grid_tube::GridTube;

    #[test]
    /// Every pass leaves consistent half-edges (opposites, origins, features, fans).
    fn operations_keep_the_topology() {
        let m = GridTube::new(vec![8.0, 17.0], 36, 0.0, 20.0, 2, (0, 1)).mesh();
        let orig = Original::new(&m, &RemeshOptions::new(0.8)).unwrap();
        let mut w = Work::new(&orig, &RemeshOptions::new(0.8));
        w.check("");
        w.split_pass();
        w.check("");
        w.collapse_pass();
        w.check("");
        w.flip_pass();
        w.check("");
        w.relax_pass();
        w.check("");
    }
}

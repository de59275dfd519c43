//! Mesh health: what a person needs to know before trusting a mesh, each defect with its
//! location.
//!
//! * size: triangle and vertex counts, bounding box, a guess of the unit from the size;
//! * topology: duplicated triangles (same three vertices, any order; the later copies are
//!   reported), triangles that repeat a vertex or have (almost) no area, boundary loops
//!   (holes: edge count, perimeter, spanned area, centroid), non-manifold edges (three or
//!   more triangles), edges whose two triangles disagree on orientation;
//! * self-intersections near the interface: see [`self_intersections`].
//!
//! Topology is built without a hash map: triangles are bucketed by vertex (counting sort),
//! and each undirected edge is found from its lower vertex, which keeps a 5-million-triangle
//! part well under a second on two cores.

use super::vec3::{add, cross, dot, norm, scale, sub, triangle_cross};
use crate::mesh::Mesh;
use rayon::prelude::*;

/// Longest list of examples kept per defect kind (counts are always complete).
pub const MAX_EXAMPLES: usize = 50;

/// A triangle-level defect.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TriangleDefect {
    /// 0-based triangle index in the file.
    pub triangle: usize,
    /// For a duplicate, the index of the first copy.
    pub duplicate_of: Option<usize>,
    /// Centroid.
    pub location: [f64; 3],
    /// Area.
    pub area: f64,
}

/// An edge-level defect.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EdgeDefect {
    /// The two vertex indices.
    pub vertices: [u32; 2],
    /// How many triangles use the edge.
    pub triangles: usize,
    /// Midpoint.
    pub location: [f64; 3],
}

/// A loop of boundary edges: the rim of a hole in the surface.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BoundaryLoop {
    /// Number of edges.
    pub edges: usize,
    /// Whether the chain closed on itself (an open chain meets a non-manifold vertex).
    pub closed: bool,
    /// Length.
    pub perimeter: f64,
    /// Area of the hole: magnitude of the loop's vector area (exact for a planar rim).
    pub area: f64,
    /// Diameter of the circle of the same area.
    pub equivalent_diameter: f64,
    /// Length-weighted centroid of the rim.
    pub centroid: [f64; 3],
    /// Bounding box of the rim.
    pub bbox: ([f64; 3], [f64; 3]),
}

/// A counted list of examples.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Findings<T> {
    /// Total number found.
    pub count: usize,
    /// The first [`MAX_EXAMPLES`] of them.
    pub examples: Vec<T>,
}

impl<T> Default for Findings<T> {
    fn default() -> Self {
        Findings {
            count: 0,
            examples: Vec::new(),
        }
    }
}

impl<T> Findings<T> {
    fn push(&mut self, t: T) {
        self.count += 1;
        if self.examples.len() < MAX_EXAMPLES {
            self.examples.push(t);
        }
    }
}

/// Topology and size of one mesh.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Topology {
    /// Triangles in the file.
    pub triangles: usize,
    /// Distinct vertices.
    pub vertices: usize,
    /// Vertices no triangle uses.
    pub unused_vertices: usize,
    /// Bounding box `(min, max)`.
    pub bbox: ([f64; 3], [f64; 3]),
    /// Unit guessed from the size.
    pub unit_guess: String,
    /// Later copies of a triangle already seen.
    pub duplicated: Findings<TriangleDefect>,
    /// Triangles that repeat a vertex or whose area is below 1e-12 of the squared box size.
    pub degenerate: Findings<TriangleDefect>,
    /// Edges used by three or more triangles (duplicates excluded).
    pub non_manifold_edges: Findings<EdgeDefect>,
    /// Edges whose two triangles traverse them in the same direction.
    pub inconsistent_edges: Findings<EdgeDefect>,
    /// Boundary loops (holes), largest first; the count is complete, the list capped.
    pub holes: Findings<BoundaryLoop>,
    /// No boundary and no non-manifold edge.
    pub watertight: bool,
}

/// A guess of the unit from the largest extent of a valve part (spool or sleeve diameters
/// are 20–60 mm and lengths 40–150 mm).
pub fn guess_unit(extent: f64) -> String {
    if (5.0..=1000.0).contains(&extent) {
        "mm".into()
    } else if (0.005..0.5).contains(&extent) {
        "m".into()
    } else if (0.5..5.0).contains(&extent) {
        "cm or inch (ambiguous: declare the unit in the manifest)".into()
    } else {
        "unknown (a valve part is 20-150 mm long)".into()
    }
}

/// Analyse the topology of `mesh`; see the module documentation.
pub fn topology(mesh: &Mesh) -> Topology {
    let nv = mesh.vertices.len();
    let nt = mesh.triangles.len();
    let bbox = mesh.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
    let extent = (0..3).map(|k| bbox.1[k] - bbox.0[k]).fold(0.0, f64::max);
    let area_floor = 1e-12 * extent * extent;
    let centroid = |t: usize| {
        let [a, b, c] = mesh.corners(t);
        scale(add(add(a, b), c), 1.0 / 3.0)
    };
    let area = |t: usize| {
        let [a, b, c] = mesh.corners(t);
        0.5 * norm(triangle_cross(a, b, c))
    };

    // Bucket triangles by vertex (CSR).
    let mut start = vec![0u32; nv + 1];
    for t in &mesh.triangles {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut incident = vec![0u32; 3 * nt];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            incident[fill[v as usize] as usize] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    drop(fill);
    let unused = (0..nv).filter(|&v| start[v] == start[v + 1]).count();

    // Duplicates and topological degenerates.
    let sorted = |t: usize| {
        let mut s = mesh.triangles[t];
        s.sort_unstable();
        s
    };
    let repeats = |t: usize| {
        let [a, b, c] = mesh.triangles[t];
        a == b || b == c || a == c
    };
    // For each triangle, the earlier triangle with the same vertex set, found among the
    // triangles of its lowest vertex.
    let dup_of: Vec<Option<u32>> = (0..nt)
        .into_par_iter()
        .map(|t| {
            if repeats(t) {
                return None;
            }
            let s = sorted(t);
            let v = s[0] as usize;
            incident[start[v] as usize..start[v + 1] as usize]
                .iter()
                .copied()
                .filter(|&o| (o as usize) < t)
                .find(|&o| sorted(o as usize) == s)
        })
        .collect();
    let mut duplicated = Findings::default();
    for (t, dup) in dup_of.iter().enumerate() {
        if let Some(o) = *dup {
            duplicated.push(TriangleDefect {
                triangle: t,
                duplicate_of: Some(o as usize),
                location: centroid(t),
                area: area(t),
            });
        }
    }
    // Every triangle's area, in parallel; the degenerate ones listed in triangle order.
    let degenerate_tris: Vec<(usize, f64)> = (0..nt)
        .into_par_iter()
        .filter_map(|t| {
            let a = area(t);
            (repeats(t) || a <= area_floor).then_some((t, a))
        })
        .collect();
    let mut degenerate = Findings::default();
    for (t, a) in degenerate_tris {
        degenerate.push(TriangleDefect {
            triangle: t,
            duplicate_of: None,
            location: centroid(t),
            area: a,
        });
    }
    let skip = |t: usize| dup_of[t].is_some() || repeats(t);

    // Undirected edges from their lower vertex: (other vertex, forward?) per triangle.
    #[derive(Clone, Copy)]
    enum EdgeKind {
        Boundary(u32, u32), // directed as in its triangle
        NonManifold(usize),
        Inconsistent,
    }
    // Only the defective edges are kept; the half-edge buffer is reused per thread.
    let per_vertex: Vec<(u32, u32, EdgeKind)> = (0..nv)
        .into_par_iter()
        .map_init(Vec::new, |half: &mut Vec<(u32, bool)>, v| {
            half.clear();
            for &t in &incident[start[v] as usize..start[v + 1] as usize] {
                if skip(t as usize) {
                    continue;
                }
                let tri = mesh.triangles[t as usize];
                for k in 0..3 {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    if a as usize == v && b as usize > v {
                        half.push((b, true));
                    } else if b as usize == v && a as usize > v {
                        half.push((a, false));
                    }
                }
            }
            half.sort_unstable_by_key(|h| h.0);
            let mut out = Vec::new();
            let mut i = 0;
            while i < half.len() {
                let w = half[i].0;
                let mut j = i;
                while j < half.len() && half[j].0 == w {
                    j += 1;
                }
                let n = j - i;
                if n == 1 {
                    let (a, b) = if half[i].1 {
                        (v as u32, w)
                    } else {
                        (w, v as u32)
                    };
                    out.push((v as u32, w, EdgeKind::Boundary(a, b)));
                } else if n > 2 {
                    out.push((v as u32, w, EdgeKind::NonManifold(n)));
                } else if half[i].1 == half[i + 1].1 {
                    out.push((v as u32, w, EdgeKind::Inconsistent));
                }
                i = j;
            }
            out
        })
        .flatten_iter()
        .collect();
    let mid = |a: u32, b: u32| {
        scale(
            add(mesh.vertices[a as usize], mesh.vertices[b as usize]),
            0.5,
        )
    };
    let mut non_manifold = Findings::default();
    let mut inconsistent = Findings::default();
    let mut boundary: Vec<(u32, u32)> = Vec::new();
    for (a, b, kind) in per_vertex {
        match kind {
            EdgeKind::Boundary(p, q) => boundary.push((p, q)),
            EdgeKind::NonManifold(n) => non_manifold.push(EdgeDefect {
                vertices: [a, b],
                triangles: n,
                location: mid(a, b),
            }),
            EdgeKind::Inconsistent => inconsistent.push(EdgeDefect {
                vertices: [a, b],
                triangles: 2,
                location: mid(a, b),
            }),
        }
    }
    let mut loops = boundary_loops(mesh, &boundary);
    loops.sort_by(|a, b| b.perimeter.total_cmp(&a.perimeter));
    let mut holes = Findings::default();
    for l in loops {
        holes.push(l);
    }
    let watertight = holes.count == 0 && non_manifold.count == 0;
    Topology {
        triangles: nt,
        vertices: nv,
        unused_vertices: unused,
        bbox,
        unit_guess: guess_unit(extent),
        duplicated,
        degenerate,
        non_manifold_edges: non_manifold,
        inconsistent_edges: inconsistent,
        holes,
        watertight,
    }
}

/// Chain directed boundary edges into loops.
fn boundary_loops(mesh: &Mesh, edges: &[(u32, u32)]) -> Vec<BoundaryLoop> {
    let mut by_start: crate::fast_hash::FastMap<u32, Vec<usize>> = Default::default();
    let mut by_end: crate::fast_hash::FastMap<u32, Vec<usize>> = Default::default();
    for (i, e) in edges.iter().enumerate() {
        by_start.entry(e.0).or_default().push(i);
        by_end.entry(e.1).or_default().push(i);
    }
    let mut used = vec![false; edges.len()];
    let mut loops = Vec::new();
    for first in 0..edges.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut chain = vec![first];
        let origin = edges[first].0;
        let mut at = edges[first].1;
        let mut closed = false;
        loop {
            if at == origin {
                closed = true;
                break;
            }
            let next = by_start
                .get(&at)
                .and_then(|c| c.iter().copied().find(|&i| !used[i]));
            match next {
                Some(i) => {
                    used[i] = true;
                    chain.push(i);
                    at = edges[i].1;
                }
                None => break,
            }
        }
        if !closed {
            // An open chain (it met a non-manifold vertex): extend it backwards too.
            let mut back = edges[first].0;
            while let Some(i) = by_end
                .get(&back)
                .and_then(|c| c.iter().copied().find(|&i| !used[i]))
            {
                used[i] = true;
                chain.insert(0, i);
                back = edges[i].0;
            }
        }
        let origin = edges[chain[0]].0;
        let p = |v: u32| mesh.vertices[v as usize];
        let mut perimeter = 0.0;
        let mut centroid = [0.0; 3];
        let mut varea = [0.0; 3];
        let mut lo = p(edges[first].0);
        let mut hi = lo;
        let base = p(origin);
        for &i in &chain {
            let (a, b) = (p(edges[i].0), p(edges[i].1));
            let l = norm(sub(b, a));
            perimeter += l;
            centroid = add(centroid, scale(add(a, b), 0.5 * l));
            varea = add(varea, cross(sub(a, base), sub(b, base)));
            for k in 0..3 {
                lo[k] = lo[k].min(b[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        let area = 0.5 * norm(varea);
        loops.push(BoundaryLoop {
            edges: chain.len(),
            closed,
            perimeter,
            area,
            equivalent_diameter: (4.0 * area / std::f64::consts::PI).sqrt(),
            centroid: if perimeter > 0.0 {
                scale(centroid, 1.0 / perimeter)
            } else {
                base
            },
            bbox: (lo, hi),
        });
    }
    loops
}

/// A pair of triangles that cross each other.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Intersection {
    /// The two triangle indices.
    pub triangles: [usize; 2],
    /// A point of the crossing (the first edge-triangle piercing found).
    pub location: [f64; 3],
}

/// Pairs of triangles that cross each other, among the triangles for which `near` holds
/// (e.g. those with a vertex within a band around the interface radius). Pairs that share
/// a vertex are not tested (a fold at a shared vertex is not found). A uniform grid of cells
/// twice the mean edge length buckets the triangles; each pair is tested once, in the cell
/// holding the lower corner of the overlap of their boxes.
pub fn self_intersections(
    mesh: &Mesh,
    near: impl Fn(usize) -> bool + Sync,
) -> Findings<Intersection> {
    let cand: Vec<u32> = (0..mesh.triangles.len())
        .into_par_iter()
        .filter(|&t| near(t))
        .map(|t| t as u32)
        .collect();
    let mut found = Findings::default();
    if cand.len() < 2 {
        return found;
    }
    let boxes: Vec<([f64; 3], [f64; 3])> = cand
        .par_iter()
        .map(|&t| {
            let c = mesh.corners(t as usize);
            let mut lo = c[0];
            let mut hi = c[0];
            for p in &c[1..] {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            (lo, hi)
        })
        .collect();
    let mean_edge = boxes
        .iter()
        .map(|(lo, hi)| (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max))
        .sum::<f64>()
        / boxes.len() as f64;
    let h = (2.0 * mean_edge).max(1e-12);
    let origin = boxes.iter().fold(boxes[0].0, |o, b| {
        [o[0].min(b.0[0]), o[1].min(b.0[1]), o[2].min(b.0[2])]
    });
    let cell = |p: [f64; 3]| -> [i64; 3] {
        [
            ((p[0] - origin[0]) / h).floor() as i64,
            ((p[1] - origin[1]) / h).floor() as i64,
            ((p[2] - origin[2]) / h).floor() as i64,
        ]
    };
    let key = |c: [i64; 3]| -> u64 {
        ((c[0] as u64 & 0x1f_ffff) << 42)
            | ((c[1] as u64 & 0x1f_ffff) << 21)
            | (c[2] as u64 & 0x1f_ffff)
    };
    let mut entries: Vec<(u64, u32)> = boxes
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, (lo, hi))| {
            let (a, b) = (cell(*lo), cell(*hi));
            let mut v = Vec::new();
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    for z in a[2]..=b[2] {
                        v.push((key([x, y, z]), i as u32));
                    }
                }
            }
            v.into_iter()
        })
        .collect();
    entries.par_sort_unstable();
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < entries.len() {
        let mut j = i;
        while j < entries.len() && entries[j].0 == entries[i].0 {
            j += 1;
        }
        if j - i > 1 {
            groups.push((i, j));
        }
        i = j;
    }
    let hits: Vec<Intersection> = groups
        .par_iter()
        .flat_map_iter(|&(i, j)| {
            let group = &entries[i..j];
            let ckey = group[0].0;
            let mut out = Vec::new();
            for x in 0..group.len() {
                for y in x + 1..group.len() {
                    let (bi, bj) = (group[x].1 as usize, group[y].1 as usize);
                    let (a, b) = (&boxes[bi], &boxes[bj]);
                    if (0..3).any(|k| a.0[k] > b.1[k] || b.0[k] > a.1[k]) {
                        continue;
                    }
                    let lo = [a.0[0].max(b.0[0]), a.0[1].max(b.0[1]), a.0[2].max(b.0[2])];
                    if key(cell(lo)) != ckey {
                        continue;
                    }
                    let (ti, tj) = (cand[bi] as usize, cand[bj] as usize);
                    let (si, sj) = (mesh.triangles[ti], mesh.triangles[tj]);
                    if si.iter().any(|v| sj.contains(v)) {
                        continue;
                    }
                    if let Some(p) = triangles_cross(mesh.corners(ti), mesh.corners(tj)) {
                        out.push(Intersection {
                            triangles: [ti.min(tj), ti.max(tj)],
                            location: p,
                        });
                    }
                }
            }
            out.into_iter()
        })
        .collect();
    for hit in hits {
        found.push(hit);
    }
    found
}

/// A point where triangles `a` and `b` cross (an edge of one pierces the other), if any.
/// Coplanar overlaps are not reported.
pub fn triangles_cross(a: [[f64; 3]; 3], b: [[f64; 3]; 3]) -> Option<[f64; 3]> {
    for (s, t) in [(a, b), (b, a)] {
        for k in 0..3 {
            if let Some(p) = segment_pierces(s[k], s[(k + 1) % 3], t) {
                return Some(p);
            }
        }
    }
    None
}

fn segment_pierces(p: [f64; 3], q: [f64; 3], t: [[f64; 3]; 3]) -> Option<[f64; 3]> {
    let n = triangle_cross(t[0], t[1], t[2]);
    let dp = dot(n, sub(p, t[0]));
    let dq = dot(n, sub(q, t[0]));
    if dp == 0.0 || dq == 0.0 || (dp > 0.0) == (dq > 0.0) {
        return None;
    }
    let x = add(p, scale(sub(q, p), dp / (dp - dq)));
    for k in 0..3 {
        let e = triangle_cross(t[k], t[(k + 1) % 3], x);
        if dot(e, n) <= 0.0 {
            return None;
        }
    }
    Some(x)
}

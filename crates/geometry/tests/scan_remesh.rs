//! The density step of the scan-like meshes (`scan::remesh`, docs/scan.md §5): on the
//! reference valve's spool and sleeve (tube mesher, rims sampled every 0.05 mm) the isotropic
//! remesh gives well-shaped triangles of the requested size where midpoint refinement keeps
//! the CAD export's slivers, keeps the mesh closed, manifold, oriented and of the same genus,
//! keeps every feature line with all its vertices, and does not move the surface.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::remesh::{RemeshOptions, remesh};
use hydrosteer_geometry::scan::scanlike::{dense, refine};
use hydrosteer_geometry::valve::{self, SynthOptions, ValveParams};
use std::collections::HashMap;
use std::path::Path;

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

fn reference_dense_rims() -> valve::synth::ReferenceValve {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let params = ValveParams::read(&p).unwrap();
    valve::reference_valve(
        &params,
        &SynthOptions {
            rim_spacing: Some(0.05e-3),
            ..SynthOptions::default()
        },
    )
    .unwrap()
}

/// Shape figures of a mesh against the target edge `h`.
#[derive(Debug)]
struct Quality {
    triangles: usize,
    /// Fraction of triangles whose smallest angle is at least 30°.
    min_angle_30: f64,
    /// Smallest angle of all, degrees.
    min_angle: f64,
    /// Fraction of edges within [0.5 h, 1.5 h].
    edges_in_band: f64,
    longest: f64,
    /// Largest ratio of longest edge to smallest height.
    worst_aspect: f64,
}

fn quality(m: &Mesh, h: f64) -> Quality {
    let mut n30 = 0;
    let mut min_angle: f64 = 180.0;
    let mut worst_aspect: f64 = 0.0;
    let (mut in_band, mut edges, mut longest): (usize, usize, f64) = (0, 0, 0.0);
    for t in 0..m.triangles.len() {
        let p = m.corners(t);
        let mut smallest: f64 = 180.0;
        let mut lmax: f64 = 0.0;
        for k in 0..3 {
            let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
            let (u, v) = (sub(b, a), sub(c, a));
            smallest = smallest.min(norm(cross(u, v)).atan2(dot(u, v)).to_degrees());
            let l = norm(u);
            lmax = lmax.max(l);
            // Each undirected edge once: from the smaller index.
            let [i, j] = [m.triangles[t][k], m.triangles[t][(k + 1) % 3]];
            if i < j {
                edges += 1;
                longest = longest.max(l);
                if (0.5 * h..=1.5 * h).contains(&l) {
                    in_band += 1;
                }
            }
        }
        let area2 = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        worst_aspect = worst_aspect.max(lmax * lmax / area2);
        if smallest >= 30.0 {
            n30 += 1;
        }
        min_angle = min_angle.min(smallest);
    }
    Quality {
        triangles: m.triangles.len(),
        min_angle_30: n30 as f64 / m.triangles.len() as f64,
        min_angle,
        edges_in_band: in_band as f64 / edges as f64,
        longest,
        worst_aspect,
    }
}

/// Every directed edge once and its reverse once (closed, manifold edges, consistently
/// oriented), every vertex a single fan; returns the Euler characteristic V − E + F.
fn closed_manifold_euler(m: &Mesh) -> i64 {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for &[a, b, c] in &m.triangles {
        for e in [(a, b), (b, c), (c, a)] {
            assert_ne!(e.0, e.1, "degenerate triangle");
            *directed.entry(e).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "edge {a}-{b} used {n} times in one direction");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "edge {a}-{b} open or flipped"
        );
    }
    // Vertex fans: the outgoing edges of v, chained by "next edge around", form one cycle.
    let mut around: HashMap<(u32, u32), u32> = HashMap::new(); // (v, u) -> w for triangle v,u,w
    let mut first: HashMap<u32, (u32, usize)> = HashMap::new();
    for &[a, b, c] in &m.triangles {
        for (v, u, w) in [(a, b, c), (b, c, a), (c, a, b)] {
            around.insert((v, u), w);
            first.entry(v).or_insert((u, 0)).1 += 1;
        }
    }
    for (&v, &(u0, n)) in &first {
        let (mut u, mut steps) = (u0, 0);
        loop {
            u = around[&(v, u)];
            steps += 1;
            if u == u0 || steps > n {
                break;
            }
        }
        assert_eq!(steps, n, "vertex {v} has more than one fan");
    }
    let used = first.len() as i64;
    used - (directed.len() / 2) as i64 + m.triangles.len() as i64
}

/// Nearest-triangle queries on a mesh within a distance `reach` (uniform grid).
struct Near<'m> {
    m: &'m Mesh,
    cell: f64,
    lo: V3,
    grid: HashMap<[i64; 3], Vec<u32>>,
}

impl<'m> Near<'m> {
    fn new(m: &'m Mesh, cell: f64, reach: f64) -> Self {
        let lo = m.bounding_box().unwrap().0;
        let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for t in 0..m.triangles.len() {
            let p = m.corners(t);
            let mut a = [f64::INFINITY; 3];
            let mut b = [f64::NEG_INFINITY; 3];
            for q in p {
                for k in 0..3 {
                    a[k] = a[k].min(q[k] - reach);
                    b[k] = b[k].max(q[k] + reach);
                }
            }
            let ia = |k: usize, x: f64| ((x - lo[k]) / cell).floor() as i64;
            for i in ia(0, a[0])..=ia(0, b[0]) {
                for j in ia(1, a[1])..=ia(1, b[1]) {
                    for l in ia(2, a[2])..=ia(2, b[2]) {
                        grid.entry([i, j, l]).or_default().push(t as u32);
                    }
                }
            }
        }
        Near { m, cell, lo, grid }
    }

    /// Distance from `p` to the mesh, or infinity beyond `reach`.
    fn distance(&self, p: V3) -> f64 {
        let key = [0, 1, 2].map(|k| ((p[k] - self.lo[k]) / self.cell).floor() as i64);
        self.grid.get(&key).map_or(f64::INFINITY, |ts| {
            ts.iter()
                .map(|&t| point_triangle_distance(p, self.m.corners(t as usize)))
                .fold(f64::INFINITY, f64::min)
        })
    }
}

fn point_triangle_distance(p: V3, [a, b, c]: [V3; 3]) -> f64 {
    let n = cross(sub(b, a), sub(c, a));
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|&(u, v)| dot(cross(sub(v, u), sub(p, u)), n) >= 0.0);
    if inside && dot(n, n) > 0.0 {
        return dot(sub(p, a), n).abs() / norm(n);
    }
    [(a, b), (b, c), (c, a)]
        .iter()
        .map(|&(u, v)| {
            let d = sub(v, u);
            let s = (dot(sub(p, u), d) / dot(d, d)).clamp(0.0, 1.0);
            norm(sub(p, [u[0] + s * d[0], u[1] + s * d[1], u[2] + s * d[2]]))
        })
        .fold(f64::INFINITY, f64::min)
}

/// Everything the remesh must keep and give on one part at `max_edge`; returns the quality.
fn assert_remesh(name: &str, m: &Mesh, max_edge: f64) -> Quality {
    let h = 0.75 * max_edge;
    let t = std::time::Instant::now();
    let d = remesh(m, &RemeshOptions::new(max_edge)).unwrap();
    let took = t.elapsed().as_secs_f64();
    let q = quality(&d, h);
    println!("{name}: input {:?}", quality(m, h));
    println!("{name}: remeshed in {took:.2} s: {q:?}");
    // Topology: closed, manifold, oriented, same genus.
    assert_eq!(
        closed_manifold_euler(&d),
        closed_manifold_euler(m),
        "{name}"
    );
    // Shape: isotropic and of the requested size (midpoint refinement of the same parts:
    // 0.16 % / 0.07 % of the triangles ≥ 30°, 67 % of the edges in the band, 7e-5° / 5e-3°).
    assert!(q.min_angle_30 >= 0.80, "{name}: {q:?}");
    assert!(q.edges_in_band >= 0.88, "{name}: {q:?}");
    assert!(q.min_angle >= 0.2, "{name}: {q:?}");
    // Longest edge² over twice the area: ≤ 500 (midpoint refinement: 7.7e5 / 1.3e4).
    assert!(q.worst_aspect <= 500.0, "{name}: {q:?}");
    // Dense: about area / (0.4 h²) triangles, far more than the CAD export's.
    assert!(q.triangles > 8 * m.triangles.len(), "{name}: {q:?}");
    assert!(q.longest <= max_edge * (1.0 + 1e-12), "{name}: {q:?}");
    // Surface: every vertex on the original triangles; centroids and edge midpoints within
    // 3·max_deviation (the chords across the cylinders' facet creases).
    let near = Near::new(m, 0.5, 0.02);
    let mut worst_v: f64 = 0.0;
    for &p in &d.vertices {
        worst_v = worst_v.max(near.distance(p));
    }
    let mut worst_c: f64 = 0.0;
    for t in 0..d.triangles.len() {
        let p = d.corners(t);
        let c = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
        worst_c = worst_c.max(near.distance(c));
        for k in 0..3 {
            let mid = [0, 1, 2].map(|i| 0.5 * (p[k][i] + p[(k + 1) % 3][i]));
            worst_c = worst_c.max(near.distance(mid));
        }
    }
    let (v0, v1) = (m.signed_volume(), d.signed_volume());
    let dv = (v1 - v0) / v0;
    println!(
        "{name}: vertices {worst_v:.1e} mm, centroids and midpoints {:.2} µm off the surface; \
         volume {dv:.2e} relative",
        worst_c * 1e3
    );
    assert!(worst_v < 1e-9, "{name}: vertex {worst_v} mm off");
    assert!(
        worst_c <= 3.0 * max_edge / 200.0,
        "{name}: {worst_c} mm off"
    );
    // The chords lie under the facets by up to a few µm over the whole area: |ΔV| ≤ A·δ with
    // δ = 1 µm bounds it (measured well under).
    let area: f64 = (0..m.triangles.len())
        .map(|t| {
            let p = m.corners(t);
            0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])))
        })
        .sum();
    assert!((v1 - v0).abs() <= area * 1e-3, "{name}: volume {dv}");
    // Every original feature vertex is still there (here: every vertex on a rim, a corner
    // or an end, i.e. all vertices with a sharp edge).
    let out: std::collections::HashSet<[u64; 3]> =
        d.vertices.iter().map(|p| p.map(f64::to_bits)).collect();
    let missing = feature_vertices(m)
        .iter()
        .filter(|p| !out.contains(&p.map(f64::to_bits)))
        .count();
    assert_eq!(missing, 0, "{name}: {missing} feature vertices lost");
    q
}

/// Vertices of `m` with an edge whose dihedral angle exceeds 30°.
fn feature_vertices(m: &Mesh) -> Vec<V3> {
    let mut faces: HashMap<(u32, u32), V3> = HashMap::new();
    for t in 0..m.triangles.len() {
        let p = m.corners(t);
        let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let [a, b, c] = m.triangles[t];
        for e in [(a, b), (b, c), (c, a)] {
            faces.insert(e, n);
        }
    }
    let mut out = std::collections::BTreeSet::new();
    for (&(a, b), &n0) in &faces {
        let n1 = faces[&(b, a)];
        if dot(n0, n1) < 30f64.to_radians().cos() * norm(n0) * norm(n1) {
            out.insert(a);
            out.insert(b);
        }
    }
    out.into_iter().map(|v| m.vertices[v as usize]).collect()
}

#[test]
fn reference_spool_is_remeshed_isotropic_on_its_surface() {
    assert_remesh("spool", &reference_dense_rims().spool, 0.4);
}

#[test]
fn reference_sleeve_is_remeshed_isotropic_on_its_surface() {
    assert_remesh("sleeve", &reference_dense_rims().sleeve, 0.4);
}

/// The level that ran away: at 0.58 mm the projection of one split's midpoint landed on an
/// end of its edge, and the edge's other half was split again and again (2 million splits,
/// 4.7 M triangles, then a collapse pass that did not finish). Now the count stays near the
/// surface area over the target triangle's (about 0.2 M here), the mesh closed and manifold.
#[test]
fn the_reference_spool_at_0_58_mm_does_not_split_without_end() {
    let m = reference_dense_rims().spool;
    let e = 0.58;
    let d = remesh(&m, &RemeshOptions::new(e)).unwrap();
    let q = quality(&d, 0.75 * e);
    println!("spool at {e} mm: {q:?}");
    assert_eq!(closed_manifold_euler(&d), closed_manifold_euler(&m));
    assert!(q.longest <= e * (1.0 + 1e-12), "{q:?}");
    let area: f64 = m
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.vertices[i as usize]);
            0.5 * norm(cross(sub(b, a), sub(c, a)))
        })
        .sum();
    let expected = area / (3f64.sqrt() / 4.0 * (0.75 * e).powi(2));
    assert!(
        (q.triangles as f64) < 2.0 * expected,
        "{} triangles against about {expected:.0}",
        q.triangles
    );
}

/// A box of long slivers (each face two triangles): flat faces and sharp edges only, so the
/// remesh must keep the volume and every vertex on the box exactly.
#[test]
fn a_box_keeps_its_faces_edges_corners_and_volume_exactly() {
    let (x, y, z) = (2.0, 1.0, 0.5);
    let vertices: Vec<V3> = (0..8)
        .map(|i| {
            [
                if i & 1 == 1 { x } else { 0.0 },
                if i & 2 == 2 { y } else { 0.0 },
                if i & 4 == 4 { z } else { 0.0 },
            ]
        })
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut triangles = Vec::new();
    for [a, b, c, d] in quads {
        triangles.push([a, b, c]);
        triangles.push([a, c, d]);
    }
    let m = Mesh {
        vertices,
        triangles,
    };
    assert!((m.signed_volume() - x * y * z).abs() < 1e-12);
    let d = remesh(&m, &RemeshOptions::new(0.1)).unwrap();
    let q = quality(&d, 0.075);
    println!("box: {q:?}");
    assert_eq!(closed_manifold_euler(&d), 2);
    assert!((d.signed_volume() - x * y * z).abs() < 1e-12 * x * y * z);
    for p in &d.vertices {
        let on = |v: f64, hi: f64| v.abs() < 1e-13 || (v - hi).abs() < 1e-13;
        assert!(
            on(p[0], x) || on(p[1], y) || on(p[2], z),
            "{p:?} off the faces"
        );
        assert!((0..3).all(|k| p[k] >= -1e-13 && p[k] <= [x, y, z][k] + 1e-13));
    }
    for c in &m.vertices {
        assert!(d.vertices.contains(c), "corner {c:?} lost");
    }
    assert!(q.min_angle_30 >= 0.9 && q.longest <= 0.1 + 1e-12, "{q:?}");
    // Deterministic.
    assert_eq!(d, remesh(&m, &RemeshOptions::new(0.1)).unwrap());
}

#[test]
fn dense_keeps_a_mesh_that_meets_the_bound_and_refines_an_open_one() {
    let v = reference_dense_rims();
    assert_eq!(dense(&v.spool, 1e3), v.spool);
    let open = Mesh {
        vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        triangles: vec![[0, 1, 2]],
    };
    assert!(remesh(&open, &RemeshOptions::new(0.3)).is_err());
    assert_eq!(dense(&open, 0.3), refine(&open, 0.3));
}

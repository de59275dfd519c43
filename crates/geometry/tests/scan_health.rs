//! Mesh-health report: each defect kind, planted at a known place, is reported once, there.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::PunchedHole;
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::health::{guess_unit, self_intersections, topology};
use hydrosteer_geometry::scan::scanlike::{punch_holes, refine};

fn spool() -> Mesh {
    refine(&valve_like_pair(1, 1).0.mesh(), 0.3)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn centroid(m: &Mesh, t: usize) -> [f64; 3] {
    let c = m.corners(t);
    [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k]) / 3.0)
}

#[test]
fn clean_part_is_watertight_with_no_defect() {
    let t = topology(&spool());
    assert!(t.watertight);
    assert_eq!(t.holes.count, 0);
    assert_eq!(t.non_manifold_edges.count, 0);
    assert_eq!(t.inconsistent_edges.count, 0);
    assert_eq!(t.duplicated.count, 0);
    assert_eq!(t.degenerate.count, 0);
    assert_eq!(t.unit_guess, "mm");
    assert!((t.bbox.1[0] - 17.0).abs() < 1e-9 && (t.bbox.1[2] - 40.0).abs() < 1e-9);
}

#[test]
fn punched_hole_is_one_loop_at_the_right_place_and_size() {
    let a = 45f64.to_radians();
    let center = [17.0 * a.cos(), 17.0 * a.sin(), 25.0];
    let m = punch_holes(
        &spool(),
        &[PunchedHole {
            center,
            radius: 1.0,
        }],
    );
    let t = topology(&m);
    assert!(!t.watertight);
    assert_eq!(t.holes.count, 1, "{:?}", t.holes);
    let h = &t.holes.examples[0];
    assert!(h.closed);
    assert!(dist(h.centroid, center) < 0.15, "centroid {:?}", h.centroid);
    // Triangles of ~0.3 mm removed by centroid: the rim is ragged by about one edge.
    assert!(
        (h.equivalent_diameter - 2.0).abs() < 0.3,
        "diameter {}",
        h.equivalent_diameter
    );
    assert_eq!(t.non_manifold_edges.count, 0);
}

#[test]
fn duplicated_degenerate_non_manifold_and_flipped_triangles_are_each_located() {
    let base = spool();
    // Duplicate (reversed order) of triangle 100.
    let mut m = base.clone();
    let [a, b, c] = m.triangles[100];
    m.triangles.push([b, c, a]);
    let t = topology(&m);
    assert_eq!(t.duplicated.count, 1);
    let d = t.duplicated.examples[0];
    assert_eq!(
        (d.triangle, d.duplicate_of),
        (base.triangles.len(), Some(100))
    );
    assert!(dist(d.location, centroid(&base, 100)) < 1e-12);
    assert_eq!(
        t.non_manifold_edges.count, 0,
        "a duplicate is reported once, as a duplicate"
    );
    assert_eq!(t.holes.count, 0);

    // A triangle repeating a vertex.
    let mut m = base.clone();
    let [a, b, _] = m.triangles[200];
    m.triangles.push([a, a, b]);
    let t = topology(&m);
    assert_eq!(t.degenerate.count, 1);
    assert_eq!(t.degenerate.examples[0].triangle, base.triangles.len());
    assert_eq!(t.holes.count, 0);

    // A fin on the edge (a, b) of triangle 300: that edge becomes non-manifold.
    let mut m = base.clone();
    let [a, b, _] = m.triangles[300];
    let (pa, pb) = (m.vertices[a as usize], m.vertices[b as usize]);
    m.vertices
        .push([pa[0] * 1.1, pa[1] * 1.1, (pa[2] + pb[2]) / 2.0]);
    let fin = (m.vertices.len() - 1) as u32;
    m.triangles.push([a, b, fin]);
    let t = topology(&m);
    assert_eq!(t.non_manifold_edges.count, 1);
    let e = t.non_manifold_edges.examples[0];
    assert_eq!(e.triangles, 3);
    let mid = [0, 1, 2].map(|k| (pa[k] + pb[k]) / 2.0);
    assert!(dist(e.location, mid) < 1e-12);
    // The fin's two free edges form one open or closed rim.
    assert_eq!(t.holes.count, 1);

    // A flipped triangle: its three edges disagree with their neighbours.
    let mut m = base.clone();
    m.triangles[400].swap(0, 1);
    let t = topology(&m);
    assert_eq!(t.inconsistent_edges.count, 3);
    for e in &t.inconsistent_edges.examples {
        assert!(dist(e.location, centroid(&base, 400)) < 0.5);
    }
}

#[test]
fn crossing_triangles_near_the_interface_are_found_there() {
    let mut m = spool();
    let clean = self_intersections(&m, |_| true);
    assert_eq!(clean.count, 0);
    // A small triangle piercing the land near θ = 30.37°, z = 5 (off the grid lines, where
    // a crossing through a shared edge would be degenerate).
    let a = 30.37f64.to_radians();
    let (c, s) = (a.cos(), a.sin());
    let n = m.vertices.len() as u32;
    m.vertices.push([16.9 * c, 16.9 * s, 4.93]);
    m.vertices.push([17.1 * c, 17.1 * s, 4.93]);
    m.vertices.push([17.0 * c, 17.0 * s, 5.15]);
    m.triangles.push([n, n + 1, n + 2]);
    let near = |t: usize| {
        m.corners(t)
            .iter()
            .any(|p| ((p[0] * p[0] + p[1] * p[1]).sqrt() - 17.0).abs() < 0.2)
    };
    let found = self_intersections(&m, near);
    assert!(found.count >= 1, "{found:?}");
    for hit in &found.examples {
        assert!(hit.triangles.contains(&(m.triangles.len() - 1)));
        assert!(
            dist(hit.location, [17.0 * c, 17.0 * s, 5.0]) < 0.3,
            "{:?}",
            hit.location
        );
    }
}

#[test]
fn unit_is_guessed_from_the_size() {
    assert_eq!(guess_unit(40.0), "mm");
    assert_eq!(guess_unit(0.04), "m");
    assert!(guess_unit(1.6).contains("ambiguous"));
    assert!(guess_unit(40000.0).starts_with("unknown"));
}

//! The verdict of the mesh check: tolerated defects are warnings at their place, defects on
//! an opening's edge are errors at their place.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::check::{Role, check_meshes, check_part};
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::scanlike::refine;
use hydrosteer_geometry::scan::{FrameHint, PunchedHole, RigidMotion, ScanLikeOptions, scan_like};
use std::path::{Path, PathBuf};

fn hint(m: &RigidMotion) -> FrameHint {
    FrameHint {
        axis_dir: Some(m.apply_dir([0.0, 0.0, 1.0])),
        origin: Some(m.apply([0.0; 3])),
        x_dir: Some(m.apply_dir([1.0, 0.0, 0.0])),
        ..FrameHint::default()
    }
}

/// The axial position a warning names ("…, z = 2.995 mm, …"), mm.
fn warning_z(w: &str) -> Option<f64> {
    let rest = w.split("z = ").nth(1)?;
    rest.split(" mm").next()?.parse().ok()
}

#[test]
fn scan_like_pair_with_a_land_hole_is_usable_and_the_hole_is_located() {
    let (spool, sleeve) = valve_like_pair(1, 1);
    let opts = |seed, holes| ScanLikeOptions {
        max_edge: 0.4,
        noise_sigma: 0.02,
        holes,
        seed,
    };
    // θ = 90°, z = 3: a land of the spool.
    let hole = PunchedHole {
        center: [0.0, 17.0, 3.0],
        radius: 0.6,
    };
    let motion = RigidMotion::random(8, 25.0);
    let mut s = scan_like(&spool.mesh(), &opts(1, vec![hole]));
    let mut b = scan_like(&sleeve.mesh(), &opts(2, vec![]));
    motion.apply_to(&mut s);
    motion.apply_to(&mut b);
    let inputs = vec![
        (PathBuf::from("spool.stl"), s, Role::Spool),
        (PathBuf::from("sleeve.stl"), b, Role::Sleeve),
    ];
    let r = check_meshes(&inputs, &hint(&motion), None);
    assert!(r.usable, "{}", r.summary());
    assert_eq!(r.unit, "mm");
    let hole = r.parts[0]
        .places
        .iter()
        .find(|p| p.what.starts_with("hole"))
        .expect("hole");
    assert!(
        (hole.theta_deg - 90.0).abs() < 1.0
            && (hole.z - 3.0).abs() < 0.2
            && (hole.r - 17.0).abs() < 0.05,
        "{hole:?}"
    );
    assert!(
        r.parts[0]
            .warnings
            .iter()
            .any(|w| w.contains("hole in the mesh")
                && warning_z(w).is_some_and(|z| (z - 3.0).abs() < 0.2)),
        "{:?}",
        r.parts[0].warnings
    );
    // What the tool sees: 18 sleeve openings, the spool's 6 drillings to the bore; the 6
    // grooves and the circumferential groove.
    assert_eq!(r.parts[1].interfaces[0].openings.len(), 18);
    assert_eq!(
        r.parts[0].interfaces[0].openings.len(),
        6 + 6,
        "{}",
        r.summary()
    );
    let f = r.frame.expect("pair frame");
    assert!(
        (f.radius_bore - f.radius_spool - 0.01).abs() < 0.003,
        "clearance"
    );
}

/// A sleeve triangle crossing the slicing cylinder (on an opening's wall) and one on the bore.
fn wall_and_bore_triangles(m: &Mesh) -> (usize, usize) {
    let r = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1]).sqrt();
    let wall = (0..m.triangles.len())
        .find(|&t| {
            let c = m.corners(t);
            c.iter().any(|&p| r(p) < 17.01 + 1e-4) && c.iter().any(|&p| r(p) > 17.02)
        })
        .expect("a wall triangle");
    let bore = (0..m.triangles.len())
        .find(|&t| {
            let c = m.corners(t);
            c.iter().all(|&p| (r(p) - 17.01).abs() < 1e-3) && c.iter().all(|p| p[2] > 30.0)
        })
        .expect("a bore triangle");
    (wall, bore)
}

#[test]
fn duplicate_on_an_opening_edge_is_an_error_and_on_the_bore_a_warning() {
    let clean = refine(&valve_like_pair(1, 1).1.mesh(), 0.4);
    let (wall, bore) = wall_and_bore_triangles(&clean);
    let h = FrameHint {
        axis_dir: Some([0.0, 0.0, 1.0]),
        origin: Some([0.0; 3]),
        x_dir: Some([1.0, 0.0, 0.0]),
        ..FrameHint::default()
    };

    let mut m = clean.clone();
    m.triangles.push(m.triangles[bore]);
    let c = check_part(Path::new("sleeve.stl"), &m, Role::Sleeve, &h, "mm");
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    let w = c
        .warnings
        .iter()
        .find(|w| w.contains("1 duplicated triangle"))
        .expect("warning");
    let p = c
        .places
        .iter()
        .find(|p| p.what.starts_with("duplicated"))
        .unwrap();
    assert!((p.r - 17.01).abs() < 0.01 && p.z > 30.0, "{w}");

    let mut m = clean.clone();
    m.triangles.push(m.triangles[wall]);
    let c = check_part(Path::new("sleeve.stl"), &m, Role::Sleeve, &h, "mm");
    assert_eq!(c.errors.len(), 1, "{:?}", c.errors);
    assert!(
        c.errors[0].contains("non-manifold seam or duplicated triangle"),
        "{}",
        c.errors[0]
    );
    let corner = clean.corners(wall)[0];
    let theta = corner[1].atan2(corner[0]).to_degrees();
    let p = c
        .places
        .iter()
        .find(|p| p.what.starts_with("broken"))
        .unwrap();
    assert!(
        (p.theta_deg - theta).abs() < 1.0 && (p.z - corner[2]).abs() < 0.6,
        "{p:?} vs θ {theta}"
    );
}

/// A degenerate triangle and a non-manifold fin on the bore, away from every opening: the
/// part stays usable and each defect is a warning located where it was put.
#[test]
fn degenerate_and_non_manifold_triangles_off_the_openings_are_located_warnings() {
    let clean = refine(&valve_like_pair(1, 1).1.mesh(), 0.4);
    let (_, bore) = wall_and_bore_triangles(&clean);
    let h = FrameHint {
        axis_dir: Some([0.0, 0.0, 1.0]),
        origin: Some([0.0; 3]),
        x_dir: Some([1.0, 0.0, 0.0]),
        ..FrameHint::default()
    };
    let mut m = clean.clone();
    let t = m.triangles[bore];
    let c = clean.corners(bore);
    m.triangles.push([t[0], t[0], t[1]]);
    // A fin: a third triangle on the edge t0-t1, reaching into the bore (the slicing
    // cylinder lies in the wall, so the fin's open edges do not cross it).
    let mid = [(c[0][0] + c[1][0]) / 2.0, (c[0][1] + c[1][1]) / 2.0];
    m.vertices
        .push([mid[0] * 0.98, mid[1] * 0.98, (c[0][2] + c[1][2]) / 2.0]);
    m.triangles
        .push([t[1], t[0], (m.vertices.len() - 1) as u32]);
    let r = check_part(Path::new("sleeve.stl"), &m, Role::Sleeve, &h, "mm");
    assert!(r.errors.is_empty(), "{:?}", r.errors);
    let theta = c[0][1].atan2(c[0][0]).to_degrees();
    for kind in ["degenerate triangle", "non-manifold edge"] {
        assert!(
            r.warnings.iter().any(|w| w.contains(kind)),
            "{kind}: {:?}",
            r.warnings
        );
        let p = r
            .places
            .iter()
            .find(|p| p.what.starts_with(kind))
            .unwrap_or_else(|| panic!("{kind} not located"));
        assert!(
            (p.theta_deg - theta).abs() < 1.0 && (p.z - c[0][2]).abs() < 0.6,
            "{kind} at {p:?}, put at θ {theta}, z {}",
            c[0][2]
        );
    }
}

//! Noise-tolerant openings: outlines on the slicing cylinder of clean and scan-like parts,
//! with and without snapping, and the error for a hole on an opening's edge.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::interface_outline::max_sagitta;
use hydrosteer_geometry::scan::{
    FrameHint, PunchedHole, RigidMotion, ScanLikeOptions, fit_valve_frame, interface_outline,
    scan_like, snap_to_interface,
};
use std::path::Path;

const BORE: f64 = 17.01;

/// Clean sleeve openings at r = 17.01 + 1 µm: (θ centre deg, z centre, area mm²).
fn expected() -> Vec<(f64, f64, f64)> {
    let r = BORE + 0.001;
    let mut v = Vec::new();
    for k in 0..12 {
        v.push((15.5 + 30.0 * k as f64, 20.0, r * 3f64.to_radians() * 2.0));
    }
    for k in 0..6 {
        v.push((60.0 * k as f64, 5.5, r * 8f64.to_radians() * 1.0));
    }
    v
}

fn wrap(t: f64) -> f64 {
    let t = t.rem_euclid(360.0);
    if t > 180.0 { t - 360.0 } else { t }
}

/// Match each expected opening with the found one nearest to it; return the relative errors.
fn area_errors(found: &[(f64, f64, f64)]) -> Vec<f64> {
    expected()
        .iter()
        .map(|&(t, z, a)| {
            let best = found
                .iter()
                .min_by(|p, q| {
                    let d = |o: &&(f64, f64, f64)| wrap(o.0 - t).abs() + (o.1 - z).abs();
                    d(p).total_cmp(&d(q))
                })
                .expect("an opening");
            assert!(
                wrap(best.0 - t).abs() < 0.2 && (best.1 - z).abs() < 0.05,
                "{best:?} vs {t} {z}"
            );
            (best.2 - a) / a
        })
        .collect()
}

fn openings(m: &Mesh, r: f64) -> Vec<(f64, f64, f64)> {
    let o = interface_outline(m, r);
    assert!(o.ambiguities.is_empty(), "{:?}", o.ambiguities);
    o.openings()
        .map(|l| (l.centroid[0], l.centroid[1], l.area))
        .collect()
}

#[test]
fn clean_sleeve_openings_have_their_closed_form_areas() {
    let m = valve_like_pair(1, 2).1.mesh();
    let found = openings(&m, BORE + 0.001);
    assert_eq!(found.len(), 18);
    for e in area_errors(&found) {
        assert!(e.abs() < 1e-9, "relative area error {e}");
    }
}

/// A scan of the sleeve: noise σ, rigid motion, a hole on a land; back in the fitted frame.
fn scanned_sleeve(sigma: f64, holes: Vec<PunchedHole>) -> (Mesh, f64, f64) {
    let (spool, sleeve) = valve_like_pair(1, 2);
    // The spool only serves the frame fit: coarser.
    let opts = |seed, max_edge| ScanLikeOptions {
        max_edge,
        noise_sigma: sigma,
        holes: holes.clone(),
        seed,
    };
    let motion = RigidMotion::random(77, 35.0);
    let mut s = scan_like(&spool.mesh(), &opts(1, 0.4));
    let mut b = scan_like(&sleeve.mesh(), &opts(2, 0.2));
    motion.apply_to(&mut s);
    motion.apply_to(&mut b);
    let hint = FrameHint {
        axis_dir: Some(motion.apply_dir([0.0, 0.0, 1.0])),
        origin: Some(motion.apply([0.0, 0.0, 0.0])),
        x_dir: Some(motion.apply_dir([1.0, 0.0, 0.0])),
        ..FrameHint::default()
    };
    let frame = fit_valve_frame(
        Path::new("spool.stl"),
        &s,
        Path::new("sleeve.stl"),
        &b,
        &hint,
    )
    .unwrap();
    (frame.mesh_to_valve(&b), frame.radius_bore, frame.band)
}

#[test]
fn noisy_sleeve_after_snapping_gives_the_clean_openings_within_two_percent() {
    let land_hole = PunchedHole {
        center: [0.0, BORE, 30.0],
        radius: 0.5,
    };
    let (mut m, r, band) = scanned_sleeve(0.020, vec![land_hole]);
    // Without snapping, the noise pokes through a slicing cylinder 1 µm off the bore.
    let raw = interface_outline(&m, r + 0.001);
    assert!(
        raw.loops.len() > 100,
        "only {} loops without snapping",
        raw.loops.len()
    );
    let moved = snap_to_interface(&mut m, r, band);
    assert!(moved > 10_000);
    let delta = 2.0 * max_sagitta(&m, r) + 1e-6 * r;
    let found = openings(&m, r + delta);
    assert_eq!(found.len(), 18, "{found:?}");
    let errs = area_errors(&found);
    let worst = errs.iter().fold(0.0f64, |w, e| w.max(e.abs()));
    assert!(worst < 0.02, "worst relative area error {worst}: {errs:?}");
}

#[test]
fn hole_on_an_opening_edge_is_an_ambiguity_at_that_place() {
    // On the rim of the hole at θ = 14..17°, z = 19..21: its wall at θ = 14°.
    let t = 14f64.to_radians();
    let spot = PunchedHole {
        center: [BORE * t.cos(), BORE * t.sin(), 20.0],
        radius: 0.3,
    };
    let (mut m, r, band) = scanned_sleeve(0.020, vec![spot]);
    snap_to_interface(&mut m, r, band);
    let o = interface_outline(&m, r + 2.0 * max_sagitta(&m, r) + 1e-6 * r);
    assert!(!o.ambiguities.is_empty());
    for a in &o.ambiguities {
        assert!(
            (a.theta_deg - 14.0).abs() < 1.5 && (a.z - 20.0).abs() < 0.4,
            "{a:?}"
        );
        assert_eq!(a.triangles_on_edge, 1);
    }
}

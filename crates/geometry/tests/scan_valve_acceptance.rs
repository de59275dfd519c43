//! Issue 3 acceptance on the project's reference valve (generated from
//! meshes/reference_valve.toml): made scan-like (noise σ = 20 µm on every vertex, a random
//! rigid motion, small holes away from the openings), its fitted axis is within 0.05° and
//! 10 µm of the truth, and after the frame and the snapping every opening of both parts
//! larger than 1 mm² is found at its place with its clean area within 2%.
//!
//! The flow table computed on a scan (`valve::flow_table` with `axis = "fit"`) is tested in
//! `scan_valve_table.rs`.

mod scan_common;

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::cylinder_fit::{axis_angle_deg, distance_to_axis};
use hydrosteer_geometry::scan::interface_outline::max_sagitta;
use hydrosteer_geometry::scan::{
    FrameHint, ScanLikeOptions, fit_valve_frame, interface_outline, scan_like,
    snapped_pair_in_frame,
};
use hydrosteer_geometry::valve::{self, SynthOptions, ValveParams};
use std::path::Path;

fn params_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml")
}

/// Openings (θ°, z, area) of a part already in the valve frame, sliced just off radius `r`
/// on the side `sign` (+1 outside: sleeve; −1 inside: spool).
fn openings(m: &Mesh, r: f64, sign: f64) -> Vec<(f64, f64, f64)> {
    let d = 2.0 * max_sagitta(m, r) + 1e-6 * r;
    let o = interface_outline(m, r + sign * d);
    assert!(o.ambiguities.is_empty(), "{:?}", o.ambiguities);
    o.openings()
        .map(|l| (l.centroid[0], l.centroid[1], l.area))
        .collect()
}

fn wrap(t: f64) -> f64 {
    let t = t.rem_euclid(360.0);
    if t > 180.0 { t - 360.0 } else { t }
}

fn compare(clean: &[(f64, f64, f64)], scan: &[(f64, f64, f64)], what: &str) -> f64 {
    let mut worst: f64 = 0.0;
    for &(t, z, a) in clean.iter().filter(|o| o.2 > 1.0) {
        let near: Vec<&(f64, f64, f64)> = scan
            .iter()
            .filter(|o| wrap(o.0 - t).abs() < 0.5 && (o.1 - z).abs() < 0.2)
            .collect();
        assert_eq!(
            near.len(),
            1,
            "{what}: opening at θ {t:.2}°, z {z:.2}: {near:?}"
        );
        let e = (near[0].2 - a) / a;
        worst = worst.max(e.abs());
    }
    println!(
        "{what}: {} openings > 1 mm², worst relative area error {:.3}%",
        clean.iter().filter(|o| o.2 > 1.0).count(),
        100.0 * worst
    );
    worst
}

#[test]
fn scan_like_reference_valve_is_fitted_and_its_openings_kept() {
    let params = ValveParams::read(&params_path()).unwrap();
    let clean = valve::reference_valve(&params, &SynthOptions::default()).unwrap();
    let m = &clean.manifest;
    // Holes on the sleeve's outside and at the spool's bore end, away from every opening.
    let holes = scan_common::holes_away_from_openings();
    let motion = scan_common::scan_motion();
    // Dense isotropic triangles, as a scan has (scan_like's remesh, longest edge 0.4 mm:
    // ≈0.5 M triangles per part); every vertex gets the noise.
    let scan = |mesh, seed| {
        let mut s = scan_like(
            mesh,
            &ScanLikeOptions {
                max_edge: 0.4,
                noise_sigma: 0.020,
                holes: holes.clone(),
                seed,
            },
        );
        motion.apply_to(&mut s);
        s
    };
    let (ss, sb) = (scan(&clean.spool, 1), scan(&clean.sleeve, 2));
    let true_axis = motion.apply_dir(m.direction);
    // The user declares the zero (origin, reference) and the axis only roughly (3° off).
    let tilt = motion.apply_dir([3f64.to_radians().sin(), 0.0, 3f64.to_radians().cos()]);
    let hint = FrameHint {
        axis_dir: Some(tilt),
        origin: Some(motion.apply(m.origin)),
        x_dir: Some(motion.apply_dir(m.reference)),
        ..FrameHint::default()
    };
    let frame = fit_valve_frame(Path::new("spool"), &ss, Path::new("sleeve"), &sb, &hint).unwrap();
    let angle = axis_angle_deg(frame.axis_dir, true_axis);
    let offset = distance_to_axis(frame.origin, motion.apply(m.origin), true_axis);
    println!(
        "fitted axis {angle:.5}° and {:.2} µm from the truth; radii {:.4} / {:.4} mm; σ {:.1} µm",
        offset * 1e3,
        frame.radius_spool,
        frame.radius_bore,
        frame.noise_sigma * 1e3
    );
    assert!(angle < 0.05, "axis angle error {angle}°");
    assert!(offset < 0.010, "axis offset {offset} mm");

    let (fs, fb, _, _) = snapped_pair_in_frame(&frame, &ss, &sb);
    let r_s = params.spool_radius() * 1e3;
    let r_b = m.interface_radius * 1e3;
    let worst_sleeve = compare(
        &openings(&clean.sleeve, r_b, 1.0),
        &openings(&fb, frame.radius_bore, 1.0),
        "sleeve",
    );
    let worst_spool = compare(
        &openings(&clean.spool, r_s, -1.0),
        &openings(&fs, frame.radius_spool, -1.0),
        "spool",
    );
    assert!(worst_sleeve < 0.02 && worst_spool < 0.02);
}

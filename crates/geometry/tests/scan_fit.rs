//! Cylinder and valve-frame fits on generated parts with known axis, radius, noise and
//! rigid motion.

use hydrosteer_geometry::scan::cylinder_fit::{axis_angle_deg, distance_to_axis};
use hydrosteer_geometry::scan::grid_tube::{GridTube, valve_like_pair};
use hydrosteer_geometry::scan::{
    FitHint, FrameHint, PunchedHole, RigidMotion, ScanLikeOptions, Surface, fit_cylinder,
    fit_valve_frame, scan_like,
};
use std::path::Path;

fn scan(
    m: &hydrosteer_geometry::Mesh,
    sigma: f64,
    seed: u64,
    holes: Vec<PunchedHole>,
) -> hydrosteer_geometry::Mesh {
    scan_like(
        m,
        &ScanLikeOptions {
            max_edge: 0.3,
            noise_sigma: sigma,
            holes,
            seed,
        },
    )
}

#[test]
fn perfect_cylinder_with_noise_is_fitted_within_tolerance() {
    // A plain tube, axis z, outer radius 17, noise σ = 20 µm, then moved.
    let tube = GridTube::new(vec![8.0, 17.0], 360, 0.0, 40.0, 40, (0, 1)).mesh();
    let motion = RigidMotion::random(11, 30.0);
    let mut m = scan(&tube, 0.020, 5, vec![]);
    motion.apply_to(&mut m);
    let fit = fit_cylinder(
        Path::new("tube.stl"),
        &m,
        Surface::Outer,
        &FitHint::default(),
    )
    .unwrap();
    let axis = motion.apply_dir([0.0, 0.0, 1.0]);
    let point = motion.apply([0.0, 0.0, 0.0]);
    let angle = axis_angle_deg(fit.axis_dir, axis);
    let offset = distance_to_axis(fit.axis_point, point, axis);
    assert!(angle < 0.01, "axis angle {angle}°");
    assert!(offset < 0.002, "axis offset {offset} mm");
    assert!((fit.radius - 17.0).abs() < 0.002, "radius {}", fit.radius);
    // The robust scale recovers the noise σ.
    assert!((fit.sigma - 0.020).abs() < 0.002, "sigma {}", fit.sigma);
    // And the bore of the same tube.
    let bore = fit_cylinder(
        Path::new("tube.stl"),
        &m,
        Surface::Bore,
        &FitHint::default(),
    )
    .unwrap();
    assert!(
        (bore.radius - 8.0).abs() < 0.002,
        "bore radius {}",
        bore.radius
    );
    assert!(axis_angle_deg(bore.axis_dir, axis) < 0.02);
}

#[test]
fn slotted_valve_pair_frame_is_recovered_after_a_rigid_motion() {
    let (spool, sleeve) = valve_like_pair(1, 1);
    let motion = RigidMotion::random(2026, 40.0);
    // Holes on the lands, away from the openings.
    let holes = vec![
        PunchedHole {
            center: [
                17.0 * 0.5f64.to_radians().cos(),
                17.0 * 0.5f64.to_radians().sin(),
                38.0,
            ],
            radius: 0.6,
        },
        PunchedHole {
            center: [0.0, -17.0, 3.0],
            radius: 0.5,
        },
    ];
    let mut s = scan(&spool.mesh(), 0.020, 1, holes.clone());
    let mut b = scan(&sleeve.mesh(), 0.020, 2, holes);
    motion.apply_to(&mut s);
    motion.apply_to(&mut b);
    let axis = motion.apply_dir([0.0, 0.0, 1.0]);
    let point = motion.apply([0.0, 0.0, 0.0]);
    // No hint at all: the axis is found from the normals.
    let frame = fit_valve_frame(
        Path::new("spool.stl"),
        &s,
        Path::new("sleeve.stl"),
        &b,
        &FrameHint::default(),
    )
    .unwrap();
    let angle = axis_angle_deg(frame.axis_dir, axis);
    let offset = distance_to_axis(frame.origin, point, axis);
    assert!(angle < 0.05, "axis angle {angle}°");
    assert!(offset < 0.010, "axis offset {offset} mm");
    assert!(
        (frame.radius_spool - 17.0).abs() < 0.003,
        "spool radius {}",
        frame.radius_spool
    );
    assert!(
        (frame.radius_bore - 17.01).abs() < 0.003,
        "bore radius {}",
        frame.radius_bore
    );
    assert!(frame.axis_angle_deg < 0.05, "{}", frame.axis_angle_deg);
    assert!(
        (frame.noise_sigma - 0.020).abs() < 0.004,
        "sigma {}",
        frame.noise_sigma
    );
    assert!((frame.band - 0.120).abs() < 0.025, "band {}", frame.band);
    // With the manifest's origin and zero, the frame maps the truth back.
    let hint = FrameHint {
        axis_dir: Some(axis),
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
    let back = frame.to_valve(motion.apply([17.0, 0.0, 20.0]));
    assert!(
        (back[0] - 17.0).abs() < 0.01 && back[1].abs() < 0.02 && (back[2] - 20.0).abs() < 0.01,
        "{back:?}"
    );
}

#[test]
fn interpenetrating_and_misaligned_pairs_are_rejected() {
    let (spool, sleeve) = valve_like_pair(1, 1);
    let (s, b) = (spool.mesh(), sleeve.mesh());
    // Spool scaled up by 1%: larger than the bore.
    let mut big = s.clone();
    big.transform(|p| [p[0] * 1.01, p[1] * 1.01, p[2]]);
    let err = fit_valve_frame(
        Path::new("spool.stl"),
        &big,
        Path::new("sleeve.stl"),
        &b,
        &FrameHint::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("interpenetrate"), "{err}");
    // Sleeve tilted by 1°.
    let mut tilted = b.clone();
    let (c, sn) = (1f64.to_radians().cos(), 1f64.to_radians().sin());
    tilted.transform(|p| [p[0], c * p[1] - sn * p[2], sn * p[1] + c * p[2]]);
    let err = fit_valve_frame(
        Path::new("spool.stl"),
        &s,
        Path::new("sleeve.stl"),
        &tilted,
        &FrameHint::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("not in their assembled position") && err.contains("1.000°"),
        "{err}"
    );
}

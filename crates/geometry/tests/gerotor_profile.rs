//! The closed-form reference geroler: the rotor is the conjugate of the rollers (every roller
//! touches it at the Camus point and none cuts into it), the exact chamber areas add up, and
//! the extremes fall where the kinematics says.

use hydrosteer_geometry::gerotor::synth::reference_meshes;
use hydrosteer_geometry::gerotor::{GerotorParams, ReferenceGerotor};
use hydrosteer_geometry::polygon::signed_area;
use std::f64::consts::{PI, TAU};
use std::path::Path;

fn reference() -> (GerotorParams, ReferenceGerotor) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/gerotor_60.toml");
    let params = GerotorParams::from_file(&p).unwrap();
    let g = ReferenceGerotor::new(&params, &p).unwrap();
    (params, g)
}

fn place(g: &ReferenceGerotor, theta: f64, x: [f64; 2]) -> [f64; 2] {
    let o = g.rotor_centre(theta);
    let (s, c) = theta.sin_cos();
    [o[0] + c * x[0] - s * x[1], o[1] + s * x[0] + c * x[1]]
}

#[test]
fn every_roller_touches_the_rotor_at_the_camus_point_and_none_cuts_it() {
    let (_, g) = reference();
    let n = g.n;
    let dense: Vec<[f64; 2]> = (0..60_000)
        .map(|i| g.rotor_point(TAU * i as f64 / 60_000.0))
        .collect();
    for step in 0..37 {
        let theta = step as f64 * 0.173;
        for k in 0..n {
            // The envelope point that belongs to roller k, placed, is the Camus contact.
            let t = TAU * k as f64 / n as f64 - theta;
            let q = place(&g, theta, g.rotor_point(t));
            let p = g.contact_point(k, theta).unwrap();
            assert!(
                (q[0] - p[0]).hypot(q[1] - p[1]) < 1e-9,
                "roller {k} at θ = {theta}"
            );
            // No rotor point lies inside the roller, and the closest is at the roller radius.
            let c = g.roller_centre(k);
            let d = dense
                .iter()
                .map(|&x| {
                    let y = place(&g, theta, x);
                    (y[0] - c[0]).hypot(y[1] - c[1])
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                (d - g.roller_radius).abs() < 1e-7,
                "roller {k} at θ = {theta}: distance {d}"
            );
        }
    }
}

#[test]
fn exact_chambers_and_rotor_fill_the_cavity() {
    let (params, g) = reference();
    let rotor = signed_area(&g.rotor_outline(20_000));
    let cavity = g.cavity_area();
    for step in 0..20 {
        let theta = step as f64 * 0.31;
        let sum: f64 = (0..g.n).map(|c| g.chamber_area(c, theta)).sum();
        let err = (sum + rotor - cavity).abs() / cavity;
        assert!(err < 1e-7, "θ = {theta}: {err}");
    }
    assert_eq!(params.rollers, g.n);
}

#[test]
fn smallest_chamber_when_the_rotor_axis_points_into_its_valley() {
    let (_, g) = reference();
    let n = g.n as f64;
    let (lo, hi) = g.chamber_area_extremes();
    // Chamber 1's valley is at π/N; the orbit angle −(N−1)θ points there at θ = −π/(N(N−1)).
    let theta_min = -PI / (n * (n - 1.0));
    let theta_max = theta_min + PI / (n - 1.0);
    assert!(
        (g.chamber_area(0, theta_min) - lo).abs() < 1e-9 * hi,
        "{} vs {lo}",
        g.chamber_area(0, theta_min)
    );
    assert!((g.chamber_area(0, theta_max) - hi).abs() < 1e-9 * hi);
    // ≈ 10 cm³ per mm of face width for R 40, r 10, e 4 (physics.md).
    let per_mm = g.displacement_per_width() * 1e-3 * 1e6;
    assert!((per_mm - 10.29).abs() < 0.01, "{per_mm} cm³/mm");
}

#[test]
fn generated_meshes_are_closed_outward_prisms_of_the_profile() {
    let (params, g) = reference();
    let b = 0.006;
    let [rotor, stator, openings, ins, outs] = reference_meshes(&params, &g, b);
    let rotor_area = signed_area(&g.rotor_outline(params.rotor_segments_per_tooth));
    assert!((rotor.signed_volume() * 1e-9 - rotor_area * b).abs() < 1e-6 * rotor_area * b);
    let ring = PI * params.outer_radius.powi(2);
    let inner = signed_area(&g.stator_outline(params.roller_segments, params.bore_segments));
    // The outside is a polygon with vertices at the cavity vertices' angles: a bit under πR².
    let v = stator.signed_volume() * 1e-9;
    assert!(
        v > 0.0 && v < (ring - inner) * b && v > (0.999 * ring - inner) * b,
        "{v}"
    );
    for m in [&openings, &ins, &outs] {
        assert!(m.signed_volume() > 0.0);
    }
    let opening =
        PI * params.opening_radius.powi(2) * params.plate_thickness * 1e9 * params.rollers as f64;
    assert!((openings.signed_volume() - opening).abs() < 0.01 * opening);
}

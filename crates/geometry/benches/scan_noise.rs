//! How the fitted frame and the opening areas depend on the noise amplitude: for σ from 0
//! to 80 µm, a scan-like valve pair (random rigid motion) is fitted and the sleeve's openings
//! are extracted (a) after snapping to the fitted bore and slicing just off it (this tool's
//! method) and (b) without snapping, slicing 0.05 mm and 0.15 mm inside the sleeve wall.
//! Prints the axis angle and offset errors, the radius errors, and the worst and mean
//! relative area errors of the 18 sleeve openings against their closed-form areas.
//!
//! Run: `cargo bench -p hydrosteer-geometry --bench scan_noise`.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::scan::cylinder_fit::{axis_angle_deg, distance_to_axis};
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::interface_outline::max_sagitta;
use hydrosteer_geometry::scan::{
    FrameHint, RigidMotion, ScanLikeOptions, fit_valve_frame, interface_outline, scan_like,
    snap_to_interface,
};
use std::path::Path;

const BORE: f64 = 17.01;

fn wrap(t: f64) -> f64 {
    let t = t.rem_euclid(360.0);
    if t > 180.0 { t - 360.0 } else { t }
}

/// (worst, mean) relative area error and the number of loops, against the closed form.
fn area_errors(m: &Mesh, r_slice: f64) -> (f64, f64, usize, usize) {
    let o = interface_outline(m, r_slice);
    let found: Vec<(f64, f64, f64)> = o
        .openings()
        .map(|l| (l.centroid[0], l.centroid[1], l.area))
        .collect();
    let mut exp = Vec::new();
    for k in 0..12 {
        exp.push((
            15.5 + 30.0 * k as f64,
            20.0,
            r_slice * 3f64.to_radians() * 2.0,
        ));
    }
    for k in 0..6 {
        exp.push((60.0 * k as f64, 5.5, r_slice * 8f64.to_radians()));
    }
    let mut worst: f64 = 0.0;
    let mut sum = 0.0;
    for (t, z, a) in exp {
        // All pieces of the opening (noise can break it): the sum of areas within its box.
        let got: f64 = found
            .iter()
            .filter(|o| wrap(o.0 - t).abs() < 4.5 && (o.1 - z).abs() < 1.2)
            .map(|o| o.2)
            .sum();
        let e = (got - a) / a;
        worst = worst.max(e.abs());
        sum += e.abs();
    }
    (worst, sum / 18.0, o.loops.len(), o.ambiguities.len())
}

fn main() {
    let (spool, sleeve) = valve_like_pair(1, 2);
    let (spool, sleeve) = (spool.mesh(), sleeve.mesh());
    println!(
        "{:>7} {:>10} {:>10} {:>10} {:>10} {:>9} | {:>22} | {:>22} | {:>22}",
        "σ_µm",
        "axis_deg",
        "offset_µm",
        "dR_spl_µm",
        "dR_bore_µm",
        "σfit_µm",
        "snapped: worst/mean %",
        "δ=0.05mm: worst/mean %",
        "δ=0.15mm: worst/mean %"
    );
    for &sigma_um in &[0.0, 5.0, 10.0, 20.0, 40.0, 80.0] {
        let sigma = sigma_um * 1e-3;
        let opts = |seed| ScanLikeOptions {
            max_edge: 0.12,
            noise_sigma: sigma,
            holes: vec![],
            seed,
        };
        let motion = RigidMotion::random(1234, 30.0);
        let mut s = scan_like(&spool, &opts(1));
        let mut b = scan_like(&sleeve, &opts(2));
        motion.apply_to(&mut s);
        motion.apply_to(&mut b);
        let axis = motion.apply_dir([0.0, 0.0, 1.0]);
        let hint = FrameHint {
            axis_dir: Some(axis),
            origin: Some(motion.apply([0.0; 3])),
            x_dir: Some(motion.apply_dir([1.0, 0.0, 0.0])),
            ..FrameHint::default()
        };
        let f =
            fit_valve_frame(Path::new("spool"), &s, Path::new("sleeve"), &b, &hint).expect("frame");
        let angle = axis_angle_deg(f.axis_dir, axis);
        let offset = distance_to_axis(f.origin, motion.apply([0.0; 3]), axis);
        let local = f.mesh_to_valve(&b);
        let mut snapped = local.clone();
        snap_to_interface(&mut snapped, f.radius_bore, f.band);
        let delta = 2.0 * max_sagitta(&snapped, f.radius_bore) + 1e-6 * f.radius_bore;
        let a = area_errors(&snapped, f.radius_bore + delta);
        let b05 = area_errors(&local, f.radius_bore + 0.05);
        let b15 = area_errors(&local, f.radius_bore + 0.15);
        let cell = |x: (f64, f64, usize, usize)| {
            format!("{:>7.3}/{:>6.3} ({:>4} l)", 100.0 * x.0, 100.0 * x.1, x.2)
        };
        println!(
            "{:>7.1} {:>10.5} {:>10.3} {:>10.3} {:>10.3} {:>9.2} | {:>22} | {:>22} | {:>22}",
            sigma_um,
            angle,
            offset * 1e3,
            (f.radius_spool - 17.0) * 1e3,
            (f.radius_bore - BORE) * 1e3,
            f.noise_sigma * 1e3,
            cell(a),
            cell(b05),
            cell(b15)
        );
    }
    println!("(l = loops on the slicing cylinder; the clean sleeve has 18 openings + 2 end loops)");
}

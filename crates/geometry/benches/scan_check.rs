//! Benchmark of the scan tools on a scan-like valve pair of N triangles per part
//! (default 5 million; `SCAN_BENCH_TRIANGLES=...` to change): reading the binary STL files,
//! fitting each cylinder and the valve frame, the topology report, and the whole check
//! (fit, snapping, outlines, self-intersections near the interface) of the pair, with the
//! peak memory (VmHWM). The triangles are written in a scanner's coherent order
//! (`bench_common::scan_order`).
//!
//! Run: `cargo bench -p hydrosteer-geometry --bench scan_check`.

mod bench_common;
use bench_common::cpu_seconds;
use hydrosteer_geometry::mesh::{read_mesh, write_stl};
use hydrosteer_geometry::scan::check::{Role, check_meshes};
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::health::topology;
use hydrosteer_geometry::scan::{
    FitHint, FrameHint, PunchedHole, RigidMotion, ScanLikeOptions, Surface, fit_cylinder,
    fit_valve_frame, scan_like,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn vm_hwm_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .map(|k| k.parse::<f64>().unwrap_or(0.0))
            })
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn main() {
    let target: usize = std::env::var("SCAN_BENCH_TRIANGLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5_000_000);
    let (spool, sleeve) = valve_like_pair(1, 2);
    let (spool, sleeve) = (spool.mesh(), sleeve.mesh());
    // Each part's edge length for about `target` triangles (bench_common).
    let calibrate = |m: &hydrosteer_geometry::Mesh| bench_common::max_edge_for(m, target);
    let (edge_s, edge_b) = (calibrate(&spool), calibrate(&sleeve));
    let t = Instant::now();
    let holes = vec![
        PunchedHole {
            center: [0.0, 17.0, 3.0],
            radius: 0.4,
        },
        PunchedHole {
            center: [0.0, -17.01, 30.0],
            radius: 0.4,
        },
    ];
    let opts = |seed, max_edge| ScanLikeOptions {
        max_edge,
        noise_sigma: 0.020,
        holes: holes.clone(),
        seed,
    };
    let motion = RigidMotion::random(99, 30.0);
    let mut s = scan_like(&spool, &opts(1, edge_s));
    let mut b = scan_like(&sleeve, &opts(2, edge_b));
    motion.apply_to(&mut s);
    motion.apply_to(&mut b);
    // A scanner's coherent triangle order (bench_common::scan_order).
    let (s, b) = (bench_common::scan_order(&s), bench_common::scan_order(&b));
    println!(
        "scan-like pair: spool {} triangles (max edge {:.4} mm), sleeve {} triangles ({:.4} mm), noise σ 20 µm, made in {:.1} s",
        s.triangles.len(),
        edge_s,
        b.triangles.len(),
        edge_b,
        t.elapsed().as_secs_f64()
    );
    let dir = tempfile::tempdir().expect("temporary folder");
    let (ps, pb): (PathBuf, PathBuf) =
        (dir.path().join("spool.stl"), dir.path().join("sleeve.stl"));
    write_stl(&ps, &s).expect("write");
    write_stl(&pb, &b).expect("write");
    drop((s, b));
    println!("memory after generation: VmHWM {:.0} MB", vm_hwm_mb());
    let time = |label: &str, f: &mut dyn FnMut()| {
        let (t, c) = (Instant::now(), cpu_seconds());
        f();
        let dt = t.elapsed().as_secs_f64();
        println!(
            "{label:<58} {dt:>7.3} s  cpu {:>7.2} s   VmHWM {:>6.0} MB",
            cpu_seconds() - c,
            vm_hwm_mb()
        );
        dt
    };
    println!("{:<58} {:>9}", "step", "time");
    let mut s = Default::default();
    let mut b = Default::default();
    time("read both binary STL files (mesh::read_mesh)", &mut || {
        s = read_mesh(&ps).expect("read");
        b = read_mesh(&pb).expect("read");
    });
    time("fit spool outer cylinder", &mut || {
        let f =
            fit_cylinder(Path::new("spool"), &s, Surface::Outer, &FitHint::default()).expect("fit");
        assert!((f.radius - 17.0).abs() < 0.005);
    });
    time("fit sleeve bore cylinder", &mut || {
        let f =
            fit_cylinder(Path::new("sleeve"), &b, Surface::Bore, &FitHint::default()).expect("fit");
        assert!((f.radius - 17.01).abs() < 0.005);
    });
    let mut angle = 0.0;
    time("fit_valve_frame (both parts)", &mut || {
        let f = fit_valve_frame(&ps, &s, &pb, &b, &FrameHint::default()).expect("frame");
        angle = hydrosteer_geometry::scan::cylinder_fit::axis_angle_deg(
            f.axis_dir,
            motion.apply_dir([0.0, 0.0, 1.0]),
        );
    });
    println!("  fitted axis error {angle:.5}°");
    time("topology (spool)", &mut || {
        let t = topology(&s);
        assert_eq!(t.holes.count, 2);
    });
    let inputs = vec![(ps.clone(), s, Role::Spool), (pb.clone(), b, Role::Sleeve)];
    let mut usable = false;
    time(
        "check_meshes: whole check of the pair, in memory",
        &mut || {
            let r = check_meshes(&inputs, &FrameHint::default(), Some("mm"));
            usable = r.usable;
            if !usable {
                print!("{}", r.summary());
            }
        },
    );
    println!("  verdict usable: {usable}");
    drop(inputs);
    time(
        "flowareas check equivalent: read both + check + write",
        &mut || {
            let s = read_mesh(&ps).expect("read");
            let b = read_mesh(&pb).expect("read");
            let r = check_meshes(
                &[(ps.clone(), s, Role::Spool), (pb.clone(), b, Role::Sleeve)],
                &FrameHint::default(),
                Some("mm"),
            );
            r.write(&dir.path().join("out")).expect("write");
        },
    );
}

//! Benchmark of the whole pipeline on a scan-like reference valve of about N triangles per
//! part (default 5 million; `SCAN_BENCH_TRIANGLES=...`): the reference valve with every
//! opening rim sampled every 0.05 mm, remeshed isotropic to about N triangles
//! (`scan::remesh` below 2 M triangles, then midpoint-subdivided: `scanlike::dense`), σ = 20 µm noise, two small holes away from the openings and a random rigid motion, with a manifest that says
//! `axis = "fit"`. Times `valve::flow_table` (read, fit, snap, slice, outline fit, the
//! 601-angle sweep of every connection) and `scan::check::check_meshes`.
//!
//! Generating the pair takes a while, so it is cached in `$CARGO_TARGET_DIR/scan-bench/`
//! (or `target/scan-bench/`) and reused; the paths are printed so that the binaries can be
//! timed on them too (`/usr/bin/time -v flowareas check ...`, `flowareas mesh ...`).
//!
//! The triangles are written in a Z-order through their centroids, as a scanner writes its
//! mesh patch by patch (`bench_common::scan_order`); `SCAN_BENCH_ORDER=remesh` keeps the
//! remesh's scattered order instead, which costs the reading about twice the CPU.
//!
//! Run: `cargo bench -p hydrosteer-geometry --bench scan_pipeline`; with
//! `SCAN_BENCH_TRIANGLES=600000,1200000,2500000,5000000` it runs each size and prints how the
//! cost grows with the triangle count.

mod bench_common;
#[path = "../tests/scan_common/mod.rs"]
mod scan_common;
use bench_common::cpu_seconds;
use hydrosteer_geometry::mesh::{read_mesh, write_stl};
use hydrosteer_geometry::scan::check::{Role, check_meshes};
use hydrosteer_geometry::scan::{FrameHint, ScanLikeOptions, scan_like};
use hydrosteer_geometry::valve::{self, SweepOptions, SynthOptions, ValveParams};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn vm_hwm_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            l.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn cache_dir(target: usize, ordered: bool) -> PathBuf {
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    base.join(format!(
        "scan-bench/valve_{target}_{}{}",
        bench_common::SCAN_GENERATOR,
        if ordered { "" } else { "_remesh_order" }
    ))
}

fn generate(dir: &Path, target: usize, ordered: bool) {
    let t = Instant::now();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let params = ValveParams::read(&p).expect("reference parameters");
    let v = valve::reference_valve(
        &params,
        &SynthOptions {
            rim_spacing: Some(0.05e-3),
            ..SynthOptions::default()
        },
    )
    .expect("reference valve");
    let holes = scan_common::holes_away_from_openings();
    let motion = scan_common::scan_motion();
    // The isotropic remesh's edge for about `target` triangles (bench_common).
    let edge_for = |m: &hydrosteer_geometry::Mesh| bench_common::max_edge_for(m, target);
    let scan = |m: &hydrosteer_geometry::Mesh, seed| {
        let max_edge = edge_for(m);
        println!("max edge {max_edge:.3} mm");
        let mut s = scan_like(
            m,
            &ScanLikeOptions {
                max_edge,
                noise_sigma: 0.020,
                holes: holes.clone(),
                seed,
            },
        );
        motion.apply_to(&mut s);
        if ordered {
            bench_common::scan_order(&s)
        } else {
            s
        }
    };
    let (s, b) = rayon::join(|| scan(&v.spool, 1), || scan(&v.sleeve, 2));
    std::fs::create_dir_all(dir).expect("cache folder");
    write_stl(&dir.join("spool.stl"), &s).expect("write");
    write_stl(&dir.join("sleeve.stl"), &b).expect("write");
    let mut m = v.manifest.clone();
    m.fit_axis = true;
    std::fs::write(dir.join("valve.manifest.toml"), m.to_toml()).expect("manifest");
    println!(
        "generated spool {} and sleeve {} triangles in {:.1} s",
        s.triangles.len(),
        b.triangles.len(),
        t.elapsed().as_secs_f64()
    );
}

/// Wall and CPU seconds and the peak resident memory so far, of one step.
struct Timing {
    wall: f64,
    cpu: f64,
    hwm_mb: f64,
}

fn time(label: &str, f: &mut dyn FnMut()) -> Timing {
    let (t, c) = (Instant::now(), cpu_seconds());
    f();
    let r = Timing {
        wall: t.elapsed().as_secs_f64(),
        cpu: cpu_seconds() - c,
        hwm_mb: vm_hwm_mb(),
    };
    println!(
        "{label:<52} wall {:>7.2} s  cpu {:>7.2} s  VmHWM {:>6.0} MB",
        r.wall, r.cpu, r.hwm_mb
    );
    r
}

/// One size: generate (or reuse) the pair, then time reading, the table and the check.
/// Returns the triangles of both parts and the three timings.
fn run_size(target: usize) -> ((usize, usize), [Timing; 3]) {
    // Triangles in a scanner's coherent order (default) or as the remesh leaves them
    // (`SCAN_BENCH_ORDER=remesh`): see `bench_common::scan_order`.
    let ordered = std::env::var("SCAN_BENCH_ORDER").map_or(true, |o| o != "remesh");
    let dir = cache_dir(target, ordered);
    let (ps, pb, pm) = (
        dir.join("spool.stl"),
        dir.join("sleeve.stl"),
        dir.join("valve.manifest.toml"),
    );
    if !(ps.exists() && pb.exists() && pm.exists()) {
        generate(&dir, target, ordered);
    }
    println!(
        "pair: {} {} (manifest {})",
        ps.display(),
        pb.display(),
        pm.display()
    );
    let mut sizes = (0, 0);
    let read = time("read both binary STL files", &mut || {
        let (s, b) = (read_mesh(&ps).expect("read"), read_mesh(&pb).expect("read"));
        sizes = (s.triangle_count(), b.triangle_count());
    });
    println!("  spool {} / sleeve {} triangles", sizes.0, sizes.1);
    let table = time("flow_table: 601 angles, every connection", &mut || {
        let t = valve::flow_table(&ps, &pb, &pm, &SweepOptions::default()).expect("table");
        println!(
            "  {} connections, frame {}, outline fit {:?}",
            t.connections.len(),
            t.frame.used,
            t.frame.outline_fit
        );
    });
    let check = time("check_meshes (read both + whole check)", &mut || {
        let (s, b) = (read_mesh(&ps).expect("read"), read_mesh(&pb).expect("read"));
        let r = check_meshes(
            &[(ps.clone(), s, Role::Spool), (pb.clone(), b, Role::Sleeve)],
            &FrameHint::default(),
            Some("mm"),
        );
        println!("  usable: {}", r.usable);
    });
    (sizes, [read, table, check])
}

fn main() {
    // One size, or a comma-separated list for the scaling table
    // (`SCAN_BENCH_TRIANGLES=600000,1200000,2500000,5000000`).
    let targets: Vec<usize> = std::env::var("SCAN_BENCH_TRIANGLES")
        .ok()
        .map(|s| s.split(',').filter_map(|t| t.trim().parse().ok()).collect())
        .filter(|v: &Vec<usize>| !v.is_empty())
        .unwrap_or_else(|| vec![5_000_000]);
    let runs: Vec<_> = targets.iter().map(|&t| run_size(t)).collect();
    if runs.len() > 1 {
        println!(
            "\n| triangles (spool + sleeve) | read: wall / CPU s | flow_table: wall / CPU s | check: wall / CPU s |"
        );
        println!("|---|---|---|---|");
        for ((s, b), [r, t, c]) in &runs {
            println!(
                "| {:.2} M + {:.2} M | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} |",
                *s as f64 / 1e6,
                *b as f64 / 1e6,
                r.wall,
                r.cpu,
                t.wall,
                t.cpu,
                c.wall,
                c.cpu
            );
        }
    }
}

//! Benchmark of the whole rotary-valve sweep, reading the files included: the shipped
//! reference meshes and refined versions up to 1 million triangles per part, and the growth
//! with the number of angles. Run with `cargo bench -p hydrosteer-geometry --bench valve_sweep`
//! (add `-- quick` to skip the 1 M case).

use hydrosteer_geometry::mesh::read_mesh;
use hydrosteer_geometry::valve::{self, SweepOptions, SynthOptions, ValveParams};
use std::path::Path;
use std::time::Instant;

fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..n {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    (best, last.unwrap())
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let params = ValveParams::read(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml"),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    println!("threads: {}", rayon::current_num_threads());
    println!(
        "| triangles spool + sleeve | read both (s) | 1 angle (s) | 601 angles (s) | sweep only, per angle (ms) |"
    );
    println!("|---|---|---|---|---|");
    let mut sizes: Vec<Option<usize>> = vec![None, Some(100_000), Some(300_000)];
    if !quick {
        sizes.push(Some(1_000_000));
    }
    let mut biggest = None;
    for target in sizes {
        let sub = dir.path().join(format!("{}", target.unwrap_or(0)));
        let opts = SynthOptions {
            min_triangles: target,
            write_obj: false,
            ..Default::default()
        };
        let v = valve::reference_valve(&params, &opts).unwrap();
        valve::write_reference_valve(&v, &sub, &opts).unwrap();
        let (spool, sleeve, man) = (
            sub.join("spool.stl"),
            sub.join("sleeve.stl"),
            sub.join("valve.manifest.toml"),
        );
        let reps = if target.unwrap_or(0) >= 1_000_000 {
            3
        } else {
            5
        };
        let (t_read, _) = best_of(reps, || {
            (read_mesh(&spool).unwrap(), read_mesh(&sleeve).unwrap())
        });
        let one = SweepOptions {
            step_deg: 0.05,
            range_deg: 0.0,
            ..Default::default()
        };
        let (t1, _) = best_of(reps, || {
            valve::flow_table(&spool, &sleeve, &man, &one).unwrap()
        });
        let (t601, t) = best_of(reps, || {
            valve::flow_table(&spool, &sleeve, &man, &SweepOptions::default()).unwrap()
        });
        println!(
            "| {} + {} | {:.3} | {:.3} | {:.3} | {:.3} |",
            t.summary.triangles.0,
            t.summary.triangles.1,
            t_read,
            t1,
            t601,
            (t601 - t1) / 600.0 * 1e3
        );
        biggest = Some((spool, sleeve, man));
    }
    let (spool, sleeve, man) = biggest.unwrap();
    println!();
    println!("| angles (largest meshes) | whole run (s) |");
    println!("|---|---|");
    for step in [0.2, 0.1, 0.05, 0.025, 0.0125] {
        let o = SweepOptions {
            step_deg: step,
            ..Default::default()
        };
        let (t, tab) = best_of(3, || valve::flow_table(&spool, &sleeve, &man, &o).unwrap());
        println!("| {} | {:.3} |", tab.angles_deg.len(), t);
    }
}

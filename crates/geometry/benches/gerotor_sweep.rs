//! Orbit-motor tables: time of a whole revolution at 0.1° for both shipped motors, split into
//! reading + slicing and the sweep, and how the sweep grows with mesh size and step count.
//!
//! `cargo bench -p hydrosteer-geometry --bench gerotor_sweep` (best of 3 runs, all cores).

use hydrosteer_geometry::gerotor::pipeline::GerotorSet;
use hydrosteer_geometry::gerotor::synth::write_reference;
use hydrosteer_geometry::gerotor::table::{summarize, sweep, write_csv};
use std::path::{Path, PathBuf};
use std::time::Instant;

fn best<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.unwrap())
}

fn files(dir: &Path, name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let f = |s: &str| dir.join(format!("gerotor_{name}{s}"));
    (f("_rotor.stl"), f("_stator.stl"), f(".manifest.toml"))
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = tempfile::tempdir().unwrap();
    println!("threads: {}", rayon::current_num_threads());
    println!("\n## Whole revolution at 0.1° (3600 angles), shipped resolution");
    println!(
        "| motor | triangles (rotor+stator) | read + slice (ms) | sweep (ms) | summary + CSV (ms) | total (ms) |"
    );
    println!("|---|---|---|---|---|---|");
    let mut total_all = 0.0;
    for d in [60, 185] {
        let params = root.join(format!("meshes/gerotor_{d}.toml"));
        write_reference(&params, dir.path()).unwrap();
        let (r, s, m) = files(dir.path(), &format!("orbit_{d}"));
        let (t_load, set) = best(3, || GerotorSet::load(&r, &s, &m).unwrap());
        let (t_sweep, table) = best(3, || sweep(&set.section, &set.commutation, 3600));
        let csv = dir.path().join(format!("orbit_{d}.csv"));
        let (t_write, _) = best(3, || {
            let s = summarize(&table, &set.section);
            write_csv(&csv, &table).unwrap();
            s
        });
        let tris = hydrosteer_geometry::mesh::read_mesh(&r)
            .unwrap()
            .triangle_count()
            + hydrosteer_geometry::mesh::read_mesh(&s)
                .unwrap()
                .triangle_count();
        let total = t_load + t_sweep + t_write;
        total_all += total;
        println!(
            "| {d} cm³/rev | {tris} | {:.1} | {:.1} | {:.1} | {:.1} |",
            t_load * 1e3,
            t_sweep * 1e3,
            t_write * 1e3,
            total * 1e3
        );
    }
    println!("both motors: {:.0} ms (target < 1000 ms)", total_all * 1e3);

    println!("\n## Sweep parts at 0.1°, 60 cm³/rev, one thread per call (µs per angle)");
    let (r, s, m) = files(dir.path(), "orbit_60");
    let set = GerotorSet::load(&r, &s, &m).unwrap();
    let (tc, _) = best(3, || {
        (0..3600)
            .map(|i| {
                set.section
                    .state_at(i as f64 * std::f64::consts::TAU / 3600.0)
                    .areas[0]
            })
            .sum::<f64>()
    });
    let (to, _) = best(3, || {
        (0..3600)
            .map(|i| {
                set.commutation
                    .at(i as f64 * std::f64::consts::TAU / 3600.0)[0]
                    .in_area
            })
            .sum::<f64>()
    });
    println!(
        "chambers {:.1} µs/angle, commutation {:.1} µs/angle",
        tc / 3600.0 * 1e6,
        to / 3600.0 * 1e6
    );

    println!("\n## Scaling with mesh size (60 cm³/rev, 0.1°)");
    println!(
        "| resolution | rotor edges | stator cavity edges | triangles | read + slice (ms) | sweep (ms) |"
    );
    println!("|---|---|---|---|---|---|");
    let base = std::fs::read_to_string(root.join("meshes/gerotor_60.toml")).unwrap();
    for f in [0.5, 1.0, 2.0, 4.0, 8.0] {
        let rs = (360.0 * f) as usize;
        let ro = (150.0 * f) as usize;
        let bo = ((32.0 * f) as usize).max(1);
        let text = base
            .replace(
                "rotor_segments_per_tooth = 360",
                &format!("rotor_segments_per_tooth = {rs}"),
            )
            .replace("roller_segments = 150", &format!("roller_segments = {ro}"))
            .replace("bore_segments = 32", &format!("bore_segments = {bo}"))
            .replace("name = \"orbit_60\"", "name = \"scale\"");
        let p = dir.path().join("scale.toml");
        std::fs::write(&p, text).unwrap();
        write_reference(&p, dir.path()).unwrap();
        let (r, s, m) = files(dir.path(), "scale");
        let (t_load, set) = best(3, || GerotorSet::load(&r, &s, &m).unwrap());
        let (t_sweep, _) = best(3, || sweep(&set.section, &set.commutation, 3600));
        let tris = hydrosteer_geometry::mesh::read_mesh(&r)
            .unwrap()
            .triangle_count()
            + hydrosteer_geometry::mesh::read_mesh(&s)
                .unwrap()
                .triangle_count();
        println!(
            "| ×{f} | {} | {} | {tris} | {:.1} | {:.1} |",
            set.section.rotor.len(),
            set.section.stator.len(),
            t_load * 1e3,
            t_sweep * 1e3
        );
    }

    println!("\n## Scaling with step count (60 cm³/rev, shipped meshes)");
    println!("| step (deg) | angles | sweep (ms) | µs per angle |");
    println!("|---|---|---|---|");
    for steps in [900, 1800, 3600, 7200, 14400] {
        let (t, _) = best(3, || sweep(&set.section, &set.commutation, steps));
        println!(
            "| {} | {steps} | {:.1} | {:.1} |",
            360.0 / steps as f64,
            t * 1e3,
            t / steps as f64 * 1e6
        );
    }
}

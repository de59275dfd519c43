//! All the paper's studies (every variant of every sweep in sim/sweeps/, Figs. 13-18 and the
//! geometry study) on the tractor, with 1 and 2 worker threads, each from an empty cache,
//! then once more from the warm cache. `cargo bench -p hydrosteer-sim --bench studies`.

use std::path::PathBuf;
use std::time::Instant;

use hydrosteer_sim::study::materialise::Base;
use hydrosteer_sim::study::runner::run_one;
use hydrosteer_sim::study::simulate::simulate_tractor;
use hydrosteer_sim::study::sweep_file::{SweepFile, Variant};
use rayon::prelude::*;

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../sim/sweeps");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("sim/sweeps")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    files.sort();
    let mut jobs: Vec<(Base, Variant)> = Vec::new();
    for f in &files {
        let s = SweepFile::load(f).unwrap_or_else(|e| panic!("{e}"));
        for v in s.variants() {
            jobs.push((
                Base::load(&s.tractor, &s.manoeuvre, s.geometry.as_deref()).expect("base"),
                v,
            ));
        }
    }
    println!(
        "{} sweep files, {} variants (baselines included; identical inputs run once per cache)",
        files.len(),
        jobs.len()
    );
    println!("| threads | cold cache (s) | warm cache (s) | runs |");
    println!("|---|---|---|---|");
    for threads in [1, 2] {
        let cache = tempfile::tempdir().expect("temp");
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut times = Vec::new();
        let mut ran = 0;
        for pass in 0..2 {
            let t0 = Instant::now();
            let outs: Vec<bool> = pool.install(|| {
                jobs.par_iter()
                    .with_max_len(1)
                    .map(|(b, v)| {
                        run_one(b, v, cache.path(), &simulate_tractor)
                            .unwrap_or_else(|e| panic!("{}: {e}", v.name))
                            .cached
                    })
                    .collect()
            });
            times.push(t0.elapsed().as_secs_f64());
            if pass == 0 {
                ran = outs.iter().filter(|c| !**c).count();
            }
        }
        println!("| {threads} | {:.2} | {:.3} | {ran} |", times[0], times[1]);
    }
}

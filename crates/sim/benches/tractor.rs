//! Cost of the whole tractor model: the paper's 10 s sine manoeuvre (target ≥ 100× real
//! time, 0.1 s of wall time on one core), cost against simulated time (2.5, 5, 10, 20 s), and
//! against the number of orbit chambers (the geometry helper's 7-chamber sets, against one set
//! only). Plain `Instant` timing, best of a few runs; run once on a quiet machine:
//! `cargo bench -p hydrosteer-sim --bench tractor`.

use std::path::Path;
use std::time::Instant;

use hydrosteer_sim::model::Model;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{RunOptions, run_manoeuvre_with};

fn best_of(
    n: usize,
    model: &Model,
    tractor: &TractorConfig,
    m: &Manoeuvre,
    o: &RunOptions,
) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0, 0);
    for _ in 0..n {
        let t0 = Instant::now();
        let r = run_manoeuvre_with(model, tractor, m, o).expect("run");
        let w = t0.elapsed().as_secs_f64();
        if w < best.0 {
            best = (w, r.summary.solver.steps, r.summary.solver.rhs_evaluations);
        }
    }
    best
}

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tractor = TractorConfig::load(&repo.join("sim/models/tractor.toml")).expect("tractor");
    let model = Model::load(&tractor.base).expect("model (needs the areas/ tables)");
    let sine = Manoeuvre::load(&repo.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let o = RunOptions::default();

    println!(
        "## the paper's sine manoeuvre, 10 s, rtol {:e}",
        o.solver.rtol
    );
    let (w, steps, rhs) = best_of(3, &model, &tractor, &sine, &o);
    println!(
        "wall {w:.3} s, {:.0}× real time, {steps} steps, {rhs} right-hand sides, {:.1} µs per step",
        10.0 / w,
        w / steps as f64 * 1e6
    );
    for rtol in [1e-3, 1e-4] {
        let mut o2 = o;
        o2.solver.rtol = rtol;
        let (w, steps, _) = best_of(1, &model, &tractor, &sine, &o2);
        println!(
            "rtol {rtol:e}: wall {w:.3} s, {:.0}× real time, {steps} steps",
            10.0 / w
        );
    }

    println!("\n## cost against simulated time (two cycles per 10 s)");
    println!("| simulated s | wall s | × real time | steps |");
    println!("|---|---|---|---|");
    for d in [2.5, 5.0, 10.0, 20.0] {
        let mut m = sine.clone();
        m.duration = d;
        let (w, steps, _) = best_of(1, &model, &tractor, &m, &o);
        println!("| {d} | {w:.3} | {:.0} | {steps} |", d / w);
    }

    println!("\n## cost against orbit chambers (one set removed: the large set isolated)");
    let chambers: usize = model.orbits.iter().map(|o| o.motor.chambers()).sum();
    let mut small = model.clone();
    small.orbits.retain(|o| !o.behind_shift_valve);
    let small_chambers: usize = small.orbits.iter().map(|o| o.motor.chambers()).sum();
    for (label, m, n) in [
        ("both sets", &model, chambers),
        ("small set only", &small, small_chambers),
    ] {
        let (w, steps, _) = best_of(1, m, &tractor, &sine, &o);
        println!(
            "{label}: {n} chambers, wall {w:.3} s, {steps} steps, {:.1} µs per step",
            w / steps as f64 * 1e6
        );
    }
}

//! Cost of the whole tractor model: the paper's 10 s sine manoeuvre (target ≥ 100× real
//! time, 0.1 s of wall time on one core), cost against simulated time (2.5, 5, 10, 20 s), and
//! against the number of orbit chambers (the geometry helper's 7-chamber sets, against one set
//! only), and the convergence of the loop metrics in the tolerance. Plain `Instant` timing and
//! the thread's CPU time (`/proc/thread-self/schedstat`), best of a few runs; run once on a
//! quiet machine: `cargo bench -p hydrosteer-sim --bench tractor`
//! (`-- quick`: the default sine only, once).

use std::path::Path;
use std::time::Instant;

use hydrosteer_sim::model::Model;
use hydrosteer_sim::solver::SolverStats;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{RunOptions, TractorRun, run_manoeuvre_with};

/// CPU time of this thread (s), from the scheduler's statistics (ns); NaN if unavailable.
fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// One load average figure (1 min) for the table.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().next().unwrap_or("?").to_string())
        .unwrap_or_else(|_| "?".into())
}

struct Timing {
    wall: f64,
    cpu: f64,
    stats: SolverStats,
    run: TractorRun,
}

fn best_of(
    n: usize,
    model: &Model,
    tractor: &TractorConfig,
    m: &Manoeuvre,
    o: &RunOptions,
) -> Timing {
    let mut best: Option<Timing> = None;
    for _ in 0..n {
        let (t0, c0) = (Instant::now(), cpu_time());
        let r = run_manoeuvre_with(model, tractor, m, o).expect("run");
        let (wall, cpu) = (t0.elapsed().as_secs_f64(), cpu_time() - c0);
        if best.as_ref().is_none_or(|b| cpu < b.cpu) {
            let s = &r.summary.solver;
            let stats = SolverStats {
                steps: s.steps,
                rhs_evaluations: s.rhs_evaluations,
                jacobian_vector_products: 0,
                jacobian_evaluations: s.jacobian_evaluations,
                factorisations: s.factorisations,
                error_test_failures: s.error_test_failures,
            };
            best = Some(Timing {
                wall,
                cpu,
                stats,
                run: r,
            });
        }
    }
    best.unwrap()
}

fn row(label: &str, sim: f64, t: &Timing) {
    let s = &t.stats;
    println!(
        "| {label} | {:.3} | {:.3} | {:.0}× | {} | {} | {} | {} | {} | {:.1} | {} |",
        t.wall,
        t.cpu,
        sim / t.cpu,
        s.steps,
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.factorisations,
        s.error_test_failures,
        t.cpu / s.steps as f64 * 1e6,
        load()
    );
}

fn header() {
    println!(
        "| case | wall s | CPU s | × real time (CPU) | steps | rhs | Jacobians | LU | rejected | CPU µs/step | load |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tractor = TractorConfig::load(&repo.join("sim/models/tractor.toml")).expect("tractor");
    let model = Model::load(&tractor.base).expect("model (needs the areas/ tables)");
    let sine = Manoeuvre::load(&repo.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let o = RunOptions::default();

    println!(
        "## the paper's sine manoeuvre, 10 s, rtol {:e} (default)\n",
        o.solver.rtol
    );
    header();
    let t = best_of(if quick { 1 } else { 3 }, &model, &tractor, &sine, &o);
    row("sine 10 s, default", 10.0, &t);
    if quick {
        return;
    }
    let base = t.run.metrics.clone();
    let mut conv = Vec::new();
    for f in [10.0, 0.1] {
        let mut o2 = o;
        o2.solver.rtol = o.solver.rtol / f;
        let t = best_of(1, &model, &tractor, &sine, &o2);
        row(&format!("sine 10 s, rtol {:.0e}", o2.solver.rtol), 10.0, &t);
        conv.push((o2.solver.rtol, t.run.metrics.clone()));
    }

    println!("\n## convergence of the loop metrics against the tolerance\n");
    println!("| rtol | peak + N·m | peak − N·m | loop area J/cycle | symmetry error |");
    println!("|---|---|---|---|---|");
    for (rtol, m) in std::iter::once((o.solver.rtol, base)).chain(conv) {
        println!(
            "| {rtol:.0e} | {:.4} | {:.4} | {:.4} | {:.4} |",
            m.peak_positive,
            m.peak_negative,
            m.area_per_cycle,
            m.symmetry_error.unwrap_or(f64::NAN)
        );
    }

    println!("\n## cost against simulated time (two cycles per 10 s)\n");
    header();
    for d in [2.5, 5.0, 10.0, 20.0] {
        let mut m = sine.clone();
        m.duration = d;
        let t = best_of(1, &model, &tractor, &m, &o);
        row(&format!("{d} s"), d, &t);
    }

    println!("\n## cost against orbit chambers (one set removed: the large set isolated)\n");
    header();
    let mut small = model.clone();
    small.orbits.retain(|o| !o.behind_shift_valve);
    for m in [&model, &small] {
        let n: usize = m.orbits.iter().map(|o| o.motor.chambers()).sum();
        let t = best_of(1, m, &tractor, &sine, &o);
        row(&format!("{n} chambers"), 10.0, &t);
    }
}

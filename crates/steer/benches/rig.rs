//! Rig benchmark: one run (one revolution there and back at 10 rpm), cost against simulated
//! time, BDF against Radau5 on the same equations, and the whole Table 1 matrix on 2 threads.
//! Uses the repository's `areas/` tables if present, else the analytic stand-ins.
//!
//! `cargo bench -p steer --bench rig`

use std::f64::consts::TAU;
use std::path::Path;
use std::time::Instant;

use hydrosteer_sim::reference_solver::integrate_radau5;
use hydrosteer_sim::rig::{Case, Rig, run_system};
use hydrosteer_sim::system::System;
use rayon::prelude::*;

const RPM: f64 = TAU / 60.0;

/// CPU time of this process (s), from /proc/self/stat (utime + stime, clock ticks of 10 ms);
/// on a shared machine it shows what the run cost apart from waiting for a core.
fn cpu_time() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    // fields after the command name start at field 3 (state); utime and stime are fields 14, 15
    let f: Vec<&str> = after.split_whitespace().collect();
    let num = |k: usize| {
        f.get(k)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (num(11) + num(12)) / 100.0
}

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tmp = tempfile::tempdir().unwrap();
    let run_file = if repo.join("areas/rotary_valve.csv").is_file() {
        println!("tables: {}", repo.join("areas").display());
        repo.join("sim/rig/table1.toml")
    } else {
        println!("tables: analytic stand-ins (areas/ not generated)");
        hydrosteer_sim::synthetic::write_all(&tmp.path().join("areas")).unwrap();
        for sub in ["sim/models", "sim/rig"] {
            std::fs::create_dir_all(tmp.path().join(sub)).unwrap();
            for e in std::fs::read_dir(repo.join(sub)).unwrap() {
                let e = e.unwrap();
                std::fs::copy(e.path(), tmp.path().join(sub).join(e.file_name())).unwrap();
            }
        }
        tmp.path().join("sim/rig/table1.toml")
    };
    let rig = Rig::load(&run_file).unwrap();
    let case = Case {
        relief: 100e5,
        speed: 10.0 * RPM,
    };

    println!(
        "\n## one rig run: 100 bar, 10 rpm, one revolution CW and back (rtol {:e}), one thread",
        rig.solver.rtol
    );
    let mut best = f64::INFINITY;
    let mut last = None;
    let c0 = cpu_time();
    for _ in 0..5 {
        let t0 = Instant::now();
        let r = rig.run(case).unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    let cpu = (cpu_time() - c0) / 5.0;
    let r = last.unwrap();
    let sim = r.system.profile.duration();
    println!(
        "| simulated s | wall s (best of 5) | × real time | CPU s (mean) | × real time on CPU | steps | RHS evals | Jacobians | LU | rejected |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    println!(
        "| {sim:.2} | {best:.3} | {:.0} | {cpu:.3} | {:.0} | {} | {} | {} | {} | {} |",
        sim / best,
        sim / cpu,
        r.stats.steps,
        r.stats.rhs_evaluations,
        r.stats.jacobian_evaluations,
        r.stats.factorisations,
        r.stats.error_test_failures
    );

    println!("\n## cost against simulated time (10 rpm, travel each way varied)");
    println!(
        "| travel rev | simulated s | wall s | steps | RHS | Jacobians | wall per simulated s |"
    );
    println!("|---|---|---|---|---|---|---|");
    for revs in [0.25, 0.5, 1.0, 2.0, 4.0] {
        let mut rig2 = rig.clone();
        rig2.travel = revs * TAU;
        let t0 = Instant::now();
        let r = rig2.run(case).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        let sim = r.system.profile.duration();
        println!(
            "| {revs} | {sim:.2} | {wall:.3} | {} | {} | {} | {:.4} |",
            r.stats.steps,
            r.stats.rhs_evaluations,
            r.stats.jacobian_evaluations,
            wall / sim
        );
    }

    println!("\n## BDF (diffsol) against Radau5 (russell_ode), same equations and samples");
    let sys: System = rig.system(&rig.model, case).unwrap();
    let x0 = sys.initial_state();
    let dt = 2f64.to_radians() / sys.profile.speed;
    let times: Vec<f64> = (0..(sys.profile.duration() / dt) as usize)
        .map(|k| k as f64 * dt)
        .collect();
    let t0 = Instant::now();
    let bdf = run_system(sys.clone(), rig.interval, &rig.solver).unwrap();
    let t_bdf = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let (_, rs) =
        integrate_radau5(&sys, &x0, &sys.profile.breakpoints(), &times, 1e-6, 1.0).unwrap();
    let t_radau = t0.elapsed().as_secs_f64();
    println!("| solver | wall s | steps | RHS | Jacobians |");
    println!("|---|---|---|---|---|");
    println!(
        "| BDF rtol {:e} | {t_bdf:.3} | {} | {} | {} |",
        rig.solver.rtol, bdf.stats.steps, bdf.stats.rhs_evaluations, bdf.stats.jacobian_evaluations
    );
    println!(
        "| Radau5 rtol 1e-6 (restarted every 2°) | {t_radau:.3} | {} | {} | {} |",
        rs.steps, rs.rhs_evaluations, rs.jacobian_evaluations
    );

    println!(
        "\n## whole Table 1 matrix ({} runs) on 2 threads",
        rig.cases().len()
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let t0 = Instant::now();
    let results: Vec<_> = pool.install(|| {
        rig.cases()
            .par_iter()
            .map(|&c| rig.run(c).unwrap())
            .collect()
    });
    let wall = t0.elapsed().as_secs_f64();
    let steps: usize = results.iter().map(|r| r.stats.steps).sum();
    let rhs: usize = results.iter().map(|r| r.stats.rhs_evaluations).sum();
    let jac: usize = results.iter().map(|r| r.stats.jacobian_evaluations).sum();
    let sim: f64 = results.iter().map(|r| r.system.profile.duration()).sum();
    println!("| runs | simulated s | wall s | steps | RHS | Jacobians |");
    println!("|---|---|---|---|---|---|");
    println!(
        "| {} | {sim:.1} | {wall:.2} | {steps} | {rhs} | {jac} |",
        results.len()
    );
}

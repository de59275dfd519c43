//! temporary probe (simspeed helper), removed before the end
use std::time::Instant;
fn main() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tmp = std::env::temp_dir().join(format!("simspeed_probe_{}", std::process::id()));
    let run_file = if std::env::var("SYNTH").is_ok() {
        hydrosteer_sim::synthetic::write_all(&tmp.join("areas")).unwrap();
        for sub in ["sim/models", "sim/rig"] {
            std::fs::create_dir_all(tmp.join(sub)).unwrap();
            for e in std::fs::read_dir(repo.join(sub)).unwrap() {
                let e = e.unwrap();
                std::fs::copy(e.path(), tmp.join(sub).join(e.file_name())).unwrap();
            }
        }
        tmp.join("sim/rig/table1.toml")
    } else {
        repo.join("sim/rig/table1.toml")
    };
    let mut rig = hydrosteer_sim::rig::Rig::load(&run_file).unwrap();
    let _ = std::fs::remove_dir_all(&tmp);
    if let Ok(r) = std::env::var("RTOL") {
        rig.solver.rtol = r.parse().unwrap();
    }
    let speed: f64 = std::env::var("RPM")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(10.0);
    let relief: f64 = std::env::var("BAR")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(100.0);
    let case = hydrosteer_sim::rig::Case {
        relief: relief * 1e5,
        speed: speed * std::f64::consts::TAU / 60.0,
    };
    let reps: usize = std::env::var("REPS")
        .ok()
        .map(|s| s.parse().unwrap())
        .unwrap_or(3);
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let r = rig.run(case).unwrap();
        best = best.min(t0.elapsed().as_secs_f64());
        last = Some(r);
    }
    let r = last.unwrap();
    let s = r.stats;
    println!(
        "rtol {:e} wall {:.3} x{:.0} steps {} rhs {} jac {} lu {} rej {} | Tcw {:.5} Tccw {:.5} disp {:.3} bal {:.2e} {:.2e} peakP {:.3}",
        rig.solver.rtol,
        best,
        r.system.profile.duration() / best,
        s.steps,
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.factorisations,
        s.error_test_failures,
        r.torque_cw,
        r.torque_ccw,
        r.displacement_per_rev * 1e6,
        r.balance_error,
        r.balance_error_throughput,
        r.peak[0] / 1e5
    );
}

//! Cost of one right-hand side and one dual-number Jacobian on the shipped rig (needs areas/).
use std::time::Instant;
fn main() {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let rig = hydrosteer_sim::rig::Rig::load(&repo.join("sim/rig/table1.toml")).unwrap();
    let case = hydrosteer_sim::rig::Case {
        relief: 100e5,
        speed: 10.0 * std::f64::consts::TAU / 60.0,
    };
    let r = rig.run(case).unwrap();
    let sys = &r.system;
    let x = r.states[r.states.len() / 4].clone();
    let t = r.times[r.times.len() / 4];
    let mut f = vec![0.0; sys.n];
    let n = 50_000;
    let t0 = Instant::now();
    for _ in 0..n {
        sys.rhs_f64(std::hint::black_box(&x), t, &mut f);
    }
    println!(
        "rhs f64: {:.2} µs",
        t0.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let mut j = vec![0.0; sys.n * sys.n];
    let t0 = Instant::now();
    for _ in 0..n / 10 {
        sys.jacobian(std::hint::black_box(&x), t, &mut j);
    }
    println!(
        "jacobian: {:.2} µs",
        t0.elapsed().as_secs_f64() / (n / 10) as f64 * 1e6
    );
}

//! Cost of the tractor load (`TractorLoad::rates`) per RHS call, in f64 and with forward-mode
//! dual numbers, and the lock report of `sim/models/tractor.toml`.
//!
//! `cargo run --release -p hydrosteer-sim --example vehicle_load_cost`

use std::path::Path;
use std::time::Instant;

use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::load::{Drive, LoadPorts, lidx};
use num_dual::{Dual64, DualSVec64};

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sim/models/tractor.toml");
    let config = match TractorConfig::load(&path) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let r = config.lock_report().expect("checked by load");
    println!(
        "locks: left wheel {:.2}° .. {:.2}°, outer wheel at lock {:.2}°, V_L lock to lock {:.1} cm³, {:.3} turns at 245 cm³/rev",
        r.q_right_lock.to_degrees(),
        r.q_left_lock.to_degrees(),
        r.outer_at_left_lock.to_degrees(),
        r.volume_l * 1e6,
        r.turns(245e-6)
    );
    let load = config.load;
    let drive = Drive {
        forward_speed: 30.0 / 3.6,
        engine_speed: 2000.0 * std::f64::consts::PI / 30.0,
    };
    let x = [0.3, 0.2, 0.01, 0.1, 0.4, 0.5, 120e5];
    let n = 200_000;
    let mut sink = 0.0;
    let t0 = Instant::now();
    for i in 0..n {
        let mut dx = [0.0; lidx::N];
        let p = LoadPorts {
            p_l: 60e5 + i as f64,
            p_r: 10e5,
            p_p: 105e5,
            p_ls: 98e5,
            p_tank: 0.0,
            external_torque: 0.0,
        };
        let f = load.rates(&x, &p, &drive, &mut dx);
        sink += dx[1] + f.q_into_p;
    }
    let f64_ns = t0.elapsed().as_secs_f64() / n as f64 * 1e9;
    let t0 = Instant::now();
    for i in 0..n {
        let xd: Vec<Dual64> = x.iter().map(|&v| Dual64::new(v, 1.0)).collect();
        let mut dx = [Dual64::from(0.0); lidx::N];
        let p = LoadPorts {
            p_l: Dual64::new(60e5 + i as f64, 1.0),
            p_r: Dual64::from(10e5),
            p_p: Dual64::from(105e5),
            p_ls: Dual64::from(98e5),
            p_tank: 0.0,
            external_torque: Dual64::from(0.0),
        };
        let f = load.rates(&xd, &p, &drive, &mut dx);
        sink += dx[1].eps + f.q_into_p.eps;
    }
    let dual_ns = t0.elapsed().as_secs_f64() / n as f64 * 1e9;
    let t0 = Instant::now();
    let m = n / 10;
    for i in 0..m {
        let xd: Vec<DualSVec64<14>> = x
            .iter()
            .enumerate()
            .map(|(j, &v)| DualSVec64::from(v).derivative(j))
            .collect();
        let mut dx = [DualSVec64::<14>::from(0.0); lidx::N];
        let p = LoadPorts {
            p_l: DualSVec64::from(60e5 + i as f64).derivative(7),
            p_r: DualSVec64::from(10e5).derivative(8),
            p_p: DualSVec64::from(105e5).derivative(9),
            p_ls: DualSVec64::from(98e5).derivative(10),
            p_tank: 0.0,
            external_torque: DualSVec64::from(0.0),
        };
        let f = load.rates(&xd, &p, &drive, &mut dx);
        sink += dx[1].re + f.q_into_p.re;
    }
    let vec_ns = t0.elapsed().as_secs_f64() / m as f64 * 1e9;
    println!("| scalar | ns per rates() call |");
    println!("|---|---|");
    println!("| f64 | {f64_ns:.0} |");
    println!("| Dual64 | {dual_ns:.0} |");
    println!("| DualSVec64<14> | {vec_ns:.0} |");
    println!("(checksum {sink:.3e})");
}

//! The shipped, calibrated baseline reproduces paper Table 2: the mean of the clockwise and
//! anticlockwise average steering torque within 2 % at 1, 10, 20 and 50 rpm, on the rig with
//! the relief valves at 100 bar (the assumption stated in docs/sim.md; the paper gives none).
//! Needs the generated `areas/` tables the baseline names.

mod common;

use std::f64::consts::TAU;

use hydrosteer_sim::calibration::TABLE2;
use hydrosteer_sim::rig::{Case, Rig};
use rayon::prelude::*;

#[test]
fn shipped_baseline_matches_table2_within_2_percent() {
    assert!(
        common::real_tables(),
        "areas/rotary_valve.csv, orbit_60.csv, orbit_185.csv are missing: generate them with flowareas (README) before this test"
    );
    let rig = Rig::load(&common::repo().join("sim/rig/table1.toml")).unwrap();
    let means: Vec<f64> = TABLE2
        .par_iter()
        .map(|(rpm, _)| {
            let r = rig
                .run(Case {
                    relief: 100e5,
                    speed: rpm * TAU / 60.0,
                })
                .unwrap();
            0.5 * (r.torque_cw + r.torque_ccw)
        })
        .collect();
    for ((rpm, measured), sim) in TABLE2.iter().zip(&means) {
        let err = sim / measured - 1.0;
        println!(
            "{rpm} rpm: measured {measured:.3} N·m, model {sim:.4} N·m ({:+.2} %)",
            err * 100.0
        );
        assert!(
            err.abs() < 0.02,
            "{rpm} rpm: {sim:.4} N·m against {measured} N·m ({:+.2} %)",
            err * 100.0
        );
    }
}

//! Emergency steering (physics.md §1, §3): with no supply the shift valve isolates the large
//! set, the spool reaches the pin stop and drags the sleeve, and the 60 cm³/rev set pumps from
//! tank (check valve T→P) into the loaded line. Torque ≈ Δp·V/(2π) = 50 bar · 60 cm³ / 2π =
//! 47.7 N·m (195 N·m if the large set were not isolated); spring and pin act in parallel between
//! spool and sleeve, so they carry this torque rather than add to it; friction adds ≈ 0.2 N·m.

mod common;

use std::f64::consts::TAU;

use hydrosteer_sim::rig::{Case, run_system};

#[test]
fn without_supply_the_small_set_works_as_a_hand_pump() {
    for (label, rig, _d) in common::rigs() {
        let mut model = rig.model.clone();
        model.supply.flow = 1e-9; // pump off
        let sys = rig
            .system(
                &model,
                Case {
                    relief: 50e5,
                    speed: 10.0 * TAU / 60.0,
                },
            )
            .unwrap();
        let r = run_system(sys, rig.interval, &rig.solver).unwrap();
        let small = model
            .orbits
            .iter()
            .find(|o| !o.behind_shift_valve)
            .unwrap()
            .motor
            .table
            .displacement();
        let hand_pump = 50e5 * small / TAU;
        let mid = r.times.len() / 4;
        let d = r.system.diagnostics(&r.states[mid], r.times[mid]);
        println!(
            "{label}: CW torque {:.2} N·m; Δp·V/2π = {hand_pump:.2} N·m; shift valve open {:.3}; valve angle {:.2}°",
            r.torque_cw,
            d.shift,
            d.valve_angle.to_degrees()
        );
        assert!(
            d.shift < 0.01,
            "{label}: large set not isolated ({})",
            d.shift
        );
        assert!(
            d.valve_angle.to_degrees() < -15.0,
            "{label}: spool not on the pin stop"
        );
        assert!(
            (r.torque_cw / hand_pump - 1.0).abs() < 0.05,
            "{label}: {:.2} N·m against {hand_pump:.2} N·m",
            r.torque_cw
        );
    }
}

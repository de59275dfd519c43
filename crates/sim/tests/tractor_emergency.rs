//! Emergency steering (sim/manoeuvres/emergency.toml): supply off at 30 km/h. The shift valve
//! isolates the 185 cm³/rev set, the spool drives the sleeve through the pin stop and the
//! 60 cm³/rev set pumps from tank: the driver's torque is Δp · V / (2π) plus friction.

mod tractor_common;

#[test]
fn emergency_torque_is_dp_times_small_displacement_over_two_pi() {
    let r = tractor_common::run("emergency");
    let e = r
        .summary
        .emergency
        .clone()
        .expect("supply off: emergency figures");
    println!("{e:#?}");
    assert!((e.displacement_cm3_per_rev - 60.0).abs() < 0.5);
    // the large set is isolated and the spool is on its 15° pin stop
    assert!(
        e.max_shift_connected < 1e-3,
        "shift {}",
        e.max_shift_connected
    );
    assert!(e.valve_angle_deg > 14.5, "valve at {}°", e.valve_angle_deg);
    // a pressure worth measuring
    assert!(e.cylinder_dp_bar > 5.0, "{} bar", e.cylinder_dp_bar);
    // within 10 % of Δp·V/(2π), with Δp across the cylinders and across the orbit set
    let rel_cyl = e.torque_Nm / e.ideal_torque_cylinder_Nm - 1.0;
    assert!(rel_cyl.abs() < 0.10, "cylinder Δp: {rel_cyl}");
    assert!(
        e.relative_difference.abs() < 0.10,
        "orbit Δp: {}",
        e.relative_difference
    );
    // the pump really is off
    assert!(r.summary.volume_balance.pump_m3.abs() < 1e-12);
    assert!(r.summary.volume_balance.relative_error.abs() < 1e-2);
    assert!(r.summary.energy_balance.relative_error.abs() < 1e-2);
}

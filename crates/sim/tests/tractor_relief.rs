//! The tractor's cylinder-line relief (shock) valves, `[line_relief]` of tractor.toml: past the
//! locks of the lock-to-lock manoeuvre the driver pumps oil into a stalled line, and the valves
//! bound its pressure; without them the line reaches far beyond.

mod tractor_common;

use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{TractorRun, run_manoeuvre};

fn peak_line_pressure(r: &TractorRun) -> f64 {
    let l = r.column("p_L_bar").unwrap();
    let rr = r.column("p_R_bar").unwrap();
    l.iter().chain(rr).fold(f64::NEG_INFINITY, |m, p| m.max(*p))
}

#[test]
fn line_relief_bounds_the_pressure_past_the_locks() {
    let (root, _g) = tractor_common::tree();
    let (model, tractor) = tractor_common::tractor(&root);
    let relief = tractor
        .load
        .line_relief
        .expect("tractor.toml ships with [line_relief]");
    let m = Manoeuvre::load(&root.join("sim/manoeuvres/lock_to_lock.toml")).unwrap();
    let with = run_manoeuvre(&model, &tractor, &m).unwrap();
    let mut none = tractor.clone();
    none.load.line_relief = None;
    let without = run_manoeuvre(&model, &none, &m).unwrap();
    let (p_with, p_without) = (peak_line_pressure(&with), peak_line_pressure(&without));
    // Bound: oil reaches the stalled line only from the orbit sets, pumped by the driver
    // (the pump is held at its 190 bar cut-off, below the line): at most their displacement
    // (245 cm³/rev) times the fastest steering-wheel speed while the valve passes oil (the PID
    // catches up the lag it built while the line rose, so faster than the command's 90 °/s).
    // The valve passes Q at Q/G over cracking; the smooth opening adds at most ε·ln 2
    // (0.14 bar); 0.5 bar more for the line's compression lag.
    let (t, angle) = (
        with.column("time_s").unwrap(),
        with.column("sw_angle_deg").unwrap(),
    );
    let w_max = t
        .windows(2)
        .zip(angle.windows(2))
        .map(|(t, a)| ((a[1] - a[0]) / (t[1] - t[0])).abs().to_radians())
        .fold(0.0, f64::max);
    let q_max = 245e-6 / std::f64::consts::TAU * w_max;
    let bound = (relief.cracking + q_max / relief.gain + relief.width * 2f64.ln()) / 1e5 + 0.5;
    println!("fastest wheel speed {:.1} °/s", w_max.to_degrees());
    println!(
        "peak line pressure: {p_with:.1} bar with the reliefs (bound {bound:.1} bar), {p_without:.1} bar without"
    );
    assert!(p_with < bound, "{p_with} bar ≥ {bound} bar");
    // the valves work: the line reaches their cracking pressure, and without them goes beyond
    assert!(p_with > relief.cracking / 1e5 - 5.0, "{p_with} bar");
    assert!(p_without > bound + 20.0, "{p_without} bar");
    // the loop picture of a run into the locks has a second panel with the wheels clear of
    // them, where the steering torque (≈ 1 N·m) is not flattened by the ≈ 160 N·m at the stops
    assert!(with.summary.max_wheel_angle_deg[0] > with.summary.lock_angle_deg - 0.5);
    let dir = tempfile::tempdir().unwrap();
    hydrosteer_sim::vehicle::run::write_outputs(&with, dir.path(), None).unwrap();
    let svg = std::fs::read_to_string(dir.path().join("loop.svg")).unwrap();
    assert!(svg.contains("clear of the locks"), "no second panel");
    // the oil they pass is booked: the balances close as without them
    for r in [&with, &without] {
        assert!(r.summary.volume_balance.relative_error.abs() < 1e-3);
        assert!(r.summary.energy_balance.relative_error.abs() < 1e-2);
    }
}

/// The reliefs never open on the paper's sine (lines at 10–20 bar): the results are the same
/// bit for bit with and without them.
#[test]
fn line_relief_leaves_the_sine_unchanged() {
    let (root, _g) = tractor_common::tree();
    let (model, tractor) = tractor_common::tractor(&root);
    let m = Manoeuvre::load(&root.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let with = run_manoeuvre(&model, &tractor, &m).unwrap();
    let mut none = tractor.clone();
    none.load.line_relief = None;
    let without = run_manoeuvre(&model, &none, &m).unwrap();
    assert_eq!(
        with.column("sw_torque_Nm").unwrap(),
        without.column("sw_torque_Nm").unwrap()
    );
    assert_eq!(with.summary.solver.steps, without.summary.solver.steps);
}

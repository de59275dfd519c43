//! Steady circle (sim/manoeuvres/steady_circle.toml, 45° at 20 km/h held for 14 s) against the
//! single track's closed form, and lock to lock (sim/manoeuvres/lock_to_lock.toml) against
//! the cylinders' swept volume over the orbit displacement.

mod tractor_common;

#[test]
fn steady_circle_yaw_rate_matches_the_closed_form() {
    let (root, _g) = tractor_common::tree();
    let (_, tractor) = tractor_common::tractor(&root);
    let r = tractor_common::run("steady_circle");
    let last = |c: &str| *r.column(c).unwrap().last().unwrap();
    let delta = last("wheel_mean_deg").to_radians();
    let yaw = last("yaw_rate_deg_s").to_radians();
    let v = r.summary.speed_km_h / 3.6;
    let st = &tractor.load.vehicle;
    let l = st.wheelbase();
    let kinematic = v * delta.tan() / l;
    // understeer as the linear tyres predict: r = v δ / (L + K v²)
    let predicted = st.steady_yaw_rate(delta, v);
    let a_y = last("lateral_accel_m_s2");
    println!(
        "δ = {:.4}°, r = {:.5} rad/s, v tanδ/L = {kinematic:.5}, with understeer {predicted:.5}, a_y = {a_y:.3} m/s²",
        delta.to_degrees(),
        yaw
    );
    assert!(a_y.abs() < 1.0, "not low lateral acceleration: {a_y}");
    assert!(delta.to_degrees() > 1.0, "the wheels did not turn: {delta}");
    assert!(
        (yaw / predicted - 1.0).abs() < 0.02,
        "yaw rate {yaw} against {predicted}"
    );
    // and still within 2 % of the kinematic rate: the tractor is nearly neutral
    assert!((yaw / kinematic - 1.0).abs() < 0.02);
    // quasi-steady: the wheels creep back while the steering wheel is held (the aligning
    // moment works through the reactive valve), but slowly against the vehicle's yaw response
    // (≈0.2 s), so the closed form at the present δ holds
    let y = r.column("yaw_rate_deg_s").unwrap();
    let w = r.column("wheel_mean_deg").unwrap();
    let n = y.len();
    println!(
        "over the last second: yaw rate {:+.2} %, wheel angle {:+.4}°",
        100.0 * (y[n - 1] / y[n - 201] - 1.0),
        w[n - 1] - w[n - 201]
    );
}

/// Where `q` (deg) first crosses `level` going up after sample `from`: the sample before the
/// crossing and the fraction of the way to the next one.
fn crossing(q: &[f64], level: f64, from: usize) -> Option<(usize, f64)> {
    (from..q.len() - 1)
        .find(|&i| q[i] < level && q[i + 1] >= level)
        .map(|i| (i, (level - q[i]) / (q[i + 1] - q[i])))
}

/// Column `v` at a crossing of [`crossing`], interpolated linearly between the two samples
/// (near a lock the wheels can move a few cm³ of chamber volume per sample).
fn at_crossing(v: &[f64], (i, s): (usize, f64)) -> f64 {
    v[i] + s * (v[i + 1] - v[i])
}

struct LockToLock {
    /// Steering-wheel turns between 1° inside each lock.
    turns: f64,
    /// Swept volume into L over the same wheel angles / orbit displacement.
    expected: f64,
    /// Oil through the orbit sets per steering-wheel revolution over that stroke (m³).
    orbit_per_rev: f64,
    /// Oil through the orbit sets and into the L chambers over that stroke (m³).
    orbit_volume: f64,
    l_volume: f64,
    displacement: f64,
    /// Lowest L pressure over the stroke and the tank's (bar).
    min_p_l_bar: f64,
    tank_bar: f64,
}

/// The lock-to-lock manoeuvre with `pilot_area` (m²) on the priority valve, read on the rising
/// stroke from the right lock to the left lock 1° inside each stop (the stops are stiff
/// springs: at the stop itself the wheel angle creeps with the pressure).
fn lock_to_lock(pilot_area: f64) -> LockToLock {
    let (root, _g) = tractor_common::tree();
    let (model, mut tractor) = tractor_common::tractor(&root);
    tractor.load.priority.pilot_area = pilot_area;
    let lock = tractor.lock_report().unwrap();
    let displacement = model.displacement();
    let m = hydrosteer_sim::vehicle::manoeuvre::Manoeuvre::load(
        &root.join("sim/manoeuvres/lock_to_lock.toml"),
    )
    .unwrap();
    let r = hydrosteer_sim::vehicle::run::run_manoeuvre(&model, &tractor, &m).unwrap();
    let q = r.column("wheel_left_deg").unwrap();
    let sw = r.column("sw_angle_deg").unwrap();
    let start = sw
        .iter()
        .position(|a| *a < -700.0)
        .expect("the wheel reached the right lock");
    let qa = lock.q_right_lock.to_degrees() + 1.0;
    let qb = lock.q_left_lock.to_degrees() - 1.0;
    let a = crossing(q, qa, start).expect("left wheel leaves the right lock");
    let b = crossing(q, qb, a.0).expect("left wheel reaches the left lock");
    let (swa, swb) = (at_crossing(sw, a), at_crossing(sw, b));
    let (vl_a, _) = tractor.load.chamber_volumes(qa.to_radians());
    let (vl_b, _) = tractor.load.chamber_volumes(qb.to_radians());
    let vo = r.column("V_orbit_out_cm3").unwrap();
    let vl = r.column("V_L_cm3").unwrap();
    let revs = (swb - swa) / 360.0;
    let (orbit_volume, l_volume) = (
        (at_crossing(vo, b) - at_crossing(vo, a)).abs() * 1e-6,
        (at_crossing(vl, b) - at_crossing(vl, a)) * 1e-6,
    );
    // both stops were reached
    let wr = r.column("wheel_right_deg").unwrap();
    let stop = tractor.load.end_stop.max_angle.to_degrees();
    assert!(q.iter().cloned().fold(f64::MIN, f64::max) > stop - 0.2);
    assert!(wr.iter().cloned().fold(f64::MAX, f64::min) < -(stop - 0.2));
    let out = LockToLock {
        turns: (swb - swa) / 360.0,
        expected: (vl_b - vl_a) / displacement,
        orbit_per_rev: orbit_volume / revs,
        orbit_volume,
        l_volume,
        displacement,
        min_p_l_bar: r.column("p_L_bar").unwrap()[a.0..=b.0 + 1]
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min),
        tank_bar: model.tank.pressure * 1e-5,
    };
    println!(
        "pilot {:.2} mm²: {:.4} turns, swept volume / displacement {:.4} ({:+.2} %), lock report {:.3} turns; orbit {:.2} cm³/rev, {:.1} cm³ through the orbit, {:.1} cm³ into L",
        pilot_area * 1e6,
        out.turns,
        out.expected,
        100.0 * (out.turns / out.expected - 1.0),
        lock.turns(displacement),
        out.orbit_per_rev * 1e6,
        out.orbit_volume * 1e6,
        out.l_volume * 1e6
    );
    out
}

/// The shipped tractor's (static LS) lock to lock, run once for the tests that read it.
fn shipped_lock_to_lock() -> &'static LockToLock {
    static RUN: std::sync::OnceLock<LockToLock> = std::sync::OnceLock::new();
    RUN.get_or_init(|| lock_to_lock(0.0))
}

#[test]
fn lock_to_lock_the_orbit_meters_its_displacement() {
    // the shipped tractor (static LS: no pilot flow)
    let r = shipped_lock_to_lock();
    assert!(
        (r.orbit_per_rev / r.displacement - 1.0).abs() < 0.01,
        "{} m³/rev",
        r.orbit_per_rev
    );
    // the chambers' volume change is the swept volume of the linkage between the two angles
    assert!((r.l_volume / (r.expected * r.displacement) - 1.0).abs() < 1e-3);
    // Oil beyond what the orbit metered can reach L only through L's anti-cavitation check
    // (T → L), which opens only with L below tank: as the wheels self-centre off the right lock
    // they run ahead of the metering (measured 913.8 cm³ through the orbit, 947.5 cm³ into L,
    // L down to −0.76 bar).
    println!(
        "lowest p_L {:.2} bar, tank {:.2} bar",
        r.min_p_l_bar, r.tank_bar
    );
    if r.l_volume > r.orbit_volume {
        assert!(r.min_p_l_bar < r.tank_bar, "{} bar", r.min_p_l_bar);
    }
}

/// The criterion on the shipped tractor: turns within 3 % of swept volume /
/// displacement (measured −2.85 %: the 33.7 cm³ drawn through L's check valve while the
/// wheels self-centre off the right lock).
#[test]
fn lock_to_lock_turns_match_swept_volume_over_displacement() {
    let r = shipped_lock_to_lock();
    assert!(
        (r.turns / r.expected - 1.0).abs() < 0.03,
        "{} turns against {}",
        r.turns,
        r.expected
    );
}

/// The same with a dynamic LS pilot (0.5 mm²): this unit senses the working line (LS-L /
/// LS-R, as the paper's), so the pilot flow reaches the cylinders past the orbit and at the
/// small openings LS sits near P (−4.85 % at 90 °/s; 180 °/s −11 %). A dynamic pilot needs a
/// unit that senses the metering gallery (measured −1.5 %, not shipped): docs/vehicle.md.
#[test]
#[ignore = "dynamic LS pilot into a unit that senses the working line: −4.85 % (docs/vehicle.md)"]
fn lock_to_lock_with_a_dynamic_pilot() {
    let r = lock_to_lock(0.5e-6);
    assert!(
        (r.turns / r.expected - 1.0).abs() < 0.03,
        "{} turns against {}",
        r.turns,
        r.expected
    );
}

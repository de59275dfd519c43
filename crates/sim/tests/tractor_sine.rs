//! The paper's manoeuvre (Fig. 12: 75° · sin(2π · 0.2 Hz · t), 30 km/h, two cycles) on the
//! whole tractor: the loop shape physics.md section 3 describes, and the volume and energy
//! balances over the run.

mod tractor_common;

use hydrosteer_sim::vehicle::run::TractorRun;

fn sine() -> TractorRun {
    tractor_common::run("sine_75deg_0p2hz")
}

/// Mean torque over the samples with `lo ≤ t < hi`.
fn mean_between(r: &TractorRun, lo: f64, hi: f64) -> f64 {
    let (t, tq) = (
        r.column("time_s").unwrap(),
        r.column("sw_torque_Nm").unwrap(),
    );
    let v: Vec<f64> = t
        .iter()
        .zip(tq)
        .filter(|(t, _)| **t >= lo && **t < hi)
        .map(|(_, q)| *q)
        .collect();
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn sine_loop_has_the_papers_shape() {
    let r = sine();
    let m = &r.metrics;
    let s = &r.summary;
    println!(
        "peaks {:+.3} / {:+.3} N·m, area {:.3} J/cycle ({:?}), symmetry {:?}",
        m.peak_positive, m.peak_negative, m.area_per_cycle, m.cycle_areas, m.symmetry_error
    );
    for v in &s.reversals {
        println!("{v:?}");
    }
    // four reversals at ±75° (t = 1.25, 3.75, 6.25, 8.75 s, a little later: the wheel lags)
    assert_eq!(m.reversals.len(), 4, "{:?}", m.reversals);
    for (k, rev) in m.reversals.iter().enumerate() {
        let expect = 1.25 + 2.5 * k as f64;
        assert!(
            (rev.time - expect).abs() < 0.05,
            "reversal {k} at {} s",
            rev.time
        );
        let up = rev.angle > 0.0; // the wheel was turning left (positive) before this reversal
        assert!((rev.angle.to_degrees().abs() - 75.0).abs() < 0.5);
        // the torque steps against the old motion at the reversal...
        assert!(
            if up {
                rev.torque_step < 0.0
            } else {
                rev.torque_step > 0.0
            },
            "reversal {k}: step {}",
            rev.torque_step
        );
        // ...but keeps its sign for a while: the aligning moment returns the wheels, and the
        // torque changes sign only after the valve has crossed its dead band
        let travel = rev
            .sign_change_travel
            .unwrap_or_else(|| panic!("reversal {k}: the torque never changes sign"))
            .to_degrees();
        assert!(
            travel > 1.0 && travel < 30.0,
            "reversal {k}: sign change {travel}° after the reversal"
        );
        // the torque falls a little from its peak as the wheel slows to the extreme
        assert!(
            rev.fall_from_peak > 0.0 && rev.fall_from_peak < 0.5 * m.peak_positive,
            "reversal {k}: fall {}",
            rev.fall_from_peak
        );
    }
    // torque rises quickly: a quarter second into each stroke it is at 80 % of its peak
    let rising = mean_between(&r, 2.55, 2.65).abs();
    assert!(rising > 0.8 * m.peak_negative.abs(), "{rising}");
    // the start-up transient (the sine starts from rest at 0° moving left) still shows in
    // these two cycles: the sign changes come 6.9°, 9.4°, 8.2° and 8.9° after the reversals
    // and converge; the mirrored reversals of the periodic state are the next test's
    let travels: Vec<f64> = m
        .reversals
        .iter()
        .map(|v| v.sign_change_travel.unwrap().to_degrees())
        .collect();
    let gap = |a: usize| (travels[a] - travels[a + 1]).abs();
    assert!(gap(2) < gap(0), "sign-change travels {travels:?}");
    // the two cycles repeat: the loop areas within 1 % of each other
    assert_eq!(m.cycle_areas.len(), 2, "{:?}", m.cycle_areas);
    assert!((m.cycle_areas[0] / m.cycle_areas[1] - 1.0).abs() < 0.01);
    assert!(m.area_per_cycle > 0.0);
}

/// Point symmetry, T_rising(θ) = −T_falling(−θ), of the periodic loop: the same sine run for
/// 30 s (six cycles), its last rising and falling branches. The sine starts from rest, and
/// the wheels' offset against the steering wheel decays over the first cycles (at the zero
/// crossings of the steering wheel the wheel angle is −0.43°, +0.02°, −0.24°, +0.13°, …,
/// ±0.17°), so the 10 s run's second cycle still carries it (15 % of the peak at −60°, where
/// the torque climbs steeply after the sign change). The spring (leaf_spring.csv), the valve
/// table and the linkage (the lib's mirror test) are symmetric and the differential cylinders
/// are arranged so that L and R take the same oil per degree; what is left is the orbit
/// commutation, whose phase differs between mirrored branches. 1 % of the peak over
/// |θ| ≤ 60° bounds it (measured 0.44 %); the mirrored reversals agree to 0.5° of travel
/// (sign change) and 2 % (torque step).
#[test]
fn sine_periodic_loop_is_point_symmetric() {
    let (root, _g) = tractor_common::tree();
    let (model, tractor) = tractor_common::tractor(&root);
    let mut man = hydrosteer_sim::vehicle::manoeuvre::Manoeuvre::load(
        &root.join("sim/manoeuvres/sine_75deg_0p2hz.toml"),
    )
    .unwrap();
    man.duration = 30.0;
    let r = hydrosteer_sim::vehicle::run::run_manoeuvre(&model, &tractor, &man).unwrap();
    let m = &r.metrics;
    assert_eq!(m.reversals.len(), 12, "{:?}", m.reversals);
    let (t, th, tq) = (
        r.column("time_s").unwrap(),
        r.column("sw_angle_deg").unwrap(),
        r.column("sw_torque_Nm").unwrap(),
    );
    let branch = |lo: f64, hi: f64| {
        let mut p: Vec<(f64, f64)> = (0..t.len())
            .filter(|&i| t[i] > lo && t[i] < hi)
            .map(|i| (th[i], tq[i]))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let at = |p: &[(f64, f64)], x: f64| {
        let i = p.partition_point(|q| q.0 < x).clamp(1, p.len() - 1);
        let s = (x - p[i - 1].0) / (p[i].0 - p[i - 1].0);
        p[i - 1].1 + s * (p[i].1 - p[i - 1].1)
    };
    let rev = |k: usize| m.reversals[k].time;
    let (rising, falling) = (branch(rev(9), rev(10)), branch(rev(10), rev(11)));
    let peak = m.peak_positive.max(-m.peak_negative);
    let sym = (-60..=60)
        .map(|k| (at(&rising, k as f64) + at(&falling, -k as f64)).abs() / peak)
        .fold(0.0, f64::max);
    println!("point symmetry of the sixth cycle over |θ| ≤ 60°: {sym:.4} of the peak");
    assert!(sym < 0.01, "point-symmetry error {sym}");
    let last = &m.reversals[8..];
    let travels: Vec<f64> = last
        .iter()
        .map(|v| v.sign_change_travel.unwrap().to_degrees())
        .collect();
    let spread = travels.iter().cloned().fold(f64::MIN, f64::max)
        - travels.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 0.5, "sign-change travels {travels:?}");
    let steps: Vec<f64> = last.iter().map(|v| v.torque_step.abs()).collect();
    let s_max = steps.iter().cloned().fold(f64::MIN, f64::max);
    let s_min = steps.iter().cloned().fold(f64::MAX, f64::min);
    assert!(s_max / s_min - 1.0 < 0.02, "steps {steps:?}");
}

#[test]
fn sine_volume_and_energy_balance_within_a_tenth_of_a_percent() {
    let r = sine();
    let (v, e) = (&r.summary.volume_balance, &r.summary.energy_balance);
    println!("{v:#?}\n{e:#?}");
    assert!(v.pump_m3 > 1e-4, "the pump delivered {} m³", v.pump_m3);
    assert!(
        v.relative_error.abs() < 1e-3,
        "volume: {:e}",
        v.relative_error
    );
    // every sink is really there: losses dominate, the tyres and friction take their share
    assert!(e.tyre_J > 1.0 && e.friction_loss_J > 1.0 && e.orifice_loss_J > 0.5 * e.pump_J);
    assert!(
        e.relative_error.abs() < 1e-3,
        "energy: {:e}",
        e.relative_error
    );
    // the loop area is the driver's work per cycle, which the energy balance integrates too
    let cycles = r.metrics.cycle_areas.len() as f64;
    assert!(cycles >= 1.0);
}

#[test]
fn pump_line_returns_to_stand_by_while_the_valve_is_shut() {
    // Around the reversal at −75° (3.75 s) the valve passes neutral and the steering unit
    // draws nothing from P for ≈ 0.4 s (3.85–4.25 s: pump at zero stroke, LS drained). The
    // pump's case leakage (pump.leakage, off in tractor.toml) then brings its line back to
    // stand-by, margin − band·(ε − ½) ≈ 21 bar over LS. Without it the compensator's overshoot
    // stays trapped (32.4 bar, constant, with no flow) and is discharged into P when the next
    // turn begins.
    let (root, _g) = tractor_common::tree();
    let (model, mut tractor) = tractor_common::tractor(&root);
    let man = hydrosteer_sim::vehicle::manoeuvre::Manoeuvre::load(
        &root.join("sim/manoeuvres/sine_75deg_0p2hz.toml"),
    )
    .unwrap();
    let mean_over_ls = |tractor: &hydrosteer_sim::vehicle::config::TractorConfig| {
        let r = hydrosteer_sim::vehicle::run::run_manoeuvre(&model, tractor, &man).unwrap();
        let col = |n: &str| r.column(n).unwrap().to_vec();
        let (t, p_pump, p_ls, eps) = (
            col("time_s"),
            col("p_pump_bar"),
            col("p_LS_bar"),
            col("pump_fraction"),
        );
        let over: Vec<f64> = (0..t.len())
            .filter(|&i| t[i] >= 3.95 && t[i] < 4.2)
            .map(|i| {
                assert!(
                    eps[i] < 0.02 && p_ls[i].abs() < 0.1,
                    "t {} s: not shut",
                    t[i]
                );
                p_pump[i] - p_ls[i]
            })
            .collect();
        over.iter().sum::<f64>() / over.len() as f64
    };
    assert_eq!(tractor.load.pump.leakage, 0.0, "tractor.toml ships without");
    let trapped = mean_over_ls(&tractor);
    tractor.load.pump.leakage = 0.015e-3 / 60.0 / 1e5; // 0.015 L/min/bar
    let leaking = mean_over_ls(&tractor);
    println!(
        "pump line over LS while shut: {trapped:.2} bar trapped, {leaking:.2} bar with leakage"
    );
    assert!((leaking - 21.0).abs() < 2.0, "{leaking} bar");
    assert!(trapped > 25.0, "{trapped} bar");
}

#[test]
fn summary_names_where_its_metrics_start() {
    // The sweep metrics read the start of the loop metrics from the run summary's JSON by name.
    use hydrosteer_sim::study::metrics::{LOOP_METRICS_FROM_KEY, StudyMetrics};
    use hydrosteer_sim::study::record::LoopSeries;
    let r = sine();
    let mut json = serde_json::to_value(&r.summary).unwrap();
    assert_eq!(
        json[LOOP_METRICS_FROM_KEY].as_f64(),
        Some(r.summary.loop_metrics_from_s)
    );
    assert!(r.summary.loop_metrics_from_s > 0.0);
    let series = LoopSeries {
        time_s: r.column("time_s").unwrap().to_vec(),
        sw_angle_deg: r.column("sw_angle_deg").unwrap().to_vec(),
        sw_torque_nm: r.column("sw_torque_Nm").unwrap().to_vec(),
    };
    let m = StudyMetrics::of_run(&series, &json).unwrap();
    // the same samples as the run's own metrics: the same peaks and area
    assert!((m.peak_positive_Nm - r.metrics.peak_positive).abs() < 1e-12);
    assert!((m.peak_negative_Nm - r.metrics.peak_negative).abs() < 1e-12);
    assert!((m.loop_area_J_per_cycle - r.metrics.area_per_cycle).abs() < 1e-9);
    json.as_object_mut().unwrap().remove(LOOP_METRICS_FROM_KEY);
    let e = StudyMetrics::of_run(&series, &json).unwrap_err();
    assert!(e.contains(LOOP_METRICS_FROM_KEY), "{e}");
}

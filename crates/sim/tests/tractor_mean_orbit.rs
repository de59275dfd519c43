//! The mean-value orbit model (`[orbit.<name>] model = "mean-value"`,
//! `components/orbit_mean.rs`) against the chamber model it stands for: closed-form flow,
//! torque and loss in the assembled system, the paper's sine manoeuvre run both ways (loop,
//! cylinders, wheels, balances), and the error for a bad `model` value.

mod tractor_common;

use std::f64::consts::TAU;
use std::sync::OnceLock;

use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::orbit_table::col;
use hydrosteer_sim::system::{System, idx, tq};
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{TractorRun, run_manoeuvre};

/// The sine with the chamber model (the shipped default) and with the mean-value model, run
/// once for all the tests of this file.
fn sine_runs() -> &'static (TractorRun, TractorRun) {
    static RUNS: OnceLock<(TractorRun, TractorRun)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let (root, _guard) = tractor_common::tree();
        let (model, tractor) = tractor_common::tractor(&root);
        let m = Manoeuvre::load(&root.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
        assert!(model.orbits.iter().all(|o| o.model == OrbitModel::Chambers));
        let chambers = run_manoeuvre(&model, &tractor, &m).unwrap();
        let mut mean = model.clone();
        mean.set_orbit_model(OrbitModel::MeanValue);
        let mean = run_manoeuvre(&mean, &tractor, &m).unwrap();
        (chambers, mean)
    })
}

/// The shipped tractor system with every orbit set mean-value, on the sine.
fn mean_system() -> (System, Model) {
    let (root, _guard) = tractor_common::tree();
    let (model, tractor) = tractor_common::tractor(&root);
    let m = Manoeuvre::load(&root.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let chambers = System::tractor(model.clone(), tractor.tractor_load(&model), m.clone()).unwrap();
    let mut mean = model.clone();
    mean.set_orbit_model(OrbitModel::MeanValue);
    let sys = System::tractor(mean, tractor.tractor_load(&model), m).unwrap();
    // the 14 chamber pressures are gone, nothing else
    assert_eq!(chambers.n - sys.n, 14, "{} against {}", sys.n, chambers.n);
    assert!(
        !sys.state_names()
            .iter()
            .any(|n| n.starts_with("p_") && n.contains("chamber")),
        "{:?}",
        sys.state_names()
    );
    (sys, model)
}

/// ½ Σ_i ∫ |dV_i/dφ| dφ of the set `name`'s table (m³/rev), by the trapezoid rule on its
/// rows: the volume the chambers sweep, independent of `OrbitTable::displacement`.
fn swept_volume(model: &Model, name: &str) -> f64 {
    let set = model.orbits.iter().find(|o| o.name == name).unwrap();
    let t = &set.motor.table;
    let x = t.table.x();
    let mut total = 0.0;
    for i in 0..t.chambers {
        let dv = t.table.column(6 * i + col::DVDTHETA);
        for k in 0..x.len() - 1 {
            total += 0.25 * (dv[k].abs() + dv[k + 1].abs()) * (x[k + 1] - x[k]);
        }
    }
    total
}

#[test]
fn metered_volume_per_sleeve_revolution_is_the_displacement() {
    let (sys, model) = mean_system();
    let (small, large) = (swept_volume(&model, "small"), swept_volume(&model, "large"));
    println!(
        "swept {:.4} + {:.4} cm³/rev; OrbitTable::displacement {:.4} cm³/rev",
        small * 1e6,
        large * 1e6,
        model.displacement() * 1e6
    );
    if tractor_common::tree().1.is_none() {
        // the shipped tables: 60 and 185 cm³/rev nominal (the generator's closed form), to
        // the 0.005 % of the tables' central-difference dV/dφ
        assert!((small / 60e-6 - 1.0).abs() < 1e-4, "{small}");
        assert!((large / 185e-6 - 1.0).abs() < 1e-4, "{large}");
    }
    assert!(((small + large) / model.displacement() - 1.0).abs() < 1e-9);
    // one sleeve revolution at 1 rad/s, every node at 20 bar (no Δp, so no leakage): the flow
    // out of the orbit sets, ∫ Q dt = ∫ Q/ω_s dθ, Simpson over 3600 panels. The cardan's
    // ratio varies over the turn but the gear also turns exactly once.
    let mut x = sys.initial_state();
    for k in 0..8 {
        x[idx::PRESSURES + k] = 20e5;
    }
    let n = 3600;
    let w_s = 1.0;
    let mut dx = vec![0.0; sys.n];
    let mut q = |theta: f64| {
        x[idx::COLUMN_ANGLE] = theta;
        x[idx::SLEEVE_ANGLE] = theta;
        x[idx::COLUMN_SPEED] = w_s;
        x[idx::SLEEVE_SPEED] = w_s;
        sys.rhs_f64(&x, 0.0, &mut dx);
        assert_eq!(dx[sys.q_chamber_volume], 0.0);
        dx[sys.q_orbit_out] / w_s
    };
    let h = TAU / n as f64;
    let mut s = q(0.0) + q(TAU);
    for i in 1..n {
        s += q(h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    let metered = (s * h / 3.0).abs();
    println!("metered {:.6} cm³ per sleeve revolution", metered * 1e6);
    assert!(
        (metered / (small + large) - 1.0).abs() < 1e-9,
        "{metered} against {}",
        small + large
    );
}

#[test]
fn gear_torque_and_orbit_loss_follow_the_pressure_drop() {
    let (sys, model) = mean_system();
    let mean: Vec<_> = model.orbits.iter().map(|o| o.mean_value()).collect();
    // G_eq = G Σ (1 − f_trapped/2): between 6 G (every chamber trapped half the time) and 7 G
    for (o, m) in model.orbits.iter().zip(&mean) {
        let r = m.leakage / o.motor.leakage;
        // the chambers open to a port: all but the trapped ones, which sit at the volume
        // extremes, so between 80 % and 100 % of the total chamber volume
        let t = &o.motor.table;
        let total: f64 = (0..t.chambers)
            .map(|i| {
                let v = t.table.column(6 * i + col::VOLUME);
                v.iter().sum::<f64>() / v.len() as f64
            })
            .sum();
        let open = (m.volume_in + m.volume_out) / total;
        println!(
            "{}: G_eq = {r:.4} G, V_IN {:.3} cm³, V_OUT {:.3} cm³, {open:.3} of the chambers' {:.3} cm³",
            o.name,
            m.volume_in * 1e6,
            m.volume_out * 1e6,
            total * 1e6
        );
        assert!(r > 6.0 && r < 7.0, "{r}");
        assert!(open > 0.8 && open < 1.0, "{open}");
        assert!((m.volume_in / m.volume_out - 1.0).abs() < 0.05);
    }
    // P at 60 bar (shift valve connected: both sets drive), LG and LG2 at 50 bar, RG and RG2
    // at 20 bar; the sleeve at 0.4 rad with the spool, turning at 0.5 rad/s
    let state = |dp: f64| {
        let mut x = sys.initial_state();
        let p = [60e5, 20e5, 20e5 + dp, 20e5, 20e5, 20e5, 20e5 + dp, 20e5];
        x[idx::PRESSURES..idx::PRESSURES + 8].copy_from_slice(&p);
        x[idx::COLUMN_ANGLE] = 0.4;
        x[idx::SLEEVE_ANGLE] = 0.4;
        x[idx::COLUMN_SPEED] = 0.5;
        x[idx::SLEEVE_SPEED] = 0.5;
        x
    };
    let (mut d0, mut d1) = (vec![0.0; sys.n], vec![0.0; sys.n]);
    sys.rhs_f64(&state(0.0), 0.0, &mut d0);
    sys.rhs_f64(&state(30e5), 0.0, &mut d1);
    // sleeve torque T_gear · s / i(φ) with T_gear = Δp D/2π: the only torque that changes
    let c = &model.cardan;
    let phi = c.gear_angle(0.4f64);
    let want = 30e5 * model.displacement() / TAU * sys.gear_sign / c.ratio(phi);
    let got = (d1[idx::SLEEVE_SPEED] - d0[idx::SLEEVE_SPEED]) * model.sleeve.inertia;
    println!("sleeve torque {got:.6} N·m, Δp·D/2π/i = {want:.6} N·m");
    assert!((got / want - 1.0).abs() < 1e-9, "{got} {want}");
    // p_in Q_in − p_out Q_out − T ω = G_eq Δp² per set, the orbit loss rate, and zero at Δp 0
    let e = sys.tractor_quadratures;
    let loss: f64 = mean.iter().map(|m| m.leakage * 30e5 * 30e5).sum();
    println!(
        "orbit loss {:.6e} W, Σ G_eq Δp² = {loss:.6e} W",
        d1[e + tq::ORBIT_LOSS]
    );
    assert!((d1[e + tq::ORBIT_LOSS] / loss - 1.0).abs() < 1e-6);
    assert!(d0[e + tq::ORBIT_LOSS].abs() < 1e-12 * loss);
}

/// Largest |a − b| over the samples of column `name` after `from` seconds.
fn max_difference(a: &TractorRun, b: &TractorRun, name: &str, from: f64) -> f64 {
    let t = a.column("time_s").unwrap();
    let (ca, cb) = (a.column(name).unwrap(), b.column(name).unwrap());
    assert_eq!(ca.len(), cb.len());
    (0..t.len())
        .filter(|&k| t[k] >= from)
        .map(|k| (ca[k] - cb[k]).abs())
        .fold(0.0, f64::max)
}

/// Root mean square of a − b over the samples of column `name` after `from` seconds.
fn rms_difference(a: &TractorRun, b: &TractorRun, name: &str, from: f64) -> f64 {
    let t = a.column("time_s").unwrap();
    let (ca, cb) = (a.column(name).unwrap(), b.column(name).unwrap());
    let d: Vec<f64> = (0..t.len())
        .filter(|&k| t[k] >= from)
        .map(|k| ca[k] - cb[k])
        .collect();
    (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt()
}

/// Largest |value| of column `name`.
fn max_abs(r: &TractorRun, name: &str) -> f64 {
    r.column(name)
        .unwrap()
        .iter()
        .fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn sine_mean_value_agrees_with_the_chamber_model() {
    let (ch, mv) = sine_runs();
    let (a, b) = (&ch.metrics, &mv.metrics);
    println!(
        "chambers: peaks {:+.4} / {:+.4} N·m, area {:.4} J/cycle, symmetry {:?}, {} steps",
        a.peak_positive,
        a.peak_negative,
        a.area_per_cycle,
        a.symmetry_error,
        ch.summary.solver.steps
    );
    println!(
        "mean:     peaks {:+.4} / {:+.4} N·m, area {:.4} J/cycle, symmetry {:?}, {} steps",
        b.peak_positive,
        b.peak_negative,
        b.area_per_cycle,
        b.symmetry_error,
        mv.summary.solver.steps
    );
    let rel = |x: f64, y: f64| (y / x - 1.0).abs();
    let peak = a.peak_positive.max(-a.peak_negative);
    let d_pp = rel(a.peak_positive, b.peak_positive);
    let d_pn = rel(a.peak_negative, b.peak_negative);
    let d_area = rel(a.area_per_cycle, b.area_per_cycle);
    assert_eq!(a.reversals.len(), b.reversals.len());
    let d_step = a
        .reversals
        .iter()
        .zip(&b.reversals)
        .map(|(x, y)| (x.torque_step - y.torque_step).abs() / peak)
        .fold(0.0, f64::max);
    let d_travel = a
        .reversals
        .iter()
        .zip(&b.reversals)
        .map(|(x, y)| (x.sign_change_travel.unwrap() - y.sign_change_travel.unwrap()).abs())
        .fold(0.0, f64::max)
        .to_degrees();
    // the chamber model's torque carries the commutation ripple: its largest sample sits on
    // a ripple crest, so the peaks also compare after a 50 ms moving average
    let smooth_peaks = |r: &TractorRun| {
        let (t, q) = (
            r.column("time_s").unwrap(),
            r.column("sw_torque_Nm").unwrap(),
        );
        let w = 5; // ±5 samples of 5 ms
        (w..t.len() - w)
            .filter(|&k| t[k] >= 0.1)
            .map(|k| q[k - w..=k + w].iter().sum::<f64>() / (2 * w + 1) as f64)
            .fold((f64::MIN, f64::MAX), |(hi, lo), v| (hi.max(v), lo.min(v)))
    };
    let ((sa_hi, sa_lo), (sb_hi, sb_lo)) = (smooth_peaks(ch), smooth_peaks(mv));
    let d_smooth = rel(sa_hi, sb_hi).max(rel(sa_lo, sb_lo));
    // mean torque over each full stroke, from 0.5 s after a reversal (past the sign change) to
    // the next reversal
    let stroke_mean = |r: &TractorRun, lo: f64, hi: f64| {
        let (t, q) = (
            r.column("time_s").unwrap(),
            r.column("sw_torque_Nm").unwrap(),
        );
        let v: Vec<f64> = (0..t.len())
            .filter(|&k| t[k] >= lo && t[k] < hi)
            .map(|k| q[k])
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let d_stroke = a
        .reversals
        .windows(2)
        .map(|w| {
            let (lo, hi) = (w[0].time + 0.5, w[1].time);
            rel(stroke_mean(ch, lo, hi), stroke_mean(mv, lo, hi))
        })
        .fold(0.0, f64::max);
    // the ripple: largest |torque − its 50 ms moving average| over the full strokes (N·m)
    let ripple = |r: &TractorRun| {
        let (t, q) = (
            r.column("time_s").unwrap(),
            r.column("sw_torque_Nm").unwrap(),
        );
        let w = 5;
        let in_stroke = |tk: f64| {
            a.reversals
                .windows(2)
                .any(|v| tk >= v[0].time + 0.5 && tk < v[1].time)
        };
        (w..t.len() - w)
            .filter(|&k| in_stroke(t[k]))
            .map(|k| (q[k] - q[k - w..=k + w].iter().sum::<f64>() / (2 * w + 1) as f64).abs())
            .fold(0.0, f64::max)
    };
    let (ripple_ch, ripple_mv) = (ripple(ch), ripple(mv));
    let d_torque = rms_difference(ch, mv, "sw_torque_Nm", 0.1) / peak;
    let d_torque_max = max_difference(ch, mv, "sw_torque_Nm", 0.1) / peak;
    let d_cyl = max_difference(ch, mv, "cyl1_x_mm", 0.0) / max_abs(ch, "cyl1_x_mm");
    let d_wheel = max_difference(ch, mv, "wheel_mean_deg", 0.0);
    let d_angle = max_difference(ch, mv, "sw_angle_deg", 0.0);
    println!(
        "ripple (torque − 50 ms mean, strokes): chambers {ripple_ch:.4} N·m, mean-value \
         {ripple_mv:.4} N·m"
    );
    println!(
        "differences: peak + {d_pp:.2e}, peak − {d_pn:.2e}, 50 ms peaks {d_smooth:.2e}, stroke \
         means {d_stroke:.2e}, area {d_area:.2e}, reversal steps \
         {d_step:.2e} of the peak, sign-change travel {d_travel:.3}°, torque rms {d_torque:.2e} \
         (largest {d_torque_max:.2e}) of the peak, cylinder 1 {d_cyl:.2e} of its largest \
         stroke, mean wheel angle {d_wheel:.3}°, steering-wheel angle {d_angle:.3}°"
    );
    // Measured 14 Dec on the shipped model and tables (shift valve 7.5 bar / 1 bar, dynamic
    // LS), in brackets with the shift valve at 4 bar / 0.5 bar: raw peaks 0.48 % (0.10 %),
    // 50 ms peaks 1.4 % (0.7 %), stroke means 0.9 % (0.3 %), reversal steps 0.5 % (0.3 %) of
    // the peak; sign-change travel 1.65° (0.12°) later, loop area 2.5 % (0.12 %), torque rms
    // 8.8 % (2.7 %) of the peak, cylinder 0.8 % (0.12 %) of its stroke, wheels 0.36° (0.05°),
    // steering wheel 0.14° (0.04°). With static LS and the 4 bar shift valve: raw peaks 2.4 %
    // and 3.1 % (0.033 and 0.043 N·m, on a chamber ripple of 0.082 N·m), 50 ms peaks 0.26 %,
    // stroke means 0.43 %, reversal steps 1.1 %, travel 0.27°, area 0.33 %, torque rms 3.1 %,
    // cylinder 0.18 %, wheels 0.08°, steering wheel 0.05°.
    //
    // The strokes agree; the difference is at the reversals. There p_P falls to the 8.5 bar
    // stand-by, inside the shift valve's transition, and the 185 cm³/rev set is 11 %
    // short-circuited: with only the small set mean-value the travels move by ≤ 1°, with only
    // the large set as in both (docs/vehicle.md, "Speed"). So: what the driver feels along a
    // stroke within 2 % of the peak (stroke means 1.5 %, 50 ms peaks, reversal steps), the
    // peaks read from single samples within the chamber model's commutation ripple (largest
    // |torque − its 50 ms mean| along the strokes, 0.05–0.08 N·m, 4–6 % of the peak); what the
    // later sign change moves (travel, loop area, and through the sleeve the wheels, the
    // cylinder and the torque history) within about twice the measured difference: travel
    // 2.5°, area 5 %, torque rms 15 % of the peak, cylinder 1.5 % of its stroke, wheels 0.5°,
    // steering wheel 0.3°. The chamber model stays the reference for reversals.
    assert!(
        (b.peak_positive - a.peak_positive).abs() < ripple_ch
            && (b.peak_negative - a.peak_negative).abs() < ripple_ch,
        "peaks {d_pp:e} {d_pn:e}, chamber ripple {ripple_ch} N·m"
    );
    assert!(d_smooth < 2e-2, "50 ms peaks {d_smooth:e}");
    assert!(d_stroke < 1.5e-2, "stroke means {d_stroke:e}");
    assert!(d_step < 2e-2, "reversal steps {d_step:e}");
    assert!(d_travel < 2.5, "sign-change travel {d_travel}°");
    assert!(d_area < 5e-2, "loop area {d_area:e}");
    assert!(d_torque < 0.15, "torque rms {d_torque:e}");
    assert!(d_cyl < 1.5e-2, "cylinder {d_cyl:e}");
    assert!(d_wheel < 0.5, "wheels {d_wheel}°");
    assert!(d_angle < 0.3, "steering wheel {d_angle}°");
}

#[test]
fn sine_mean_value_balances_close() {
    let (ch, mv) = sine_runs();
    for (name, r) in [("chambers", ch), ("mean-value", mv)] {
        let (v, e) = (&r.summary.volume_balance, &r.summary.energy_balance);
        println!(
            "{name}: volume {:.2e} (orbit {:.3e} m³), energy {:.2e} (orbit loss {:.3} J)",
            v.relative_error, v.orbit_chambers_m3, e.relative_error, e.orbit_loss_J
        );
    }
    let (v, e) = (&mv.summary.volume_balance, &mv.summary.energy_balance);
    // the chambers open to the ports store oil at the port pressures: the balance needs that
    // term (measured 4.2e-8 to 4.3e-8 m³, 8e-5 of the pump delivery; residual 4.7e-9 to
    // 6.7e-9 m³)
    assert!(
        v.orbit_chambers_m3.abs() > 3.0 * v.residual_m3.abs(),
        "orbit {:e}, residual {:e}",
        v.orbit_chambers_m3,
        v.residual_m3
    );
    // the only orbit loss left is the leakage, G_eq Δp² > 0
    assert!(
        e.orbit_loss_J > 0.0 && e.orbit_loss_J < 0.1,
        "{}",
        e.orbit_loss_J
    );
    assert!(
        v.relative_error.abs() < 1e-4,
        "volume {:e}",
        v.relative_error
    );
    assert!(
        e.relative_error.abs() < 1e-4,
        "energy {:e}",
        e.relative_error
    );
}

#[test]
fn a_bad_orbit_model_names_the_file_and_the_key() {
    let (root, _guard) = tractor_common::tree();
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root.join("sim/models/baseline.toml")).unwrap();
    // the copy elsewhere: its relative table and spring paths made absolute
    let models = root.join("sim/models").canonicalize().unwrap();
    let text = text
        .replace(
            "\"../../areas/",
            &format!("\"{}/../../areas/", models.display()),
        )
        .replace(
            "\"leaf_spring.csv\"",
            &format!("\"{}/leaf_spring.csv\"", models.display()),
        );
    let good = dir.path().join("good.toml");
    std::fs::write(
        &good,
        text.replace("[orbit.large]\n", "[orbit.large]\nmodel = \"mean-value\"\n"),
    )
    .unwrap();
    let m = Model::load(&good).unwrap();
    let kinds: Vec<_> = m
        .orbits
        .iter()
        .map(|o| (o.name.as_str(), o.model))
        .collect();
    assert_eq!(
        kinds,
        [
            ("large", OrbitModel::MeanValue),
            ("small", OrbitModel::Chambers)
        ]
    );
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        text.replace("[orbit.small]\n", "[orbit.small]\nmodel = \"mean\"\n"),
    )
    .unwrap();
    let err = Model::load(&bad).unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains(&bad.display().to_string()), "{err}");
    assert!(err.contains("orbit.small.model"), "{err}");
    assert!(
        err.contains("\"mean\"") && err.contains("\"mean-value\"") && err.contains("\"chambers\""),
        "{err}"
    );
}

//! The library of candidate effects (crates/sim/src/effects): each effect's equation against a
//! value computed by hand, the registry and model-file API, exact Jacobians through the duals,
//! and on the Table 1 rig (synthetic tables, shortened strokes): all effects at zero magnitude
//! reproduce the baseline bit for bit, and each effect at a realistic magnitude moves the
//! torque (or its own signature channel) the way physics.md section 4 says.

mod common;

use std::f64::consts::{E, PI, TAU};
use std::path::Path;

use hydrosteer_sim::effects::backlash::Backlash;
use hydrosteer_sim::effects::compliance::Compliance;
use hydrosteer_sim::effects::flow_torque::FlowTorque;
use hydrosteer_sim::effects::leakage::Leakage;
use hydrosteer_sim::effects::pressure_friction::PressureFriction;
use hydrosteer_sim::effects::spring_asymmetry::SpringAsymmetry;
use hydrosteer_sim::effects::stiction::Stiction;
use hydrosteer_sim::effects::viscous_drag::ViscousDrag;
use hydrosteer_sim::effects::{
    CandidateEffect, EffectInputs, EffectOutputs, Effects, parse_effects,
};
use hydrosteer_sim::model::{Model, TANK, node_index};
use hydrosteer_sim::profile::Phase;
use hydrosteer_sim::rig::{Case, Rig, RunResult};
use hydrosteer_sim::system::idx;
use num_dual::Dual64;
use rayon::prelude::*;

const DEG: f64 = PI / 180.0;
const BAR: f64 = 1e5;
const RPM: f64 = TAU / 60.0;
const LPM_PER_BAR: f64 = 1e-3 / 60.0 / 1e5;

fn model() -> (Model, tempfile::TempDir) {
    let dir = common::fixture();
    let m = Model::load(&dir.path().join("sim/models/baseline.toml")).unwrap();
    (m, dir)
}

/// One evaluation of `e` at the given state; pressures gauge (Pa) in NODES order, tank last.
fn eval<E: CandidateEffect>(
    e: &E,
    m: &Model,
    delta: f64,
    rate: f64,
    column_speed: f64,
    p: [f64; TANK + 1],
) -> EffectOutputs<f64> {
    let inputs = EffectInputs {
        t: 0.0,
        delta,
        rate,
        column_speed,
        sleeve_angle: 0.0,
        sleeve_speed: column_speed - rate,
        p: &p,
        model: m,
    };
    let mut out = EffectOutputs::default();
    e.apply(&inputs, &mut out);
    out
}

fn pressures(pairs: &[(&str, f64)]) -> [f64; TANK + 1] {
    let mut p = [0.0; TANK + 1];
    for (n, v) in pairs {
        p[node_index(n).unwrap()] = *v;
    }
    p
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

#[test]
fn spring_asymmetry_by_hand() {
    let (m, _d) = model();
    // leaf_spring.csv: 1.25 N·m at 5°, 2.0 at 10°, so 1.40 at 6°; −1.25 at −5°, −1.10 at −4°.
    let e = SpringAsymmetry {
        offset: 1.0 * DEG,
        stiffness_ratio: 0.0,
    };
    // zero at +1°: at +5° the spring reads T(4°) = 1.10, at −5° T(−6°) = −1.40
    let plus = eval(&e, &m, 5.0 * DEG, 0.0, 0.0, [0.0; TANK + 1]).spool_sleeve_torque;
    let minus = eval(&e, &m, -5.0 * DEG, 0.0, 0.0, [0.0; TANK + 1]).spool_sleeve_torque;
    assert!((plus - (1.10 - 1.25)).abs() < 1e-12, "{plus}");
    assert!((minus - (-1.40 + 1.25)).abs() < 1e-12, "{minus}");
    // stiffer by 10 % for positive deflection, softer by 10 % for negative
    let e = SpringAsymmetry {
        offset: 0.0,
        stiffness_ratio: 0.1,
    };
    let plus = eval(&e, &m, 5.0 * DEG, 0.0, 0.0, [0.0; TANK + 1]).spool_sleeve_torque;
    let minus = eval(&e, &m, -5.0 * DEG, 0.0, 0.0, [0.0; TANK + 1]).spool_sleeve_torque;
    assert!((plus - 0.125).abs() < 1e-12, "{plus}");
    assert!((minus - 0.125).abs() < 1e-12, "{minus}");
}

#[test]
fn pressure_friction_by_hand() {
    let (m, _d) = model();
    let e = PressureFriction {
        column: 0.002 / BAR,
        spool_sleeve: 0.001 / BAR,
    };
    // load = max(100, 20) bar = 100 bar (the smoothing is e^(−800) away); ω ≫ ω_ε = 0.01 rad/s
    let p = pressures(&[("L", 100.0 * BAR), ("R", 20.0 * BAR)]);
    let out = eval(&e, &m, 0.0, -1.0, 1.0, p);
    assert!(
        (out.column_torque - 0.2).abs() < 1e-12,
        "{}",
        out.column_torque
    );
    assert!((out.spool_sleeve_torque + 0.1).abs() < 1e-12);
    // the other side loaded: same torque; no load: (almost) none
    let p = pressures(&[("L", 20.0 * BAR), ("R", 100.0 * BAR)]);
    assert!((eval(&e, &m, 0.0, 0.0, 1.0, p).column_torque - 0.2).abs() < 1e-12);
    let idle = eval(&e, &m, 0.0, 0.0, 1.0, [0.0; TANK + 1]).column_torque;
    // softplus of softplus(0) at 0.1 bar: ≤ 0.1 bar·(ln 2 + 0.5), i.e. < 2.5e-4 N·m
    assert!(idle > 0.0 && idle < 2.5e-4, "{idle}");
}

#[test]
fn stiction_peak_and_decay_by_hand() {
    let (m, _d) = model();
    let e = Stiction {
        column: 0.3,
        spool_sleeve: 0.2,
        stribeck_speed: 0.05,
    };
    let peak = 0.05 / 2f64.sqrt();
    let out = eval(&e, &m, 0.0, -peak, peak, [0.0; TANK + 1]);
    assert!(
        (out.column_torque - 0.3).abs() < 1e-12,
        "{}",
        out.column_torque
    );
    assert!((out.spool_sleeve_torque + 0.2).abs() < 1e-12);
    // beyond 3 ω_St: below 1 % of the breakaway (3·e^(−9)·sqrt(2e) = 0.0009)
    let far = eval(&e, &m, 0.0, 0.0, 0.15, [0.0; TANK + 1]).column_torque;
    assert!(far > 0.0 && far < 0.01 * 0.3, "{far}");
    // finite slope through zero speed: sqrt(2e)·ΔT/ω_St
    let s = e.hump(0.3, Dual64::new(0.0, 1.0));
    assert!(s.re == 0.0 && close(s.eps, (2.0 * E).sqrt() * 0.3 / 0.05, 1e-12));
}

#[test]
fn viscous_drag_by_hand() {
    let (m, _d) = model();
    // r = 16 mm, L = 50 mm, h = 10 µm: G = 2π r³ L / h = 0.12868 m³
    let g = 2.0 * PI * 0.016f64.powi(3) * 0.05 / 10e-6;
    let e = ViscousDrag {
        column: g,
        spool_sleeve: 2.0 * g,
    };
    let out = eval(&e, &m, 0.0, 0.5, 2.0, [0.0; TANK + 1]);
    // μ = 870 kg/m³ · 32 mm²/s = 0.02784 Pa·s; T = μ G ω = 0.02784·0.12868·2 = 7.1651e-3 N·m
    assert!(close(out.column_torque, 0.02784 * g * 2.0, 1e-12));
    assert!(
        close(out.column_torque, 7.1651e-3, 1e-4),
        "{}",
        out.column_torque
    );
    assert!(close(
        out.spool_sleeve_torque,
        0.02784 * 2.0 * g * 0.5,
        1e-12
    ));
}

#[test]
fn leakage_is_laminar_and_conserves_volume() {
    let (m, _d) = model();
    let e = Leakage {
        spool_pt: 0.01 * LPM_PER_BAR,
        spool_lr: 0.02 * LPM_PER_BAR,
        gerotor: 0.05 * LPM_PER_BAR,
    };
    let p = pressures(&[
        ("P", 120.0 * BAR),
        ("L", 100.0 * BAR),
        ("R", 5.0 * BAR),
        ("LG", 110.0 * BAR),
        ("RG", 104.0 * BAR),
        ("LG2", 110.0 * BAR),
        ("RG2", 106.0 * BAR),
        ("T", 2.0 * BAR),
    ]);
    let q = eval(&e, &m, 0.0, 0.0, 0.0, p).flow_into;
    let n = |s: &str| node_index(s).unwrap();
    // Q = G Δp: 0.01 L/min/bar · 118 bar = 1.18 L/min out of P into T
    assert!(close(-q[n("P")], 1.18e-3 / 60.0, 1e-12), "{}", q[n("P")]);
    assert!(close(q[n("T")], 1.18e-3 / 60.0, 1e-12));
    assert!(close(-q[n("L")], 0.02 * 95.0 * 1e-3 / 60.0, 1e-12));
    assert!(close(q[n("R")], 0.02 * 95.0 * 1e-3 / 60.0, 1e-12));
    assert!(close(-q[n("LG")], 0.05 * 6.0 * 1e-3 / 60.0, 1e-12));
    assert!(close(q[n("RG2")], 0.05 * 4.0 * 1e-3 / 60.0, 1e-12));
    let total: f64 = q.iter().sum();
    assert!(total.abs() < 1e-20, "{total}");
}

#[test]
fn compliance_scales_the_pressure_rate_by_the_capacitance_ratio() {
    let (m, _d) = model();
    let e = Compliance {
        lines: 200.0e-9 / BAR,
        line_air: 0.0,
        supply: 50.0e-9 / BAR,
    };
    let p = pressures(&[("P", 120.0 * BAR), ("L", 100.0 * BAR), ("R", 3.0 * BAR)]);
    let s = eval(&e, &m, 0.0, 0.0, 0.0, p).pressure_rate_scale;
    for (name, cx) in [("L", 200e-14), ("R", 200e-14), ("P", 50e-14)] {
        let k = node_index(name).unwrap();
        let c0 = m.volumes[k].capacitance(&m.fluid, p[k]);
        assert!(
            close(s[k], c0 / (c0 + cx), 1e-12),
            "{name}: {} {}",
            s[k],
            c0
        );
    }
    for name in ["LS", "LG", "RG", "LG2", "RG2"] {
        assert_eq!(s[node_index(name).unwrap()], 1.0);
    }
    // free air: 1 cm³ at atmospheric pressure, n = 1.4, at 0 bar gauge:
    // C = 1e-6 / (1.4 · 1.013e5) = 7.0516e-12 m³/Pa (705 mm³/bar); at 100 bar it is
    // (1.013/101.013)^(1/1.4) / (1.4·101.013e5) = 3.9e-15 m³/Pa: air is soft only when unloaded.
    let c_air: f64 = Compliance::air_capacitance(1e-6, 1.4, 0.0);
    assert!(close(c_air, 1e-6 / (1.4 * 1.013e5), 1e-9), "{c_air}");
    let c_100: f64 = Compliance::air_capacitance(1e-6, 1.4, 100.0 * BAR);
    let by_hand = 1e-6 * (1.013f64 / 101.013).powf(1.0 / 1.4) / (1.4 * 101.013e5);
    assert!(close(c_100, by_hand, 1e-9), "{c_100}");
}

#[test]
fn backlash_lag_limits_and_rate() {
    let (m, _d) = model();
    let e = Backlash {
        width: 1.0 * DEG,
        transition: 0.1 * DEG,
    };
    let lag = |d: f64| eval(&e, &m, d, 0.0, 0.0, [0.0; TANK + 1]).cardan_lag;
    assert!(close(lag(2.0 * DEG), 0.5 * DEG, 1e-12));
    assert!(close(lag(-2.0 * DEG), -0.5 * DEG, 1e-12));
    assert_eq!(lag(0.0), 0.0);
    for d in [-3.0, -0.05, 0.03, 0.2, 5.0] {
        assert!(lag(d * DEG).abs() <= 0.5 * DEG, "{d}");
    }
    // the lag's rate equals d(lag)/dΔθ · ω_rel, by a dual number through the lag
    let rate = 0.7;
    let delta = 0.04 * DEG;
    let p = [Dual64::from(0.0); TANK + 1];
    let inputs = EffectInputs {
        t: 0.0,
        delta: Dual64::new(delta, rate),
        rate: Dual64::from(rate),
        column_speed: Dual64::from(0.0),
        sleeve_angle: Dual64::from(0.0),
        sleeve_speed: Dual64::from(0.0),
        p: &p,
        model: &m,
    };
    let mut out = EffectOutputs::default();
    e.apply(&inputs, &mut out);
    assert!(close(out.cardan_lag_rate.re, out.cardan_lag.eps, 1e-12));
}

#[test]
fn flow_torque_by_hand() {
    let (m, _d) = model();
    let e = FlowTorque { lever: 4e-3 };
    // only P is pressurised, so only passages from P carry flow; at ±5° one P passage is open
    let p = pressures(&[("P", 50.0 * BAR)]);
    let vt = &m.valve_table;
    for delta in [5.0 * DEG, -5.0 * DEG] {
        let loc = vt.table.locate(delta);
        let mut expected = 0.0;
        for pass in vt.passages.iter().filter(|p| p.from == "P" || p.to == "P") {
            let area: f64 = vt.table.at(pass.area_col, &loc);
            if area <= 0.0 {
                continue;
            }
            let dh: f64 = vt.table.at(pass.dh_col, &loc);
            let dp = if pass.from == "P" {
                50.0 * BAR
            } else {
                -50.0 * BAR
            };
            let q = m.orifice.flow(&m.fluid, area, dh, dp);
            // ρQ²/A = 2 Cq² A Δp; the opening side decides the sign (it pushes back)
            let n = vt.table.x().len();
            let ends = (
                vt.table
                    .at(pass.area_col, &vt.table.locate(vt.table.x()[0])),
                vt.table
                    .at(pass.area_col, &vt.table.locate(vt.table.x()[n - 1])),
            );
            let o: f64 = if ends.1 > ends.0 { 1.0 } else { -1.0 };
            expected += 4e-3 * o * 870.0 * q * q / area;
        }
        let t = eval(&e, &m, delta, 0.0, 0.0, p).spool_sleeve_torque;
        assert!(close(t, expected, 1e-12), "{t} {expected}");
        // centring: it pushes the spool back towards neutral
        assert!(t * delta > 0.0, "{t} at {delta}");
        assert!(t.abs() > 1e-3, "{t}");
    }
}

#[test]
fn registry_and_parameter_api() {
    let names: Vec<&str> = Effects::available().iter().map(|(n, _)| *n).collect();
    for n in [
        "spring_asymmetry",
        "pressure_friction",
        "stiction",
        "viscous_drag",
        "leakage",
        "compliance",
        "backlash",
        "flow_torque",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let mut fx = Effects::default();
    assert!(fx.is_empty() && !fx.is_on("stiction"));
    fx.switch_on("stiction").unwrap();
    fx.switch_on("spring_asymmetry").unwrap();
    assert!(fx.is_on("stiction") && fx.is_on("spring_asymmetry") && !fx.is_empty());
    let e = fx.switch_on("no_such_effect").unwrap_err();
    assert!(
        e.contains("no_such_effect") && e.contains("backlash"),
        "{e}"
    );
    // registry order, fitted magnitudes only, all at zero
    let keys: Vec<String> = fx.parameters().iter().map(|p| p.key.clone()).collect();
    assert_eq!(
        keys,
        [
            "spring_asymmetry.offset",
            "spring_asymmetry.stiffness_ratio",
            "stiction.column",
            "stiction.spool_sleeve"
        ]
    );
    assert!(
        fx.parameters()
            .iter()
            .all(|p| p.value == 0.0 && p.scale > 0.0)
    );
    fx.set_parameter("spring_asymmetry.offset", 1.5 * DEG)
        .unwrap();
    let p = &fx.parameters()[0];
    assert_eq!((p.value, p.unit), (1.5 * DEG, "deg"));
    let e = fx
        .set_parameter("spring_asymmetry.offset", 10.0 * DEG)
        .unwrap_err();
    assert!(e.contains("out of bounds"), "{e}");
    assert!(fx.set_parameter("spring_asymmetry.bogus", 0.0).is_err());
    assert!(fx.set_parameter("backlash.width", 0.0).is_err()); // not switched on
    assert!(fx.set_parameter("offset", 0.0).is_err());
    // shape settings are settable though not fitted
    fx.set_parameter("stiction.stribeck_speed", 0.2).unwrap();
    assert!(fx.switch_off("stiction") && !fx.is_on("stiction"));
}

#[test]
fn toml_round_trip_and_errors_name_file_and_key() {
    let mut fx = Effects::default();
    for (n, _) in Effects::available() {
        fx.switch_on(n).unwrap();
    }
    for (key, v) in [
        ("spring_asymmetry.offset", 1.7 * DEG),
        ("spring_asymmetry.stiffness_ratio", -0.05),
        ("pressure_friction.column", 0.002 / BAR),
        ("stiction.column", 0.15),
        ("stiction.stribeck_speed", 0.08),
        ("viscous_drag.column", 0.47),
        ("leakage.gerotor", 0.03 * LPM_PER_BAR),
        ("compliance.lines", 120e-14),
        ("compliance.line_air", 0.5e-6),
        ("backlash.width", 0.6 * DEG),
        ("flow_torque.lever", 4e-3),
    ] {
        fx.set_parameter(key, v).unwrap();
    }
    let table = fx.to_toml();
    let text = toml::to_string(&table).unwrap();
    assert!(text.contains("[effects.spring_asymmetry]"), "{text}");
    assert!(text.contains("deg\""), "{text}");
    assert!(text.contains("N·m/bar"), "{text}");
    let file = Path::new("model.toml");
    // both the whole table and its `effects` entry parse back to the same effects
    let back: toml::Table = toml::from_str(&text).unwrap();
    let again = parse_effects(&back, file).unwrap();
    assert_eq!(again.parameters().len(), fx.parameters().len());
    for (a, b) in fx.parameters().iter().zip(again.parameters()) {
        assert_eq!(a.key, b.key);
        assert!(
            close(b.value, a.value, 1e-14) || a.value == b.value,
            "{}",
            a.key
        );
    }
    let inner = back["effects"].as_table().unwrap();
    assert_eq!(parse_effects(inner, file).unwrap(), again);

    let err = |src: &str| {
        let t: toml::Table = toml::from_str(src).unwrap();
        parse_effects(&t, file).unwrap_err().to_string()
    };
    let e = err("[warp_drive]\nfactor = 2");
    assert!(
        e.contains("model.toml") && e.contains("effects.warp_drive"),
        "{e}"
    );
    assert!(e.contains("spring_asymmetry"), "{e}");
    let e = err("[stiction]\nbreakaway = \"0.1 N·m\"");
    assert!(
        e.contains("effects.stiction.breakaway") && e.contains("column"),
        "{e}"
    );
    let e = err("[spring_asymmetry]\noffset = \"0.3 bar\"");
    assert!(
        e.contains("effects.spring_asymmetry.offset") && e.contains("deg"),
        "{e}"
    );
    let e = err("[spring_asymmetry]\noffset = 0.3");
    assert!(e.contains("missing unit"), "{e}");
    let e = err("[backlash]\nwidth = \"10 deg\"");
    assert!(
        e.contains("effects.backlash.width") && e.contains("out of bounds"),
        "{e}"
    );
    let e = err("stiction = 3");
    assert!(e.contains("effects.stiction") && e.contains("table"), "{e}");
    // a missing parameter takes its off default
    let t: toml::Table = toml::from_str("[stiction]\ncolumn = \"0.1 N·m\"").unwrap();
    let fx = parse_effects(&t, file).unwrap();
    let p = fx.parameters();
    assert_eq!((p[0].value, p[1].value), (0.1, 0.0));
}

#[test]
fn model_file_effects_table_loads() {
    let dir = common::fixture();
    let path = dir.path().join("sim/models/baseline.toml");
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("\n[effects.spring_asymmetry]\noffset = \"1.5 °\"\n\n[effects.leakage]\ngerotor = \"0.02 L/min/bar\"\n");
    std::fs::write(&path, &text).unwrap();
    let m = Model::load(&path).unwrap();
    assert!(m.effects.is_on("spring_asymmetry") && m.effects.is_on("leakage"));
    assert!(close(m.effects.parameters()[0].value, 1.5 * DEG, 1e-12));
    text.push_str("\n[effects.stiction]\ncolumn = \"3 N·m\"\n");
    std::fs::write(&path, &text).unwrap();
    let e = Model::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("baseline.toml") && e.contains("effects.stiction.column"),
        "{e}"
    );
}

/// Every effect on at a realistic magnitude: the dense dual Jacobian of the system equals
/// central differences of the right-hand side (so the BDF Newton sees the effects exactly).
#[test]
fn jacobian_with_every_effect_matches_finite_differences() {
    let dir = common::fixture();
    let rig = Rig::load(&dir.path().join("sim/rig/table1.toml")).unwrap();
    let mut m = rig.model.clone();
    m.effects = all_effects_realistic();
    let sys = rig
        .system(
            &m,
            Case {
                relief: 100e5,
                speed: 10.0 * RPM,
            },
        )
        .unwrap();
    let t = 1.3;
    let mut x = sys.initial_state();
    let cmd = sys.profile.command(t);
    x[idx::COLUMN_ANGLE] = cmd.0 - 0.01;
    x[idx::COLUMN_SPEED] = cmd.1 + 0.02;
    x[idx::SLEEVE_ANGLE] = cmd.0 - 0.002; // within the backlash transition
    x[idx::SLEEVE_SPEED] = cmd.1 - 0.03;
    for (k, p) in [
        (0, 120e5),
        (1, 100e5),
        (2, 104e5),
        (3, 101e5),
        (4, 3e5),
        (5, 100e5),
    ] {
        x[idx::PRESSURES + k] = p;
    }
    let n = sys.n;
    let mut jac = vec![0.0; n * n];
    sys.jacobian(&x, t, &mut jac);
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in [
        idx::COLUMN_ANGLE,
        idx::COLUMN_SPEED,
        idx::SLEEVE_ANGLE,
        idx::SLEEVE_SPEED,
        idx::PRESSURES,
        idx::PRESSURES + 4,
        idx::PRESSURES + 5,
    ] {
        let h = 1e-7 * x[j].abs().max(if j >= idx::PRESSURES { 1e5 } else { 1e-2 });
        let mut xp = x.clone();
        xp[j] += h;
        let mut xm = x.clone();
        xm[j] -= h;
        sys.rhs_f64(&xp, t, &mut fp);
        sys.rhs_f64(&xm, t, &mut fm);
        for i in 0..sys.q_tank {
            let fd = (fp[i] - fm[i]) / (2.0 * h);
            let a = jac[i * n + j];
            let scale = a.abs().max(fd.abs());
            // central differences carry a round-off error of about ε·|f|/h on top of O(h²)
            let round_off = 64.0 * f64::EPSILON * fp[i].abs().max(fm[i].abs()) / h;
            assert!(
                (a - fd).abs() <= 1e-4 * scale + round_off + 1e-9,
                "J[{i}][{j}] dual {a:e} finite difference {fd:e}"
            );
        }
    }
}

fn all_effects_realistic() -> Effects {
    let mut fx = Effects::default();
    for (n, _) in Effects::available() {
        fx.switch_on(n).unwrap();
    }
    for (key, v) in [
        ("spring_asymmetry.offset", 1.7 * DEG),
        ("spring_asymmetry.stiffness_ratio", -0.05),
        ("pressure_friction.column", 0.002 / BAR),
        ("pressure_friction.spool_sleeve", 0.001 / BAR),
        ("stiction.column", 0.15),
        ("stiction.spool_sleeve", 0.1),
        ("viscous_drag.column", 0.47),
        ("viscous_drag.spool_sleeve", 0.13),
        ("leakage.spool_pt", 0.005 * LPM_PER_BAR),
        ("leakage.spool_lr", 0.005 * LPM_PER_BAR),
        ("leakage.gerotor", 0.03 * LPM_PER_BAR),
        ("compliance.lines", 120e-14),
        ("compliance.line_air", 0.5e-6),
        ("compliance.supply", 50e-14),
        ("backlash.width", 0.6 * DEG),
        ("flow_torque.lever", 4e-3),
    ] {
        fx.set_parameter(key, v).unwrap();
    }
    fx
}

// ---------------------------------------------------------------------------------------------
// Run-level checks on the Table 1 rig (synthetic tables; strokes shortened to 90° to keep the
// suite fast).

fn short_rig() -> (Rig, tempfile::TempDir) {
    let dir = common::fixture();
    let mut rig = Rig::load(&dir.path().join("sim/rig/table1.toml")).unwrap();
    rig.travel = 90.0 * DEG;
    (rig, dir)
}

fn with(rig: &Rig, set: &[(&str, f64)]) -> Model {
    let mut m = rig.model.clone();
    for (key, v) in set {
        let name = key.split('.').next().unwrap();
        m.effects.switch_on(name).unwrap();
        m.effects.set_parameter(key, *v).unwrap();
    }
    m
}

fn case(relief_bar: f64, rpm: f64) -> Case {
    Case {
        relief: relief_bar * BAR,
        speed: rpm * RPM,
    }
}

#[test]
fn zero_magnitude_effects_reproduce_the_baseline_bit_for_bit() {
    let (rig, _d) = short_rig();
    let mut m = rig.model.clone();
    for (n, _) in Effects::available() {
        m.effects.switch_on(n).unwrap();
    }
    assert!(!m.effects.is_empty());
    let c = case(100.0, 50.0);
    let (base, zero) = rayon::join(
        || rig.run(c).unwrap(),
        || rig.run_with(&m, c, &rig.solver).unwrap(),
    );
    assert_eq!(base.times, zero.times);
    assert_eq!(base.states, zero.states, "states differ");
    assert_eq!(base.torque_cw, zero.torque_cw);
    assert_eq!(base.torque_ccw, zero.torque_ccw);
}

/// Mean of `f(state)` over the samples in the constant-speed phases (as the rig's supply-flow
/// mean).
fn stroke_mean(r: &RunResult, f: impl Fn(&[f64]) -> f64) -> f64 {
    let (mut s, mut n) = (0.0, 0);
    for (t, x) in r.times.iter().zip(&r.states) {
        if matches!(
            r.system.profile.phase(*t),
            Phase::Clockwise | Phase::Anticlockwise
        ) {
            s += f(x);
            n += 1;
        }
    }
    s / n as f64
}

/// Time from the end of the first hold until p_L or p_R first reaches `level` (Pa).
fn rise_time(r: &RunResult, level: f64) -> f64 {
    let profile = &r.system.profile;
    let begin = r
        .times
        .iter()
        .copied()
        .find(|t| !matches!(profile.phase(*t), Phase::Hold))
        .unwrap();
    r.times
        .iter()
        .zip(&r.states)
        .find(|(t, x)| **t >= begin && x[idx::PRESSURES + 4].max(x[idx::PRESSURES + 5]) >= level)
        .map_or(f64::INFINITY, |(t, _)| t - begin)
}

#[test]
fn each_effect_moves_the_rig_torque_the_way_physics_says() {
    let (rig, _d) = short_rig();
    let runs: Vec<(&str, Model, Case)> = vec![
        ("base 100/50", rig.model.clone(), case(100.0, 50.0)),
        ("base 100/10", rig.model.clone(), case(100.0, 10.0)),
        ("base 25/50", rig.model.clone(), case(25.0, 50.0)),
        ("base 150/50", rig.model.clone(), case(150.0, 50.0)),
        (
            "offset 100/50",
            with(&rig, &[("spring_asymmetry.offset", 1.5 * DEG)]),
            case(100.0, 50.0),
        ),
        (
            "offset 100/10",
            with(&rig, &[("spring_asymmetry.offset", 1.5 * DEG)]),
            case(100.0, 10.0),
        ),
        (
            "pfric 25/50",
            with(&rig, &[("pressure_friction.column", 0.002 / BAR)]),
            case(25.0, 50.0),
        ),
        (
            "pfric 150/50",
            with(&rig, &[("pressure_friction.column", 0.002 / BAR)]),
            case(150.0, 50.0),
        ),
        (
            "stiction 100/50",
            with(
                &rig,
                &[("stiction.column", 0.3), ("stiction.stribeck_speed", 0.15)],
            ),
            case(100.0, 50.0),
        ),
        (
            "backlash 100/50",
            with(&rig, &[("backlash.width", 0.6 * DEG)]),
            case(100.0, 50.0),
        ),
        (
            "drag 100/50",
            with(&rig, &[("viscous_drag.column", 0.5)]),
            case(100.0, 50.0),
        ),
        (
            "drag 100/10",
            with(&rig, &[("viscous_drag.column", 0.5)]),
            case(100.0, 10.0),
        ),
        (
            "leak 100/50",
            with(&rig, &[("leakage.spool_pt", 0.01 * LPM_PER_BAR)]),
            case(100.0, 50.0),
        ),
        (
            "compliance 100/50",
            with(&rig, &[("compliance.lines", 200e-14)]),
            case(100.0, 50.0),
        ),
        (
            "jet 100/50",
            with(&rig, &[("flow_torque.lever", 4e-3)]),
            case(100.0, 50.0),
        ),
    ];
    let started = std::time::Instant::now();
    let results: Vec<RunResult> = runs
        .par_iter()
        .map(|(label, m, c)| {
            rig.run_with(m, *c, &rig.solver)
                .unwrap_or_else(|e| panic!("{label}: {e}"))
        })
        .collect();
    println!(
        "{} runs in {:.1} s",
        runs.len(),
        started.elapsed().as_secs_f64()
    );
    let r = |label: &str| &results[runs.iter().position(|(l, _, _)| *l == label).unwrap()];
    for (l, _, _) in &runs {
        let x = r(l);
        println!(
            "{l:18} cw {:.4} ccw {:.4} N·m, supply {:.3} L/min, steps {}",
            x.torque_cw,
            x.torque_ccw,
            x.mean_supply_flow * 6e4,
            x.stats.steps
        );
    }
    let dcw = |a: &str, b: &str| r(a).torque_cw - r(b).torque_cw;
    let dccw = |a: &str, b: &str| r(a).torque_ccw - r(b).torque_ccw;

    // spring offset: clockwise up, anticlockwise down, by about k·θ₀ (k = 0.15 N·m/° in the
    // linear part: 0.225 N·m), the same at 10 and 50 rpm
    for (e, b) in [
        ("offset 100/50", "base 100/50"),
        ("offset 100/10", "base 100/10"),
    ] {
        let (up, down) = (dcw(e, b), dccw(e, b));
        println!("{e}: ΔCW {up:+.4}, ΔCCW {down:+.4} N·m");
        assert!(up > 0.15 && up < 0.3, "{e}: ΔCW {up}");
        assert!(down < -0.15 && down > -0.3, "{e}: ΔCCW {down}");
    }
    let split = |e: &str, b: &str| dcw(e, b) - dccw(e, b);
    let (s50, s10) = (
        split("offset 100/50", "base 100/50"),
        split("offset 100/10", "base 100/10"),
    );
    assert!(
        (s50 - s10).abs() < 0.1 * s10.abs(),
        "split {s50} at 50 rpm, {s10} at 10 rpm"
    );

    // pressure-dependent friction: the added torque grows with the load pressure, ≈ μ·p_load
    let lo = 0.5 * (dcw("pfric 25/50", "base 25/50") + dccw("pfric 25/50", "base 25/50"));
    let hi = 0.5 * (dcw("pfric 150/50", "base 150/50") + dccw("pfric 150/50", "base 150/50"));
    println!("pressure friction: +{lo:.4} N·m at 25 bar, +{hi:.4} N·m at 150 bar");
    assert!(hi > 4.0 * lo && lo > 0.0, "{lo} {hi}");
    assert!(close(hi, 0.002 * 150.0, 0.15), "{hi}");

    // stiction: no change at steady speed far above the Stribeck speed (50 rpm is 35 ω_St)
    let steady =
        dcw("stiction 100/50", "base 100/50").abs() + dccw("stiction 100/50", "base 100/50").abs();
    println!("stiction: steady torque moved by {steady:.5} N·m at 50 rpm");
    assert!(
        steady < 0.01,
        "stiction moved the steady torque by {steady}"
    );

    // backlash: nothing during steady steering (the lag is a constant b/2 while Δθ ≠ 0)
    let steady =
        dcw("backlash 100/50", "base 100/50").abs() + dccw("backlash 100/50", "base 100/50").abs();
    println!("backlash: steady torque moved by {steady:.5} N·m at 50 rpm");
    assert!(
        steady < 0.01,
        "backlash moved the steady torque by {steady}"
    );

    // viscous drag: a term linear in speed, μ G ω in both directions
    let mu = 870.0 * 32e-6;
    for (e, b, rpm) in [
        ("drag 100/50", "base 100/50", 50.0),
        ("drag 100/10", "base 100/10", 10.0),
    ] {
        let expected = mu * 0.5 * rpm * RPM;
        for d in [dcw(e, b), dccw(e, b)] {
            println!("{e}: +{d:.5} N·m, μGω = {expected:.5}");
            assert!(close(d, expected, 0.1), "{e}: {d} against {expected}");
        }
    }

    // P→T leakage: the supply delivers G·p_P more while steering (the unit meters the same)
    let (base, leak) = (r("base 100/50"), r("leak 100/50"));
    let extra = leak.mean_supply_flow - base.mean_supply_flow;
    let expected = 0.01 * LPM_PER_BAR * stroke_mean(leak, |x| x[idx::PRESSURES]);
    println!(
        "leakage: supply +{:.4} L/min, G·p_P = {:.4}",
        extra * 6e4,
        expected * 6e4
    );
    assert!(close(extra, expected, 0.05), "{extra} {expected}");

    // compliance: the load pressure rises later by about ΔC·Δp/Q at stroke start
    let level = 0.9 * 100.0 * BAR;
    let (t0, t1) = (
        rise_time(base, level),
        rise_time(r("compliance 100/50"), level),
    );
    let q = rig.model.displacement() * 50.0 * RPM / TAU;
    let expected = 200e-14 * level / q;
    println!("compliance: rise {t0:.4} s → {t1:.4} s (ΔC·Δp/Q = {expected:.4} s)");
    assert!(
        t1 - t0 > 0.5 * expected && t1 - t0 < 1.5 * expected,
        "{t0} {t1}"
    );

    // flow torque: centring, so more torque in both directions at high flow
    let (a, b) = (
        dcw("jet 100/50", "base 100/50"),
        dccw("jet 100/50", "base 100/50"),
    );
    println!("flow torque: ΔCW {a:+.4}, ΔCCW {b:+.4} N·m");
    assert!(a > 0.0 && b > 0.0, "{a} {b}");
}

/// Stiction's dip: with ω_St = 0.15 rad/s, 1 rpm (0.105 rad/s = 0.70 ω_St) sits on the Stribeck
/// peak, so the steady torque rises by ΔT_s·sqrt(2e)·s·e^(−s²) = 0.99997·ΔT_s in both
/// directions, while at 10 rpm (s = 7) it has fallen away to nothing.
#[test]
fn stiction_adds_torque_at_low_speed_only() {
    let (mut rig, _d) = short_rig();
    rig.travel = 20.0 * DEG; // 3.3 s per stroke at 1 rpm
    let m = with(
        &rig,
        &[("stiction.column", 0.3), ("stiction.stribeck_speed", 0.15)],
    );
    let cases = [
        (&rig.model, case(100.0, 1.0)),
        (&m, case(100.0, 1.0)),
        (&rig.model, case(100.0, 10.0)),
        (&m, case(100.0, 10.0)),
    ];
    let r: Vec<RunResult> = cases
        .par_iter()
        .map(|(m, c)| rig.run_with(m, *c, &rig.solver).unwrap())
        .collect();
    let s: f64 = 1.0 * RPM / 0.15;
    let expected = 0.3 * (2.0 * E).sqrt() * s * (-s * s).exp();
    for (k, rpm) in [(0, 1.0), (2, 10.0)] {
        let (a, b) = (&r[k], &r[k + 1]);
        let (dcw, dccw) = (b.torque_cw - a.torque_cw, b.torque_ccw - a.torque_ccw);
        println!("stiction at {rpm} rpm: ΔCW {dcw:+.4}, ΔCCW {dccw:+.4} N·m (peak {expected:.4})");
        if rpm == 1.0 {
            assert!(
                close(dcw, expected, 0.1) && close(dccw, expected, 0.1),
                "{dcw} {dccw}"
            );
        } else {
            let tail = 0.3 * (2.0 * E).sqrt() * (7.0 * s) * (-49.0 * s * s).exp();
            assert!(
                dcw.abs() < 0.01 && dccw.abs() < 0.01 && tail < 1e-9,
                "{dcw} {dccw} {tail}"
            );
        }
    }
}

/// Backlash leaves a flat spot at reversal: over the start of the second stroke the column
/// turns b further than the gear (measured by the orbit's displaced volume). Needs the gear
/// speed fed with the lag's rate, `w_gear = (w_s - fx.cardan_lag_rate) / ratio` in
/// `System::rhs_with` (system.rs, not owned by the effects library); measured with that line:
/// 0.525° extra lost motion for b = 0.5°, 1.003° for b = 1°, volume balance 1e-6.
#[test]
fn backlash_adds_its_width_of_lost_motion_at_reversal() {
    let (rig, _d) = short_rig();
    let c = case(100.0, 10.0);
    let lost = |r: &RunResult| {
        let p = &r.system.profile;
        let ka = r
            .times
            .iter()
            .position(|t| *t >= p.stroke_end(0) - 0.01)
            .unwrap();
        let kb = r
            .times
            .iter()
            .position(|t| *t >= p.averaging_window(1).0)
            .unwrap();
        let column = r.states[kb][idx::COLUMN_ANGLE] - r.states[ka][idx::COLUMN_ANGLE];
        let volume = r.states[kb][r.system.q_orbit_out] - r.states[ka][r.system.q_orbit_out];
        column - (volume / r.system.model.displacement() * TAU).abs()
    };
    let m = with(&rig, &[("backlash.width", 1.0 * DEG)]);
    let (base, play) = rayon::join(
        || rig.run(c).unwrap(),
        || rig.run_with(&m, c, &rig.solver).unwrap(),
    );
    let extra = (lost(&play) - lost(&base)) / DEG;
    println!("backlash 1°: {extra:.4}° more lost motion");
    assert!(close(extra, 1.0, 0.1), "{extra}");
    assert!(play.balance_error.abs() < 1e-4, "{}", play.balance_error);
}

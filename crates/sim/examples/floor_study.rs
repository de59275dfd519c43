//! The noise floor of model against measurement: the true model on its own
//! synthetic campaign (quick spec of tests/measurement_hidden.rs), with the truth's internal
//! states kept, so the model's torque error can be split into noise, model mismatch and
//! components.
//!
//! ```sh
//! cargo run --release -p hydrosteer-sim --example floor_study -- [key=value ...]
//! ```
//! keys: angle_noise (deg), torque_noise (N·m), fa (angle smoother Hz), ft (torque low-pass
//! Hz), torque = lp (the whole torque low-passed, as before) | once (J·α of the smoothed motion
//! kept out of the low-pass, as simulate.rs now) | none, orbit / truth_orbit = chamber | mean
//! (model / truth), truth_rtol, model_rtol, dump = DIR (per-sample CSVs), seed, effects = a,b
//! (default: the one the seed draws, as the floor test), imprint = N (magnitudes raised to a
//! torque imprint of N torque noises, as the hidden-effect tests: `detectable_effects`). Prints the
//! torque RMS per phase as `vs measured/vs clean truth`, and checks that the shipped
//! `simulate_run` on the same data gives the `once` variant.

use std::collections::BTreeMap;

use hydrosteer_sim::components::pressure_valve::PressureValve;
use hydrosteer_sim::measurement::command::{Smoothing, command, low_pass, smooth};
use hydrosteer_sim::measurement::regime::classify;
use hydrosteer_sim::measurement::synthetic_campaign::{
    Rng, Spec, detectable_effects, hidden_effects, library,
};
use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::profile::Profile;
use hydrosteer_sim::rig::{Case, Rig};
use hydrosteer_sim::solver::integrate;
use hydrosteer_sim::system::{ColumnDrive, RigLoad, System, idx};

struct Opts {
    angle_noise: f64,
    torque_noise: f64,
    fa: f64,
    ft: f64,
    torque: String,
    orbit: String,
    truth_orbit: String,
    truth_rtol: f64,
    model_rtol: f64,
    dump: Option<String>,
    seed: u64,
    effects: Vec<String>,
    imprint: Option<f64>,
}

/// Column-side torque components at a state: spring, pin, spool–sleeve friction, column
/// friction, effects' column-side torques.
fn components(sys: &System, th_c: f64, w_c: f64, x: &[f64]) -> [f64; 4] {
    let m = &sys.model;
    let delta = th_c - x[idx::SLEEVE_ANGLE];
    let rate = w_c - x[idx::SLEEVE_SPEED];
    [
        m.spring.torque(delta),
        m.pin.torque(delta, rate),
        m.spool_sleeve_friction.torque(rate),
        m.column_friction.torque(w_c),
    ]
}

fn rms(v: impl Iterator<Item = f64>) -> (f64, usize) {
    let (mut s, mut n) = (0.0, 0);
    for x in v {
        s += x * x;
        n += 1;
    }
    ((s / n.max(1) as f64).sqrt(), n)
}

fn main() {
    let mut o = Opts {
        angle_noise: 0.001,
        torque_noise: 0.01,
        fa: 35.0,
        ft: 35.0,
        torque: "lp".into(),
        orbit: "chamber".into(),
        truth_orbit: "chamber".into(),
        truth_rtol: 1e-3,
        model_rtol: 1e-4,
        dump: None,
        seed: 20261213,
        effects: Vec::new(),
        imprint: None,
    };
    for a in std::env::args().skip(1) {
        let (k, v) = a.split_once('=').expect("key=value");
        match k {
            "angle_noise" => o.angle_noise = v.parse().unwrap(),
            "torque_noise" => o.torque_noise = v.parse().unwrap(),
            "fa" => o.fa = v.parse().unwrap(),
            "ft" => o.ft = v.parse().unwrap(),
            "torque" => o.torque = v.into(),
            "orbit" => o.orbit = v.into(),
            "truth_orbit" => o.truth_orbit = v.into(),
            "truth_rtol" => o.truth_rtol = v.parse().unwrap(),
            "model_rtol" => o.model_rtol = v.parse().unwrap(),
            "dump" => o.dump = Some(v.into()),
            "seed" => o.seed = v.parse().unwrap(),
            "effects" => o.effects = v.split(',').map(String::from).collect(),
            "imprint" => o.imprint = Some(v.parse().unwrap()),
            _ => panic!("unknown key {k}"),
        }
    }
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let rig = Rig::load(&repo.join("sim/rig/table1.toml")).unwrap();
    let lib = library();
    let effects: Vec<&str> = if o.effects.is_empty() {
        vec![lib[(o.seed % lib.len() as u64) as usize]]
    } else {
        o.effects.iter().map(String::as_str).collect()
    };
    let mut spec = Spec::short(o.seed);
    spec.speeds.truncate(1);
    let (mut truth, set) = match o.imprint {
        Some(noises) => {
            let d = detectable_effects(
                &rig,
                &rig.model,
                &effects,
                o.seed,
                &spec,
                noises * spec.noise.torque_nm,
            )
            .unwrap();
            eprintln!("imprint {:.4} N·m", d.imprint_nm);
            (d.truth, d.values)
        }
        None => hidden_effects(&rig.model, &effects, o.seed).unwrap(),
    };
    if o.truth_orbit == "mean" {
        truth.set_orbit_model(OrbitModel::MeanValue);
    }
    eprintln!("hidden {set:?}");
    let mut model: Model = truth.clone();
    if o.orbit == "mean" {
        model.set_orbit_model(OrbitModel::MeanValue);
    }
    // per phase: (Σ err² vs measured, Σ err² vs clean, n)
    let mut acc: BTreeMap<String, (f64, f64, usize)> = BTreeMap::new();
    let t_cpu = std::time::Instant::now();
    for (k, &relief) in spec.reliefs.iter().enumerate() {
        let case = Case {
            relief,
            speed: spec.speeds[0],
        };
        // ---- truth, as synthetic_campaign::generate
        let mut tsys = rig.system(&truth, case).unwrap();
        tsys.profile = Profile::rig(case.speed, spec.travel, spec.hold, spec.blend);
        let t_end = tsys.profile.duration();
        let dt = 1.0 / spec.sample_rate;
        let n = (t_end / dt).floor() as usize + 1;
        let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let mut solver = rig.solver;
        solver.rtol = o.truth_rtol;
        let t_truth = std::time::Instant::now();
        let (tstates, tstats) = integrate(
            &tsys,
            &tsys.initial_state(),
            &tsys.profile.breakpoints(),
            &times,
            &solver,
        )
        .unwrap();
        eprintln!(
            "truth {:.0} bar: {:.3} s, {} steps",
            relief / 1e5,
            t_truth.elapsed().as_secs_f64(),
            tstats.steps
        );
        let mut rng = Rng::new(o.seed.wrapping_mul(1000).wrapping_add(k as u64));
        let mut ang_clean = Vec::new();
        let mut tq_clean = Vec::new();
        let mut alpha_true = Vec::new();
        let mut comp_true = Vec::new();
        let mut ang_meas = Vec::new();
        let mut tq_meas = Vec::new();
        for (t, x) in times.iter().zip(&tstates) {
            let d = tsys.diagnostics(x, *t);
            let mut dx = vec![0.0; tsys.n];
            tsys.rhs_f64(x, *t, &mut dx);
            ang_clean.push(x[idx::COLUMN_ANGLE].to_degrees());
            tq_clean.push(d.driver_torque);
            alpha_true.push(dx[idx::COLUMN_SPEED]);
            comp_true.push(components(
                &tsys,
                x[idx::COLUMN_ANGLE],
                x[idx::COLUMN_SPEED],
                x,
            ));
            // same draw order as generate: angle then torque (then pressures, not used here)
            let ga = rng.gauss();
            let gt = rng.gauss();
            for _ in 0..4 {
                rng.gauss();
            }
            // rounded as the campaign's CSV (6 decimals)
            let r6 = |v: f64| (v * 1e6).round() / 1e6;
            ang_meas.push(r6(x[idx::COLUMN_ANGLE].to_degrees() + o.angle_noise * ga));
            tq_meas.push(r6(d.driver_torque + o.torque_noise * gt));
        }
        if o.angle_noise == 0.001 && o.torque_noise == 0.01 {
            // the library's generator on the same case, for a check: the whole spec, so that
            // this run keeps its index k and with it the generator's noise draw (a spec of this
            // relief alone would draw run 0's noise, a difference of √2 × the noise that is not
            // the integration's)
            use hydrosteer_sim::measurement::channel::Channel;
            let g = hydrosteer_sim::measurement::synthetic_campaign::generate(
                &rig, &truth, &spec, None,
            )
            .unwrap();
            let ga = g[k].data.get(Channel::SwAngle).unwrap();
            let gt = g[k].data.get(Channel::SwTorque).unwrap();
            let (da, _) = rms(ga.iter().zip(&ang_meas).map(|(a, b)| a - b));
            let (dt_, _) = rms(gt.iter().zip(&tq_meas).map(|(a, b)| a - b));
            eprintln!("generate vs this: angle {da:.2e} deg, torque {dt_:.2e} N·m");
        }
        // ---- model side, as simulate::simulate_run with variants
        let (profile, smoothed) = command(&times, &ang_meas, Smoothing { cutoff: o.fa });
        let valve = |cracking| PressureValve {
            cracking,
            gain: rig.relief_gain,
            width: rig.relief_width,
        };
        let mut msys = System::new(
            model.clone(),
            RigLoad {
                relief_l: valve(relief),
                relief_r: valve(relief),
            },
            profile,
        )
        .unwrap();
        msys.drive = ColumnDrive::Prescribed;
        let mut x0 = msys.initial_state();
        x0[idx::COLUMN_ANGLE] = smoothed[0].0;
        x0[idx::SLEEVE_ANGLE] = smoothed[0].0;
        x0[idx::SLEEVE_ANGLE] -= msys.centring_neutral(&x0);
        x0[idx::COLUMN_SPEED] = smoothed[0].1;
        x0[idx::SLEEVE_SPEED] = smoothed[0].1;
        let mut msolver = rig.solver;
        msolver.rtol = o.model_rtol;
        let (mstates, _) = integrate(&msys, &x0, &[t_end], &times, &msolver).unwrap();
        let mut tq_raw = Vec::new();
        let mut j_alpha = Vec::new();
        let mut comp_model = Vec::new();
        for (t, x) in times.iter().zip(&mstates) {
            let d = msys.diagnostics(x, *t);
            tq_raw.push(d.driver_torque);
            j_alpha.push(msys.model.column.inertia * msys.command_acceleration(*t));
            let cmd = msys.command(*t);
            comp_model.push(components(&msys, cmd.0, cmd.1, x));
        }
        let sm_t = Smoothing { cutoff: o.ft };
        let tq_model: Vec<f64> = match o.torque.as_str() {
            "none" => tq_raw.clone(),
            "lp" => low_pass(&times, &tq_raw, sm_t),
            "once" => {
                let rest: Vec<f64> = tq_raw.iter().zip(&j_alpha).map(|(a, b)| a - b).collect();
                low_pass(&times, &rest, sm_t)
                    .iter()
                    .zip(&j_alpha)
                    .map(|(a, b)| a + b)
                    .collect()
            }
            other => panic!("torque={other}"),
        };
        {
            // the shipped path (simulate::simulate_run) on the same data, for a check
            use hydrosteer_sim::measurement::campaign::Run;
            use hydrosteer_sim::measurement::channel::Channel;
            use hydrosteer_sim::measurement::time_series::TimeSeries;
            let mut ch = BTreeMap::new();
            ch.insert(Channel::SwAngle, ang_meas.clone());
            ch.insert(Channel::SwTorque, tq_meas.clone());
            let run = Run {
                name: "x".into(),
                data: TimeSeries {
                    path: "x".into(),
                    time: times.clone(),
                    channels: ch,
                    masked: Vec::new(),
                },
                setup: hydrosteer_sim::measurement::campaign::Setup::Rig { relief },
                supply_flow: None,
                oil_temperature: None,
                held_out: false,
            };
            let mut rig2 = rig.clone();
            rig2.solver.rtol = o.model_rtol;
            let all: Vec<usize> = (0..n).collect();
            let sim =
                hydrosteer_sim::measurement::simulate::simulate_run(&rig2, &model, &run, &all)
                    .unwrap();
            let tq = &sim.channels[&Channel::SwTorque];
            let (r1, _) = rms(tq.iter().zip(&tq_meas).map(|(a, b)| a - b));
            let (r2, _) = rms(tq.iter().zip(&tq_model).map(|(a, b)| a - b));
            eprintln!(
                "relief {:.0} bar: simulate_run vs measured {r1:.4}, vs this variant {r2:.5}",
                relief / 1e5
            );
        }
        let reg = classify(&smooth(&times, &ang_meas, Smoothing::default()));
        for i in 0..n {
            let e_m = tq_model[i] - tq_meas[i];
            let e_c = tq_model[i] - tq_clean[i];
            for key in ["all".to_string(), format!("{:?}", reg[i].1)] {
                let a = acc.entry(key).or_default();
                a.0 += e_m * e_m;
                a.1 += e_c * e_c;
                a.2 += 1;
            }
        }
        if let Some(dir) = &o.dump {
            std::fs::create_dir_all(dir).unwrap();
            let mut s = String::from(
                "t,phase,ang_clean,ang_meas,ang_smooth,w_true,w_smooth,alpha_true,alpha_model,tq_clean,tq_meas,tq_raw,tq_model,spring_t,pin_t,ss_t,col_t,spring_m,pin_m,ss_m,col_m,sleeve_t,sleeve_m,dsl_t,dsl_m,pP_t,pLS_t,pL_t,pR_t,pP_m,pLS_m,pL_m,pR_m\n",
            );
            for i in 0..n {
                let ct = comp_true[i];
                let cm = comp_model[i];
                s.push_str(&format!(
                    "{:.4},{:?},{:.9},{:.9},{:.9},{:.9},{:.9},{:.6},{:.6},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.7},{:.9},{:.9},{:.9},{:.9},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
                    times[i],
                    reg[i].1,
                    ang_clean[i],
                    ang_meas[i],
                    smoothed[i].0.to_degrees(),
                    tstates[i][idx::COLUMN_SPEED],
                    smoothed[i].1,
                    alpha_true[i],
                    j_alpha[i] / msys.model.column.inertia,
                    tq_clean[i],
                    tq_meas[i],
                    tq_raw[i],
                    tq_model[i],
                    ct[0],
                    ct[1],
                    ct[2],
                    ct[3],
                    cm[0],
                    cm[1],
                    cm[2],
                    cm[3],
                    tstates[i][idx::SLEEVE_ANGLE],
                    mstates[i][idx::SLEEVE_ANGLE],
                    tstates[i][idx::SLEEVE_SPEED],
                    mstates[i][idx::SLEEVE_SPEED],
                    tstates[i][idx::PRESSURES] / 1e5,
                    tstates[i][idx::PRESSURES + 1] / 1e5,
                    tstates[i][idx::PRESSURES + 4] / 1e5,
                    tstates[i][idx::PRESSURES + 5] / 1e5,
                    mstates[i][idx::PRESSURES] / 1e5,
                    mstates[i][idx::PRESSURES + 1] / 1e5,
                    mstates[i][idx::PRESSURES + 4] / 1e5,
                    mstates[i][idx::PRESSURES + 5] / 1e5,
                ));
            }
            std::fs::write(format!("{dir}/r{:.0}.csv", relief / 1e5), s).unwrap();
        }
    }
    let mut line = format!(
        "an={} tn={} fa={} ft={} torque={} orbit={}/{} rtol t/m={}/{}:",
        o.angle_noise,
        o.torque_noise,
        o.fa,
        o.ft,
        o.torque,
        o.orbit,
        o.truth_orbit,
        o.truth_rtol,
        o.model_rtol
    );
    for (k, (sm, sc, n)) in &acc {
        line.push_str(&format!(
            " {k} {:.4}/{:.4}",
            (sm / *n as f64).sqrt(),
            (sc / *n as f64).sqrt()
        ));
    }
    println!("{line}  [{:.1} s]", t_cpu.elapsed().as_secs_f64());
}

//! Write a synthetic time-series campaign: the short-stroke rig runs of
//! `sim/campaigns/short_rig.toml` (50 and 150 bar, 10 rpm, 90° each way, 500 Hz, noise)
//! simulated by the baseline with hidden effects whose magnitudes come from a seed.
//!
//! ```sh
//! cargo run --release -p hydrosteer-sim --example synthetic_campaign -- \
//!     sim/campaigns/synthetic 42 spring_asymmetry [more effects...]
//! ```
//! The truth (effect parameters) is printed, not written into the campaign. With
//! `--setpoint`, each rig run also logs the rig motor's set point (`sw_setpoint_deg`), which
//! then drives the model through its actuator (docs/measurement.md); the shipped
//! `sim/campaigns/setpoint` is
//!
//! ```sh
//! cargo run --release -p hydrosteer-sim --example synthetic_campaign -- \
//!     sim/campaigns/setpoint 7 pressure_friction --setpoint
//! ```
//!
//! With `--road`, a road campaign instead: the shipped tractor (sim/models/tractor.toml) with
//! the hidden effects in its steering unit, under its PID driver, on the paper's 75° / 0.2 Hz
//! sine at 30 km/h faded in over 0.5 s, 10.5 s (two cycles), 200 Hz, measuring the
//! steering-wheel angle and torque, the road-wheel angle and p_LS, p_L, p_R:
//!
//! ```sh
//! cargo run --release -p hydrosteer-sim --example synthetic_campaign -- \
//!     sim/campaigns/road 7 spring_asymmetry --road
//! ```

use std::path::Path;

use hydrosteer_sim::measurement::synthetic_campaign::{
    Spec, generate, hidden_effects, write_campaign,
};
use hydrosteer_sim::rig::Rig;

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let road = args.iter().any(|a| a == "--road");
    let setpoint = args.iter().any(|a| a == "--setpoint");
    args.retain(|a| a != "--road" && a != "--setpoint");
    if args.len() < 2 {
        eprintln!("usage: synthetic_campaign OUT_DIR SEED [EFFECT...] [--road | --setpoint]");
        std::process::exit(2);
    }
    let out = Path::new(&args[0]);
    let seed: u64 = args[1].parse().unwrap_or_else(|_| {
        eprintln!(
            "synthetic_campaign: seed `{}` is not a whole number",
            args[1]
        );
        std::process::exit(2)
    });
    let effects: Vec<&str> = args[2..].iter().map(String::as_str).collect();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let rig_path = repo.join("sim/campaigns/short_rig.toml");
    if road {
        if let Err(e) = road_campaign(&repo, out, seed, &effects) {
            eprintln!("synthetic_campaign: {e}");
            std::process::exit(1);
        }
        return;
    }
    let run = || -> Result<(), String> {
        let rig = Rig::load(&rig_path).map_err(|e| e.to_string())?;
        let (truth, set) = hidden_effects(&rig.model, &effects, seed)?;
        let mut spec = Spec::short(seed);
        spec.speeds.truncate(1);
        if setpoint {
            spec.channels
                .push(hydrosteer_sim::measurement::channel::Channel::SwSetpoint);
        }
        let runs = generate(&rig, &truth, &spec, None).map_err(|e| e.to_string())?;
        std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
        let rig_rel = pathdiff(&rig_path, out);
        let path = write_campaign(
            out,
            &rig_rel,
            &runs,
            &format!(
                "synthetic: short-stroke rig, hidden effects from seed {seed}{}",
                if setpoint {
                    ", the rig motor's set point logged"
                } else {
                    ""
                }
            ),
            &[],
        )
        .map_err(|e| e.to_string())?;
        println!("wrote {}; hidden: {set:?}", path.display());
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("synthetic_campaign: {e}");
        std::process::exit(1);
    }
}

/// The road campaign of the module doc.
fn road_campaign(repo: &Path, out: &Path, seed: u64, effects: &[&str]) -> Result<(), String> {
    use hydrosteer_sim::measurement::channel::{Channel, Node};
    use hydrosteer_sim::measurement::synthetic_campaign::{
        Noise, RoadRun, generate_road, write_road_campaign,
    };
    use hydrosteer_sim::model::Model;
    use hydrosteer_sim::vehicle::config::TractorConfig;
    use hydrosteer_sim::vehicle::manoeuvre::{DEFAULT_ENGINE_SPEED, Manoeuvre, WheelCommand};
    let tractor_path = repo.join("sim/models/tractor.toml");
    let tractor = TractorConfig::load(&tractor_path).map_err(|e| e.to_string())?;
    let model = Model::load(&tractor.base).map_err(|e| e.to_string())?;
    let (truth, set) = hidden_effects(&model, effects, seed)?;
    let manoeuvre = Manoeuvre {
        path: out.join("campaign.toml"),
        description: "75 deg sine at 0.2 Hz, faded in over 0.5 s, 30 km/h".into(),
        speed: 30.0 / 3.6,
        duration: 10.5,
        engine_speed: DEFAULT_ENGINE_SPEED,
        supply_off: false,
        tractor: Some(tractor_path.clone()),
        wheel: WheelCommand::Sine {
            amplitude: 75f64.to_radians(),
            omega: std::f64::consts::TAU * 0.2,
            phase: 0.0,
            offset: 0.0,
            fade_in: 0.5,
        },
    };
    let channels = [
        Channel::SwTorque,
        Channel::WheelAngle,
        // not P: at neutral the closed-centre P node holds whatever pressure the priority
        // valve left in it, and the angle-driven model traps a different one (the true
        // model's own P differed by 21 bar RMS on this run)
        Channel::Pressure(Node::LS),
        Channel::Pressure(Node::L),
        Channel::Pressure(Node::R),
    ];
    let noise = Noise::default();
    let data = generate_road(&truth, &tractor, &manoeuvre, &channels, 5e-3, noise, seed)
        .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
    let path = write_road_campaign(
        out,
        &pathdiff(&tractor_path, out),
        &[RoadRun {
            name: "sine_30kmh".into(),
            speed: manoeuvre.speed,
            engine_speed: manoeuvre.engine_speed,
            data,
        }],
        noise.torque_nm,
        &format!("synthetic road run: the tractor's 75 deg sine at 30 km/h, hidden effects from seed {seed}"),
    )
    .map_err(|e| e.to_string())?;
    println!("wrote {}; hidden: {set:?}", path.display());
    Ok(())
}

/// `target` relative to folder `from`.
fn pathdiff(target: &Path, from: &Path) -> std::path::PathBuf {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (t, f) = (abs(target), abs(from));
    let tc: Vec<_> = t.components().collect();
    let fc: Vec<_> = f.components().collect();
    let common = tc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    let mut out = std::path::PathBuf::new();
    for _ in common..fc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    out
}

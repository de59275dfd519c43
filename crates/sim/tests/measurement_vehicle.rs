//! Vehicle runs in a campaign: a road run's measured steering-wheel angle drives the tractor
//! model (the campaign's `tractor`, the compared model as its steering unit) and its torque,
//! pressures and road-wheel angle are compared with what was measured. The "measurement" here
//! is the tractor itself under its PID driver (`steer run`'s), so the model it is compared
//! with differs from it only in how the column is driven; more column friction must then show.
//! A hidden spring asymmetry in a noisy road run is named and fitted. Bad input: a vehicle run without the campaign's tractor, with a rig relief, without its
//! speed; a road-wheel angle on a rig run.

mod common;

use std::path::Path;

use hydrosteer_sim::measurement::campaign::{Campaign, Setup};
use hydrosteer_sim::measurement::channel::Channel;
use hydrosteer_sim::measurement::channel::Node;
use hydrosteer_sim::measurement::compare::compare;
use hydrosteer_sim::measurement::diagnose::{DiagnoseOptions, diagnose};
use hydrosteer_sim::measurement::fit::{FitOptions, fit};
use hydrosteer_sim::measurement::synthetic_campaign::{
    Noise, RoadRun, generate_road, write_road_campaign,
};
use hydrosteer_sim::model::Model;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;

/// A road run of the shipped tractor (its steering unit `truth`) under its PID driver: the
/// 75° / 0.2 Hz sine faded in over 0.5 s at 30 km/h for `duration_s`, sampled every 5 ms,
/// with torque, road-wheel angle, p_L, p_R and valve angle, from `from_s` on, with `noise`
/// (`None`: noise-free), as a campaign (torque noise stated as 0.01 N·m).
fn road_campaign_of(
    dir: &Path,
    truth: &Model,
    duration_s: f64,
    from_s: f64,
    noise: Option<Noise>,
) -> std::path::PathBuf {
    let m = dir.join("sine.toml");
    std::fs::write(
        &m,
        format!("description = \"75 deg sine at 0.2 Hz, 30 km/h\"\nspeed = \"30 km/h\"\nduration = \"{duration_s} s\"\n[wheel]\ntype = \"sine\"\namplitude = \"75 deg\"\nfrequency = \"0.2 Hz\"\nfade_in = \"0.5 s\"\n"),
    )
    .unwrap();
    let tractor_file = common::repo().join("sim/models/tractor.toml");
    let tractor = TractorConfig::load(&tractor_file).unwrap();
    let manoeuvre = Manoeuvre::load(&m).unwrap();
    let channels = [
        Channel::SwTorque,
        Channel::WheelAngle,
        Channel::Pressure(Node::L),
        Channel::Pressure(Node::R),
        Channel::ValveAngle,
    ];
    let mut data = generate_road(
        truth,
        &tractor,
        &manoeuvre,
        &channels,
        5e-3,
        noise.unwrap_or(Noise::NONE),
        20261224,
    )
    .unwrap();
    let first = data.time.partition_point(|t| *t < from_s - 1e-9);
    data.time.drain(..first);
    for v in data.channels.values_mut() {
        v.drain(..first);
    }
    let runs = [RoadRun {
        name: "sine_30kmh".into(),
        speed: manoeuvre.speed,
        engine_speed: manoeuvre.engine_speed,
        data,
    }];
    write_road_campaign(dir, &tractor_file, &runs, 0.01, "road run").unwrap()
}

/// [`road_campaign_of`] the shipped steering unit, 3 s, noise-free.
fn road_campaign(dir: &Path, from_s: f64) -> std::path::PathBuf {
    let tractor = TractorConfig::load(&common::repo().join("sim/models/tractor.toml")).unwrap();
    let model = Model::load(&tractor.base).unwrap();
    road_campaign_of(dir, &model, 3.0, from_s, None)
}

/// RMS of model − measured of `channel` in a comparison.
fn rms_of(c: &hydrosteer_sim::measurement::compare::Comparison, channel: Channel) -> f64 {
    c.errors
        .iter()
        .find(|e| e.channel == channel && e.group == "all")
        .map(|e| e.rms)
        .unwrap()
}

#[test]
fn a_road_run_is_driven_by_its_measured_angle_and_compared_on_the_tractor() {
    assert!(common::real_tables(), "areas/ tables missing (README)");
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::load(&road_campaign(dir.path(), 0.0)).unwrap();
    assert!(matches!(c.runs[0].setup, Setup::Vehicle { .. }));
    // no rig file: the default model is the tractor's steering unit
    assert!(c.rig.model.path.ends_with("baseline.toml"));
    let model = c.rig.model.clone();
    let same = compare(&c, &model).unwrap();
    let torque = rms_of(&same, Channel::SwTorque);
    let wheel = rms_of(&same, Channel::WheelAngle);
    let p_l = rms_of(
        &same,
        Channel::Pressure(hydrosteer_sim::measurement::channel::Node::L),
    );
    println!("same model: torque {torque:.4} N·m, wheel {wheel:.4} deg, p_L {p_l:.3} bar");
    // the model differs from the "measurement" only in the column's drive: the PID's torque
    // holds what the 35 Hz comparison band leaves out; the wheels follow the same oil
    // (measured 2026-12-24: 0.0096 N·m, 0.0002°, 0.023 bar)
    assert!(torque < 0.03, "torque RMS {torque} N·m (peak ≈ 1.4 N·m)");
    assert!(wheel < 0.01, "road-wheel angle RMS {wheel} deg");
    assert!(p_l < 0.2, "p_L RMS {p_l} bar");
    // the vehicle's regime is reported by its speed, not by a relief
    assert!(
        same.errors
            .iter()
            .any(|e| e.group == "vehicle speed" && e.value == "30 km/h"),
        "{:?}",
        same.errors
            .iter()
            .map(|e| (&e.group, &e.value))
            .collect::<Vec<_>>()
    );
    // 0.3 N·m more column Coulomb friction is seen in the torque, far above the drive's own
    // difference (with the measured angle driving the column it adds ±0.3 N·m wherever the
    // wheel turns)
    let mut heavier = model.clone();
    heavier.column_friction.coulomb += 0.3;
    heavier.column_friction.breakaway += 0.3;
    let other = compare(&c, &heavier).unwrap();
    let torque_heavier = rms_of(&other, Channel::SwTorque);
    println!("column friction + 0.3 N·m: torque {torque_heavier:.4} N·m");
    assert!(
        torque_heavier > 0.25 && torque_heavier > 3.0 * torque,
        "heavier column {torque_heavier} N·m against {torque} N·m"
    );
}

#[test]
fn a_road_run_that_starts_mid_turn_starts_with_the_wheels_where_they_were_measured() {
    assert!(common::real_tables(), "areas/ tables missing (README)");
    let dir = tempfile::tempdir().unwrap();
    let c = Campaign::load(&road_campaign(dir.path(), 1.5)).unwrap();
    let first = c.runs[0].data.get(Channel::WheelAngle).unwrap()[0];
    let cmp = compare(&c, &c.rig.model).unwrap();
    let wheel = rms_of(&cmp, Channel::WheelAngle);
    println!("from 1.5 s: wheels at {first:.3} deg, RMS {wheel:.4} deg");
    // the wheels are well into the turn at 1.5 s; started straight ahead, the model's would
    // stay that far off all along (the unit meters oil, not angle). Measured 2026-12-24:
    // 0.0074° with the wheels, the valve, the pressures and the steady turn taken from the
    // first sample; earlier, with the truth and the model at rtol 3e-4, 0.0072° so, 0.268°
    // without the valve and pressures, 0.111° with the wheels alone (no steady turn: the
    // tyres' slip angle is then the whole steer angle)
    assert!(first.abs() > 3.0, "{first} deg");
    assert!(wheel < 0.02, "road-wheel angle RMS {wheel} deg");
}

#[test]
fn a_hidden_spring_asymmetry_on_the_road_is_named_and_fitted() {
    assert!(common::real_tables(), "areas/ tables missing (README)");
    let dir = tempfile::tempdir().unwrap();
    let tractor = TractorConfig::load(&common::repo().join("sim/models/tractor.toml")).unwrap();
    let model = Model::load(&tractor.base).unwrap();
    let mut truth = model.clone();
    truth.effects.switch_on("spring_asymmetry").unwrap();
    truth
        .effects
        .set_parameter("spring_asymmetry.offset", 1.5f64.to_radians())
        .unwrap();
    let c = Campaign::load(&road_campaign_of(
        dir.path(),
        &truth,
        5.5,
        0.0,
        Some(Noise::default()),
    ))
    .unwrap();
    let floor = rms_of(&compare(&c, &truth).unwrap(), Channel::SwTorque);
    println!("the truth's own torque RMS: {floor:.4} N·m");
    let t = std::time::Instant::now();
    let d = diagnose(&c, &model, DiagnoseOptions::default()).unwrap();
    println!(
        "diagnose {:.1} s: {:?} ({}) {}",
        t.elapsed().as_secs_f64(),
        d.named,
        d.confidence.label(),
        d.statement
    );
    assert_eq!(d.rounds[0].candidates[0].name, "spring_asymmetry");
    assert_eq!(
        d.named.first().map(String::as_str),
        Some("spring_asymmetry")
    );
    let t = std::time::Instant::now();
    let f = fit(
        &c,
        &model,
        &["spring_asymmetry".to_string()],
        FitOptions::default(),
    )
    .unwrap();
    let before = compare(&c, &model).unwrap();
    let after = compare(&c, &f.model).unwrap();
    let (b, a) = (
        rms_of(&before, Channel::SwTorque),
        rms_of(&after, Channel::SwTorque),
    );
    let offset = f
        .model
        .effects
        .get("spring_asymmetry")
        .unwrap()
        .get(0)
        .to_degrees();
    println!(
        "fit {:.1} s: offset {offset:.3} deg (truth 1.5); torque RMS {b:.4} -> {a:.4} N·m ({:.1}x, {:.2}x the noise)",
        t.elapsed().as_secs_f64(),
        b / a,
        a / 0.01
    );
    // measured 2026-12-24: named first (medium, 94 %), offset 1.493–1.501°, 0.336 -> 0.018 to
    // 0.030 N·m (11–18×), the truth's own 0.0183–0.0185 N·m on these data. Where in that range
    // the fit ends depends on nothing physical: moving the wheels' start by 1e-18 rad (the
    // bisection's bracket) moved it from one end to the other, the residual being jagged in
    // the spring parameters at the model's tolerance. So the test holds the fit to the 5× cut
    // and the offset, not to the truth's own error.
    assert!(b / a >= 5.0, "torque RMS {b} -> {a} N·m");
    assert!((offset - 1.5).abs() < 0.05, "offset {offset} deg");
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn load_error(dir: &Path, campaign: &str) -> String {
    Campaign::load(&write(dir, "c.toml", campaign))
        .unwrap_err()
        .to_string()
}

#[test]
fn vehicle_runs_and_road_channels_are_checked_on_loading() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tractor = common::repo().join("sim/models/tractor.toml");
    let rig = common::repo().join("sim/rig/table1.toml");
    write(
        d,
        "road.csv",
        "time_s,sw_angle_deg,sw_torque_Nm,wheel_angle_deg\n0,0,0,0\n0.01,0.1,0.1,0\n0.02,0.2,0.1,0\n",
    );
    let run = "[[run]]\nname = \"a\"\ncsv = \"road.csv\"\n";
    // no tractor
    let e = load_error(
        d,
        &format!(
            "rig = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
            rig.display()
        ),
    );
    assert!(e.contains("run[0].setup") && e.contains("tractor ="), "{e}");
    // a rig relief on a vehicle run
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\nrelief = \"100 bar\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("run[0].relief") && e.contains("no rig relief"),
        "{e}"
    );
    // no speed
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("run[0].vehicle_speed") && e.contains("missing"),
        "{e}"
    );
    // a speed in the wrong unit
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 bar\"\n",
            tractor.display()
        ),
    );
    assert!(e.contains("run[0].vehicle_speed"), "{e}");
    // a speed beyond the manoeuvres' range, with the range in the unit it was written in
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"100 km/h\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("run[0].vehicle_speed")
            && e.contains("out of bounds")
            && e.contains("allowed 1.8 km/h to 72 km/h"),
        "{e}"
    );
    // a rig run in a campaign without a rig file
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}relief = \"100 bar\"\n",
            tractor.display()
        ),
    );
    assert!(e.contains("run[0].setup") && e.contains("rig ="), "{e}");
    // neither rig nor tractor
    let e = load_error(d, &format!("{run}relief = \"100 bar\"\n"));
    assert!(e.contains("rig") && e.contains("missing"), "{e}");
    // a road-wheel angle on a rig run
    let e = load_error(
        d,
        &format!("rig = \"{}\"\n{run}relief = \"100 bar\"\n", rig.display()),
    );
    assert!(
        e.contains("road.csv") && e.contains("wheel_angle_deg") && e.contains("no road wheels"),
        "{e}"
    );
    // a rig flow on a vehicle run
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\nsupply_flow = \"20 L/min\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("run[0].supply_flow") && e.contains("LS pump"),
        "{e}"
    );
    // a run too short to estimate a channel's noise, which the campaign does not state
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("noise") && e.contains("sw_torque_Nm") && e.contains("state it"),
        "{e}"
    );
    // a rig-run key without setup in a campaign of the tractor only: the hint says both
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}vehicle_speed = \"30 km/h\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("rig =") && e.contains("setup = \"vehicle\""),
        "{e}"
    );
    // a vehicle key on a rig run
    let e = load_error(
        d,
        &format!(
            "rig = \"{}\"\n{run}relief = \"100 bar\"\nvehicle_speed = \"30 km/h\"\n",
            rig.display()
        ),
    );
    assert!(e.contains("run[0].vehicle_speed"), "{e}");
    // a rig motor's set point on a vehicle run
    write(
        d,
        "road.csv",
        "time_s,sw_angle_deg,sw_setpoint_deg,sw_torque_Nm\n0,0,0,0\n0.01,0.1,0.1,0.1\n0.02,0.2,0.2,0.1\n",
    );
    let e = load_error(
        d,
        &format!(
            "tractor = \"{}\"\n{run}setup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
            tractor.display()
        ),
    );
    assert!(
        e.contains("road.csv") && e.contains("sw_setpoint_deg") && e.contains("vehicle run"),
        "{e}"
    );
}

/// The shipped road run with its first sample's road-wheel angle (the last column) replaced
/// by `cell`, as a campaign in `dir`.
fn road_with_first_wheel(dir: &Path, cell: &str) -> std::path::PathBuf {
    let csv =
        std::fs::read_to_string(common::repo().join("sim/campaigns/road/runs/sine_30kmh.csv"))
            .unwrap();
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    assert!(lines[0].ends_with(",wheel_angle_deg"), "{}", lines[0]);
    let (head, _) = lines[1].rsplit_once(',').unwrap();
    lines[1] = format!("{head},{cell}");
    std::fs::write(dir.join("road.csv"), lines.join("\n") + "\n").unwrap();
    let c = dir.join("road.toml");
    std::fs::write(
        &c,
        format!(
            "tractor = \"{}\"\nmissing = \"mask\"\n[[run]]\nname = \"a\"\ncsv = \"road.csv\"\nsetup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
            common::repo().join("sim/models/tractor.toml").display()
        ),
    )
    .unwrap();
    c
}

#[test]
fn a_road_run_must_start_with_a_wheel_angle_the_tractor_can_reach() {
    assert!(common::real_tables(), "areas/ tables missing (README)");
    let dir = tempfile::tempdir().unwrap();
    for (cell, want) in [
        ("60", "beyond the tractor's locks"),
        ("-60", "beyond the tractor's locks"),
        ("", "wheel_angle_deg is masked"),
    ] {
        let c = Campaign::load(&road_with_first_wheel(dir.path(), cell)).unwrap();
        let e = match compare(&c, &c.rig.model) {
            Ok(_) => panic!("first wheel angle {cell:?} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("road.csv") && e.contains("row 1") && e.contains(want),
            "{cell:?}: {e}"
        );
    }
}

/// A road run without `wheel_angle_deg` starts the model's wheels straight ahead: the
/// campaign says so, naming the run and its file, since no other channel tells whether the
/// record began in a turn; with the channel nothing is said, and a rig run never warns.
#[test]
fn a_road_run_without_the_wheel_angle_is_warned_of() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let tractor = common::repo().join("sim/models/tractor.toml");
    let rig = common::repo().join("sim/rig/table1.toml");
    let rows = "0,0,0,0\n0.01,0.1,0.1,0\n0.02,0.2,0.1,0\n0.03,0.3,0.1,0\n";
    write(
        d,
        "with.csv",
        &format!("time_s,sw_angle_deg,sw_torque_Nm,wheel_angle_deg\n{rows}"),
    );
    write(
        d,
        "without.csv",
        &format!("time_s,sw_angle_deg,sw_torque_Nm,p_L_bar\n{rows}"),
    );
    let vehicle = |name: &str, csv: &str| {
        format!(
            "[[run]]\nname = \"{name}\"\ncsv = \"{csv}\"\nsetup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n"
        )
    };
    let c = Campaign::load(&write(
        d,
        "c.toml",
        &format!(
            "rig = \"{}\"\ntractor = \"{}\"\n[noise]\nsw_torque_Nm = \"0.01 N·m\"\np_L_bar = \"0.2 bar\"\nwheel_angle_deg = \"0.02 deg\"\n{}{}[[run]]\nname = \"on_the_rig\"\ncsv = \"without.csv\"\nrelief = \"100 bar\"\n",
            rig.display(),
            tractor.display(),
            vehicle("turned", "with.csv"),
            vehicle("unknown", "without.csv")
        ),
    ))
    .unwrap();
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    let w = &c.warnings[0];
    assert!(
        w.contains("run \"unknown\"")
            && w.contains("without.csv")
            && w.contains("no wheel_angle_deg")
            && w.contains("straight ahead"),
        "{w}"
    );
}

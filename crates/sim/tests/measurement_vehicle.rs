//! Vehicle runs in a campaign: a road run's measured steering-wheel angle drives the tractor
//! model (the campaign's `tractor`, the compared model as its steering unit) and its torque,
//! pressures and road-wheel angle are compared with what was measured. The "measurement" here
//! is the tractor itself under its PID driver (`steer run`'s), so the model it is compared
//! with differs from it only in how the column is driven; more column friction must then show.
//! Bad input: a vehicle run without the campaign's tractor, with a rig relief, without its
//! speed; a road-wheel angle on a rig run.

mod common;

use std::path::Path;

use hydrosteer_sim::measurement::campaign::{Campaign, Setup};
use hydrosteer_sim::measurement::channel::Channel;
use hydrosteer_sim::measurement::compare::compare;
use hydrosteer_sim::model::Model;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::run_manoeuvre;

const COLUMNS: [&str; 6] = [
    "sw_angle_deg",
    "sw_torque_Nm",
    "wheel_mean_deg",
    "p_L_bar",
    "p_R_bar",
    "valve_angle_deg",
];

/// A 3 s road run of the shipped tractor under its PID driver, written as a campaign CSV from
/// `from_s` on (`wheel_mean_deg` as `wheel_angle_deg`), and the campaign file naming it.
fn road_campaign(dir: &Path, from_s: f64) -> std::path::PathBuf {
    let repo = common::repo();
    let m = dir.join("sine.toml");
    std::fs::write(
        &m,
        "description = \"75 deg sine at 0.2 Hz, 30 km/h, 3 s\"\nspeed = \"30 km/h\"\nduration = \"3 s\"\n[wheel]\ntype = \"sine\"\namplitude = \"75 deg\"\nfrequency = \"0.2 Hz\"\nfade_in = \"0.5 s\"\n",
    )
    .unwrap();
    let tractor_file = repo.join("sim/models/tractor.toml");
    let tractor = TractorConfig::load(&tractor_file).unwrap();
    let model = Model::load(&tractor.base).unwrap();
    let run = run_manoeuvre(&model, &tractor, &Manoeuvre::load(&m).unwrap()).unwrap();
    let cols: Vec<&[f64]> = std::iter::once("time_s")
        .chain(COLUMNS)
        .map(|c| run.column(c).unwrap())
        .collect();
    let mut csv = String::from(
        "time_s,sw_angle_deg,sw_torque_Nm,wheel_angle_deg,p_L_bar,p_R_bar,valve_angle_deg\n",
    );
    for k in (0..cols[0].len()).filter(|&k| cols[0][k] >= from_s - 1e-9) {
        let row: Vec<String> = cols.iter().map(|c| format!("{:.9}", c[k])).collect();
        csv += &row.join(",");
        csv += "\n";
    }
    std::fs::write(dir.join("road.csv"), csv).unwrap();
    let campaign = dir.join("road.toml");
    std::fs::write(
        &campaign,
        format!(
            "description = \"road run\"\ntractor = \"{}\"\n[noise]\nsw_torque_Nm = \"0.01 N·m\"\n[[run]]\nname = \"sine_30kmh\"\ncsv = \"road.csv\"\nsetup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
            tractor_file.display()
        ),
    )
    .unwrap();
    campaign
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
    // (measured 2026-12-24: 0.0113 N·m, 0.0008°, 0.080 bar)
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
    // 0.0072° with the wheels, the valve, the pressures and the steady turn taken from the
    // first sample; 0.268° without the valve and pressures, 0.111° with the wheels alone
    // (no steady turn: the tyres' slip angle is then the whole steer angle)
    assert!(first.abs() > 3.0, "{first} deg");
    assert!(wheel < 0.02, "road-wheel angle RMS {wheel} deg");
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
    // a vehicle key on a rig run
    let e = load_error(
        d,
        &format!(
            "rig = \"{}\"\n{run}relief = \"100 bar\"\nvehicle_speed = \"30 km/h\"\n",
            rig.display()
        ),
    );
    assert!(e.contains("run[0].vehicle_speed"), "{e}");
}

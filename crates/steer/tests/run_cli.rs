//! `steer run`: a manoeuvre end to end through the binary, and bad input (one clear message,
//! non-zero exit, nothing written).

mod common;

use std::path::Path;

use common::{repo, steer};

fn tables() -> bool {
    ["rotary_valve.csv", "orbit_60.csv", "orbit_185.csv"]
        .iter()
        .all(|f| repo().join("areas").join(f).is_file())
}

#[test]
fn step_manoeuvre_writes_series_summary_and_plots() {
    if !tables() {
        eprintln!("areas/ tables missing: skipped (run `steer synth-tables` or flowareas)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("step");
    let m = repo().join("sim/manoeuvres/step.toml");
    let o = steer(&[
        "run",
        m.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--baseline-peak",
        "1.2 N·m",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("peak torque"), "{stdout}");
    for f in [
        "timeseries.csv",
        "summary.json",
        "time.svg",
        "loop.svg",
        "loop_normalised.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // far from the locks: one loop panel
    let svg = std::fs::read_to_string(out.join("loop.svg")).unwrap();
    assert!(!svg.contains("clear of the locks"));
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "time_s",
        "sw_angle_deg",
        "sw_torque_Nm",
        "valve_angle_deg",
        "cyl1_x_mm",
        "cyl2_x_mm",
        "wheel_left_deg",
        "wheel_right_deg",
        "yaw_rate_deg_s",
        "lateral_accel_m_s2",
        "side_slip_deg",
        "aligning_moment_Nm",
        "p_P_bar",
        "p_LS_bar",
        "p_L_bar",
        "p_R_bar",
        "p_pump_bar",
        "q_pump_l_min",
        "priority_spool",
    ] {
        assert!(header.contains(&c), "column {c} missing: {header:?}");
    }
    // 5 s at 5 ms plus the start
    assert_eq!(csv.lines().count(), 1 + 1001);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let peak = summary["peak_torque_positive_Nm"].as_f64().unwrap();
    let norm = summary["normalised_peak"].as_f64().unwrap();
    assert!(peak > 0.5 && peak < 20.0, "{peak}");
    let neg = summary["peak_torque_negative_Nm"].as_f64().unwrap();
    assert!((norm - peak.max(-neg) / 1.2).abs() < 1e-9);
    assert!(
        summary["volume_balance"]["relative_error"]
            .as_f64()
            .unwrap()
            .abs()
            < 1e-2
    );
}

/// Run `steer run` with `args`, expect failure with one message containing `needle`, and no
/// output folder.
fn fails(args: &[&str], out: &Path, needle: &str) {
    let o = steer(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "succeeded: {args:?}");
    assert!(
        err.contains(needle),
        "{args:?}: stderr `{err}` lacks `{needle}`"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
}

#[test]
fn bad_input_is_one_clear_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = out.to_str().unwrap();
    // a manoeuvre that does not exist
    fails(
        &["run", "/nonexistent/m.toml", "--out", o],
        &out,
        "/nonexistent/m.toml",
    );
    // a value without its unit, named by key
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "speed = 30\nduration = \"1 s\"\n[wheel]\ntype = \"sine\"\namplitude = \"10 deg\"\nfrequency = \"1 Hz\"\n",
    )
    .unwrap();
    fails(&["run", bad.to_str().unwrap(), "--out", o], &out, "speed");
    // an unknown key
    std::fs::write(
        &bad,
        "speed = \"30 km/h\"\nduration = \"1 s\"\nwhat = 1\n[wheel]\ntype = \"sine\"\namplitude = \"10 deg\"\nfrequency = \"1 Hz\"\n",
    )
    .unwrap();
    fails(&["run", bad.to_str().unwrap(), "--out", o], &out, "what");
    // a good manoeuvre, but no tractor beside it
    let lone = dir.path().join("lone.toml");
    std::fs::copy(repo().join("sim/manoeuvres/step.toml"), &lone).unwrap();
    fails(
        &["run", lone.to_str().unwrap(), "--out", o],
        &out,
        "--tractor",
    );
    // a tractor file that does not exist
    let m = repo().join("sim/manoeuvres/step.toml");
    fails(
        &[
            "run",
            m.to_str().unwrap(),
            "--tractor",
            "/nonexistent/t.toml",
            "--out",
            o,
        ],
        &out,
        "/nonexistent/t.toml",
    );
    // a baseline peak without a torque unit
    fails(
        &[
            "run",
            m.to_str().unwrap(),
            "--out",
            o,
            "--baseline-peak",
            "3 bar",
        ],
        &out,
        "--baseline-peak \"3 bar\": unit `bar` in \"3 bar\" is not a unit of torque",
    );
    fails(
        &[
            "run",
            m.to_str().unwrap(),
            "--out",
            o,
            "--baseline-peak=-1 N·m",
        ],
        &out,
        "--baseline-peak",
    );
}

//! The real `steer` binary on real files in a temporary folder: a small rig run writes its
//! outputs; bad input gives one clear message, a non-zero exit and no output at all.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn steer(args: &[&str], cwd: &Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_steer"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Temp tree: synthetic `areas/`, the shipped `sim/` files, and a one-case rig file.
fn tree() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let (ok, err) = steer(&["synth-tables", "--out", "areas"], dir.path());
    assert!(ok, "{err}");
    for sub in ["sim/models", "sim/rig"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        for e in std::fs::read_dir(repo().join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.path().join(sub).join(e.file_name())).unwrap();
        }
    }
    let rig = std::fs::read_to_string(dir.path().join("sim/rig/table1.toml")).unwrap();
    let small = rig
        .lines()
        .map(|l| {
            if l.starts_with("relief_pressures") {
                "relief_pressures = [\"50 bar\"]".to_string()
            } else if l.starts_with("speeds") {
                "speeds = [\"50 rpm\"]".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.path().join("sim/rig/small.toml"), small).unwrap();
    dir
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{from} not in {}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// Run `steer rig sim/rig/small.toml --out out` and expect failure with all of `needles`.
fn expect_failure(dir: &Path, needles: &[&str]) {
    let (ok, err) = steer(&["rig", "sim/rig/small.toml", "--out", "out"], dir);
    assert!(!ok, "should fail");
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`: {err}");
    }
    assert!(err.lines().count() == 1, "one message expected: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.join("out").exists(), "partial output left");
}

#[test]
fn small_rig_run_writes_csv_time_series_and_plots() {
    let dir = tree();
    let (ok, err) = steer(&["rig", "sim/rig/small.toml", "--out", "out"], dir.path());
    assert!(ok, "{err}");
    let csv = std::fs::read_to_string(dir.path().join("out/rig.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(
        header.starts_with("relief_bar,speed_rpm,torque_cw_Nm,torque_ccw_Nm"),
        "{header}"
    );
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!((row[0], row[1]), (50.0, 50.0));
    assert!(
        row[2] > 0.3 && row[2] < 5.0 && row[3] > 0.3 && row[3] < 5.0,
        "torques {row:?}"
    );
    let ts =
        std::fs::read_to_string(dir.path().join("out/runs/relief_50bar_speed_50rpm.csv")).unwrap();
    assert!(ts.starts_with("time_s,sw_angle_deg,sw_cmd_deg,sw_torque_Nm,valve_angle_deg"));
    assert!(ts.lines().count() > 700);
    for f in ["torque_vs_time.svg", "torque_vs_angle.svg", "summary.json"] {
        assert!(dir.path().join("out").join(f).is_file(), "{f}");
    }
}

#[test]
fn unknown_key_is_rejected_with_file_and_key() {
    let dir = tree();
    edit(
        &dir.path().join("sim/models/baseline.toml"),
        "[oil]\n",
        "[oil]\ncolour = \"amber\"\n",
    );
    expect_failure(dir.path(), &["baseline.toml", "unknown field `colour`"]);
}

#[test]
fn missing_unit_is_rejected() {
    let dir = tree();
    edit(
        &dir.path().join("sim/models/baseline.toml"),
        "density = \"870 kg/m³\"",
        "density = 870",
    );
    expect_failure(
        dir.path(),
        &["baseline.toml", "oil.density", "missing unit"],
    );
}

#[test]
fn wrong_unit_is_rejected() {
    let dir = tree();
    edit(
        &dir.path().join("sim/models/baseline.toml"),
        "flow = \"20 L/min\"",
        "flow = \"20 bar\"",
    );
    expect_failure(dir.path(), &["supply.flow", "not a unit of flow"]);
}

#[test]
fn negative_volume_is_rejected() {
    let dir = tree();
    edit(
        &dir.path().join("sim/models/baseline.toml"),
        "P = { volume = \"20 cm³\"",
        "P = { volume = \"-20 cm³\"",
    );
    expect_failure(dir.path(), &["volumes.P.volume", "positive"]);
}

#[test]
fn missing_table_is_an_error() {
    let dir = tree();
    std::fs::remove_file(dir.path().join("areas/orbit_60.csv")).unwrap();
    expect_failure(dir.path(), &["orbit_60.csv", "not found"]);
}

#[test]
fn stale_table_names_the_mesh_and_the_fix() {
    let dir = tree();
    std::fs::create_dir_all(dir.path().join("meshes")).unwrap();
    std::fs::write(dir.path().join("meshes/spool.stl"), "solid changed").unwrap();
    std::fs::write(
        dir.path().join("areas/rotary_valve.meta.json"),
        r#"{"inputs": [{"path": "../meshes/spool.stl", "sha256": "0000000000000000000000000000000000000000000000000000000000000000"}]}"#,
    )
    .unwrap();
    expect_failure(
        dir.path(),
        &["rotary_valve.csv is stale", "spool.stl", "regenerate"],
    );
}

#[test]
fn solver_that_cannot_proceed_reports_time_and_state() {
    let dir = tree();
    edit(
        &dir.path().join("sim/rig/small.toml"),
        "max_steps = 400000",
        "max_steps = 50",
    );
    expect_failure(
        dir.path(),
        &[
            "solver failed at t =",
            "maximum number of timesteps",
            "state: column_angle_rad=",
        ],
    );
}

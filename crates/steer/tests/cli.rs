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

/// In a fresh tree, replace `from` by `to` in `file` (relative to the tree) and expect the
/// small rig run to fail with all of `needles`.
fn rejects_edit(file: &str, from: &str, to: &str, needles: &[&str]) {
    let dir = tree();
    edit(&dir.path().join(file), from, to);
    expect_failure(dir.path(), needles);
}

#[test]
fn small_rig_run_writes_csv_time_series_and_plots() {
    let dir = tree();
    // a difference picture left in the folder by an earlier run with two reliefs
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    std::fs::write(dir.path().join("out/torque_differences.svg"), "<svg/>").unwrap();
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
    // one relief: nothing to take a difference from, and the stale picture is gone
    assert!(!dir.path().join("out/torque_differences.svg").exists());
}

#[test]
fn unknown_key_is_rejected_with_file_and_key() {
    rejects_edit(
        "sim/models/baseline.toml",
        "[oil]\n",
        "[oil]\ncolour = \"amber\"\n",
        &["baseline.toml", "unknown field `colour`"],
    );
}

#[test]
fn missing_unit_is_rejected() {
    rejects_edit(
        "sim/models/baseline.toml",
        "density = \"870 kg/m³\"",
        "density = 870",
        &["baseline.toml", "oil.density", "missing unit"],
    );
}

#[test]
fn wrong_unit_is_rejected() {
    rejects_edit(
        "sim/models/baseline.toml",
        "flow = \"20 L/min\"",
        "flow = \"20 bar\"",
        &["supply.flow", "not a unit of flow"],
    );
}

#[test]
fn negative_volume_is_rejected() {
    rejects_edit(
        "sim/models/baseline.toml",
        "P = { volume = \"20 cm³\"",
        "P = { volume = \"-20 cm³\"",
        &["volumes.P.volume", "positive"],
    );
}

#[test]
fn missing_table_is_an_error() {
    let dir = tree();
    std::fs::remove_file(dir.path().join("areas/orbit_60.csv")).unwrap();
    // the model file and its key, the path as written and where it led
    expect_failure(
        dir.path(),
        &[
            "baseline.toml",
            "orbit.small.table",
            "\"../../areas/orbit_60.csv\" resolves to",
            "not a file",
        ],
    );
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
    rejects_edit(
        "sim/rig/small.toml",
        "max_steps = 400000",
        "max_steps = 50",
        &[
            "solver failed at t =",
            "maximum number of timesteps",
            "state: column_angle_rad=",
        ],
    );
}

/// Run `steer` with stdout and stderr piped to readers that are gone before it writes (as in
/// `steer … 2>&1 | true`); the exit code.
fn steer_closed_pipes(args: &[&str], cwd: &Path) -> Option<i32> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_steer"))
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    child.wait().unwrap().code()
}

#[test]
fn closed_stderr_neither_panics_nor_loses_outputs() {
    let dir = tree();
    // a warning, the progress bar and the closing line all go to the closed pipe
    let code = steer_closed_pipes(&["rig", "sim/rig/small.toml", "--out", "out"], dir.path());
    assert_eq!(
        code,
        Some(0),
        "a failed message write must not fail the run"
    );
    for f in [
        "rig.csv",
        "summary.json",
        "runs/relief_50bar_speed_50rpm.csv",
    ] {
        assert!(dir.path().join("out").join(f).is_file(), "{f}");
    }
    // the error message of a failing command: its normal exit code, not a panic's 101
    let code = steer_closed_pipes(&["rig", "sim/rig/none.toml", "--out", "o2"], dir.path());
    assert_eq!(code, Some(1));
}

#[cfg(unix)]
#[test]
fn outputs_are_readable_like_any_file_the_user_creates() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tree();
    let (ok, err) = steer(&["rig", "sim/rig/small.toml", "--out", "out"], dir.path());
    assert!(ok, "{err}");
    // the plots are written directly, the tables through a temporary file: the same mode
    let mode = |f: &str| {
        std::fs::metadata(dir.path().join("out").join(f))
            .unwrap()
            .permissions()
            .mode()
            & 0o777
    };
    let plot = mode("torque_vs_time.svg");
    for f in [
        "rig.csv",
        "summary.json",
        "runs/relief_50bar_speed_50rpm.csv",
    ] {
        assert_eq!(mode(f), plot, "{f}: {:o}, the plots {plot:o}", mode(f));
    }
}

#[test]
fn out_that_is_a_file_is_rejected_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "x").unwrap();
    // the inputs do not exist: the message must be about --out, found first
    let commands: [&[&str]; 9] = [
        &["rig", "r.toml"],
        &["calibrate", "r.toml"],
        &["run", "m.toml"],
        &["sweep", "s.toml"],
        &[
            "compare-designs",
            "a.toml",
            "b.toml",
            "--manoeuvre",
            "m.toml",
        ],
        &["compare", "c.toml", "--model", "m.toml"],
        &["diagnose", "c.toml", "--model", "m.toml"],
        &["fit", "c.toml", "--model", "m.toml", "--with", "leakage"],
        &["synth-tables"],
    ];
    for cmd in commands {
        let args: Vec<&str> = cmd.iter().copied().chain(["--out", "afile"]).collect();
        let (ok, err) = steer(&args, dir.path());
        assert!(!ok, "{cmd:?} should fail");
        assert!(
            err.contains("--out afile is a file, not a folder"),
            "{cmd:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{cmd:?}: {err}");
    }
    let (ok, err) = steer(&["rig", "r.toml", "--out", "afile/sub"], dir.path());
    assert!(!ok);
    assert!(err.contains("afile is a file, not a folder"), "{err}");
    let (ok, err) = steer(
        &["sweep", "s.toml", "--out", "o", "--cache", "afile"],
        dir.path(),
    );
    assert!(!ok);
    assert!(err.contains("--cache afile is a file"), "{err}");
    assert!(!dir.path().join("o").exists());
}

#[test]
fn absurd_worker_counts_are_rejected() {
    let dir = tree();
    for jobs in ["0", "100000"] {
        let t0 = std::time::Instant::now();
        let (ok, err) = steer(
            &["rig", "sim/rig/small.toml", "--out", "out", "--jobs", jobs],
            dir.path(),
        );
        assert!(!ok, "--jobs {jobs} should fail");
        assert!(err.contains("give 1 to 256"), "{err}");
        assert!(t0.elapsed().as_secs_f64() < 10.0, "--jobs {jobs} took long");
        assert!(!dir.path().join("out").exists());
    }
    // more threads than runs: clamped to the one run, and it finishes
    let (ok, err) = steer(
        &["rig", "sim/rig/small.toml", "--out", "out", "--jobs", "256"],
        dir.path(),
    );
    assert!(ok, "{err}");
}

#[test]
fn close_conditions_get_time_series_files_of_their_own() {
    let dir = tree();
    edit(
        &dir.path().join("sim/rig/small.toml"),
        "relief_pressures = [\"50 bar\"]",
        "relief_pressures = [\"50 bar\", \"50.4 bar\"]",
    );
    let (ok, err) = steer(&["rig", "sim/rig/small.toml", "--out", "out"], dir.path());
    assert!(ok, "{err}");
    let mut files: Vec<String> = std::fs::read_dir(dir.path().join("out/runs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "relief_50bar_speed_50rpm.csv",
            "relief_50p4bar_speed_50rpm.csv"
        ]
    );
    // two reliefs at one speed: the 50.4 bar run's torque minus the 50 bar run's
    let svg = std::fs::read_to_string(dir.path().join("out/torque_differences.svg")).unwrap();
    assert!(
        svg.contains("50 rpm: torque minus the 50 bar run")
            && svg.contains("50 bar (reference)")
            && svg.contains("50.4 bar"),
        "{svg}"
    );
}

#[test]
fn repeated_condition_is_rejected_with_its_key() {
    let dir = tree();
    // the same pressure in two units
    edit(
        &dir.path().join("sim/rig/small.toml"),
        "relief_pressures = [\"50 bar\"]",
        "relief_pressures = [\"50 bar\", \"5 MPa\"]",
    );
    expect_failure(
        dir.path(),
        &[
            "small.toml",
            "relief_pressures[1]",
            "repeats relief_pressures[0]",
        ],
    );
}

#[test]
fn empty_speeds_blame_speeds() {
    rejects_edit(
        "sim/rig/small.toml",
        "speeds = [\"50 rpm\"]",
        "speeds = []",
        &["small.toml", "key `speeds`", "at least one"],
    );
}

#[test]
fn calibrate_relief_out_of_bounds_is_rejected_before_running() {
    let dir = tree();
    for relief in ["0 bar", "-100 bar", "401 bar"] {
        let arg = format!("--relief={relief}");
        let (ok, err) = steer(
            &["calibrate", "sim/rig/table1.toml", &arg, "--out", "out"],
            dir.path(),
        );
        assert!(!ok, "{relief} should fail");
        assert!(
            err.contains(&format!("--relief \"{relief}\" is out of bounds"))
                && err.contains("1 to 400 bar"),
            "{err}"
        );
        assert!(!dir.path().join("out").exists());
    }
    // within the rig's bounds but above the model's 210 bar supply relief: never reached
    let (ok, err) = steer(
        &[
            "calibrate",
            "sim/rig/table1.toml",
            "--relief=300 bar",
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert!(
        !ok && err.contains("not below the supply's max_pressure (210 bar"),
        "{err}"
    );
    assert!(!dir.path().join("out").exists());
}

#[test]
fn conditions_too_close_for_distinct_file_names_are_rejected() {
    let dir = tree();
    // different values (not a repeat), but equal to the names' 6 decimals
    edit(
        &dir.path().join("sim/rig/small.toml"),
        "relief_pressures = [\"50 bar\"]",
        "relief_pressures = [\"50 bar\", \"50.0000001 bar\"]",
    );
    expect_failure(
        dir.path(),
        &[
            "small.toml",
            "runs/relief_50bar_speed_50rpm.csv",
            "0.000001 bar",
        ],
    );
}

#[test]
fn a_supply_relief_below_stand_by_is_rejected() {
    rejects_edit(
        "sim/models/baseline.toml",
        "max_pressure = \"210 bar\"",
        "max_pressure = \"15 bar\"",
        &[
            "baseline.toml",
            "supply.max_pressure",
            "supply.margin (20 bar)",
        ],
    );
}

#[test]
fn a_rig_relief_the_supply_cannot_reach_is_rejected() {
    // P is capped at 40 bar, so the 50 bar rig relief would never open: the run was of 40
    // bar under the name 50 bar.
    rejects_edit(
        "sim/models/baseline.toml",
        "max_pressure = \"210 bar\"",
        "max_pressure = \"40 bar\"",
        &["small.toml", "relief_pressures[0]", "max_pressure (40 bar"],
    );
}

#[test]
fn an_orbit_table_short_of_a_revolution_is_rejected() {
    let dir = tree();
    let path = dir.path().join("areas/orbit_60.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // angle_deg written in radians (0 … 6.28): was closed to 360° by one interpolated interval
    let radians: Vec<String> = std::iter::once(lines[0].to_string())
        .chain(lines[1..].iter().map(|l| {
            let (a, rest) = l.split_once(',').unwrap();
            format!("{},{rest}", a.parse::<f64>().unwrap().to_radians())
        }))
        .collect();
    std::fs::write(&path, radians.join("\n") + "\n").unwrap();
    expect_failure(
        dir.path(),
        &["orbit_60.csv", "not one revolution", "radians"],
    );
    // half a revolution of rows
    let half = lines[..lines.len() / 2 + 1].join("\n") + "\n";
    std::fs::write(&path, half).unwrap();
    expect_failure(
        dir.path(),
        &["orbit_60.csv", "not one revolution", "cut short"],
    );
}

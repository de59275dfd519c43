//! `steer sweep` and `steer compare-designs` from the command line: outputs, the cache,
//! shards and their merge, and bad input (short manoeuvres, few variants).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> PathBuf {
    std::path::absolute(Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")).unwrap()
}

fn steer(args: &[&str]) -> Output {
    steer_in(&repo(), args)
}

/// `steer` run from the working folder `dir`.
fn steer_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_steer"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("steer runs")
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "stdout: {}\nstderr: {}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn sweep_file(dir: &Path) -> PathBuf {
    let r = repo();
    let p = dir.join("tiny.toml");
    std::fs::write(
        &p,
        format!(
            r#"description = "two spring scales, 3 s"
tractor = "{}"
manoeuvre = "{}"
[fixed]
"manoeuvre.duration" = "3 s"
[[parameter]]
name = "spring scale"
keys = ["spring.scale"]
values = [0.5, 1.5]
"#,
            r.join("sim/models/tractor.toml").display(),
            r.join("sim/manoeuvres/sine_75deg_0p2hz.toml").display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn sweep_cache_shards_and_merge() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_file(tmp.path());
    let s = sweep.to_str().unwrap();
    let out = tmp.path().join("whole");
    let o = out.to_str().unwrap();
    let first = ok(&steer(&["sweep", s, "--out", o, "--jobs", "2"]));
    assert!(
        first.contains("3 variants (0 from the cache, 0 failed)"),
        "{first}"
    );
    for f in [
        "metrics.csv",
        "summary.txt",
        "loops.svg",
        "loops.png",
        "shard.json",
        "variants/v002/loop.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // stdout and stderr closed before it prints (`steer sweep … 2>&1 | true`): the report is
    // still written, after the first message (from the cache, so quick)
    let quiet = tmp.path().join("quiet");
    let cache = out.join("cache");
    let mut child = Command::new(env!("CARGO_BIN_EXE_steer"))
        .args([
            "sweep",
            s,
            "--out",
            quiet.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ])
        .current_dir(repo())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    assert_eq!(child.wait().unwrap().code(), Some(0));
    for f in ["metrics.csv", "summary.txt", "shard.json"] {
        assert!(quiet.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4);
    assert!(csv.lines().next().unwrap().contains("peak_torque_Nm"));
    let again = ok(&steer(&["sweep", s, "--out", o]));
    assert!(again.contains("3 variants (3 from the cache"), "{again}");
    // Two shards, each its own job with its own cache, then the merge.
    let mut dirs = Vec::new();
    for i in 1..=2 {
        let d = tmp.path().join(format!("shard{i}"));
        let text = ok(&steer(&[
            "sweep",
            s,
            "--out",
            d.to_str().unwrap(),
            "--shard",
            &format!("{i}/2"),
        ]));
        assert!(text.contains(&format!("shard {i}/2")), "{text}");
        assert!(!d.join("metrics.csv").exists());
        dirs.push(d);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["sweep", s, "--out", merged.to_str().unwrap(), "--merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    ok(&steer(&args));
    assert_eq!(
        std::fs::read_to_string(merged.join("metrics.csv")).unwrap(),
        csv,
        "merged shards give the unsharded metrics"
    );
    // Bad input: one message naming the file and the key, non-zero exit.
    std::fs::write(
        &sweep,
        std::fs::read_to_string(&sweep)
            .unwrap()
            .replace("spring.scale", "spring.scael"),
    )
    .unwrap();
    let bad = steer(&["sweep", s, "--out", o]);
    assert!(!bad.status.success());
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(e.contains("tiny.toml") && e.contains("scael"), "{e}");
    let bad = steer(&["sweep", s, "--out", o, "--shard", "3/2"]);
    assert!(!bad.status.success());
}

#[test]
fn compare_a_tractor_with_a_geometry() {
    let tmp = tempfile::tempdir().unwrap();
    let r = repo();
    let man = tmp.path().join("short.toml");
    std::fs::write(
        &man,
        std::fs::read_to_string(r.join("sim/manoeuvres/sine_75deg_0p2hz.toml"))
            .unwrap()
            .replace("duration = \"10 s\"", "duration = \"3 s\""),
    )
    .unwrap();
    // B: the reference valve with slot D (L-T) and D' (R-T) moved by 0.5°.
    let params = tmp.path().join("valve_b.toml");
    std::fs::write(
        &params,
        std::fs::read_to_string(r.join("meshes/reference_valve.toml"))
            .unwrap()
            .replace("angle_min = \"5.093 deg\"", "angle_min = \"5.593 deg\"")
            .replace("angle_max = \"19.593 deg\"", "angle_max = \"20.093 deg\"")
            .replace("angle_min = \"-19.593 deg\"", "angle_min = \"-20.093 deg\"")
            .replace("angle_max = \"-5.093 deg\"", "angle_max = \"-5.593 deg\""),
    )
    .unwrap();
    // `--out` relative to the working folder, as a user types it: the generated table lands
    // in the default cache under it and the run, in a folder of its own, must still find it
    // (it looked for out/cache/… under its own folder until 2026-12-23)
    let out = tmp.path().join("cmp");
    let tractor = r.join("sim/models/tractor.toml");
    let tractor = tractor.to_str().unwrap();
    let compare_b = |extra: &[&str]| {
        let mut args = vec![
            "compare-designs",
            tractor,
            "valve_b.toml",
            "--manoeuvre",
            "short.toml",
        ];
        args.extend_from_slice(extra);
        steer_in(tmp.path(), &args)
    };
    let text = ok(&compare_b(&["--tractor", tractor, "--out", "cmp"]));
    for f in [
        "loops_short.svg",
        "metric_deltas.csv",
        "metric_deltas.json",
        "table_diff.csv",
        "table_diff.json",
        "table_diff.svg",
        "A/short/record.json",
        "B/short/loop.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let diff: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("table_diff.json")).unwrap())
            .unwrap();
    for c in diff["connections"].as_array().unwrap() {
        let (name, shift) = (
            c["connection"].as_str().unwrap(),
            c["best_shift_deg"].as_f64().unwrap(),
        );
        let max = c["max_abs_diff_mm2"].as_f64().unwrap();
        match name {
            "L-T" => assert!((shift + 0.5).abs() < 0.011, "{c}"),
            "R-T" => assert!((shift - 0.5).abs() < 0.011, "{c}"),
            _ => assert!(max < 1e-3, "{c}"),
        }
    }
    assert!(
        text.contains("L-T") && text.contains("peak_torque_Nm"),
        "{text}"
    );
    let bad = steer(&[
        "compare-designs",
        "sim/models/tractor.toml",
        "README.md",
        "--manoeuvre",
        man.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    // a geometry design without --tractor, away from the repository: the default tractor is
    // not there, and the message says which option to give
    let no_tractor = compare_b(&["--out", "cmp2"]);
    let e = String::from_utf8_lossy(&no_tractor.stderr);
    assert!(
        !no_tractor.status.success() && e.contains("valve_b.toml") && e.contains("--tractor"),
        "{e}"
    );
    assert!(!tmp.path().join("cmp2").exists());
}

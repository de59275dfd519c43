//! Bad input to the study commands (`steer sweep`, `steer compare-designs`) and to the
//! manoeuvres they run: a damaged cache, an output folder that is one of the shards being
//! merged, two manoeuvres of one name, wheel angles out of bounds. Each is refused with a
//! message naming what is wrong, or (a damaged cache) repaired by running again.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{repo, steer};

fn abs(p: &str) -> PathBuf {
    std::path::absolute(repo().join(p)).unwrap()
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

/// Failed, without a panic; its stderr.
fn failed(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        !o.status.success(),
        "succeeded: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// The paper's sine, 3 s long, at `dir/<name>.toml`, with `amplitude`.
fn short_sine(dir: &Path, name: &str, amplitude: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        std::fs::read_to_string(abs("sim/manoeuvres/sine_75deg_0p2hz.toml"))
            .unwrap()
            .replace("duration = \"10 s\"", "duration = \"3 s\"")
            .replace(
                "amplitude = \"75 deg\"",
                &format!("amplitude = \"{amplitude}\""),
            ),
    )
    .unwrap();
    p
}

/// A sweep of two spring scales (three variants) on the 3 s sine.
fn sweep_file(dir: &Path) -> PathBuf {
    let man = short_sine(dir, "short", "75 deg");
    let p = dir.join("sweep.toml");
    std::fs::write(
        &p,
        format!(
            "tractor = \"{}\"\nmanoeuvre = \"{}\"\n[[parameter]]\nname = \"spring scale\"\nkeys = [\"spring.scale\"]\nvalues = [0.5, 1.5]\n",
            abs("sim/models/tractor.toml").display(),
            man.display()
        ),
    )
    .unwrap();
    p
}

#[test]
fn a_cut_cached_series_is_run_again_and_said_so() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_file(tmp.path());
    let (s, out) = (sweep.to_str().unwrap(), tmp.path().join("o"));
    let o = out.to_str().unwrap();
    ok(&steer(&["sweep", s, "--out", o]));
    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("variants/v002/record.json")).unwrap(),
    )
    .unwrap();
    let csv = out
        .join("cache/runs")
        .join(record["key"].as_str().unwrap())
        .join("loop.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(
        &csv,
        text.lines().take(5).collect::<Vec<_>>().join("\n") + "\n",
    )
    .unwrap();
    let again = steer(&["sweep", s, "--out", o]);
    let stdout = ok(&again);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(stdout.contains("3 variants (2 from the cache"), "{stdout}");
    assert!(
        stderr.contains("v002")
            && stderr.contains("loop.csv")
            && stderr.contains("running it again"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("metrics.csv")).unwrap(),
        metrics,
        "the rerun gives the first run's metrics"
    );
}

#[test]
fn a_merge_into_one_of_its_shards_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = sweep_file(tmp.path());
    let s = sweep.to_str().unwrap();
    let cache = tmp.path().join("cache");
    let dirs: Vec<PathBuf> = (1..=2).map(|i| tmp.path().join(format!("s{i}"))).collect();
    for (i, d) in dirs.iter().enumerate() {
        ok(&steer(&[
            "sweep",
            s,
            "--shard",
            &format!("{}/2", i + 1),
            "--out",
            d.to_str().unwrap(),
            "--cache",
            cache.to_str().unwrap(),
        ]));
    }
    let (s1, s2) = (dirs[0].to_str().unwrap(), dirs[1].to_str().unwrap());
    let manifest = std::fs::read(dirs[0].join("shard.json")).unwrap();
    let e = failed(&steer(&["sweep", s, "--merge", s1, s2, "--out", s1]));
    assert!(
        e.contains("shard.json") && e.contains("shard 1/2") && e.contains("new folder"),
        "{e}"
    );
    assert_eq!(std::fs::read(dirs[0].join("shard.json")).unwrap(), manifest);
    assert!(!dirs[0].join("metrics.csv").exists());
    // The shards are intact: they still merge.
    let merged = tmp.path().join("merged");
    ok(&steer(&[
        "sweep",
        s,
        "--merge",
        s1,
        s2,
        "--out",
        merged.to_str().unwrap(),
    ]));
    assert!(merged.join("metrics.csv").is_file());
}

#[test]
fn two_manoeuvres_of_one_name_do_not_share_their_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let a = short_sine(&tmp.path().join("a"), "short_sine", "75 deg");
    let b = short_sine(&tmp.path().join("b"), "short_sine", "60 deg");
    let out = tmp.path().join("o");
    let e = failed(&steer(&[
        "compare-designs",
        abs("sim/models/tractor.toml").to_str().unwrap(),
        abs("sim/models/tractor.toml").to_str().unwrap(),
        "--manoeuvre",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("`short_sine`"), "{e}");
    assert!(!out.join("metric_deltas.csv").exists());
}

#[test]
fn csv_wheel_angles_beyond_ten_turns_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(
        tmp.path().join("huge.csv"),
        "time_s,sw_angle_deg\n0,0\n0.01,188372\n0.02,0\n",
    )
    .unwrap();
    let m = tmp.path().join("m.toml");
    std::fs::write(
        &m,
        "speed = \"30 km/h\"\nduration = \"1 s\"\n[wheel]\ntype = \"csv\"\nfile = \"huge.csv\"\n",
    )
    .unwrap();
    let out = tmp.path().join("o");
    let e = failed(&steer(&[
        "run",
        m.to_str().unwrap(),
        "--tractor",
        abs("sim/models/tractor.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        e.contains("huge.csv") && e.contains("line 3") && e.contains("188372"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn an_infinite_sweep_value_is_refused_with_its_key() {
    // A shift or stretch by inf gave a finite table (every row an end value) and ran.
    let tmp = tempfile::tempdir().unwrap();
    let man = short_sine(tmp.path(), "short", "75 deg");
    for (key, value) in [
        ("table.P-LG.shift", "\"inf deg\""),
        ("table.LS-T.stretch", "inf"),
        ("model.supply.flow", "\"-inf L/min\""),
    ] {
        let p = tmp.path().join("sweep.toml");
        std::fs::write(
            &p,
            format!(
                "tractor = \"{}\"\nmanoeuvre = \"{}\"\n[[parameter]]\nkeys = [\"{key}\"]\nvalues = [{value}]\n",
                abs("sim/models/tractor.toml").display(),
                man.display()
            ),
        )
        .unwrap();
        let out = tmp.path().join("o");
        let e = failed(&steer(&[
            "sweep",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(
            e.contains("sweep.toml")
                && e.contains("parameter[0].values[0]")
                && e.contains("finite"),
            "{key}: {e}"
        );
        assert!(!out.exists());
    }
}

/// Every value of a sweep is checked against the files it changes before anything runs: a
/// misspelt key, a wrong unit, a value out of bounds or a duplicate parameter name is one
/// error naming the sweep file and the key (not one failed run per variant, after the
/// baseline's run, each naming a file in the cache), and nothing is written.
#[test]
fn a_sweep_value_the_base_files_refuse_is_one_error_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let man = short_sine(tmp.path(), "short", "75 deg");
    let head = format!(
        "tractor = \"{}\"\nmanoeuvre = \"{}\"\n",
        abs("sim/models/tractor.toml").display(),
        man.display()
    );
    let param = |keys: &str, op: &str, values: &str| {
        format!(
            "[[parameter]]\nname = \"p\"\nkeys = [{keys}]\nop = \"{op}\"\nvalues = [{values}]\n"
        )
    };
    for (body, key, said) in [
        (
            param("\"model.column.friction.coulombb\"", "scale", "0.5, 2.0"),
            "parameter[0]",
            "if it is misspelt, its table has breakaway, coulomb",
        ),
        (
            param("\"model.column.friction.coulombb\"", "set", "\"0.5 N·m\""),
            "parameter[0]",
            "unknown field `coulombb`",
        ),
        (
            param("\"model.column.friction.coulomb\"", "set", "\"0.5 bar\""),
            "parameter[0]",
            "not a unit of torque",
        ),
        (
            param("\"model.column.friction.coulomb\"", "set", "\"-1 N·m\""),
            "parameter[0]",
            "out of bounds",
        ),
        (
            format!(
                "[fixed]\n\"manoeuvre.durration\" = \"5 s\"\n{}",
                param("\"spring.scale\"", "set", "0.5")
            ),
            "fixed.\"manoeuvre.durration\"",
            "unknown field `durration`",
        ),
        (
            format!(
                "{}{}",
                param("\"spring.scale\"", "set", "0.5"),
                param("\"spring.stiffness\"", "set", "0.5")
            ),
            "parameter[1].name",
            "also the name of parameter[0]",
        ),
    ] {
        let p = tmp.path().join("sweep.toml");
        std::fs::write(&p, format!("{head}{body}")).unwrap();
        let out = tmp.path().join("o");
        let started = std::time::Instant::now();
        let e = failed(&steer(&[
            "sweep",
            p.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(
            e.contains("sweep.toml") && e.contains(&format!("key `{key}`")) && e.contains(said),
            "{body}: {e}"
        );
        // one message, and from the check, not from a run (a run folder names the cache)
        assert_eq!(e.trim().lines().count(), 1, "{e}");
        assert!(!e.contains("cache"), "{e}");
        assert!(!out.exists(), "{body}: output written");
        // the check loads files and runs nothing (a run of the 3 s sine takes about 0.3 s)
        println!("{key}: refused in {:.2} s", started.elapsed().as_secs_f64());
    }
}

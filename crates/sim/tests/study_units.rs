//! Sweep files, variants, cache, shards and reports, with a stand-in simulator (fast; the
//! tractor itself is exercised in study_tractor.rs).

mod study_common;

use std::path::Path;

use hydrosteer_sim::SimError;
use hydrosteer_sim::study::materialise::Base;
use hydrosteer_sim::study::report::{metrics_csv, write_report};
use hydrosteer_sim::study::runner::{Outcome, run_variants};
use hydrosteer_sim::study::shard::{Shard, merge, write_shard};
use hydrosteer_sim::study::sweep_file::SweepFile;
use study_common::{FakeSim, copy_inputs, repo};

fn write_sweep(dir: &Path, body: &str) -> std::path::PathBuf {
    let p = dir.join("sweep.toml");
    std::fs::write(
        &p,
        format!("tractor = \"tractor.toml\"\nmanoeuvre = \"sine.toml\"\n{body}"),
    )
    .unwrap();
    p
}

fn run_all(
    sweep: &SweepFile,
    cache: &Path,
    sim: &FakeSim,
    shard: Shard,
) -> Vec<Result<Outcome, SimError>> {
    let base = Base::load(&sweep.tractor, &sweep.manoeuvre, sweep.geometry.as_deref()).unwrap();
    let owned = shard.select(&sweep.variants());
    run_variants(&base, &owned, cache, &|d| sim.run(d), &|_, _| {})
}

#[test]
fn shipped_sweeps_load_and_expand() {
    let dir = repo().join("sim/sweeps");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let s = SweepFile::load(&p).unwrap_or_else(|e| panic!("{e}"));
        let v = s.variants();
        assert!(v.len() >= 3, "{}", p.display());
        assert_eq!(v[0].name, "baseline");
        assert!(
            s.tractor.is_file() && s.manoeuvre.is_file(),
            "{}",
            p.display()
        );
        n += 1;
    }
    assert!(n >= 8, "the paper's Figs. 13-18 each need a sweep file");
}

#[test]
fn grid_zip_ranges_mirrors_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        r#"
[[parameter]]
name = "c"
keys = ["model.column.friction.coulomb"]
range = { from = "0.05 N·m", to = "0.07 N·m", steps = 3 }
[[parameter]]
name = "shift"
keys = ["table.LG-L.shift"]
mirror_keys = ["table.RG-R.shift"]
values = ["0.5 deg", "-0.25 deg"]
"#,
    );
    let s = SweepFile::load(&p).unwrap();
    let v = s.variants();
    assert_eq!(v.len(), 1 + 3 * 2);
    assert_eq!(v[2].name, "c = 0.05 N·m, shift = -0.25 deg");
    // The mirror key gets the negated angle.
    let mirror = v[1]
        .changes
        .iter()
        .find(|c| format!("{:?}", c.target).contains("RG-R"))
        .unwrap();
    assert_eq!(mirror.value.as_str(), Some("-0.5 deg"));
    let zip = write_sweep(
        dir.path(),
        r#"combine = "zip"
[[parameter]]
keys = ["spring.scale"]
values = [0.5, 2.0]
[[parameter]]
keys = ["model.column.inertia"]
values = ["0.02 kg·m²"]
"#,
    );
    let e = SweepFile::load(&zip).unwrap_err().to_string();
    assert!(e.contains("sweep.toml") && e.contains("zip"), "{e}");
    for (body, expect) in [
        (
            "[[parameter]]\nkeys = [\"wheel.amplitude\"]\nvalues = [1]",
            "namespace",
        ),
        (
            "[[parameter]]\nkeys = [\"table.LS-T.shift\"]\nvalues = [0.5]",
            "angle",
        ),
        (
            "[[parameter]]\nkeys = [\"spring.scale\"]\nvalues = [\"2 deg\"]",
            "ratio",
        ),
        (
            "[[parameter]]\nkeys = [\"geometry.valve.sectors\"]\nvalues = [3]",
            "geometry =",
        ),
        (
            "[[parameter]]\nkeys = [\"spring.scale\"]\nvalues = [1]\nop = \"mul\"",
            "op",
        ),
        ("[[parameter]]\nkeys = [\"spring.scale\"]", "values"),
    ] {
        let p = write_sweep(dir.path(), body);
        let e = SweepFile::load(&p).unwrap_err().to_string();
        assert!(
            e.contains("sweep.toml") && e.contains(expect),
            "{body}: {e}"
        );
    }
}

#[test]
fn cache_reruns_exactly_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let (tractor, _) = copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        r#"
[fixed]
"manoeuvre.duration" = "6 s"
[[parameter]]
name = "spring"
keys = ["spring.scale"]
values = [0.5, 2.0]
"#,
    );
    let cache = dir.path().join("cache");
    let sim = FakeSim::new();
    let s = SweepFile::load(&p).unwrap();
    let first: Vec<Outcome> = run_all(&s, &cache, &sim, Shard::ALL)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(sim.calls(), 3);
    assert!(first.iter().all(|o| !o.cached));
    // The spring scale reaches the result: peak torque grows with it.
    let peaks: Vec<f64> = first
        .iter()
        .map(|o| o.record.metrics.peak_torque_Nm)
        .collect();
    assert!(peaks[1] < peaks[0] && peaks[0] < peaks[2], "{peaks:?}");
    // Unchanged: nothing reruns, and the results are the same.
    let again: Vec<Outcome> = run_all(&s, &cache, &sim, Shard::ALL)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(sim.calls(), 3);
    assert!(again.iter().all(|o| o.cached));
    for (a, b) in first.iter().zip(&again) {
        assert_eq!(a.record.key, b.record.key);
        assert_eq!(a.record.series, b.record.series);
    }
    // Each kind of input, changed, reruns every variant that depends on it.
    let edits: [(&str, &str, &str); 3] = [
        ("leaf_spring.csv", "15,2.7500", "15,2.7600"),
        (
            "baseline.toml",
            "coulomb = \"0.08844 N·m\"",
            "coulomb = \"0.08 N·m\"",
        ),
        ("tractor.toml", "mass = \"8500 kg\"", "mass = \"8600 kg\""),
    ];
    let mut calls = 3;
    for (file, from, to) in edits {
        let f = dir.path().join(file);
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(text.contains(from), "{file}: {from}");
        std::fs::write(&f, text.replace(from, to)).unwrap();
        let r: Vec<Outcome> = run_all(&SweepFile::load(&p).unwrap(), &cache, &sim, Shard::ALL)
            .into_iter()
            .map(Result::unwrap)
            .collect();
        calls += 3;
        assert_eq!(sim.calls(), calls, "{file}");
        assert!(r.iter().all(|o| !o.cached), "{file}");
    }
    // The sweep's own values: a changed value reruns only that variant.
    std::fs::write(
        &p,
        std::fs::read_to_string(&p).unwrap().replace("2.0]", "2.5]"),
    )
    .unwrap();
    let r: Vec<Outcome> = run_all(&SweepFile::load(&p).unwrap(), &cache, &sim, Shard::ALL)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(sim.calls(), calls + 1);
    assert_eq!(
        r.iter().map(|o| o.cached).collect::<Vec<_>>(),
        [true, true, false]
    );
    // A tampered cache record (key mismatch) is not trusted.
    let rec = r[2].dir.join("record.json");
    let text = std::fs::read_to_string(&rec).unwrap();
    std::fs::write(&rec, text.replace(&r[2].record.key, "0000")).unwrap();
    run_all(&SweepFile::load(&p).unwrap(), &cache, &sim, Shard::ALL);
    assert_eq!(sim.calls(), calls + 2);
    let _ = tractor;
}

#[test]
fn variants_with_the_same_inputs_run_once_even_at_the_same_time() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    // the first value is the base's own: the baseline and that variant have one key
    let p = write_sweep(
        dir.path(),
        r#"
[[parameter]]
name = "coulomb"
keys = ["model.column.friction.coulomb"]
values = ["0.08844 N·m", "0.1 N·m"]
"#,
    );
    let s = SweepFile::load(&p).unwrap();
    let base = Base::load(&s.tractor, &s.manoeuvre, None).unwrap();
    let variants = s.variants();
    assert_eq!(variants.len(), 3);
    let cache = dir.path().join("cache");
    let sim = FakeSim::new();
    // the two equal variants alone, on two threads, each run slow enough to overlap
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let slow = |d: &Path| {
        std::thread::sleep(std::time::Duration::from_millis(300));
        sim.run(d)
    };
    let r = pool.install(|| run_variants(&base, &variants[..2], &cache, &slow, &|_, _| {}));
    let r: Vec<Outcome> = r.into_iter().map(Result::unwrap).collect();
    assert_eq!(r[0].record.key, r[1].record.key);
    assert_eq!(sim.calls(), 1);
    assert_eq!(r.iter().filter(|o| o.cached).count(), 1);
    assert_eq!(r[0].record.series, r[1].record.series);
    // named after each variant, not after the one that ran
    assert_ne!(r[0].record.id, r[1].record.id);
}

#[test]
fn sharded_and_merged_equals_unsharded() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        r#"
[fixed]
"manoeuvre.duration" = "6 s"
[[parameter]]
name = "spring"
keys = ["spring.scale"]
values = [0.5, 1.5, 2.0]
[[parameter]]
name = "friction"
keys = ["model.column.friction.coulomb", "model.column.friction.breakaway"]
op = "scale"
values = [0.5, 2.0]
"#,
    );
    let s = SweepFile::load(&p).unwrap();
    let title = "test";
    let records = |rs: Vec<Result<Outcome, SimError>>| -> Vec<_> {
        rs.into_iter().map(|r| r.unwrap().record).collect()
    };
    let whole = dir.path().join("whole");
    let sim = FakeSim::new();
    let all = records(run_all(&s, &dir.path().join("cache0"), &sim, Shard::ALL));
    assert_eq!(all.len(), 7);
    write_shard(&whole, &s, Shard::ALL, &s.variants(), &all, &[]).unwrap();
    write_report(&whole, title, &all, &[]).unwrap();
    let mut dirs = Vec::new();
    for i in 1..=3 {
        let shard = Shard { index: i, count: 3 };
        let d = dir.path().join(format!("shard{i}"));
        // Separate caches: each shard as an independent job.
        let sim = FakeSim::new();
        let rs = records(run_all(&s, &d.join("cache"), &sim, shard));
        write_shard(&d, &s, shard, &shard.select(&s.variants()), &rs, &[]).unwrap();
        dirs.push(d);
    }
    let (merged, failures) = merge(&s, &dirs).unwrap();
    assert!(failures.is_empty());
    assert_eq!(merged.len(), all.len());
    for (a, b) in all.iter().zip(&merged) {
        assert_eq!((&a.id, &a.key, &a.series), (&b.id, &b.key, &b.series));
    }
    assert_eq!(metrics_csv(&all, &[]), metrics_csv(&merged, &[]));
    // a failed variant keeps its place among the rows (it was appended after the others)
    let without_v002: Vec<_> = all.iter().filter(|r| r.id != "v002").cloned().collect();
    let failure = (
        "v002".to_string(),
        "v002's name".to_string(),
        "x".to_string(),
    );
    let text = metrics_csv(&without_v002, std::slice::from_ref(&failure));
    let ids: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        ids,
        ["v000", "v001", "v002", "v003", "v004", "v005", "v006"],
        "{text}"
    );
    let out = dir.path().join("merged");
    write_report(&out, title, &merged, &[]).unwrap();
    for f in ["metrics.csv", "summary.txt"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(out.join(f)).unwrap(),
            "{f}"
        );
    }
    // A shard written into the whole run's folder leaves neither the whole run's report nor
    // the variants it does not own (a merge would take them for this sweep's).
    let first = Shard { index: 1, count: 3 };
    let rs = records(run_all(&s, &dirs[0].join("cache"), &FakeSim::new(), first));
    write_shard(&whole, &s, first, &first.select(&s.variants()), &rs, &[]).unwrap();
    for f in ["metrics.csv", "summary.txt", "loops.svg", "loops.png"] {
        assert!(!whole.join(f).exists(), "{f} left from the whole run");
    }
    let mut left: Vec<String> = std::fs::read_dir(whole.join("variants"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    left.sort();
    let owned: Vec<String> = rs.iter().map(|r| r.id.clone()).collect();
    assert_eq!(left, owned);
    // A missing shard, a shard given twice, another sweep: errors that say so.
    let e = merge(&s, &dirs[..2]).unwrap_err().to_string();
    assert!(e.contains("3/3") && e.contains("missing"), "{e}");
    let e = merge(&s, &[dirs[0].clone(), dirs[0].clone()])
        .unwrap_err()
        .to_string();
    assert!(e.contains("twice"), "{e}");
    std::fs::write(&p, std::fs::read_to_string(&p).unwrap() + "\n# edited\n").unwrap();
    let e = merge(&SweepFile::load(&p).unwrap(), &dirs)
        .unwrap_err()
        .to_string();
    assert!(e.contains("another version"), "{e}");
}

#[test]
fn report_files_and_plots_from_synthetic_runs() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        "[fixed]\n\"manoeuvre.duration\" = \"6 s\"\n[[parameter]]\nname = \"neutral\"\nkeys = [\"spring.neutral_width\"]\nvalues = [\"1 deg\", \"4 deg\"]\n",
    );
    let s = SweepFile::load(&p).unwrap();
    let sim = FakeSim::new();
    let rs: Vec<_> = run_all(&s, &dir.path().join("cache"), &sim, Shard::ALL)
        .into_iter()
        .map(|r| r.unwrap().record)
        .collect();
    let out = dir.path().join("out");
    let failures = vec![(
        "v009".to_string(),
        "broken".to_string(),
        "solver failed".to_string(),
    )];
    let written = write_report(&out, "neutral", &rs, &failures).unwrap();
    assert_eq!(written.len(), 4);
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("variant,name,status,neutral (deg),peak_torque_Nm"),
        "{header}"
    );
    // the values as numbers under their unit (\"1 deg\", \"4 deg\"); the baseline's cell empty
    let neutral: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(3).unwrap())
        .collect();
    assert_eq!(neutral, ["", "1", "4", ""], "{csv}");
    assert!(
        header.contains("run.duration_s") && !header.contains("wall_time"),
        "{header}"
    );
    assert_eq!(csv.lines().count(), 1 + 3 + 1);
    assert!(csv.contains("error: solver failed"));
    // the overlay and, below it, each variant's difference from the baseline
    let svg = std::fs::read_to_string(out.join("loops.svg")).unwrap();
    assert!(
        svg.contains("difference from the baseline"),
        "one panel only"
    );
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    assert!(
        summary.contains("v002 neutral = 4 deg") && summary.contains("%"),
        "{summary}"
    );
    assert!(summary.contains("FAILED"));
    // for people: a count that agrees with itself, numbers to four decimals at most
    assert!(summary.contains("variants run, 1 failed"), "{summary}");
    for word in summary.split_whitespace() {
        if let Some((_, decimals)) = word.split_once('.') {
            let digits = decimals.chars().take_while(char::is_ascii_digit).count();
            assert!(
                digits <= 4 || word.parse::<f64>().is_err(),
                "{word} in {summary}"
            );
        }
    }
    // A wider neutral ramp: a less steep torque change where the torque crosses zero.
    let slope = |i: usize| rs[i].metrics.sign_change_slope_Nm_per_deg;
    assert!(
        slope(2) < slope(1) && slope(1) < slope(0),
        "{} {} {}",
        slope(0),
        slope(1),
        slope(2)
    );
    let svg = std::fs::read_to_string(out.join("loops.svg")).unwrap();
    assert!(svg.contains("baseline") && svg.contains("neutral = 4 deg"));
}

/// `loop.csv` cut to its header and 4 rows, as a full disk or a killed job leaves it.
fn cut_loop_csv(dir: &Path) {
    let p = dir.join("loop.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let head: Vec<&str> = text.lines().take(5).collect();
    assert!(text.lines().count() > 5);
    std::fs::write(&p, head.join("\n") + "\n").unwrap();
}

#[test]
fn a_cut_cached_series_is_run_again_not_trusted() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        "[fixed]\n\"manoeuvre.duration\" = \"6 s\"\n[[parameter]]\nname = \"spring\"\nkeys = [\"spring.scale\"]\nvalues = [0.5, 2.0]\n",
    );
    let s = SweepFile::load(&p).unwrap();
    let cache = dir.path().join("cache");
    let sim = FakeSim::new();
    let first: Vec<Outcome> = run_all(&s, &cache, &sim, Shard::ALL)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(sim.calls(), 3);
    cut_loop_csv(&first[2].dir);
    let again: Vec<Outcome> = run_all(&s, &cache, &sim, Shard::ALL)
        .into_iter()
        .map(Result::unwrap)
        .collect();
    assert_eq!(sim.calls(), 4, "only the cut record runs again");
    assert_eq!(
        again.iter().map(|o| o.cached).collect::<Vec<_>>(),
        [true, true, false]
    );
    assert_eq!(again[2].record.series, first[2].record.series);
    assert_eq!(
        again[2].record.metrics.peak_torque_Nm,
        first[2].record.metrics.peak_torque_Nm
    );
    // The rewritten record is trusted again.
    run_all(&s, &cache, &sim, Shard::ALL);
    assert_eq!(sim.calls(), 4);
    // The read itself says what is wrong.
    cut_loop_csv(&first[2].dir);
    let e = hydrosteer_sim::study::record::RunRecord::read(&first[2].dir)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("loop.csv") && e.contains("4 rows") && e.contains("cut short or changed"),
        "{e}"
    );
    // One changed digit, same row count: also not trusted.
    run_all(&s, &cache, &sim, Shard::ALL);
    assert_eq!(sim.calls(), 5);
    let csv = first[1].dir.join("loop.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let last = text.trim_end().rsplit_once(',').unwrap().0.len();
    let mut edited = text.clone();
    edited.replace_range(
        last + 1..last + 2,
        if &text[last + 1..last + 2] == "9" {
            "8"
        } else {
            "9"
        },
    );
    std::fs::write(&csv, edited).unwrap();
    let r = run_all(&s, &cache, &sim, Shard::ALL);
    assert_eq!(sim.calls(), 6);
    assert!(!r[1].as_ref().unwrap().cached);
}

#[test]
fn a_merge_refuses_a_cut_shard_and_an_out_that_is_a_shard() {
    let dir = tempfile::tempdir().unwrap();
    copy_inputs(dir.path());
    let p = write_sweep(
        dir.path(),
        "[fixed]\n\"manoeuvre.duration\" = \"6 s\"\n[[parameter]]\nname = \"spring\"\nkeys = [\"spring.scale\"]\nvalues = [0.5, 2.0]\n",
    );
    let s = SweepFile::load(&p).unwrap();
    let sim = FakeSim::new();
    let mut dirs = Vec::new();
    for i in 1..=2 {
        let shard = Shard { index: i, count: 2 };
        let d = dir.path().join(format!("s{i}"));
        let rs: Vec<_> = run_all(&s, &dir.path().join("cache"), &sim, shard)
            .into_iter()
            .map(|r| r.unwrap().record)
            .collect();
        write_shard(&d, &s, shard, &shard.select(&s.variants()), &rs, &[]).unwrap();
        dirs.push(d);
    }
    // `--merge s1 s2 --out s1`: refused before anything is written, so s1 stays shard 1/2.
    let (records, failures) = merge(&s, &dirs).unwrap();
    let manifest = std::fs::read(dirs[0].join("shard.json")).unwrap();
    let e = write_shard(&dirs[0], &s, Shard::ALL, &s.variants(), &records, &failures)
        .unwrap_err()
        .to_string();
    assert!(e.contains("shard 1/2") && e.contains("new folder"), "{e}");
    assert_eq!(std::fs::read(dirs[0].join("shard.json")).unwrap(), manifest);
    assert!(!dirs[0].join("variants/v001").exists());
    // A shard rerun into its own folder and a merge into a new one are fine.
    let shard = Shard { index: 1, count: 2 };
    let own: Vec<_> = records
        .iter()
        .filter(|r| shard.select(&s.variants()).iter().any(|v| v.id == r.id))
        .cloned()
        .collect();
    write_shard(&dirs[0], &s, shard, &shard.select(&s.variants()), &own, &[]).unwrap();
    write_shard(
        &dir.path().join("merged"),
        &s,
        Shard::ALL,
        &s.variants(),
        &records,
        &failures,
    )
    .unwrap();
    // A shard whose series was cut is not merged.
    cut_loop_csv(&dirs[1].join("variants/v001"));
    let e = merge(&s, &dirs).unwrap_err().to_string();
    assert!(
        e.contains("v001") && e.contains("shard 2/2") && e.contains("cut short"),
        "{e}"
    );
}

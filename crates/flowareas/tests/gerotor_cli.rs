//! `flowareas synth` (gerotor parameters), `flowareas gerotor` and `flowareas plot` on an orbit
//! table, through the real binary in a temporary folder: the good path and bad input (one
//! message, non-zero exit, no panic, no table left behind).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn flowareas(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flowareas"))
        .args(args)
        .output()
        .expect("the flowareas binary runs")
}

fn params() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../meshes/gerotor_60.toml")
        .display()
        .to_string()
}

/// Synthesize the 60 cm³/rev motor into `dir/meshes`.
fn synth(dir: &Path) -> PathBuf {
    let meshes = dir.join("meshes");
    let o = flowareas(&["synth", &params(), "--out", meshes.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    meshes
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A failed run: non-zero, one line on stderr mentioning `needle`, no panic, nothing in `out`.
fn assert_fails(o: &Output, needle: &str, out: &Path) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one message expected: {err}"
    );
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    let left: Vec<_> = std::fs::read_dir(out)
        .map(|d| d.flatten().collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

#[test]
fn synth_gerotor_and_plot_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = synth(dir.path());
    let areas = dir.path().join("areas");
    let o = flowareas(&[
        "gerotor",
        s(&meshes.join("gerotor_orbit_60_rotor.stl")),
        s(&meshes.join("gerotor_orbit_60_stator.stl")),
        "--step",
        "1",
        "--out",
        s(&areas),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(areas.join("orbit_60.csv")).unwrap();
    assert_eq!(csv.lines().count(), 361);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(areas.join("orbit_60.meta.json")).unwrap())
            .unwrap();
    let d = meta["displacement_cm3_per_rev"].as_f64().unwrap();
    assert!((d - 60.0).abs() < 0.3, "{d}");
    let o = flowareas(&["plot", s(&areas.join("orbit_60.csv")), "--out", s(&areas)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(areas.join("orbit_60.svg").exists() && areas.join("orbit_60.png").exists());
    // --name and --manifest.
    let o = flowareas(&[
        "gerotor",
        s(&meshes.join("gerotor_orbit_60_rotor.stl")),
        s(&meshes.join("gerotor_orbit_60_stator.stl")),
        "--manifest",
        s(&meshes.join("gerotor_orbit_60.manifest.toml")),
        "--step",
        "2",
        "--name",
        "small",
        "--out",
        s(&areas),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(areas.join("small.csv"))
            .unwrap()
            .lines()
            .count(),
        181
    );
}

#[test]
fn bad_input_gives_one_message_and_no_table() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = synth(dir.path());
    let out = dir.path().join("areas");
    let rotor = meshes.join("gerotor_orbit_60_rotor.stl");
    let stator = meshes.join("gerotor_orbit_60_stator.stl");
    let manifest = meshes.join("gerotor_orbit_60.manifest.toml");
    let run = |r: &Path, st: &Path, extra: &[&str]| {
        let mut a = vec!["gerotor", s(r), s(st), "--step", "1", "--out", s(&out)];
        a.extend_from_slice(extra);
        flowareas(&a)
    };
    // Missing file.
    assert_fails(
        &run(
            &meshes.join("missing_rotor.stl"),
            &stator,
            &["--manifest", s(&manifest)],
        ),
        "missing_rotor.stl",
        &out,
    );
    // Not a mesh.
    let text = dir.path().join("notes.stl");
    std::fs::write(&text, "a shopping list, not a mesh").unwrap();
    assert_fails(
        &run(&text, &stator, &["--manifest", s(&manifest)]),
        "not a mesh",
        &out,
    );
    // Truncated binary STL.
    let bytes = std::fs::read(&stator).unwrap();
    let cut = dir.path().join("cut_stator.stl");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert_fails(
        &run(&rotor, &cut, &["--manifest", s(&manifest)]),
        "truncated",
        &out,
    );
    // No manifest beside a renamed rotor.
    let lone = dir.path().join("lone.stl");
    std::fs::copy(&rotor, &lone).unwrap();
    assert_fails(&run(&lone, &stator, &[]), "manifest.toml", &out);
    // Wrong manifest.
    let bad = meshes.join("bad.manifest.toml");
    let t = std::fs::read_to_string(&manifest)
        .unwrap()
        .replace("teeth_internal = 6", "teeth_internal = 5");
    std::fs::write(&bad, t).unwrap();
    assert_fails(
        &run(&rotor, &stator, &["--manifest", s(&bad)]),
        "teeth_external",
        &out,
    );
    // A rotor that does not fit (eccentricity 4.3 mm declared for a 4 mm gear set).
    let t = std::fs::read_to_string(&manifest)
        .unwrap()
        .replace("\"4.000000 mm\", \"0 mm\"", "\"4.3 mm\", \"0 mm\"");
    std::fs::write(&bad, t).unwrap();
    assert_fails(
        &run(&rotor, &stator, &["--manifest", s(&bad)]),
        "overlaps",
        &out,
    );
    // The IN commutator named for OUT too: every chamber open to IN and OUT together.
    let t = std::fs::read_to_string(&manifest).unwrap().replace(
        "commutator_out = \"gerotor_orbit_60_commutator_out.stl\"",
        "commutator_out = \"gerotor_orbit_60_commutator_in.stl\"",
    );
    std::fs::write(&bad, t).unwrap();
    let o = run(&rotor, &stator, &["--manifest", s(&bad)]);
    assert_fails(&o, "open to IN and OUT together", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.manifest.toml")
            && err.contains("commutator_in and commutator_out are the same mesh"),
        "{err}"
    );
    // A step that does not divide a revolution.
    let o = flowareas(&[
        "gerotor",
        s(&rotor),
        s(&stator),
        "--step",
        "0.7",
        "--out",
        s(&out),
    ]);
    assert_fails(&o, "divide 360", &out);
    // Bad generator parameters.
    let p = dir.path().join("p.toml");
    std::fs::write(
        &p,
        "[gerotor]\nname = \"x\"\ndisplacement = \"60 cm³\"\neccentricity = \"6 mm\"\n",
    )
    .unwrap();
    let synth_out = dir.path().join("synth_out");
    let o = flowareas(&["synth", s(&p), "--out", s(&synth_out)]);
    assert_fails(&o, "gerotor.eccentricity", &synth_out);
}

/// The nominal-displacement check holds the manifest against the chambers' volume swings at
/// their true extremes, not against the table's ∮ max(dV/dθ, 0): a coarse `--step` makes the
/// latter fall short (57.56 for 60 cm³ at 5°), and a right manifest must not be doubted for
/// it, while a wrong one is still caught at that step.
#[test]
fn a_coarse_step_does_not_doubt_a_right_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes");
    for part in [
        "rotor",
        "stator",
        "openings",
        "commutator_in",
        "commutator_out",
    ] {
        let f = format!("gerotor_orbit_60_{part}.stl");
        std::fs::copy(shipped.join(&f), dir.path().join(&f)).unwrap();
    }
    let manifest = dir.path().join("gerotor_orbit_60.manifest.toml");
    let text = std::fs::read_to_string(shipped.join("gerotor_orbit_60.manifest.toml")).unwrap();
    std::fs::write(&manifest, &text).unwrap();
    let rotor = dir.path().join("gerotor_orbit_60_rotor.stl");
    let stator = dir.path().join("gerotor_orbit_60_stator.stl");
    let areas = dir.path().join("areas");
    let run = |step: &str| {
        let o = flowareas(&[
            "gerotor",
            s(&rotor),
            s(&stator),
            "--step",
            step,
            "--out",
            s(&areas),
        ]);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "--step {step}: {err}");
        err
    };
    // 5° is the coarsest step allowed (12 rows a 60° chamber cycle; 10° is refused since
    // 24 December): its table falls 4 % short, the manifest check must not
    for step in ["5", "3", "4", "0.5"] {
        let err = run(step);
        assert!(
            !err.contains("is this the manifest"),
            "--step {step}: {err}"
        );
    }
    let wrong = text.replace("displacement = \"60 cm³\"", "displacement = \"62 cm³\"");
    assert_ne!(wrong, text);
    std::fs::write(&manifest, wrong).unwrap();
    for step in ["5", "0.5"] {
        let err = run(step);
        assert!(
            err.contains("is this the manifest") && err.contains("62 cm³"),
            "--step {step}: {err}"
        );
    }
}

/// An orbit table cut short (`head -50 areas/orbit_60.csv`: 4.8° of the revolution) is
/// refused by `plot`, instead of drawn and labelled "first 120°" with a ripple over 4.8°.
#[test]
fn plot_refuses_an_orbit_table_that_does_not_hold_what_it_shows() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../areas/orbit_60.csv");
    let text = std::fs::read_to_string(shipped).unwrap();
    let head: String = text.lines().take(50).map(|l| format!("{l}\n")).collect();
    let csv = dir.path().join("orbit_short.csv");
    std::fs::write(&csv, head).unwrap();
    let out = dir.path().join("plots");
    let o = flowareas(&["plot", s(&csv), "--out", s(&out)]);
    assert_fails(&o, "0° .. 4.8° in 49 row(s)", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("orbit_short.csv") && err.contains("first 120°") && err.contains("truncated"),
        "{err}"
    );
    // The whole table still plots.
    let full = dir.path().join("orbit_60.csv");
    std::fs::write(&full, &text).unwrap();
    let o = flowareas(&["plot", s(&full), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The valve generator's resolution options are refused for an orbit-motor parameter file
/// (they were silently ignored), and a negative contact tolerance in a gerotor manifest is a
/// key error, not a failed run blaming the kinematics.
#[test]
fn options_and_keys_that_do_not_apply_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("meshes");
    for (option, value) in [("--chord-error", "0.01 mm"), ("--min-triangles", "100000")] {
        let o = flowareas(&["synth", &params(), option, value, "--out", s(&out)]);
        assert_fails(&o, option, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("gerotor_60.toml") && err.contains("does not apply"),
            "{err}"
        );
    }
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes");
    for part in [
        "rotor",
        "stator",
        "openings",
        "commutator_in",
        "commutator_out",
    ] {
        let f = format!("gerotor_orbit_60_{part}.stl");
        std::fs::copy(shipped.join(&f), dir.path().join(&f)).unwrap();
    }
    let text = std::fs::read_to_string(shipped.join("gerotor_orbit_60.manifest.toml")).unwrap();
    let manifest = dir.path().join("gerotor_orbit_60.manifest.toml");
    let negative = text.replace(
        "contact_tolerance = \"0.005 mm\"",
        "contact_tolerance = \"-1 mm\"",
    );
    assert_ne!(negative, text);
    std::fs::write(&manifest, negative).unwrap();
    let areas = dir.path().join("areas");
    let o = flowareas(&[
        "gerotor",
        s(&dir.path().join("gerotor_orbit_60_rotor.stl")),
        s(&dir.path().join("gerotor_orbit_60_stator.stl")),
        "--out",
        s(&areas),
    ]);
    assert_fails(&o, "checks.contact_tolerance", &areas);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("'-1 mm'") && err.contains("≥ 0"), "{err}");
}

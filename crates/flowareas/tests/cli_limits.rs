//! Inputs at the limits, through the real binary: a closed stdout/stderr (a pipe whose reader
//! is gone), sweep settings and a chord error that would run without end, and tables that
//! `plot` cannot draw. Each fails with one message naming the option, key or line, or, for a
//! closed pipe, finishes its files with its normal exit status.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_flowareas");

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn flowareas(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

/// The reference valve (STL only) generated into `dir/meshes`.
fn synth_valve(dir: &Path) -> PathBuf {
    let meshes = dir.join("meshes");
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let o = flowareas(&["synth", s(&params), "--no-obj", "--out", s(&meshes)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    meshes
}

/// Failure with exit status 1, one message on stderr containing every needle, no panic, and
/// nothing in `out` (not even the folder).
fn assert_fails(o: &Output, needles: &[&str], out: &Path) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one message: {err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    assert!(!out.exists(), "{} was created", out.display());
    err
}

/// Run with stdout and stderr connected to pipes whose reading ends are already closed, so
/// every write gets EPIPE (as with `flowareas ... 2>&1 | true`, deterministically).
fn run_with_closed_output(args: &[&str]) -> std::process::ExitStatus {
    let (out_reader, out_writer) = std::io::pipe().unwrap();
    let (err_reader, err_writer) = std::io::pipe().unwrap();
    drop(out_reader);
    drop(err_reader);
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(out_writer)
        .stderr(err_writer)
        .status()
        .unwrap()
}

#[test]
fn a_closed_stdout_and_stderr_do_not_abort_the_command() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = synth_valve(dir.path());
    let (spool, sleeve) = (meshes.join("spool.stl"), meshes.join("sleeve.stl"));
    // Success: the report lines go nowhere, the table is still written, exit 0 (not 101).
    let areas = dir.path().join("areas");
    let status = run_with_closed_output(&[
        "mesh",
        s(&spool),
        s(&sleeve),
        "--step",
        "0.5",
        "--out",
        s(&areas),
    ]);
    assert_eq!(status.code(), Some(0), "{status}");
    assert!(areas.join("rotary_valve.csv").exists());
    assert!(areas.join("rotary_valve.meta.json").exists());
    // Failure: the error message goes nowhere, the exit status is still 1.
    let status = run_with_closed_output(&["mesh", s(&spool), s(&dir.path().join("none.stl"))]);
    assert_eq!(status.code(), Some(1), "{status}");
    // synth prints what it wrote.
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let again = dir.path().join("again");
    let status = run_with_closed_output(&["synth", s(&params), "--no-obj", "--out", s(&again)]);
    assert_eq!(status.code(), Some(0), "{status}");
    assert!(again.join("valve.manifest.toml").exists());
}

#[test]
fn a_step_or_range_that_gives_no_usable_table_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = synth_valve(dir.path());
    let (spool, sleeve) = (meshes.join("spool.stl"), meshes.join("sleeve.stl"));
    let out = dir.path().join("areas");
    let mesh = |extra: &[&str]| {
        let mut a = vec!["mesh", s(&spool), s(&sleeve), "--out", s(&out)];
        a.extend_from_slice(extra);
        let started = std::time::Instant::now();
        let o = flowareas(&a);
        // Refused before the meshes are read, let alone 3·10⁸ angles allocated.
        assert!(started.elapsed().as_secs_f64() < 10.0);
        o
    };
    let e = assert_fails(
        &mesh(&["--step", "1e-7"]),
        &["--step", "300000001 angles", "at most 100001"],
        &out,
    );
    assert!(!e.contains("manifest"), "{e}");
    assert_fails(
        &mesh(&["--range", "0"]),
        &["--range 0", "1 angle", "at least 2 rows"],
        &out,
    );
    assert_fails(&mesh(&["--step", "0"]), &["--step 0", "positive"], &out);
    assert_fails(&mesh(&["--range", "200"]), &["--range 200", "180"], &out);
}

#[test]
fn a_chord_error_too_fine_to_finish_is_refused_naming_key_and_file() {
    let dir = tempfile::tempdir().unwrap();
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let text = std::fs::read_to_string(&params).unwrap();
    let fine = dir.path().join("fine_valve.toml");
    std::fs::write(
        &fine,
        text.replace("chord_error = \"0.001 mm\"", "chord_error = \"1e-9 mm\""),
    )
    .unwrap();
    let out = dir.path().join("meshes");
    let started = std::time::Instant::now();
    let o = flowareas(&["synth", s(&fine), "--no-obj", "--out", s(&out)]);
    assert!(started.elapsed().as_secs_f64() < 10.0);
    assert_fails(
        &o,
        &[
            "fine_valve.toml",
            "resolution.chord_error",
            "finer than the smallest allowed, 0.0001 mm",
            "meridians",
        ],
        &out,
    );
    let o = flowareas(&[
        "synth",
        s(&params),
        "--no-obj",
        "--chord-error",
        "0.00001 mm",
        "--out",
        s(&out),
    ]);
    assert_fails(&o, &["--chord-error 0.00001 mm", "smallest allowed"], &out);
}

#[test]
fn plot_checks_the_table_first_and_creates_nothing_on_failure() {
    let dir = tempfile::tempdir().unwrap();
    let header = "angle_deg,P-LG_area_mm2,P-LG_perimeter_mm,P-LG_dh_mm";
    let good = format!("{header}\n-1,0.5,3,0.6\n0,1.0,4,1.0\n1,0.5,3,0.6\n");
    let cases = [
        (format!("{header}\n"), vec!["0 data row(s)"]),
        (
            good.replace("0,1.0,4,1.0", "0,NaN,4,1.0"),
            vec![":3:", "P-LG_area_mm2", "'NaN' is not a finite number"],
        ),
        (
            good.replace("\n1,0.5,3,0.6", "\n-0.5,0.5,3,0.6"),
            vec![":4:", "angle_deg -0.5 does not increase", "line 3"],
        ),
        (
            good.replace("0,1.0,4,1.0", "0,1.0,4"),
            vec![":3:", "3 fields, the header has 4"],
        ),
        (
            good.replace("0.5", "0").replace("1.0,4", "0,4"),
            vec!["every flow area is 0"],
        ),
        // a hand-edited table whose area column lost its diameter column beside it: the
        // diameter is found by name, not taken from whatever column comes two to the right
        (
            good.replace("P-LG_dh_mm", "P-RG_area_mm2"),
            vec![":1:", "P-LG_area_mm2 has no P-LG_dh_mm"],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let csv = dir.path().join(format!("table_{i}.csv"));
        std::fs::write(&csv, text).unwrap();
        let out = dir.path().join(format!("pictures_{i}"));
        let o = flowareas(&["plot", s(&csv), "--out", s(&out)]);
        let mut all = vec![s(&csv)];
        all.extend(needles.iter().copied());
        assert_fails(&o, &all, &out);
    }
    let csv = dir.path().join("good.csv");
    std::fs::write(&csv, &good).unwrap();
    let out = dir.path().join("pictures");
    let o = flowareas(&["plot", s(&csv), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("good.svg").exists() && out.join("good.png").exists());
}

#[test]
fn a_triangle_target_out_of_range_is_refused_before_any_mesh_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let out = dir.path().join("meshes");
    for (n, needle) in [
        ("0", "--min-triangles 0"),
        ("10000001", "--min-triangles 10000001"),
    ] {
        let started = std::time::Instant::now();
        let o = flowareas(&[
            "synth",
            s(&params),
            "--no-obj",
            "--min-triangles",
            n,
            "--out",
            s(&out),
        ]);
        assert!(started.elapsed().as_secs_f64() < 10.0);
        assert_fails(&o, &[needle, "1 to 10000000 triangles per part"], &out);
    }
}

/// Mistakes in the valve parameter file are named by their entry: an inverted band by the
/// band (not by the hole it then misses), a reversed groove by the one key that is wrong, a
/// part without length by its z_end, and the generator's findings (a cut reaching an end of
/// the part, two cuts overlapping) by the parameter file's entries and sectors instead of the
/// generator's cut numbers and raw SI values.
#[test]
fn valve_parameter_mistakes_name_their_entry() {
    let dir = tempfile::tempdir().unwrap();
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let text = std::fs::read_to_string(&params).unwrap();
    let out = dir.path().join("meshes");
    let run = |name: &str, edited: String, needles: &[&str]| -> String {
        assert_ne!(edited, text, "{name}: the edit must change the file");
        let p = dir.path().join(name);
        std::fs::write(&p, edited).unwrap();
        let o = flowareas(&["synth", s(&p), "--no-obj", "--out", s(&out)]);
        let err = assert_fails(&o, needles, &out);
        assert!(err.contains(name), "{err}");
        err
    };
    run(
        "zend0.toml",
        text.replacen("z_end = \"58 mm\"", "z_end = \"0 mm\"", 1),
        &["spool.z_end", "0 mm must exceed spool.z_start (0 mm)"],
    );
    let e = run(
        "band_inverted.toml",
        text.replace(
            "z_min = \"27 mm\"\nz_max = \"31 mm\"",
            "z_min = \"31 mm\"\nz_max = \"27 mm\"",
        ),
        &[
            "port[3].z_max",
            "27 mm must exceed z_min (31 mm)",
            "band of port P is inverted",
        ],
    );
    assert!(!e.contains("sleeve.hole"), "{e}");
    let e = run(
        "groove_angles.toml",
        text.replace(
            "angle_min = \"-19.093 deg\"\nangle_max = \"-2.593 deg\"",
            "angle_min = \"-2.593 deg\"\nangle_max = \"-19.093 deg\"",
        ),
        &[
            "spool.groove[0].angle_max",
            "-19.093 deg must exceed angle_min (-2.593 deg)",
        ],
    );
    assert!(!e.contains("z_max z_min"), "{e}");
    run(
        "groove_z.toml",
        text.replacen("z_max = \"23.75 mm\"", "z_max = \"3.75 mm\"", 1),
        &[
            "spool.groove[0].z_max",
            "3.75 mm must exceed z_min (13.25 mm)",
        ],
    );
    run(
        "hole_huge.toml",
        text.replacen("diameter = \"0.8 mm\"", "diameter = \"40 mm\"", 1),
        &[
            "generator",
            "sleeve.hole[0] (\"port LS\") in sector 1 of 4 reaches an end of the part",
            "z 0.000 mm .. 58.000 mm",
        ],
    );
    let e = run(
        "five_sectors.toml",
        text.replace("sectors = 4", "sectors = 5"),
        &["generator", "overlap at θ", "of 5"],
    );
    assert!(e.contains("spool.") && !e.contains("cuts "), "{e}");
}

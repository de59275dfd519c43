//! Bad input to the orbit-motor pipeline and generator: a clear error naming the file and the
//! field, and no table left behind.

use hydrosteer_geometry::GeometryError;
use hydrosteer_geometry::gerotor::pipeline::{RunReport, run};
use hydrosteer_geometry::gerotor::synth::write_reference;
use hydrosteer_geometry::mesh::{read_mesh, write_stl};
use std::path::{Path, PathBuf};

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/gerotor_60.toml");
        write_reference(&params, dir.path()).unwrap();
        Case { dir }
    }
    fn p(&self, s: &str) -> PathBuf {
        self.dir.path().join(format!("gerotor_orbit_60{s}"))
    }
    fn manifest_text(&self) -> String {
        std::fs::read_to_string(self.p(".manifest.toml")).unwrap()
    }
    fn out(&self) -> PathBuf {
        self.dir.path().join("areas")
    }
    /// Run the reference rotor, stator and manifest at `step` (deg).
    fn run_reference(&self, step: f64) -> Result<RunReport, GeometryError> {
        run(
            &self.p("_rotor.stl"),
            &self.p("_stator.stl"),
            &self.p(".manifest.toml"),
            step,
            &self.out(),
            None,
            "test",
        )
    }
    /// Run with the given rotor, stator and manifest; assert failure and no output.
    fn fails(&self, rotor: &Path, stator: &Path, manifest: &Path, step: f64) -> GeometryError {
        let err = run(rotor, stator, manifest, step, &self.out(), None, "test").unwrap_err();
        let written: Vec<_> = std::fs::read_dir(self.out())
            .map(|d| d.flatten().collect())
            .unwrap_or_default();
        assert!(
            written.is_empty(),
            "files left behind after an error: {written:?}"
        );
        err
    }
    fn fails_manifest(&self, text: &str) -> String {
        let m = self.dir.path().join("edited.manifest.toml");
        std::fs::write(&m, text).unwrap();
        self.fails(&self.p("_rotor.stl"), &self.p("_stator.stl"), &m, 1.0)
            .to_string()
    }
}

#[test]
fn the_good_case_runs() {
    let c = Case::new();
    let r = c.run_reference(1.0).unwrap();
    assert_eq!(r.rows, 360);
    assert!(r.csv.ends_with("orbit_60.csv") && r.csv.exists() && r.meta.exists());
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&r.meta).unwrap()).unwrap();
    assert_eq!(meta["teeth_internal"], 6);
    assert_eq!(meta["teeth_external"], 7);
    assert_eq!(meta["inputs"].as_array().unwrap().len(), 6);
    assert!(meta["inputs"][0]["sha256"].as_str().unwrap().len() == 64);
    let header = std::fs::read_to_string(&r.csv)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert!(header.starts_with("angle_deg,chamber1_volume_mm3,chamber1_dvdtheta_mm3_per_rad,chamber1_in_area_mm2,chamber1_in_perimeter_mm,chamber1_out_area_mm2,chamber1_out_perimeter_mm,chamber2_volume_mm3"), "{header}");
    assert_eq!(header.split(',').count(), 1 + 7 * 6);
}

#[test]
fn missing_mesh_is_an_io_error_naming_the_file() {
    let c = Case::new();
    let missing = c.dir.path().join("nope_rotor.stl");
    let e = c.fails(&missing, &c.p("_stator.stl"), &c.p(".manifest.toml"), 1.0);
    assert!(matches!(e, GeometryError::Io { .. }), "{e}");
    assert!(e.to_string().contains("nope_rotor.stl"), "{e}");
}

#[test]
fn a_file_that_is_not_a_mesh_is_rejected() {
    let c = Case::new();
    let fake = c.dir.path().join("fake.stl");
    std::fs::write(&fake, b"this is a text file, not a mesh").unwrap();
    let e = c.fails(&fake, &c.p("_stator.stl"), &c.p(".manifest.toml"), 1.0);
    assert!(matches!(e, GeometryError::NotAMesh { .. }), "{e}");
    let e = c.fails(
        &c.p(".manifest.toml"),
        &c.p("_stator.stl"),
        &c.p(".manifest.toml"),
        1.0,
    );
    assert!(matches!(e, GeometryError::NotAMesh { .. }), "{e}");
}

#[test]
fn missing_manifest_names_it() {
    let c = Case::new();
    let e = c.fails(
        &c.p("_rotor.stl"),
        &c.p("_stator.stl"),
        &c.dir.path().join("none.manifest.toml"),
        1.0,
    );
    assert!(e.to_string().contains("none.manifest.toml"), "{e}");
}

#[test]
fn wrong_manifests_name_the_field() {
    let c = Case::new();
    let t = c.manifest_text();
    let e = c.fails_manifest(&t.replace("teeth_external = 7", "teeth_external = 8"));
    assert!(
        e.contains("teeth_external") && e.contains("one lobe more"),
        "{e}"
    );
    let e = c.fails_manifest(&t.replace("[checks]", "[checks]\ncolour = \"red\""));
    assert!(
        e.contains("checks.colour") && e.contains("unknown key"),
        "{e}"
    );
    let e =
        c.fails_manifest(&t.replace("first_lobe_angle = \"0 deg\"", "first_lobe_angle = \"0\""));
    assert!(
        e.contains("kinematics.first_lobe_angle") && e.contains("no unit"),
        "{e}"
    );
    let e = c.fails_manifest(&t.replace("unit = \"mm\"", "unit = \"inch\""));
    assert!(e.contains("unit") && e.contains("\"mm\" or \"m\""), "{e}");
    let e = c.fails_manifest(&t.replace("[kinematics]", "[kinematix]"));
    assert!(e.contains("kinematix") || e.contains("kinematics"), "{e}");
    let e = c.fails_manifest("name = [1, 2");
    assert!(e.contains("not a valid TOML manifest"), "{e}");
    let e = c.fails_manifest(&t.replace("gerotor_orbit_60_openings.stl", "gone.stl"));
    assert!(e.contains("gone.stl"), "{e}");
}

#[test]
fn a_rotor_that_does_not_fit_its_stator_is_an_error() {
    let c = Case::new();
    let t = c.manifest_text();
    // Eccentricity 4.3 mm instead of 4: the rotor runs into the rollers.
    let e = c.fails_manifest(&t.replace(
        "rotor_axis = [\"4.000000 mm\", \"0 mm\"]",
        "rotor_axis = [\"4.3 mm\", \"0 mm\"]",
    ));
    assert!(e.contains("overlaps the stator"), "{e}");
    // The mesh in metres declared as mm: far too small to hold the rotor axis in its cavity.
    let e = c.fails_manifest(&t.replace("unit = \"mm\"", "unit = \"m\""));
    assert!(
        e.contains("stator axis") || e.contains("overlaps") || e.contains("star-shaped"),
        "{e}"
    );
}

#[test]
fn rotor_and_stator_swapped_are_recognised() {
    let c = Case::new();
    let e = c
        .fails(
            &c.p("_stator.stl"),
            &c.p("_rotor.stl"),
            &c.p(".manifest.toml"),
            1.0,
        )
        .to_string();
    assert!(
        e.contains("no cavity") || e.contains("star-shaped") || e.contains("face width"),
        "{e}"
    );
}

#[test]
fn an_open_mesh_is_reported_where_it_is_open() {
    let c = Case::new();
    let mut m = read_mesh(&c.p("_stator.stl")).unwrap();
    // Remove side-wall triangles (they cross the mid plane).
    let z_mid = 0.5 * m.bounding_box().unwrap().1[2];
    let before = m.triangles.len();
    let mut removed = 0;
    m.triangles.retain(|t| {
        let zs: Vec<f64> = t.iter().map(|&i| m.vertices[i as usize][2]).collect();
        let crosses = zs.iter().any(|&z| z < z_mid) && zs.iter().any(|&z| z > z_mid);
        if crosses && removed < 2 {
            removed += 1;
            false
        } else {
            true
        }
    });
    assert_eq!(m.triangles.len(), before - 2);
    let holed = c.dir.path().join("holed_stator.stl");
    write_stl(&holed, &m).unwrap();
    let e = c
        .fails(&c.p("_rotor.stl"), &holed, &c.p(".manifest.toml"), 1.0)
        .to_string();
    assert!(e.contains("holed_stator.stl") && e.contains("open"), "{e}");
}

#[test]
fn a_chamber_without_an_opening_is_an_error() {
    let c = Case::new();
    let mut m = read_mesh(&c.p("_openings.stl")).unwrap();
    // The openings are 7 separate prisms of equal size: drop the first one.
    let per = m.triangles.len() / 7;
    let keep: Vec<[u32; 3]> = m.triangles[per..].to_vec();
    m.triangles = keep;
    write_stl(&c.p("_openings.stl"), &m).unwrap();
    let e = c
        .fails(
            &c.p("_rotor.stl"),
            &c.p("_stator.stl"),
            &c.p(".manifest.toml"),
            1.0,
        )
        .to_string();
    assert!(
        e.contains("chamber 1") && e.contains("no port-plate opening"),
        "{e}"
    );
}

#[test]
fn a_step_that_does_not_divide_a_revolution_is_refused() {
    let c = Case::new();
    let e = c
        .fails(
            &c.p("_rotor.stl"),
            &c.p("_stator.stl"),
            &c.p(".manifest.toml"),
            0.7,
        )
        .to_string();
    assert!(e.contains("--step") && e.contains("divide 360"), "{e}");
    let e = c
        .fails(
            &c.p("_rotor.stl"),
            &c.p("_stator.stl"),
            &c.p(".manifest.toml"),
            -1.0,
        )
        .to_string();
    assert!(e.contains("--step"), "{e}");
}

#[test]
fn a_step_too_coarse_for_the_chamber_cycle_is_refused_and_a_coarse_one_warned() {
    let c = Case::new();
    // 30° samples the 60° chamber cycle of the 6-tooth rotor twice: until 24 December this
    // came out as "IN and OUT swapped", and 15° as 38.7 cm³/rev for a 60 cm³ motor.
    for step in [30.0, 15.0, 6.0] {
        let e = c
            .fails(
                &c.p("_rotor.stl"),
                &c.p("_stator.stl"),
                &c.p(".manifest.toml"),
                step,
            )
            .to_string();
        assert!(
            e.contains("--step") && e.contains("too coarse") && e.contains("--step 5 or less"),
            "{e}"
        );
    }
    // 5°: 12 rows a cycle, accepted, with the shortfall named (sin x / x at x = 30°: 4.5 %).
    let r = c.run_reference(5.0).unwrap();
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("4.5 % short") && w.contains("--step 1.5 keeps")),
        "{:?}",
        r.warnings
    );
    // The shortfall the warning estimates is the table's: 57.6 against 59.9 cm³/rev at 1°.
    let fine = c.run_reference(1.0).unwrap();
    assert!(
        fine.warnings.iter().all(|w| !w.contains("short")),
        "{:?}",
        fine.warnings
    );
    let short = 1.0 - r.summary.displacement_cm3_per_rev / fine.summary.displacement_cm3_per_rev;
    assert!((0.02..0.06).contains(&short), "{short}");
}

fn synth_err(params: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("p.toml");
    std::fs::write(&p, params).unwrap();
    let e = write_reference(&p, dir.path()).unwrap_err().to_string();
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .filter(|f| f.path() != p)
        .collect();
    assert!(left.is_empty(), "synth left files after an error: {left:?}");
    e
}

#[test]
fn bad_generator_parameters_name_the_key() {
    let base = "[gerotor]\nname = \"x\"\ndisplacement = \"60 cm³\"\n";
    let e = synth_err(&format!("{base}rollerz = 7\n"));
    assert!(
        e.contains("gerotor.rollerz") && e.contains("unknown key"),
        "{e}"
    );
    let e = synth_err(&format!("{base}eccentricity = \"6 mm\"\n"));
    assert!(
        e.contains("gerotor.eccentricity") && e.contains("R/N"),
        "{e}"
    );
    let e = synth_err(&format!("{base}roller_radius = \"19 mm\"\n"));
    assert!(e.contains("gerotor.roller_radius"), "{e}");
    // e = 5.5 mm: the trochoid's smallest convex curvature radius is 6.1 mm < r = 10 mm.
    let e = synth_err(&format!("{base}eccentricity = \"5.5 mm\"\n"));
    assert!(
        e.contains("gerotor.roller_radius") && e.contains("cusps"),
        "{e}"
    );
    let e = synth_err(&format!("{base}bore_radius = \"39.5 mm\"\n"));
    assert!(e.contains("gerotor.bore_radius"), "{e}");
    let e = synth_err(&format!("{base}bore_radius = \"37 mm\"\n"));
    assert!(
        e.contains("gerotor.bore_radius") && e.contains("rotor tips"),
        "{e}"
    );
    let e = synth_err(&format!("{base}pitch_radius = \"40\"\n"));
    assert!(
        e.contains("gerotor.pitch_radius") && e.contains("no unit"),
        "{e}"
    );
    let e = synth_err("[gerotor]\nname = \"x\"\n");
    assert!(
        e.contains("gerotor.displacement") && e.contains("missing"),
        "{e}"
    );
    let e = synth_err("[valve]\nname = \"x\"\n");
    assert!(e.contains("[gerotor]"), "{e}");
    let e = synth_err(&format!("{base}commutator_port_angle = \"31 deg\"\n"));
    assert!(
        e.contains("gerotor.commutator_port_angle") && e.contains("land"),
        "{e}"
    );
}

#[test]
fn obj_and_moved_meshes_give_the_same_table() {
    use hydrosteer_geometry::mesh::write_obj;
    let c = Case::new();
    let (t_stl, _) = hydrosteer_geometry::gerotor::pipeline::GerotorSet::load(
        &c.p("_rotor.stl"),
        &c.p("_stator.stl"),
        &c.p(".manifest.toml"),
    )
    .unwrap()
    .table(360)
    .unwrap();
    // The same parts as OBJ, and the whole assembly turned by 20° about z and shifted by
    // (7, −3, 11) mm, with the axes and the first lobe declared accordingly in the manifest.
    let shift = [7.0, -3.0, 11.0];
    let (sn, cs) = 20f64.to_radians().sin_cos();
    for name in [
        "_rotor",
        "_stator",
        "_openings",
        "_commutator_in",
        "_commutator_out",
    ] {
        let mut m = read_mesh(&c.p(&format!("{name}.stl"))).unwrap();
        m.transform(|v| {
            [
                cs * v[0] - sn * v[1] + shift[0],
                sn * v[0] + cs * v[1] + shift[1],
                v[2] + shift[2],
            ]
        });
        write_obj(&c.dir.path().join(format!("moved{name}.obj")), &m).unwrap();
    }
    let text = c
        .manifest_text()
        .replace(
            "stator_axis = [\"0 mm\", \"0 mm\"]",
            "stator_axis = [\"7 mm\", \"-3 mm\"]",
        )
        .replace(
            "rotor_axis = [\"4.000000 mm\", \"0 mm\"]",
            &format!(
                "rotor_axis = [\"{:.9} mm\", \"{:.9} mm\"]",
                4.0 * cs + shift[0],
                4.0 * sn + shift[1]
            ),
        )
        .replace(
            "first_lobe_angle = \"0 deg\"",
            "first_lobe_angle = \"20 deg\"",
        )
        .replace("gerotor_orbit_60_", "moved_")
        .replace(".stl\"", ".obj\"");
    let m = c.dir.path().join("moved.manifest.toml");
    std::fs::write(&m, text).unwrap();
    let set = hydrosteer_geometry::gerotor::pipeline::GerotorSet::load(
        &c.dir.path().join("moved_rotor.obj"),
        &c.dir.path().join("moved_stator.obj"),
        &m,
    )
    .unwrap();
    let (t_obj, _) = set.table(360).unwrap();
    let swing = t_stl.volume[0].iter().fold(0.0f64, |a, &x| a.max(x));
    for ch in 0..7 {
        for i in 0..360 {
            // The STL's f32 coordinates, moved, round differently (≈1e-6 relative).
            assert!(
                (t_stl.volume[ch][i] - t_obj.volume[ch][i]).abs() < 1e-5 * swing,
                "chamber {ch} row {i}"
            );
            // Within 1e-4 of an opening's 50 mm².
            assert!(
                (t_stl.opening[ch][i].in_area - t_obj.opening[ch][i].in_area).abs() < 5e-9,
                "chamber {ch} row {i}"
            );
            assert!((t_stl.opening[ch][i].out_area - t_obj.opening[ch][i].out_area).abs() < 5e-9);
        }
    }
}

#[test]
fn a_manifest_of_another_motor_is_flagged() {
    let c = Case::new();
    let params = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/gerotor_185.toml");
    write_reference(&params, c.dir.path()).unwrap();
    let other = c.dir.path().join("gerotor_orbit_185.manifest.toml");
    let r = run(
        &c.p("_rotor.stl"),
        &c.p("_stator.stl"),
        &other,
        1.0,
        &c.out(),
        None,
        "test",
    )
    .unwrap();
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(r.warnings[0].contains("185 cm³"), "{}", r.warnings[0]);
    let ok = c.run_reference(1.0).unwrap();
    assert!(ok.warnings.is_empty(), "{:?}", ok.warnings);
}

#[test]
fn a_rotor_with_a_spline_bore_gives_the_same_table() {
    // A user's rotor has a bore for the cardan's spline: a 12 mm hole through the middle.
    use hydrosteer_geometry::Mesh;
    let c = Case::new();
    let solid = read_mesh(&c.p("_rotor.stl")).unwrap();
    let (lo, hi) = solid.bounding_box().unwrap();
    // The solid rotor's outline: its vertices on the top face except the fan centre.
    let centre = [4.0, 0.0];
    let outline: Vec<[f64; 2]> = solid
        .vertices
        .iter()
        .filter(|v| v[2] == hi[2] && (v[0] - centre[0]).hypot(v[1] - centre[1]) > 1.0)
        .map(|v| [v[0], v[1]])
        .collect();
    let k = outline.len();
    let hole: Vec<[f64; 2]> = outline
        .iter()
        .map(|p| {
            let a = (p[1] - centre[1]).atan2(p[0] - centre[0]);
            [centre[0] + 12.0 * a.cos(), centre[1] + 12.0 * a.sin()]
        })
        .collect();
    // Band between the hole (inner) and the outline (outer), both caps and both walls.
    let mut vertices = Vec::new();
    for z in [lo[2], hi[2]] {
        vertices.extend(hole.iter().chain(outline.iter()).map(|p| [p[0], p[1], z]));
    }
    let n = (2 * k) as u32;
    let (i, o) = (|j: usize| (j % k) as u32, |j: usize| (k + j % k) as u32);
    let mut triangles = Vec::new();
    for j in 0..k {
        let (i0, i1, o0, o1) = (i(j), i(j + 1), o(j), o(j + 1));
        triangles.extend([[i0 + n, o0 + n, o1 + n], [i0 + n, o1 + n, i1 + n]]);
        triangles.extend([[i0, o1, o0], [i0, i1, o1]]);
        triangles.extend([[o0, o1, o1 + n], [o0, o1 + n, o0 + n]]);
        triangles.extend([[i0, i1 + n, i1], [i0, i0 + n, i1 + n]]);
    }
    let bored = Mesh {
        vertices,
        triangles,
    };
    let area = hydrosteer_geometry::polygon::signed_area(&hole);
    assert!(
        (solid.signed_volume() - bored.signed_volume() - area * (hi[2] - lo[2])).abs()
            < 1e-3 * area * (hi[2] - lo[2])
    );
    let path = c.dir.path().join("bored_rotor.stl");
    write_stl(&path, &bored).unwrap();
    let set = |r: &Path| {
        hydrosteer_geometry::gerotor::pipeline::GerotorSet::load(
            r,
            &c.p("_stator.stl"),
            &c.p(".manifest.toml"),
        )
        .unwrap()
        .table(360)
        .unwrap()
    };
    let (t0, s0) = set(&c.p("_rotor.stl"));
    let (t1, s1) = set(&path);
    assert_eq!(t0.volume, t1.volume);
    assert!(
        s1.conservation_error_max < 1e-9,
        "{}",
        s1.conservation_error_max
    );
    assert_eq!(s0.displacement_cm3_per_rev, s1.displacement_cm3_per_rev);
}

/// Each mesh flipped inside out on its own: either a clear error naming the file and the
/// fix, or (where winding decides nothing: slices filled by the even-odd rule) the same table
/// to the byte.
#[test]
fn an_inside_out_mesh_is_named_or_changes_nothing() {
    let c = Case::new();
    let good = c.run_reference(2.0).unwrap();
    let expected = std::fs::read_to_string(&good.csv).unwrap();
    for part in [
        "rotor",
        "stator",
        "openings",
        "commutator_in",
        "commutator_out",
    ] {
        let flipped = c.dir.path().join(format!("flipped_{part}"));
        std::fs::create_dir_all(&flipped).unwrap();
        for entry in std::fs::read_dir(c.dir.path()).unwrap().flatten() {
            let p = entry.path();
            let name = p.file_name().unwrap().to_str().unwrap().to_string();
            if name == format!("gerotor_orbit_60_{part}.stl") {
                let mut m = read_mesh(&p).unwrap();
                for t in &mut m.triangles {
                    t.swap(1, 2);
                }
                write_stl(&flipped.join(&name), &m).unwrap();
            } else if p.is_file() {
                std::fs::copy(&p, flipped.join(&name)).unwrap();
            }
        }
        let out = c.dir.path().join(format!("areas_{part}"));
        let r = run(
            &flipped.join("gerotor_orbit_60_rotor.stl"),
            &flipped.join("gerotor_orbit_60_stator.stl"),
            &flipped.join("gerotor_orbit_60.manifest.toml"),
            2.0,
            &out,
            None,
            "test",
        );
        match part {
            // the outlines' winding tells the gear body from its cavity
            "rotor" | "stator" => {
                let e = r.unwrap_err().to_string();
                assert!(
                    e.contains(&format!("gerotor_orbit_60_{part}.stl"))
                        && e.contains("clockwise")
                        && e.contains("flip the normals"),
                    "{e}"
                );
                assert!(!out.exists(), "{part}: output written");
            }
            _ => assert_eq!(
                std::fs::read_to_string(r.unwrap().csv).unwrap(),
                expected,
                "{part}"
            ),
        }
    }
}

#[test]
fn swapped_ports_or_a_lobe_angle_off_the_rollers_are_errors() {
    let c = Case::new();
    let text = c.manifest_text();
    // IN and OUT exchanged: every chamber fills through OUT (was a table with the two
    // swapped and no message).
    let swapped = text
        .replace("_commutator_in.stl", "_commutator_TMP.stl")
        .replace("_commutator_out.stl", "_commutator_in.stl")
        .replace("_commutator_TMP.stl", "_commutator_out.stl");
    let e = c.fails_manifest(&swapped);
    assert!(
        e.contains("against the flow") && e.contains("swapped") && e.contains("100 %"),
        "{e}"
    );
    // Lobe 1 put in a valley (15° and half a pitch off): chamber boundaries in the valleys,
    // 131-140 cm³/rev instead of 60 (was only a warning against [nominal]).
    for lobe in ["15 deg", "25.714 deg"] {
        let off = text.replace(
            "first_lobe_angle = \"0 deg\"",
            &format!("first_lobe_angle = \"{lobe}\""),
        );
        let e = c.fails_manifest(&off);
        assert!(e.contains("first_lobe_angle"), "{e}");
    }
    // A lobe angle a whole pitch on, or a few degrees off, is the same motor.
    for lobe in ["51.428571 deg", "5 deg"] {
        let m = c.dir.path().join("ok.manifest.toml");
        std::fs::write(
            &m,
            text.replace(
                "first_lobe_angle = \"0 deg\"",
                &format!("first_lobe_angle = \"{lobe}\""),
            ),
        )
        .unwrap();
        run(
            &c.p("_rotor.stl"),
            &c.p("_stator.stl"),
            &m,
            1.0,
            &c.out(),
            None,
            "test",
        )
        .unwrap();
    }
}

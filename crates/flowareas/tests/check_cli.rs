//! `flowareas check` through the real binary, one defect kind at a time: each is planted at
//! a known place of a small valve-like part (`scan::grid_tube::valve_like_pair`: 1° × 1 mm
//! cells, 0.3 mm × 1 mm on the interface, in its own frame so that the reported θ and z can
//! be compared with where the defect was put), and the run must report it there, with the
//! exit status its kind asks for: 0 (usable, a warning) for a defect away from the
//! openings, 1 (an error) for one that makes an opening's outline ambiguous.

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::mesh::write_stl;
use hydrosteer_geometry::scan::PunchedHole;
use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
use hydrosteer_geometry::scan::scanlike::punch_holes;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_flowareas");

/// Radius of the spool's lands and of the sleeve's bore in `valve_like_pair`.
const R_SPOOL: f64 = 17.0;
const R_BORE: f64 = 17.01;

fn spool() -> Mesh {
    valve_like_pair(1, 1).0.mesh()
}

fn sleeve() -> Mesh {
    valve_like_pair(1, 1).1.mesh()
}

/// A point at radius `r`, angle `theta_deg`, height `z`.
fn at(r: f64, theta_deg: f64, z: f64) -> [f64; 3] {
    let t = theta_deg.to_radians();
    [r * t.cos(), r * t.sin(), z]
}

fn centroid(m: &Mesh, t: usize) -> [f64; 3] {
    let c = m.corners(t);
    [0, 1, 2].map(|k| (c[0][k] + c[1][k] + c[2][k]) / 3.0)
}

/// The triangle whose centroid is nearest to `p`.
fn triangle_near(m: &Mesh, p: [f64; 3]) -> usize {
    let d = |t: usize| {
        let c = centroid(m, t);
        (0..3).map(|k| (c[k] - p[k]).powi(2)).sum::<f64>()
    };
    (0..m.triangles.len())
        .min_by(|&a, &b| d(a).total_cmp(&d(b)))
        .expect("a triangle")
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// `flowareas check` on `meshes` (written as `<name>.stl` into a temporary folder), with the
/// report into `<folder>/out`; also checks that the report and a picture were written.
fn check(meshes: &[(&str, &Mesh)]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = Command::new(BIN);
    cmd.arg("check");
    for (name, m) in meshes {
        let p = dir.path().join(format!("{name}.stl"));
        write_stl(&p, m).unwrap();
        cmd.arg(p);
    }
    let out_dir = dir.path().join("out");
    let out = cmd.arg("--out").arg(&out_dir).output().unwrap();
    let run = Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(!run.stderr.contains("panicked"), "panic: {}", run.stderr);
    // Usable or not, the report and the pictures are written, so the place can be seen.
    assert!(out_dir.join("check.json").exists(), "{}", run.stdout);
    let svg = std::fs::read_dir(&out_dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .any(|e| e.path().extension().is_some_and(|x| x == "svg"));
    assert!(svg, "no picture in {}", out_dir.display());
    run
}

/// The number after `label` in `s` (e.g. "θ = " → the angle).
fn number_after(s: &str, label: &str) -> f64 {
    let rest = &s[s
        .find(label)
        .unwrap_or_else(|| panic!("no '{label}' in: {s}"))
        + label.len()..];
    let end = rest
        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
        .unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|_| panic!("no number after '{label}' in: {s}"))
}

/// The first line of `text` containing `what`, and the place (θ in degrees, z) it names
/// right after it.
fn place_of(text: &str, what: &str) -> (String, f64, f64) {
    let line = text
        .lines()
        .find(|l| l.contains(what))
        .unwrap_or_else(|| panic!("no line with '{what}' in:\n{text}"))
        .to_string();
    let after = &line[line.find(what).unwrap()..];
    (
        line.clone(),
        number_after(after, "θ = "),
        number_after(after, "z = "),
    )
}

/// Within `tol_deg` and `tol_z` of (θ, z): a defect's reported place is the centroid of a
/// triangle, an edge's midpoint or a hole's rim, each within about one cell (1° × 1 mm) of
/// where it was planted.
fn assert_near(found: (String, f64, f64), theta_deg: f64, z: f64, tol_deg: f64, tol_z: f64) {
    let (line, t, zz) = found;
    assert!(
        (t - theta_deg).abs() <= tol_deg && (zz - z).abs() <= tol_z,
        "expected near θ = {theta_deg}°, z = {z}; got θ = {t}°, z = {zz}: {line}"
    );
}

#[test]
fn a_clean_pair_is_usable_with_no_warning() {
    let run = check(&[("spool", &spool()), ("sleeve", &sleeve())]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("verdict: usable"), "{}", run.stdout);
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    assert_eq!(run.stdout.matches("watertight: yes").count(), 2);
}

#[test]
fn a_hole_away_from_the_openings_is_a_warning_with_its_place() {
    // On a land of the spool, between the groove at θ = 58..62° and the drilling at 29..31°:
    // the two triangles of the cell θ = 44..45°, z = 24..25.
    let m = punch_holes(
        &spool(),
        &[PunchedHole {
            center: at(R_SPOOL, 44.5, 24.5),
            radius: 0.2,
        }],
    );
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("watertight: no; holes 1"),
        "{}",
        run.stdout
    );
    let found = place_of(&run.stdout, "hole in the mesh");
    assert!(found.0.contains("tolerated"), "{}", found.0);
    assert_near(found, 44.5, 24.5, 0.3, 0.3);
}

#[test]
fn a_duplicated_triangle_away_from_the_openings_is_a_warning_with_its_place() {
    let mut m = spool();
    let t = triangle_near(&m, at(R_SPOOL, 45.0, 25.0));
    let c = centroid(&m, t);
    let [a, b, d] = m.triangles[t];
    m.triangles.push([b, d, a]);
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("duplicated 1"), "{}", run.stdout);
    let theta = c[1].atan2(c[0]).to_degrees();
    // The duplicate's centroid is the original's: reported to the printed precision.
    assert_near(
        place_of(&run.stdout, "1 duplicated triangle(s), e.g. at"),
        theta,
        c[2],
        0.01,
        0.001,
    );
}

#[test]
fn a_degenerate_triangle_is_a_warning_with_its_place() {
    let mut m = spool();
    let t = triangle_near(&m, at(R_SPOOL, 200.0, 3.0));
    let [a, b, _] = m.triangles[t];
    // A triangle repeating a vertex: no area, lying on the edge (a, b).
    m.triangles.push([a, a, b]);
    let (pa, pb) = (m.vertices[a as usize], m.vertices[b as usize]);
    let c = [0, 1, 2].map(|k| (2.0 * pa[k] + pb[k]) / 3.0);
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("degenerate 1"), "{}", run.stdout);
    assert_near(
        place_of(&run.stdout, "1 degenerate triangle(s), e.g. at"),
        c[1].atan2(c[0]).to_degrees(),
        c[2],
        0.01,
        0.001,
    );
}

/// A fin on the edge (a, b) of triangle `t` (a third triangle on that edge, as where two
/// scans were merged and a flap of one is left over), pointing out of the part.
fn add_fin(m: &mut Mesh, t: usize) -> [f64; 3] {
    let [a, b, _] = m.triangles[t];
    let (pa, pb) = (m.vertices[a as usize], m.vertices[b as usize]);
    let mid = [0, 1, 2].map(|k| (pa[k] + pb[k]) / 2.0);
    m.vertices.push([mid[0] * 1.05, mid[1] * 1.05, mid[2]]);
    let fin = (m.vertices.len() - 1) as u32;
    m.triangles.push([a, b, fin]);
    mid
}

#[test]
fn a_merged_scan_seam_away_from_the_openings_is_a_warning_with_its_place() {
    let mut m = spool();
    let t = triangle_near(&m, at(R_SPOOL, 135.0, 20.0));
    let mid = add_fin(&mut m, t);
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    assert!(
        run.stdout.contains("non-manifold edges 1"),
        "{}",
        run.stdout
    );
    assert_near(
        place_of(&run.stdout, "1 non-manifold edge(s), e.g. at"),
        mid[1].atan2(mid[0]).to_degrees(),
        mid[2],
        0.01,
        0.001,
    );
}

/// A triangle of the wall θ = 56° of the sleeve's slot at θ = 56..64°, z = 5..6, with a
/// corner on the bore: the slot's outline on the slicing cylinder (just outside the bore)
/// crosses it.
fn slot_wall_triangle(m: &Mesh) -> usize {
    let theta = |p: [f64; 3]| p[1].atan2(p[0]).to_degrees();
    let r = |p: [f64; 3]| p[0].hypot(p[1]);
    (0..m.triangles.len())
        .find(|&t| {
            let c = m.corners(t);
            c.iter()
                .all(|&p| (theta(p) - 56.0).abs() < 1e-6 && (5.0..=6.0).contains(&p[2]))
                && c.iter().any(|&p| (r(p) - R_BORE).abs() < 1e-6)
                && c.iter().any(|&p| r(p) > R_BORE + 1.0)
        })
        .expect("a wall triangle of the slot at the bore")
}

#[test]
fn a_merged_scan_seam_across_an_opening_edge_is_an_error_with_its_place() {
    // A second copy of a wall triangle of the sleeve's slot at θ = 56..64°, z = 5..6 (the
    // wall at θ = 56°, from the bore at r = 17.01 out to r = 22): the slot's outline crosses
    // that triangle, and its crossing edges now have three triangles each.
    let mut m = sleeve();
    let t = slot_wall_triangle(&m);
    let [a, b, c] = m.triangles[t];
    m.triangles.push([a, b, c]);
    let run = check(&[("sleeve", &m)]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("verdict: NOT usable"), "{}", run.stdout);
    let (line, theta, z) = place_of(&run.stdout, "is broken at");
    assert!(line.contains("ERROR"), "{line}");
    assert!(
        line.contains("non-manifold seam or duplicated triangle"),
        "{line}"
    );
    assert!(
        (theta - 56.0).abs() < 0.05 && (5.0..=6.0).contains(&z),
        "{line}"
    );
    assert!(run.stderr.contains("unusable"), "{}", run.stderr);
}

#[test]
fn a_self_intersection_on_the_slicing_cylinder_is_an_error_with_its_place() {
    // A small triangle piercing the wall θ = 2° of the spool's groove at θ = −2..2°,
    // z = 10..30, between the slicing cylinder (just inside the lands, r ≈ 16.9984) and the
    // lands (r = 17): there inside and outside are ambiguous for the slice. All three corners
    // lie outside the slicing cylinder, so the triangle's own free edges do not cut the
    // outline; only the crossing is an error.
    let mut m = spool();
    let n = m.vertices.len() as u32;
    m.vertices.push(at(16.9993, 1.7, 20.3));
    m.vertices.push(at(16.9993, 2.3, 20.3));
    m.vertices.push(at(16.9996, 2.05, 20.6));
    m.triangles.push([n, n + 1, n + 2]);
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let found = place_of(&run.stdout, "cross each other at");
    assert!(found.0.contains("ERROR"), "{}", found.0);
    assert!(found.0.contains("on the slicing cylinder"), "{}", found.0);
    assert!(!run.stdout.contains("is broken"), "{}", run.stdout);
    let (line, theta, z) = found;
    assert!(
        (theta - 2.0).abs() < 0.05 && (20.25..=20.65).contains(&z),
        "{line}"
    );
}

#[test]
fn a_self_intersection_off_the_slicing_cylinder_is_a_warning_with_its_place() {
    // Two flaps of a merged scan crossing each other just outside the spool's land
    // (r ≈ 17.0008, within the band looked at around the interface, but 2 µm from the
    // slicing cylinder at r ≈ 16.9987, where it does not change the outline).
    let mut m = spool();
    let n = m.vertices.len() as u32;
    m.vertices.push(at(17.001, 10.0, 25.0));
    m.vertices.push(at(17.001, 10.6, 25.0));
    m.vertices.push(at(17.001, 10.3, 25.6));
    m.vertices.push(at(17.0005, 10.3, 25.2));
    m.vertices.push(at(17.0011, 10.3, 25.2));
    m.vertices.push(at(17.0008, 10.3, 25.45));
    m.triangles.push([n, n + 1, n + 2]);
    m.triangles.push([n + 3, n + 4, n + 5]);
    let run = check(&[("spool", &m)]);
    assert_eq!(run.code, Some(0), "{}{}", run.stdout, run.stderr);
    let (line, theta, z) = place_of(&run.stdout, "cross each other at");
    assert!(
        line.contains("warning") && line.contains("off the slicing cylinder"),
        "{line}"
    );
    assert!(
        (theta - 10.3).abs() < 0.05 && (25.2..=25.45).contains(&z),
        "{line}"
    );
}

#[test]
fn a_hole_through_an_opening_edge_is_an_error_with_its_place() {
    // The wall θ = 56° of the sleeve's slot at θ = 56..64°, z = 5..6 torn open where it
    // meets the bore (a triangle of it missing, as where a scan saw no surface): the slot's
    // outline has a gap there.
    let mut m = sleeve();
    let t = slot_wall_triangle(&m);
    m.triangles.remove(t);
    let run = check(&[("sleeve", &m)]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    let found = place_of(&run.stdout, "is broken at");
    assert!(found.0.contains("ERROR"), "{}", found.0);
    assert!(found.0.contains("hole in the mesh"), "{}", found.0);
    let (line, theta, z) = found;
    assert!(
        (theta - 56.0).abs() < 0.05 && (5.0..=6.0).contains(&z),
        "{line}"
    );
    // One message on stderr, naming the file.
    let err = run.stderr.trim();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("flowareas: error:") && err.contains("sleeve.stl"),
        "{err}"
    );
}

#[test]
fn a_file_that_is_not_a_mesh_is_a_clear_error_and_no_report() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("spool.stl");
    std::fs::write(&p, b"hello").unwrap();
    let out_dir = dir.path().join("out");
    let out = Command::new(BIN)
        .arg("check")
        .arg(&p)
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("spool.stl") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!Path::new(&out_dir).join("check.json").exists());
}

#[test]
fn an_inside_out_part_is_an_error_that_names_it() {
    let mut flipped = spool();
    for t in &mut flipped.triangles {
        t.swap(1, 2);
    }
    let run = check(&[("spool", &flipped), ("sleeve", &sleeve())]);
    assert_eq!(run.code, Some(1), "{}{}", run.stdout, run.stderr);
    assert!(run.stdout.contains("verdict: NOT usable"), "{}", run.stdout);
    assert!(
        run.stderr.contains("spool.stl: the mesh is inside out")
            && run.stderr.contains("flip the normals"),
        "{}",
        run.stderr
    );
    assert!(!run.stdout.contains("sleeve.stl: the mesh is inside out"));
}

//! The same table from binary STL, OBJ and ASCII STL, and when both parts are moved by a
//! rigid motion that the manifest declares.

mod valve_common;
use hydrosteer_geometry::mesh::{read_mesh, write_ascii_stl, write_stl};
use hydrosteer_geometry::valve::FlowTable;
use valve_common::*;

fn largest_difference(a: &FlowTable, b: &FlowTable) -> f64 {
    assert_eq!(a.connections, b.connections);
    let mut d = 0.0f64;
    for (ra, rb) in a.rows.iter().zip(&b.rows) {
        for (pa, pb) in ra.iter().zip(rb) {
            d = d
                .max((pa.area - pb.area).abs() * 1e6)
                .max((pa.perimeter - pb.perimeter).abs() * 1e3);
        }
    }
    d
}

#[test]
fn stl_obj_and_ascii_give_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    generate(d);
    let m = d.join("valve.manifest.toml");
    let bin = table(&d.join("spool.stl"), &d.join("sleeve.stl"), &m);
    let obj = table(&d.join("spool.obj"), &d.join("sleeve.obj"), &m);
    for part in ["spool", "sleeve"] {
        let mesh = read_mesh(&d.join(format!("{part}.stl"))).unwrap();
        write_ascii_stl(&d.join(format!("{part}_ascii.stl")), &mesh).unwrap();
    }
    let ascii = table(&d.join("spool_ascii.stl"), &d.join("sleeve_ascii.stl"), &m);
    let (d_obj, d_ascii) = (
        largest_difference(&bin, &obj),
        largest_difference(&bin, &ascii),
    );
    println!("largest difference: OBJ {d_obj:e}, ASCII STL {d_ascii:e} (mm², mm)");
    assert_eq!(d_obj, 0.0);
    assert_eq!(d_ascii, 0.0);
}

#[test]
fn a_rigid_motion_declared_in_the_manifest_gives_the_same_table() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    generate(d);
    let base = table(
        &d.join("spool.stl"),
        &d.join("sleeve.stl"),
        &d.join("valve.manifest.toml"),
    );
    // Rotation about a skew axis by 37°, then a translation (mm).
    let (k, ang) = ([1.0f64, 2.0, 2.0], 37f64.to_radians());
    let n = (k[0] * k[0] + k[1] * k[1] + k[2] * k[2]).sqrt();
    let k = [k[0] / n, k[1] / n, k[2] / n];
    let (c, s) = (ang.cos(), ang.sin());
    let rot = |v: [f64; 3]| {
        let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
        let x = [
            k[1] * v[2] - k[2] * v[1],
            k[2] * v[0] - k[0] * v[2],
            k[0] * v[1] - k[1] * v[0],
        ];
        [0, 1, 2].map(|i| v[i] * c + x[i] * s + k[i] * kv * (1.0 - c))
    };
    let t = [12.5, -40.0, 7.25];
    let motion = |v: [f64; 3]| {
        let r = rot(v);
        [r[0] + t[0], r[1] + t[1], r[2] + t[2]]
    };
    for part in ["spool", "sleeve"] {
        let mut mesh = read_mesh(&d.join(format!("{part}.stl"))).unwrap();
        mesh.transform(motion);
        write_stl(&d.join(format!("{part}_moved.stl")), &mesh).unwrap();
    }
    let text = std::fs::read_to_string(d.join("valve.manifest.toml")).unwrap();
    let (o, dir_z, refx) = (motion([0.0; 3]), rot([0.0, 0.0, 1.0]), rot([1.0, 0.0, 0.0]));
    let moved_text = text
        .lines()
        .map(|l| {
            if l.starts_with("origin =") {
                format!("origin = [{:?}, {:?}, {:?}]", o[0], o[1], o[2])
            } else if l.starts_with("direction =") {
                format!(
                    "direction = [{:?}, {:?}, {:?}]",
                    dir_z[0], dir_z[1], dir_z[2]
                )
            } else if l.starts_with("reference =") {
                format!("reference = [{:?}, {:?}, {:?}]", refx[0], refx[1], refx[2])
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert_ne!(moved_text, text);
    std::fs::write(d.join("moved.manifest.toml"), moved_text).unwrap();
    let moved = table(
        &d.join("spool_moved.stl"),
        &d.join("sleeve_moved.stl"),
        &d.join("moved.manifest.toml"),
    );
    let diff = largest_difference(&base, &moved);
    let max_area = base
        .rows
        .iter()
        .flatten()
        .map(|p| p.area * 1e6)
        .fold(0.0, f64::max);
    println!(
        "rigid motion: largest difference {diff:e} (mm², mm) against areas up to {max_area:.3} mm²"
    );
    // Moved coordinates are rounded to f32 (≈ 4e-6 mm at 50 mm): far below this.
    assert!(diff < 1e-3 * max_area, "{diff}");
}

#[test]
fn a_slice_below_the_grooves_is_warned_about() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    generate(d);
    let m = d.join("valve.manifest.toml");
    let text = std::fs::read_to_string(&m).unwrap();
    assert!(text.contains("slice_depth = \"0.05 mm\""), "{text}");
    // the reference spool's grooves are 1.5 mm deep: a 2 mm slice passes under them
    let deep = d.join("deep.manifest.toml");
    std::fs::write(
        &deep,
        text.replace("slice_depth = \"0.05 mm\"", "slice_depth = \"2 mm\""),
    )
    .unwrap();
    let opts = hydrosteer_geometry::valve::SweepOptions {
        step_deg: 1.0,
        range_deg: 5.0,
        ..Default::default()
    };
    let t = hydrosteer_geometry::valve::flow_table(
        &d.join("spool.stl"),
        &d.join("sleeve.stl"),
        &deep,
        &opts,
    )
    .unwrap();
    assert_eq!(t.summary.spool_grooves, 0);
    assert!(
        t.warnings
            .iter()
            .any(|w| w.contains("cuts no groove") && w.contains("slice_depth")),
        "{:?}",
        t.warnings
    );
    // at the manifest's own depth: grooves found, no such warning
    let ok = hydrosteer_geometry::valve::flow_table(
        &d.join("spool.stl"),
        &d.join("sleeve.stl"),
        &m,
        &opts,
    )
    .unwrap();
    assert!(ok.summary.spool_grooves > 0);
    assert!(!ok.warnings.iter().any(|w| w.contains("cuts no groove")));
}

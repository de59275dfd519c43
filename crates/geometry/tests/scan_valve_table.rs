//! Issue 3 acceptance through the pipeline itself (`valve::flow_table`, what `flowareas mesh`
//! calls): the reference valve made scan-like (remeshed into dense isotropic triangles of at
//! most 0.4 mm, about half a million per part; σ = 20 µm on every vertex, small holes away
//! from the openings, a random rigid motion that the pipeline is not told: the manifest says
//! `axis = "fit"`) gives every connection's area within 2% of the clean table wherever the
//! clean area exceeds 1 mm², first and last open angles within 0.1°, and a fitted axis within
//! 0.05° and 10 µm of the truth. A hole through an opening's edge is an error naming θ and z.

mod scan_common;

use hydrosteer_geometry::Mesh;
use hydrosteer_geometry::mesh::write_stl;
use hydrosteer_geometry::scan::cylinder_fit::{axis_angle_deg, distance_to_axis};
use hydrosteer_geometry::scan::{PunchedHole, RigidMotion, ScanLikeOptions, scan_like};
use hydrosteer_geometry::valve::{self, FlowTable, SweepOptions, SynthOptions, ValveParams};
use std::path::{Path, PathBuf};

fn reference() -> valve::synth::ReferenceValve {
    reference_with(SynthOptions::default())
}

/// The reference valve with every opening rim sampled at most every 0.1 mm, as a scan of a
/// ~0.1 mm point spacing samples it (the CAD export has only the corners on the grooves'
/// and slots' axial sides; holes and circumferential sides are already denser).
fn reference_dense_rims() -> valve::synth::ReferenceValve {
    reference_with(SynthOptions {
        rim_spacing: Some(0.05e-3),
        ..SynthOptions::default()
    })
}

fn reference_with(opts: SynthOptions) -> valve::synth::ReferenceValve {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml");
    let params = ValveParams::read(&p).unwrap();
    valve::reference_valve(&params, &opts).unwrap()
}

/// Write the pair and a manifest into `dir`; returns the three paths.
fn write_pair(dir: &Path, spool: &Mesh, sleeve: &Mesh, manifest: &str) -> [PathBuf; 3] {
    let paths = [
        dir.join("spool.stl"),
        dir.join("sleeve.stl"),
        dir.join("valve.manifest.toml"),
    ];
    write_stl(&paths[0], spool).unwrap();
    write_stl(&paths[1], sleeve).unwrap();
    std::fs::write(&paths[2], manifest).unwrap();
    paths
}

fn table(p: &[PathBuf; 3]) -> Result<FlowTable, hydrosteer_geometry::GeometryError> {
    valve::flow_table(&p[0], &p[1], &p[2], &SweepOptions::default())
}

/// First and last angle with a non-zero area in column `c`.
fn open_range(t: &FlowTable, c: usize) -> Option<(f64, f64)> {
    let open: Vec<f64> = t
        .angles_deg
        .iter()
        .zip(&t.rows)
        .filter(|(_, r)| r[c].area > 0.0)
        .map(|(a, _)| *a)
        .collect();
    Some((*open.first()?, *open.last()?))
}

fn scanned(
    mesh: &Mesh,
    holes: &[PunchedHole],
    max_edge: f64,
    seed: u64,
    motion: &RigidMotion,
) -> Mesh {
    scanned_with(mesh, holes, max_edge, seed, motion, 0.020)
}

fn scanned_with(
    mesh: &Mesh,
    holes: &[PunchedHole],
    max_edge: f64,
    seed: u64,
    motion: &RigidMotion,
    noise_sigma: f64,
) -> Mesh {
    let mut s = scan_like(
        mesh,
        &ScanLikeOptions {
            max_edge,
            noise_sigma,
            holes: holes.to_vec(),
            seed,
        },
    );
    motion.apply_to(&mut s);
    s
}

/// Longest edge of the scan-like parts, mm: about half a million isotropic triangles per
/// part (docs/scan.md §5).
const SCAN_MAX_EDGE: f64 = 0.4;

/// The parts of [`reference_dense_rims`] remeshed isotropically at [`SCAN_MAX_EDGE`], once
/// per test binary.
fn remeshed_parts() -> (&'static Mesh, &'static Mesh) {
    static PARTS: std::sync::OnceLock<(Mesh, Mesh)> = std::sync::OnceLock::new();
    let p = PARTS.get_or_init(|| {
        let clean = reference_dense_rims();
        let (a, b) = rayon::join(
            || hydrosteer_geometry::scan::scanlike::dense(&clean.spool, SCAN_MAX_EDGE),
            || hydrosteer_geometry::scan::scanlike::dense(&clean.sleeve, SCAN_MAX_EDGE),
        );
        println!(
            "remeshed at {SCAN_MAX_EDGE} mm: spool {} and sleeve {} triangles",
            a.triangle_count(),
            b.triangle_count()
        );
        (a, b)
    });
    (&p.0, &p.1)
}

/// Worst relative area error (clean area > 1 mm²) and timing shift of each connection, for
/// the scan-like reference valve with noise `sigma` (mm); asserts the axis tolerance.
fn scan_table_errors(sigma: f64) -> Vec<(String, f64, f64)> {
    let clean = reference_dense_rims();
    let dir = tempfile::tempdir().unwrap();
    let clean_dir = dir.path().join("clean");
    let scan_dir = dir.path().join("scan");
    std::fs::create_dir_all(&clean_dir).unwrap();
    std::fs::create_dir_all(&scan_dir).unwrap();
    let clean_paths = write_pair(
        &clean_dir,
        &clean.spool,
        &clean.sleeve,
        &clean.manifest.to_toml(),
    );
    let t0 = table(&clean_paths).unwrap();

    // Holes on the sleeve's outside and at the spool's bore end, away from every opening.
    let holes = scan_common::holes_away_from_openings();
    let motion = scan_common::scan_motion();
    // Dense isotropic triangles (the remesh at 0.4 mm, done once for every noise level: the
    // remeshed parts have no edge above 0.4 mm, so `scan_like` keeps them and adds noise,
    // holes and motion only).
    let (dense_spool, dense_sleeve) = remeshed_parts();
    let spool = scanned_with(dense_spool, &holes, SCAN_MAX_EDGE, 1, &motion, sigma);
    let sleeve = scanned_with(dense_sleeve, &holes, SCAN_MAX_EDGE, 2, &motion, sigma);
    let mut fit_manifest = clean.manifest.clone();
    fit_manifest.fit_axis = true;
    let text = fit_manifest.to_toml();
    assert!(text.contains("axis = \"fit\""), "{text}");
    let scan_paths = write_pair(&scan_dir, &spool, &sleeve, &text);
    let start = std::time::Instant::now();
    let t1 = table(&scan_paths).unwrap();
    println!("scan table in {:.2} s", start.elapsed().as_secs_f64());

    assert_eq!(t1.frame.used, "fitted");
    let f = t1.frame.fitted.expect("fitted frame");
    let true_axis = motion.apply_dir(clean.manifest.direction);
    let angle = axis_angle_deg(f.axis_dir, true_axis);
    let offset = distance_to_axis(f.origin, motion.apply(clean.manifest.origin), true_axis);
    println!(
        "fitted axis {angle:.5}° and {:.2} µm from the truth; radii {:.4} / {:.4} mm; σ {:.1} µm; \
         slice depth {:.3} mm",
        offset * 1e3,
        f.radius_spool,
        f.radius_bore,
        f.noise_sigma * 1e3,
        t1.frame.slice_depth_mm
    );
    println!(
        "openings {:?}; outline fit {:?}",
        t1.summary, t1.frame.outline_fit
    );
    println!("clean openings {:?}", t0.summary);
    assert!(angle < 0.05, "axis angle error {angle}°");
    assert!(offset < 0.010, "axis offset {offset} mm");

    assert_eq!(t0.angles_deg, t1.angles_deg);
    let mut worst_all = Vec::new();
    for (c, name) in t0.connections.iter().enumerate() {
        let c1 = t1
            .column(name)
            .unwrap_or_else(|| panic!("{name} missing from the scan's table"));
        let mut worst: f64 = 0.0;
        let mut at = (0.0, 0.0, 0.0);
        for ((ang, r0), r1) in t0.angles_deg.iter().zip(&t0.rows).zip(&t1.rows) {
            let a0 = r0[c].area * 1e6;
            let e = ((r1[c1].area * 1e6 - a0) / a0).abs();
            if a0 > 1.0 && e > worst {
                worst = e;
                at = (*ang, a0, r1[c1].area * 1e6);
            }
        }
        println!("{name}: worst at {at:?}");
        let (o0, o1) = (open_range(&t0, c), open_range(&t1, c1));
        let shift = match (o0, o1) {
            (Some(a), Some(b)) => (a.0 - b.0).abs().max((a.1 - b.1).abs()),
            (None, None) => 0.0,
            _ => panic!("{name}: open in one table only: {o0:?} vs {o1:?}"),
        };
        println!(
            "{name}: worst area error {:.3}% (clean > 1 mm²), open {o0:?} vs {o1:?}, timing shift \
             {shift:.3}°",
            100.0 * worst
        );
        worst_all.push((name.clone(), worst, shift));
    }
    worst_all
}

fn assert_acceptance(errors: &[(String, f64, f64)]) {
    for (name, worst, shift) in errors {
        assert!(*worst < 0.02, "{name}: area error {:.3}%", 100.0 * worst);
        assert!(*shift < 0.1 + 1e-9, "{name}: timing shift {shift}°");
    }
}

/// The acceptance at σ = 20 µm (rims sampled every 0.05 mm at most, outlines
/// denoised by their fitted lines and arcs: docs/scan.md §2).
#[test]
fn scan_like_reference_valve_gives_the_clean_table_at_20_um() {
    assert_acceptance(&scan_table_errors(0.020));
}

/// The figures of docs/scan.md (error against noise, 0 to 30 µm): five scans, about half a
/// minute, so not in the default run (`--ignored`). The worst area error must grow with the
/// noise and stay within the acceptance up to 20 µm.
#[test]
#[ignore = "long (five scans): the noise table of docs/scan.md"]
fn error_against_noise_from_0_to_30_um() {
    let mut rows = Vec::new();
    for sigma_um in [0.0, 5.0, 10.0, 20.0, 30.0] {
        let e = scan_table_errors(sigma_um * 1e-3);
        let worst = e.iter().map(|x| x.1).fold(0.0, f64::max);
        let shift = e.iter().map(|x| x.2).fold(0.0, f64::max);
        rows.push((sigma_um, worst, shift));
    }
    println!("| σ (µm) | worst area error (clean > 1 mm²) | largest timing shift |");
    for (s, w, t) in &rows {
        println!("| {s} | {:.3} % | {t:.2}° |", 100.0 * w);
    }
    // Without noise the remeshed parts are not the CAD parts: every vertex stays on the
    // surface, but triangles across the facet creases of a hole's wall cut chords within
    // max_edge/200 (2 µm) of it. Measured: 0.04–0.09 % near 1 mm² on eight connections,
    // 0.27 % on LS-T (1.0047 against 1.0020 mm² at −2.05°), all smaller, none shifted.
    assert!(
        rows[0].1 < 5e-3 && rows[0].2 == 0.0,
        "noise-free scan: {rows:?}"
    );
    for w in rows.windows(2) {
        assert!(w[1].1 > w[0].1, "{rows:?}");
    }
    assert!(rows[3].1 < 0.02 && rows[3].2 < 0.1 + 1e-9, "{rows:?}");
}

/// The same acceptance at σ = 5 µm, and the error falls with the noise.
#[test]
fn scan_like_reference_valve_gives_the_clean_table_at_5_um() {
    let e5 = scan_table_errors(0.005);
    let e10 = scan_table_errors(0.010);
    let worst = |e: &[(String, f64, f64)]| e.iter().map(|x| x.1).fold(0.0, f64::max);
    println!(
        "worst area error: {:.3}% at 5 µm, {:.3}% at 10 µm",
        100.0 * worst(&e5),
        100.0 * worst(&e10)
    );
    assert!(worst(&e5) < worst(&e10));
    assert_acceptance(&e5);
}

#[test]
fn a_hole_through_an_opening_edge_is_an_error_naming_its_place() {
    let clean = reference();
    // The sleeve's holes at the interface, found on the clean sleeve: one of them gets a
    // hole punched on its rim at the bore.
    let o = hydrosteer_geometry::scan::interface_outline(&clean.sleeve, 17.5 + 0.001);
    let hole = o
        .openings()
        .find(|l| l.area > 1.0)
        .expect("a sleeve opening");
    let (theta, z) = (hole.centroid[0].to_radians(), hole.centroid[1]);
    let half_height = hole.points.iter().map(|p| p[1] - z).fold(0.0f64, f64::max);
    let rim = [17.5 * theta.cos(), 17.5 * theta.sin(), z + half_height];
    let motion = RigidMotion::random(7, 25.0);
    let spool = scanned(&clean.spool, &[], 1e3, 3, &motion);
    let sleeve = scanned(
        &clean.sleeve,
        &[PunchedHole {
            center: rim,
            radius: 0.6,
        }],
        1.0,
        4,
        &motion,
    );
    let mut m = clean.manifest.clone();
    m.fit_axis = true;
    let dir = tempfile::tempdir().unwrap();
    let paths = write_pair(dir.path(), &spool, &sleeve, &m.to_toml());
    let e = table(&paths)
        .expect_err("a hole on an opening's edge")
        .to_string();
    println!("{e}");
    assert!(e.contains("ambiguous"), "{e}");
    assert!(e.contains("θ =") && e.contains("z ="), "{e}");
    assert!(e.contains("Repair the mesh there"), "{e}");
    assert!(e.contains("sleeve"), "{e}");
}

/// The angular zero from a stated feature: the spool turned by 1.3° in its file (as a scan
/// of the spool alone would be) and the manifest saying "P-LG opens at −2.5°" give the
/// clean table again; without the feature the table is 1.3° off.
#[test]
fn the_angular_zero_from_a_stated_feature_undoes_a_turned_spool() {
    let clean = reference();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("clean"), dir.path().join("turned"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    let t0 = table(&write_pair(
        &a,
        &clean.spool,
        &clean.sleeve,
        &clean.manifest.to_toml(),
    ))
    .unwrap();
    let mut spool = clean.spool.clone();
    let (c, s) = (1.3f64.to_radians().cos(), 1.3f64.to_radians().sin());
    spool.transform(|v| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]);
    let mut m = clean.manifest.clone();
    let plain = table(&write_pair(&b, &spool, &clean.sleeve, &m.to_toml())).unwrap();
    m.zero = Some(valve::manifest::FeatureZero {
        connection: "P-LG".into(),
        edge: (-2.5f64).to_radians(),
    });
    let text = m.to_toml();
    assert!(text.contains("zero") && text.contains("P-LG"), "{text}");
    let t1 = table(&write_pair(&b, &spool, &clean.sleeve, &text)).unwrap();
    let z = t1.frame.zero.clone().expect("zero report");
    println!("{z:?}");
    // Turned by +1.3°, the spool meets P earlier: table angle = meshed angle + 1.3°.
    assert!((z.shift_deg + 1.3).abs() < 1e-3, "{z:?}");
    let worst = |t: &FlowTable| {
        let mut w: f64 = 0.0;
        for (r0, r1) in t0.rows.iter().zip(&t.rows) {
            for (p0, p1) in r0.iter().zip(r1) {
                w = w.max((p0.area - p1.area).abs() * 1e6);
            }
        }
        w
    };
    // The clean mesh's P-LG edge lies 0.0005° from the nominal −2.5° (facets), which moves
    // the steepest areas by ~0.002 mm².
    assert!(
        worst(&t1) < 0.01,
        "with the feature zero: {} mm²",
        worst(&t1)
    );
    assert!(worst(&plain) > 1.0, "without: {} mm²", worst(&plain));
    // A connection the valve does not have is an error naming the field.
    let bad = text.replace("connection = \"P-LG\"", "connection = \"P-X\"");
    let e = table(&write_pair(&b, &spool, &clean.sleeve, &bad))
        .expect_err("unknown connection")
        .to_string();
    assert!(e.contains("zero.connection"), "{e}");
}

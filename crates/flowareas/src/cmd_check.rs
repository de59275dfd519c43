//! `flowareas check MESH...`: a mesh-health report a person can act on, and a picture of the
//! unrolled interface with the openings found.
//!
//! Writes `check.json` and `<stem>_<surface>_unrolled.svg` per interface into `--out`, prints
//! the summary, and fails (non-zero exit) when a mesh cannot be used for flow areas.

use hydrosteer_geometry::mesh::read_mesh;
use hydrosteer_geometry::scan::FrameHint;
use hydrosteer_geometry::scan::check::{CheckReport, Role, check_meshes};
use hydrosteer_geometry::valve::{MANIFEST_FILE, Manifest};
use std::path::PathBuf;

/// The role of a mesh on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoleArg {
    /// The spool: its outer surface is the interface.
    Spool,
    /// The sleeve: its bore is the interface.
    Sleeve,
    /// Check both the outer surface and the bore.
    Unknown,
}

/// Arguments of `flowareas check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Meshes to check (STL binary or ASCII, or OBJ).
    #[arg(required = true)]
    pub meshes: Vec<PathBuf>,
    /// Valve manifest: its unit and axis (origin, direction, angular zero) are the hint of
    /// the fit; default: `valve.manifest.toml` beside the first mesh, if it exists.
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Role of each mesh, in order (default: from the file name, "spool" or "sleeve", else
    /// both surfaces are checked).
    #[arg(long, value_enum)]
    pub role: Vec<RoleArg>,
    /// Unit of the mesh coordinates when there is no manifest (mm, m, cm, in, um).
    #[arg(long)]
    pub unit: Option<String>,
    /// Folder for check.json and the pictures.
    #[arg(long, default_value = "check")]
    pub out: PathBuf,
}

/// Run the check; `Err` (one message) when a mesh cannot be used or an input is wrong.
pub fn run(args: &CheckArgs) -> Result<(), String> {
    let report = check(args)?;
    say_raw!("{}", report.summary());
    let written = report.write(&args.out).map_err(|e| e.to_string())?;
    for w in &written {
        say!("wrote {}", w.display());
    }
    if report.usable {
        Ok(())
    } else {
        let mut first: Vec<String> = report.pair_errors.clone();
        for p in &report.parts {
            first.extend(p.errors.iter().cloned());
        }
        Err(format!(
            "{} error(s) make the mesh unusable for flow areas; the first: {}",
            first.len(),
            first.first().cloned().unwrap_or_default()
        ))
    }
}

/// Read the inputs and build the report (no output written).
pub fn check(args: &CheckArgs) -> Result<CheckReport, String> {
    if !args.role.is_empty() && args.role.len() != args.meshes.len() {
        return Err(format!(
            "--role was given {} time(s) for {} mesh(es): give one role per mesh, in order, \
             or none",
            args.role.len(),
            args.meshes.len()
        ));
    }
    let manifest_path = args.manifest.clone().or_else(|| {
        let p = args.meshes.first()?.parent()?.join(MANIFEST_FILE);
        p.exists().then_some(p)
    });
    let mut hint = FrameHint::default();
    let mut unit = args.unit.clone();
    if let Some(p) = &manifest_path {
        let m = Manifest::read(p).map_err(|e| e.to_string())?;
        hint.axis_dir = Some(m.direction);
        hint.origin = Some(m.origin);
        hint.x_dir = Some(m.reference);
        if unit.is_none() {
            unit = Some(m.unit.name.to_string());
        }
    }
    // The files are read at the same time (one thread each): reading is a third of the
    // check of a 5 M-triangle pair, and the vertex merge of one file is serial.
    let meshes: Vec<Result<_, String>> = std::thread::scope(|scope| {
        let readers: Vec<_> = args
            .meshes
            .iter()
            .map(|path| scope.spawn(move || read_mesh(path).map_err(|e| e.to_string())))
            .collect();
        readers
            .into_iter()
            .map(|r| {
                r.join()
                    .unwrap_or_else(|_| Err("a mesh reader thread failed".to_string()))
            })
            .collect()
    });
    let mut inputs = Vec::new();
    for ((i, path), mesh) in args.meshes.iter().enumerate().zip(meshes) {
        let mesh = mesh?;
        let role = match args.role.get(i) {
            Some(RoleArg::Spool) => Role::Spool,
            Some(RoleArg::Sleeve) => Role::Sleeve,
            Some(RoleArg::Unknown) => Role::Unknown,
            None => Role::from_file_name(path),
        };
        inputs.push((path.clone(), mesh, role));
    }
    Ok(check_meshes(&inputs, &hint, unit.as_deref()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hydrosteer_geometry::mesh::write_stl;
    use hydrosteer_geometry::scan::grid_tube::valve_like_pair;
    use hydrosteer_geometry::scan::scanlike::{punch_holes, refine};
    use hydrosteer_geometry::scan::{PunchedHole, RigidMotion, ScanLikeOptions, scan_like};

    fn args(dir: &std::path::Path, meshes: Vec<PathBuf>) -> CheckArgs {
        CheckArgs {
            meshes,
            manifest: None,
            role: vec![],
            unit: None,
            out: dir.join("out"),
        }
    }

    #[test]
    fn scan_like_pair_is_usable_and_reports_its_land_hole() {
        let dir = tempfile::tempdir().unwrap();
        let (spool, sleeve) = valve_like_pair(1, 1);
        let opts = |seed, holes| ScanLikeOptions {
            max_edge: 0.4,
            noise_sigma: 0.02,
            holes,
            seed,
        };
        let hole = PunchedHole {
            center: [0.0, 17.0, 3.0],
            radius: 0.6,
        };
        let motion = RigidMotion::random(5, 20.0);
        let mut s = scan_like(&spool.mesh(), &opts(1, vec![hole]));
        let mut b = scan_like(&sleeve.mesh(), &opts(2, vec![]));
        motion.apply_to(&mut s);
        motion.apply_to(&mut b);
        let (ps, pb) = (dir.path().join("spool.stl"), dir.path().join("sleeve.stl"));
        write_stl(&ps, &s).unwrap();
        write_stl(&pb, &b).unwrap();
        let a = args(dir.path(), vec![ps, pb]);
        let report = check(&a).unwrap();
        assert!(report.usable, "{}", report.summary());
        assert_eq!(report.unit, "mm");
        let spool_check = &report.parts[0];
        assert_eq!(spool_check.role, Role::Spool);
        assert_eq!(spool_check.topology.holes.count, 1);
        let w = spool_check
            .warnings
            .iter()
            .find(|w| w.contains("hole in the mesh"))
            .unwrap();
        // Without a manifest the angular zero and the axial origin are the fit's own, but
        // the hole's distance from the axis is known.
        let place = spool_check
            .places
            .iter()
            .find(|p| p.what.starts_with("hole"))
            .unwrap();
        assert!((place.r - 17.0).abs() < 0.1, "{w}");
        // Sleeve: 18 openings found on the bore.
        assert_eq!(
            report.parts[1].interfaces[0].openings.len(),
            18,
            "{}",
            report.summary()
        );
        let f = report.frame.unwrap();
        assert!(f.axis_angle_deg < 0.05);
        run(&a).unwrap();
        assert!(dir.path().join("out/check.json").exists());
        let svg = std::fs::read_to_string(dir.path().join("out/sleeve_bore_unrolled.svg")).unwrap();
        assert!(svg.contains("<polygon") && svg.contains("18 openings"));
    }

    #[test]
    fn hole_on_an_opening_edge_makes_check_fail_with_its_place() {
        let dir = tempfile::tempdir().unwrap();
        let sleeve = refine(&valve_like_pair(1, 1).1.mesh(), 0.4);
        // On the wall of the slot at θ = 56..64°, z = 5..6: its edge at θ = 56°.
        let t = 56f64.to_radians();
        let m = punch_holes(
            &sleeve,
            &[PunchedHole {
                center: [17.01 * t.cos(), 17.01 * t.sin(), 5.5],
                radius: 0.3,
            }],
        );
        let p = dir.path().join("sleeve.stl");
        write_stl(&p, &m).unwrap();
        let err = run(&args(dir.path(), vec![p])).unwrap_err();
        println!("{err}");
        assert!(
            err.contains("outline of an opening on the bore") && err.contains("is broken"),
            "{err}"
        );
        assert!(err.contains("hole in the mesh"), "{err}");
        // The report and the picture are still written, so the user can see the place.
        assert!(dir.path().join("out/check.json").exists());
        assert!(dir.path().join("out/sleeve_bore_unrolled.svg").exists());
    }

    #[test]
    fn wrong_number_of_roles_and_missing_file_are_clear_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut a = args(dir.path(), vec![dir.path().join("a.stl")]);
        a.role = vec![RoleArg::Spool, RoleArg::Sleeve];
        assert!(run(&a).unwrap_err().contains("one role per mesh"));
        a.role.clear();
        let err = run(&a).unwrap_err();
        assert!(err.contains("a.stl") && err.contains("reading"), "{err}");
    }
}

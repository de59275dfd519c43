//! `areas/rotary_valve.csv` and its metadata: from two mesh files and a manifest to the table
//! of flow areas, perimeters and hydraulic diameters of every connection at every angle.

use super::flow_area::{Passage, SleeveOpening, SpoolOpening, sweep};
use super::manifest::{Manifest, TANK};
use super::openings::{openings, reaches_bore};
use super::part::{FittedRadii, Part, Role, check_pair_with};
use crate::error::{GeometryError, Result};
use crate::mesh::Mesh;
use crate::output::write_bytes_atomic;
use crate::polygon::is_convex;
use crate::scan::{self, FittedFrame, FrameHint};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Connections every table has (when their ports are declared), in this order.
pub const STANDARD: [&str; 7] = ["P-LG", "P-RG", "LG-L", "RG-R", "L-T", "R-T", "LS-T"];

/// Sweep settings.
#[derive(Debug, Clone, Copy)]
pub struct SweepOptions {
    /// Angle step, degrees (default 0.05).
    pub step_deg: f64,
    /// Half range, degrees: angles −range..=+range (default 15).
    pub range_deg: f64,
    /// Polygon simplification tolerance, metres (default 0.2 µm, far below any usable
    /// mesh's chord error).
    pub simplify_tol: f64,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            step_deg: 0.05,
            range_deg: 15.0,
            simplify_tol: 0.2e-6,
        }
    }
}

/// What was found at the interface (for the metadata and messages).
#[derive(Debug, Clone, serde::Serialize)]
pub struct OpeningsSummary {
    /// Sleeve openings per port, in port order.
    pub sleeve_per_port: Vec<(String, usize)>,
    /// Spool grooves.
    pub spool_grooves: usize,
    /// Spool openings to the bore (tank).
    pub spool_tank_openings: usize,
    /// Slice radius used on the sleeve, mm.
    pub sleeve_slice_radius_mm: f64,
    /// Slice radius used on the spool, mm.
    pub spool_slice_radius_mm: f64,
    /// Triangles of each part.
    pub triangles: (usize, usize),
}

/// The computed table.
#[derive(Debug, Clone)]
pub struct FlowTable {
    /// Relative angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Connection names ("P-LG"), column order.
    pub connections: Vec<String>,
    /// `rows[i][c]`: connection c at angle i.
    pub rows: Vec<Vec<Passage>>,
    /// Non-fatal findings.
    pub warnings: Vec<String>,
    /// What was found.
    pub summary: OpeningsSummary,
    /// SHA-256 of the spool and sleeve files as read.
    pub mesh_sha256: [String; 2],
    /// Which frame was used, and the fitted one.
    pub frame: FrameReport,
}

/// The valve frame of a table, for the metadata.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FrameReport {
    /// "fitted" (manifest `axis = "fit"`) or "manifest" (the manifest declares the axis and
    /// wins).
    pub used: &'static str,
    /// The frame fitted from the meshes (mesh coordinates and unit): axis, radii, residuals,
    /// angle and offset between the parts' axes; `None` if the fit failed on a declared axis.
    pub fitted: Option<FittedFrame>,
    /// How the sign of the axis was chosen.
    pub axis_sign: &'static str,
    /// Slice depth used inside each wall, mm: the manifest's, or the noise band if larger.
    pub slice_depth_mm: f64,
    /// Interface vertices snapped onto the fitted cylinders (spool, sleeve).
    pub snapped_vertices: (usize, usize),
}

type Sliced = (Vec<super::openings::Opening>, usize);

/// Both parts in the fitted frame (interfaces snapped in memory, metres), with the sleeve's
/// openings. The fit fixes the axis line only: its sign is the one that puts a sleeve
/// opening in every port band of the manifest (the bands are measured from the lower end of
/// the sleeve's bore along the axis). Openings made ambiguous by a defect are an error.
#[allow(clippy::too_many_arguments)]
fn fitted_pair(
    frame: &FittedFrame,
    paths: [&Path; 2],
    raw: [&Mesh; 2],
    sha: [String; 2],
    manifest: &Manifest,
    depth: f64,
    tol: f64,
    sense: Option<usize>,
    warnings: &mut Vec<String>,
) -> std::result::Result<(Part, Part, Sliced, FrameReport), Sense> {
    let unit = manifest.unit.metres;
    let [spool_path, sleeve_path] = paths;
    let flipped = {
        let (mut fs, mut fb) = (frame.spool, frame.sleeve);
        fs.axis_dir = fs.axis_dir.map(|c| -c);
        fb.axis_dir = fb.axis_dir.map(|c| -c);
        fb.axial_range = (-fb.axial_range.1, -fb.axial_range.0);
        scan::valve_frame_from_fits(spool_path, fs, sleeve_path, fb, &FrameHint::default())?
    };
    // (score, every band found, frame, spool, sleeve, snapped counts, sleeve openings)
    type Candidate = (usize, bool, FittedFrame, Mesh, Mesh, (usize, usize), Sliced);
    let mut best: Option<Candidate> = None;
    let mut tie = false;
    for (k, f) in [*frame, flipped].iter().enumerate() {
        if sense.is_some_and(|want| want != k) {
            continue;
        }
        let (mut s, mut b, ns, nb) = scan::snapped_pair_in_frame(f, raw[0], raw[1]);
        if k == 0 || sense.is_some() {
            check_ambiguities(&s, &b, f, [spool_path, sleeve_path], depth / unit)?;
        }
        s.transform(|p| p.map(|c| c * unit));
        b.transform(|p| p.map(|c| c * unit));
        let sliced = openings(
            &b,
            f.radius_bore * unit + depth,
            manifest.interface_radius,
            tol,
            sleeve_path,
        )?;
        let in_band = |z: f64| manifest.ports.iter().any(|p| z >= p.z_min && z <= p.z_max);
        let score = sliced.0.iter().filter(|o| in_band(o.centre()[1])).count();
        let all = manifest.ports.iter().all(|p| {
            sliced
                .0
                .iter()
                .any(|o| (p.z_min..=p.z_max).contains(&o.centre()[1]))
        });
        let better = match &best {
            None => true,
            Some((bs, ball, ..)) => {
                if (all, score) == (*ball, *bs) {
                    tie = true;
                }
                (all, score) > (*ball, *bs)
            }
        };
        if better {
            best = Some((score, all, *f, s, b, (ns, nb), sliced));
        }
    }
    let (_, _, f, s, b, snapped, sliced) = best.expect("two candidates");
    if tie {
        return Err(Sense::Tie);
    }
    let spool = Part::in_frame(
        spool_path,
        Role::Spool,
        s,
        sha[0].clone(),
        manifest,
        warnings,
    )?;
    let sleeve = Part::in_frame(
        sleeve_path,
        Role::Sleeve,
        b,
        sha[1].clone(),
        manifest,
        warnings,
    )?;
    let report = FrameReport {
        used: "fitted",
        fitted: Some(f),
        axis_sign: "the sense that puts a sleeve opening in every port band (origin at the \
                    lower end of the sleeve bore, angular zero along the file's x axis)",
        slice_depth_mm: depth * 1e3,
        snapped_vertices: snapped,
    };
    Ok((spool, sleeve, sliced, report))
}

/// An opening edge crossed by a hole or a non-manifold seam cannot be followed: an error
/// naming the place (fitted frame), rather than a wrong table. Both parts are cut just off
/// their snapped surfaces and at the slicing depth `depth` (mesh unit).
fn check_ambiguities(
    spool: &Mesh,
    sleeve: &Mesh,
    f: &FittedFrame,
    paths: [&Path; 2],
    depth: f64,
) -> Result<()> {
    for (mesh, r, sign, path, what) in [
        (sleeve, f.radius_bore, 1.0, paths[1], "sleeve"),
        (spool, f.radius_spool, -1.0, paths[0], "spool"),
    ] {
        let just_off = 2.0 * scan::interface_outline::max_sagitta(mesh, r) + 1e-6 * r;
        for d in [just_off, depth] {
            let o = scan::interface_outline(mesh, r + sign * d);
            if let Some(a) = o.ambiguities.first() {
                let kind = if a.triangles_on_edge == 1 {
                    "a hole in the mesh"
                } else {
                    "a non-manifold edge"
                };
                return Err(GeometryError::InvalidGeometry {
                    path: path.into(),
                    message: format!(
                        "an opening of the {what} at the interface is ambiguous: {kind} crosses \
                         its edge at θ = {:.2}°, z = {:.3} (mesh unit, fitted frame: origin at \
                         the lower end of the sleeve bore, θ from the file's x axis), {} such \
                         place(s) on the cylinder r = {:.4}. Repair the mesh there (fill the \
                         hole, or rescan that edge); a table from it would be wrong.",
                        a.theta_deg,
                        a.z,
                        o.ambiguities.len(),
                        r + sign * d
                    ),
                });
            }
        }
    }
    Ok(())
}

impl FlowTable {
    /// Column index of a connection.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.connections.iter().position(|c| c == name)
    }
}

/// Angles −range..=range by `step` (degrees); the range must be a whole number of steps.
pub fn angles(step_deg: f64, range_deg: f64) -> std::result::Result<Vec<f64>, String> {
    if !(step_deg > 0.0 && step_deg.is_finite() && (0.0..=180.0).contains(&range_deg)) {
        return Err(format!(
            "step {step_deg}° must be positive and range {range_deg}° in 0..180"
        ));
    }
    let n = range_deg / step_deg;
    if (n - n.round()).abs() > 1e-6 {
        return Err(format!(
            "the range {range_deg}° is not a whole number of steps of {step_deg}°"
        ));
    }
    let n = n.round() as i64;
    Ok((-n..=n).map(|i| i as f64 * step_deg).collect())
}

/// Read both parts and the manifest and compute the table.
///
/// With the axis declared in the manifest, the parts are put in that frame (the manifest
/// wins); the cylinder fit still gives the radii for the interpenetration check and the noise
/// band. With `axis = "fit"`, the frame is fitted from the parts (`scan::fit_valve_frame`),
/// the interfaces are snapped onto the fitted cylinders in memory, openings made ambiguous by
/// a defect are an error, and the sense of the axis is the one that puts a sleeve opening in
/// every port band; when both senses do (symmetric bands), both tables are computed and must
/// agree (a mirror-symmetric valve), else the manifest must declare the axis. In both cases
/// the slice depth is the manifest's or the fitted noise band, whichever is larger.
pub fn flow_table(
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
) -> Result<FlowTable> {
    match flow_table_sensed(spool_path, sleeve_path, manifest_path, opts, None) {
        Err(Sense::Tie) => {
            let a = flow_table_sensed(spool_path, sleeve_path, manifest_path, opts, Some(0))
                .map_err(Sense::into_error)?;
            let b = flow_table_sensed(spool_path, sleeve_path, manifest_path, opts, Some(1))
                .map_err(Sense::into_error)?;
            match tables_differ(&a, &b) {
                None => {
                    let mut a = a;
                    a.frame.axis_sign = "either sense: the port bands are symmetric and both \
                                         senses give the same table (mirror-symmetric valve)";
                    Ok(a)
                }
                Some(why) => Err(GeometryError::InvalidGeometry {
                    path: manifest_path.into(),
                    message: format!(
                        "axis = \"fit\": both senses of the fitted axis put the sleeve's \
                         openings into the port bands, and they give different tables ({why}). \
                         Declare the [axis] table (origin, direction) in the manifest."
                    ),
                }),
            }
        }
        r => r.map_err(Sense::into_error),
    }
}

/// A table computation that may stop because the sense of a fitted axis is undecided.
enum Sense {
    Tie,
    Error(GeometryError),
}

impl Sense {
    fn into_error(self) -> GeometryError {
        match self {
            Sense::Error(e) => e,
            Sense::Tie => unreachable!("the sense is forced"),
        }
    }
}

impl From<GeometryError> for Sense {
    fn from(e: GeometryError) -> Self {
        Sense::Error(e)
    }
}

/// Where two tables of the same valve differ: an area by more than 1% of the connection's
/// largest area plus 0.05 mm² (the scatter a 20 µm scan leaves on a Ø 1 mm hole), or a first
/// or last open angle by more than 0.1°.
fn tables_differ(a: &FlowTable, b: &FlowTable) -> Option<String> {
    if a.connections != b.connections {
        return Some(format!(
            "connections {:?} vs {:?}",
            a.connections, b.connections
        ));
    }
    for (c, name) in a.connections.iter().enumerate() {
        let open = |t: &FlowTable| {
            let on: Vec<f64> = t
                .angles_deg
                .iter()
                .zip(&t.rows)
                .filter(|(_, r)| r[c].area > 0.0)
                .map(|(x, _)| *x)
                .collect();
            (on.first().copied(), on.last().copied())
        };
        let (oa, ob) = (open(a), open(b));
        let near = |x: Option<f64>, y: Option<f64>| match (x, y) {
            (Some(x), Some(y)) => (x - y).abs() <= 0.1 + 1e-9,
            (None, None) => true,
            _ => false,
        };
        if !near(oa.0, ob.0) || !near(oa.1, ob.1) {
            return Some(format!("{name} open over {oa:?} vs {ob:?} degrees"));
        }
        let peak = a.rows.iter().map(|r| r[c].area).fold(0.0, f64::max);
        for ((ang, ra), rb) in a.angles_deg.iter().zip(&a.rows).zip(&b.rows) {
            let d = (ra[c].area - rb[c].area).abs();
            if d > 0.01 * peak + 5e-8 {
                return Some(format!(
                    "{name} at {ang}°: {:.4} vs {:.4} mm²",
                    ra[c].area * 1e6,
                    rb[c].area * 1e6
                ));
            }
        }
    }
    None
}

fn flow_table_sensed(
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
    sense: Option<usize>,
) -> std::result::Result<FlowTable, Sense> {
    // FLOWAREAS_PROFILE=1 prints the time of each phase to stderr (for benchmarks).
    let profile = std::env::var_os("FLOWAREAS_PROFILE").is_some();
    let t0 = std::time::Instant::now();
    let phase = |name: &str| {
        if profile {
            eprintln!(
                "profile: {name} done at {:.3} s",
                t0.elapsed().as_secs_f64()
            );
        }
    };
    let manifest = Manifest::read(manifest_path)?;
    let angle_list = angles(opts.step_deg, opts.range_deg).map_err(|m| GeometryError::Config {
        path: manifest_path.into(),
        field: "--step/--range".into(),
        message: m,
    })?;
    let (spool_read, sleeve_read) = rayon::join(
        || super::part::read_and_hash(spool_path),
        || super::part::read_and_hash(sleeve_path),
    );
    let ((spool_raw, spool_sha), (sleeve_raw, sleeve_sha)) = (spool_read?, sleeve_read?);
    phase("read");
    let mut warnings = Vec::new();
    let r_i = manifest.interface_radius;
    let unit = manifest.unit.metres;
    let hint = if manifest.fit_axis {
        FrameHint::default()
    } else {
        FrameHint {
            axis_dir: Some(manifest.direction),
            origin: Some(manifest.origin),
            x_dir: Some(manifest.reference),
            ..FrameHint::default()
        }
    };
    let fit = scan::fit_valve_frame(spool_path, &spool_raw, sleeve_path, &sleeve_raw, &hint);
    let fit = match fit {
        Ok(f) => Some(f),
        Err(e) if !manifest.fit_axis => {
            // A declared axis does not need the fit; the vertex-based pair check then applies
            // (fine for CAD exports, too strict for a scan).
            warnings.push(format!(
                "the cylinder fit of the interface failed ({e}); the manifest's axis is used and \
                 interpenetration is checked on vertex extremes"
            ));
            None
        }
        Err(e) => return Err(e.into()),
    };
    let fitted = fit.map(|f| FittedRadii {
        spool: f.radius_spool * unit,
        bore: f.radius_bore * unit,
        sigma_spool: f.spool.sigma * unit,
        sigma_bore: f.sleeve.sigma * unit,
    });
    // The slice must not meet the noise of the interface surfaces: it goes at least the
    // noise band (6σ) inside each wall. Snapped interfaces (fitted frame) would not need
    // it, but it costs nothing measurable there (LG-L at σ = 20 µm: 3.78 % instead of
    // 3.66 %, same timing) and keeps one rule for both frames.
    let depth = match fit {
        Some(f) => manifest.slice_depth.max(f.band * unit),
        None => manifest.slice_depth,
    };
    let (spool, sleeve, frame_report, sleeve_sliced) = match fit {
        Some(frame) if manifest.fit_axis => {
            let (spool, sleeve, sliced, report) = fitted_pair(
                &frame,
                [spool_path, sleeve_path],
                [&spool_raw, &sleeve_raw],
                [spool_sha, sleeve_sha],
                &manifest,
                depth,
                opts.simplify_tol,
                sense,
                &mut warnings,
            )?;
            (spool, sleeve, report, Some(sliced))
        }
        _ => {
            let to_frame = manifest.to_valve_frame();
            let mut parts = Vec::new();
            for (mut mesh, sha, path, role) in [
                (spool_raw, spool_sha, spool_path, Role::Spool),
                (sleeve_raw, sleeve_sha, sleeve_path, Role::Sleeve),
            ] {
                mesh.vertices.par_iter_mut().for_each(|v| *v = to_frame(*v));
                parts.push(Part::in_frame(
                    path,
                    role,
                    mesh,
                    sha,
                    &manifest,
                    &mut warnings,
                )?);
            }
            let sleeve = parts.pop().expect("two parts");
            let spool = parts.pop().expect("two parts");
            let report = FrameReport {
                used: "manifest",
                fitted: fit,
                axis_sign: "declared by the manifest",
                slice_depth_mm: depth * 1e3,
                snapped_vertices: (0, 0),
            };
            (spool, sleeve, report, None)
        }
    };
    phase("read, frame, closedness and axis checks");
    check_pair_with(&spool, &sleeve, &manifest, fitted, depth)?;
    // Fitted frame: slice just outside the fitted (snapped) surfaces; declared frame: around
    // the manifest's interface radius.
    let (s_sleeve, s_spool) = match (manifest.fit_axis, fitted) {
        (true, Some(f)) => (f.bore + depth, f.spool - depth),
        _ => (r_i + depth, r_i - depth),
    };
    let (sl, sp) = rayon::join(
        || match sleeve_sliced {
            Some(done) => Ok(done),
            None => openings(&sleeve.mesh, s_sleeve, r_i, opts.simplify_tol, sleeve_path),
        },
        || openings(&spool.mesh, s_spool, r_i, opts.simplify_tol, spool_path),
    );
    let ((sleeve_ops, sleeve_around), (spool_ops, spool_around)) = (sl?, sp?);
    phase("pair check and slicing");
    for (n, role, path) in [
        (sleeve_around, "sleeve", sleeve_path),
        (spool_around, "spool", spool_path),
    ] {
        if n > 2 {
            warnings.push(format!(
                "{}: {n} loops around the whole circumference at the interface (2 are the part's \
                 ends): annular grooves there are not openings of this tool and are ignored",
                path.display()
            ));
            let _ = role;
        }
    }
    // Sleeve openings to ports by axial band.
    let bands = &manifest.ports;
    let names = manifest.port_names();
    let mut sleeve_open = Vec::new();
    for o in sleeve_ops {
        let z = o.centre()[1];
        match bands.iter().find(|p| z >= p.z_min && z <= p.z_max) {
            Some(b) => {
                let port = names.iter().position(|n| *n == b.name).expect("declared");
                sleeve_open.push(SleeveOpening {
                    convex: is_convex(&o.polygon),
                    opening: o,
                    port,
                });
            }
            None => warnings.push(format!(
                "{}: a sleeve opening at θ = {:.2}°, z = {:.3} mm lies in no port band of the \
                 manifest and is ignored",
                sleeve_path.display(),
                (o.centre()[0] / r_i).to_degrees(),
                z * 1e3
            )),
        }
    }
    for b in bands {
        let found = sleeve_open.iter().any(|s| {
            let z = s.opening.centre()[1];
            z >= b.z_min && z <= b.z_max
        });
        if !found {
            return Err(Sense::Error(GeometryError::InvalidGeometry {
                path: manifest_path.into(),
                message: format!(
                    "port '{}' (band z {:.3} .. {:.3} mm) has no sleeve opening in its band: \
                     check the band against the sleeve's holes, or remove the port",
                    b.name,
                    b.z_min * 1e3,
                    b.z_max * 1e3
                ),
            }));
        }
    }
    let mut per_port = vec![0usize; names.len()];
    for s in &sleeve_open {
        per_port[s.port] += 1;
    }
    let tank = reaches_bore(&spool.mesh, &spool_ops, s_spool, r_i);
    let spool_open: Vec<SpoolOpening> = spool_ops
        .into_iter()
        .zip(tank)
        .map(|(opening, to_tank)| SpoolOpening {
            convex: is_convex(&opening.polygon),
            opening,
            to_tank,
        })
        .collect();
    if spool_open.is_empty() {
        return Err(Sense::Error(GeometryError::InvalidGeometry {
            path: spool_path.into(),
            message: "the spool has no opening (groove or drilling) at the interface".into(),
        }));
    }
    phase("ports and tank rays");
    let radians: Vec<f64> = angle_list.iter().map(|a| a.to_radians()).collect();
    let n = names.len();
    let sweep = sweep(&radians, r_i, &spool_open, &sleeve_open, n);
    phase("sweep");
    // Names and columns.
    let port_name = |i: usize| {
        if i == n {
            TANK.to_string()
        } else {
            names[i].clone()
        }
    };
    let name = |a: usize, b: usize| {
        let (x, y) = (port_name(a), port_name(b));
        let fwd = format!("{x}-{y}");
        let rev = format!("{y}-{x}");
        if STANDARD.contains(&rev.as_str()) {
            rev
        } else {
            fwd
        }
    };
    let mut keys: Vec<(usize, usize)> = Vec::new();
    for s in STANDARD {
        let (a, b) = s.split_once('-').unwrap();
        let ia = if a == TANK {
            Some(n)
        } else {
            names.iter().position(|p| p == a)
        };
        let ib = if b == TANK {
            Some(n)
        } else {
            names.iter().position(|p| p == b)
        };
        if let (Some(ia), Some(ib)) = (ia, ib) {
            keys.push((ia.min(ib), ia.max(ib)));
        }
    }
    let mut extra: Vec<(usize, usize)> = sweep.iter().flat_map(|m| m.keys().copied()).collect();
    extra.sort();
    extra.dedup();
    for k in extra {
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let rows = sweep
        .iter()
        .map(|m| {
            keys.iter()
                .map(|k| m.get(k).copied().unwrap_or_default())
                .collect()
        })
        .collect();
    let summary = OpeningsSummary {
        sleeve_per_port: names.iter().cloned().zip(per_port).collect(),
        spool_grooves: spool_open.iter().filter(|o| !o.to_tank).count(),
        spool_tank_openings: spool_open.iter().filter(|o| o.to_tank).count(),
        sleeve_slice_radius_mm: s_sleeve * 1e3,
        spool_slice_radius_mm: s_spool * 1e3,
        triangles: (spool.mesh.triangle_count(), sleeve.mesh.triangle_count()),
    };
    Ok(FlowTable {
        angles_deg: angle_list,
        connections: keys.iter().map(|&(a, b)| name(a, b)).collect(),
        rows,
        warnings,
        summary,
        mesh_sha256: [spool.sha256.clone(), sleeve.sha256.clone()],
        frame: frame_report,
    })
}

/// The CSV text: `angle_deg`, then `C_area_mm2`, `C_perimeter_mm`, `C_dh_mm` per connection.
pub fn csv_text(t: &FlowTable) -> String {
    let mut s = String::from("angle_deg");
    for c in &t.connections {
        s.push_str(&format!(",{c}_area_mm2,{c}_perimeter_mm,{c}_dh_mm"));
    }
    s.push('\n');
    for (a, row) in t.angles_deg.iter().zip(&t.rows) {
        s.push_str(&format!("{}", (a * 1e6).round() / 1e6));
        for p in row {
            s.push_str(&format!(
                ",{:.6},{:.6},{:.6}",
                p.area * 1e6,
                p.perimeter * 1e3,
                p.hydraulic_diameter() * 1e3
            ));
        }
        s.push('\n');
    }
    s
}

/// Write `rotary_valve.csv` and `rotary_valve.meta.json` into `out`. Both are prepared in
/// memory first, so a failure leaves neither half-written.
pub fn write_table(
    t: &FlowTable,
    out: &Path,
    inputs: [&Path; 3],
    opts: &SweepOptions,
    tool_version: &str,
) -> Result<Vec<PathBuf>> {
    let csv = csv_text(t);
    let manifest_text = std::fs::read_to_string(inputs[2])
        .map_err(|e| GeometryError::io(inputs[2], "reading", e))?;
    let manifest_json: serde_json::Value = toml::from_str::<toml::Value>(&manifest_text)
        .ok()
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or(serde_json::Value::Null);
    std::fs::create_dir_all(out).map_err(|e| GeometryError::io(out, "creating the folder", e))?;
    let mut ins = Vec::new();
    let hashes = [
        t.mesh_sha256[0].clone(),
        t.mesh_sha256[1].clone(),
        crate::output::sha256_hex(manifest_text.as_bytes()),
    ];
    for ((role, p), h) in ["spool", "sleeve", "manifest"]
        .iter()
        .zip(inputs)
        .zip(hashes)
    {
        // Named relative to the meta file's folder, so a checkout anywhere can re-hash them.
        let rel = crate::output::path_relative_to(out, p);
        ins.push(serde_json::json!({"role": role, "path": rel.display().to_string(), "sha256": h}));
    }
    let meta = serde_json::json!({
        "table": "rotary_valve.csv",
        "tool": {"name": "flowareas", "version": tool_version},
        // What the simulator prints when the table is stale.
        "command": format!(
            "flowareas mesh {} {} --manifest {} --step {} --range {} --out {}",
            inputs[0].display(),
            inputs[1].display(),
            inputs[2].display(),
            opts.step_deg,
            opts.range_deg,
            out.display()
        ),
        "created": crate::output::utc_now_rfc3339(),
        "inputs": ins,
        "manifest": manifest_json,
        "manifest_text": manifest_text,
        "step_deg": opts.step_deg,
        "range_deg": opts.range_deg,
        "rows": t.angles_deg.len(),
        "connections": t.connections,
        "angle_convention": "angle_deg = spool angle minus sleeve angle about the valve axis \
            (right-hand rule); negative = steering right. The axis is the manifest's when it \
            declares one (frame.used = manifest), else the fitted one (frame.used = fitted)",
        "method": "openings sliced at the interface cylinder and unrolled (x = R·θ, z); overlap \
            windows by polygon intersection; holes in parallel add; a groove between two ports \
            is two windows in series (1/A² = 1/A1² + 1/A2², D_h of the smaller window); tank \
            openings (spool drillings to the bore) connect directly",
        "simplify_tolerance_mm": opts.simplify_tol * 1e3,
        "openings": t.summary,
        "frame": t.frame,
        "warnings": t.warnings,
    });
    let meta_text = serde_json::to_string_pretty(&meta).expect("json") + "\n";
    let csv_path = out.join("rotary_valve.csv");
    let meta_path = out.join("rotary_valve.meta.json");
    write_bytes_atomic(&csv_path, csv.as_bytes())?;
    write_bytes_atomic(&meta_path, meta_text.as_bytes())?;
    Ok(vec![csv_path, meta_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_angles_are_601_from_minus_15() {
        let a = angles(0.05, 15.0).unwrap();
        assert_eq!(a.len(), 601);
        assert_eq!(a[0], -15.0);
        assert_eq!(a[300], 0.0);
        assert!((a[600] - 15.0).abs() < 1e-12);
        assert!(angles(0.07, 15.0).is_err());
    }
}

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
    /// The opening outlines' in-plane denoising (fitted frame only, `scan::rim_fit`).
    pub outline_fit: Option<OutlineFitReport>,
    /// The angular zero from a stated feature (manifest `zero`), if one was asked for.
    pub zero: Option<ZeroReport>,
}

/// Where the stated feature of the manifest's `zero` was found.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ZeroReport {
    /// The connection whose edge fixes the zero.
    pub connection: String,
    /// The table angle asked for that edge, degrees.
    pub edge_deg: f64,
    /// Where the edge lies at the meshes' own relative position, degrees.
    pub found_at_deg: f64,
    /// Added to every table angle to get the meshes' relative angle, degrees.
    pub shift_deg: f64,
}

/// The shift that puts the open/closed edge of `z.connection` nearest to the meshes' own
/// relative position at `z.edge`: searched outward from 0 in 0.02° steps, then bisected to
/// 1e-9 rad.
fn feature_zero(
    z: &super::manifest::FeatureZero,
    r_unroll: f64,
    spool: &[SpoolOpening],
    sleeve: &[SleeveOpening],
    names: &[String],
    manifest_path: &Path,
) -> Result<ZeroReport> {
    let n = names.len();
    let index = |p: &str| {
        if p == TANK {
            Some(n)
        } else {
            names.iter().position(|x| x == p)
        }
    };
    let bad = |message: String| GeometryError::Config {
        path: manifest_path.into(),
        field: "zero.connection".into(),
        message,
    };
    let (a, b) = z
        .connection
        .split_once('-')
        .and_then(|(a, b)| Some((index(a)?, index(b)?)))
        .ok_or_else(|| bad(format!("'{}' names an unknown port", z.connection)))?;
    let key = (a.min(b), a.max(b));
    let open = |phi: f64| {
        super::flow_area::passages_at(phi, r_unroll, spool, sleeve, n)
            .get(&key)
            .is_some_and(|p| p.area > 0.0)
    };
    let step = 0.02f64.to_radians();
    let mut found = None;
    'search: for k in 0..3000 {
        for sign in [1.0, -1.0] {
            let (p0, p1) = (sign * k as f64 * step, sign * (k + 1) as f64 * step);
            if open(p0) != open(p1) {
                let (mut lo, mut hi) = (p0, p1);
                let o0 = open(lo);
                while (hi - lo).abs() > 1e-9 {
                    let mid = 0.5 * (lo + hi);
                    if open(mid) == o0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                found = Some(0.5 * (lo + hi));
                break 'search;
            }
        }
    }
    let at = found.ok_or_else(|| {
        bad(format!(
            "{} neither opens nor closes within ±60° of the meshes' relative position: name a              connection that has an edge",
            z.connection
        ))
    })?;
    Ok(ZeroReport {
        connection: z.connection.clone(),
        edge_deg: z.edge.to_degrees(),
        found_at_deg: at.to_degrees(),
        shift_deg: (at - z.edge).to_degrees(),
    })
}

/// What the in-plane denoising of the opening outlines did (fitted frame).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct OutlineFitReport {
    /// Line and arc primitives fitted over all openings (spool, sleeve).
    pub primitives: (usize, usize),
    /// Largest RMS distance of an opening's outline points from its primitives, µm (spool,
    /// sleeve): about the in-plane noise of the rims.
    pub worst_residual_um: (f64, f64),
    /// Largest noise σ an outline's segmentation used, µm (spool, sleeve): the outline's own
    /// in-plane noise, or the fitted surface noise if larger.
    pub sigma_um: (f64, f64),
    /// Outline points outside the tolerance band (4σ) of their primitive (spool, sleeve).
    pub outliers: (usize, usize),
    /// Openings whose fit moved the area by more than 2σ·perimeter and kept their raw
    /// outline instead (spool, sleeve).
    pub kept_raw: (usize, usize),
    /// Openings whose fitted outline is not convex (spool, sleeve): those overlaps take the
    /// general polygon boolean instead of convex clipping.
    pub non_convex: (usize, usize),
}

/// Replace every opening's outline by its fitted lines and arcs (`scan::rim_fit`); returns
/// the primitives, the worst residual RMS (m) and the outliers.
fn denoise_openings(
    ops: Vec<super::openings::Opening>,
    sigma: f64,
    tol: f64,
) -> (
    Vec<super::openings::Opening>,
    usize,
    f64,
    usize,
    f64,
    usize,
    usize,
) {
    let fitted: Vec<_> = ops
        .into_par_iter()
        .map(|o| scan::rim_fit::fit_outline(&o.polygon, sigma))
        .collect();
    let prims = fitted.iter().map(|f| f.primitives.len()).sum();
    let worst = fitted.iter().map(|f| f.residual_rms).fold(0.0, f64::max);
    let out = fitted.iter().map(|f| f.outliers).sum();
    let used = fitted.iter().map(|f| f.sigma).fold(0.0, f64::max);
    let raw = fitted.iter().filter(|f| f.fell_back).count();
    let ops: Vec<super::openings::Opening> = fitted
        .into_iter()
        // Points on a fitted line are collinear and drop out; an arc keeps a chord every
        // √(8·r·tol) (the sweep clips fewer vertices).
        .map(|f| super::openings::Opening::new(super::openings::simplify(&f.polygon, tol)))
        .collect();
    let non_convex = ops.iter().filter(|o| !is_convex(&o.polygon)).count();
    (ops, prims, worst, out, used, raw, non_convex)
}

type Sliced = (Vec<super::openings::Opening>, usize);

/// One sense of the fitted axis: both parts snapped in that frame (metres), the sleeve's
/// openings, and how well they fill the manifest's port bands.
struct SenseCandidate {
    /// Sleeve openings whose centre lies in a port band.
    score: usize,
    /// Every port band holds a sleeve opening.
    all: bool,
    frame: FittedFrame,
    spool: Mesh,
    sleeve: Mesh,
    snapped: (usize, usize),
    sliced: Sliced,
}

impl SenseCandidate {
    fn rank(&self) -> (bool, usize) {
        (self.all, self.score)
    }
}

/// Both senses of the fitted axis, each with both parts snapped (metres), checked for
/// ambiguous openings and the sleeve sliced. The fit fixes the axis line only: its sign is
/// the one that puts a sleeve opening in every port band of the manifest (the bands are
/// measured from the lower end of the sleeve's bore along the axis). Computed once: a tie of
/// the senses (symmetric bands) continues both from here rather than snapping again.
fn sense_candidates(
    frame: &FittedFrame,
    paths: [&Path; 2],
    raw: [&Mesh; 2],
    manifest: &Manifest,
    depth: f64,
    tol: f64,
) -> Result<[SenseCandidate; 2]> {
    let unit = manifest.unit.metres;
    let [spool_path, sleeve_path] = paths;
    let flipped = {
        let (mut fs, mut fb) = (frame.spool, frame.sleeve);
        fs.axis_dir = fs.axis_dir.map(|c| -c);
        fb.axis_dir = fb.axis_dir.map(|c| -c);
        fb.axial_range = (-fb.axial_range.1, -fb.axial_range.0);
        scan::valve_frame_from_fits(spool_path, fs, sleeve_path, fb, &FrameHint::default())?
    };
    let candidate = |f: &FittedFrame| -> Result<SenseCandidate> {
        let (mut s, mut b, ns, nb) = scan::snapped_pair_in_frame(f, raw[0], raw[1]);
        // Both senses are checked: either may be the one used, or both (a tie).
        check_ambiguities(&s, &b, f, [spool_path, sleeve_path], depth / unit)?;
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
        Ok(SenseCandidate {
            score,
            all,
            frame: *f,
            spool: s,
            sleeve: b,
            snapped: (ns, nb),
            sliced,
        })
    };
    let first = candidate(frame)?;
    let second = candidate(&flipped)?;
    Ok([first, second])
}

/// The parts of one sense checked on their own, with the sleeve's openings and the frame
/// report.
fn fitted_pair(
    c: SenseCandidate,
    paths: [&Path; 2],
    sha: [String; 2],
    manifest: &Manifest,
    depth: f64,
    warnings: &mut Vec<String>,
) -> Result<(Part, Part, Sliced, FrameReport)> {
    let [spool_path, sleeve_path] = paths;
    let spool = Part::in_frame(
        spool_path,
        Role::Spool,
        c.spool,
        sha[0].clone(),
        manifest,
        warnings,
    )?;
    let sleeve = Part::in_frame(
        sleeve_path,
        Role::Sleeve,
        c.sleeve,
        sha[1].clone(),
        manifest,
        warnings,
    )?;
    let report = FrameReport {
        used: "fitted",
        fitted: Some(c.frame),
        axis_sign: "the sense that puts a sleeve opening in every port band (origin at the \
                    lower end of the sleeve bore, angular zero along the file's x axis)",
        slice_depth_mm: depth * 1e3,
        snapped_vertices: c.snapped,
        outline_fit: None,
        zero: None,
    };
    Ok((spool, sleeve, c.sliced, report))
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
    let phase = profiler();
    let inputs = read_inputs(spool_path, sleeve_path, manifest_path, opts, &phase)?;
    let sensed = |candidate| {
        flow_table_sensed(
            &inputs,
            spool_path,
            sleeve_path,
            manifest_path,
            opts,
            candidate,
            &phase,
        )
    };
    let frame = match inputs.fit {
        Some(f) if inputs.manifest.fit_axis => f,
        _ => return sensed(None),
    };
    let [first, second] = sense_candidates(
        &frame,
        [spool_path, sleeve_path],
        [&inputs.spool_raw, &inputs.sleeve_raw],
        &inputs.manifest,
        slice_depth(&inputs),
        opts.simplify_tol,
    )?;
    phase("both axis senses: snapped, ambiguity checks, sleeve sliced");
    if first.rank() != second.rank() {
        let best = if second.rank() > first.rank() {
            second
        } else {
            first
        };
        return sensed(Some(best));
    }
    // Both senses put the sleeve's openings into the bands: both tables, which must agree.
    let a = sensed(Some(first))?;
    let b = sensed(Some(second))?;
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

/// What every sense of a table shares: the manifest, the angles, both meshes as read (and
/// their hashes) and the fitted frame. Read once: a tie of the axis senses computes two
/// tables from the same inputs.
struct Inputs {
    manifest: Manifest,
    angle_list: Vec<f64>,
    spool_raw: Mesh,
    spool_sha: String,
    sleeve_raw: Mesh,
    sleeve_sha: String,
    fit: Option<FittedFrame>,
    warnings: Vec<String>,
}

fn read_inputs(
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
    phase: &dyn Fn(&str),
) -> Result<Inputs> {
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
        Err(e) => return Err(e),
    };
    phase("frame fit");
    Ok(Inputs {
        manifest,
        angle_list,
        spool_raw,
        spool_sha,
        sleeve_raw,
        sleeve_sha,
        fit,
        warnings,
    })
}

/// FLOWAREAS_PROFILE=1 prints the time of each phase to stderr (for benchmarks).
fn profiler() -> impl Fn(&str) {
    let profile = std::env::var_os("FLOWAREAS_PROFILE").is_some();
    let t0 = std::time::Instant::now();
    move |name: &str| {
        if profile {
            eprintln!(
                "profile: {name} done at {:.3} s",
                t0.elapsed().as_secs_f64()
            );
        }
    }
}

/// The slice must not meet the noise of the interface surfaces: it goes at least the noise
/// band (6σ) inside each wall. Snapped interfaces (fitted frame) would not need it, but it
/// costs nothing measurable there (LG-L at σ = 20 µm: 3.78 % instead of 3.66 %, same timing)
/// and keeps one rule for both frames. The manifest's depth, or the band if larger.
fn slice_depth(inputs: &Inputs) -> f64 {
    let m = &inputs.manifest;
    match inputs.fit {
        Some(f) => m.slice_depth.max(f.band * m.unit.metres),
        None => m.slice_depth,
    }
}

fn flow_table_sensed(
    inputs: &Inputs,
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
    candidate: Option<SenseCandidate>,
    phase: &dyn Fn(&str),
) -> Result<FlowTable> {
    let manifest = &inputs.manifest;
    let angle_list = inputs.angle_list.clone();
    let (spool_raw, sleeve_raw) = (&inputs.spool_raw, &inputs.sleeve_raw);
    let (spool_sha, sleeve_sha) = (inputs.spool_sha.clone(), inputs.sleeve_sha.clone());
    let mut warnings = inputs.warnings.clone();
    let r_i = manifest.interface_radius;
    let unit = manifest.unit.metres;
    let fit = inputs.fit;
    let fitted = fit.map(|f| FittedRadii {
        spool: f.radius_spool * unit,
        bore: f.radius_bore * unit,
        sigma_spool: f.spool.sigma * unit,
        sigma_bore: f.sleeve.sigma * unit,
    });
    let depth = slice_depth(inputs);
    let (spool, sleeve, frame_report, sleeve_sliced) = match candidate {
        Some(c) => {
            let (spool, sleeve, sliced, report) = fitted_pair(
                c,
                [spool_path, sleeve_path],
                [spool_sha, sleeve_sha],
                manifest,
                depth,
                &mut warnings,
            )?;
            (spool, sleeve, report, Some(sliced))
        }
        None => {
            let to_frame = manifest.to_valve_frame();
            let mut parts = Vec::new();
            for (mut mesh, sha, path, role) in [
                (spool_raw.clone(), spool_sha, spool_path, Role::Spool),
                (sleeve_raw.clone(), sleeve_sha, sleeve_path, Role::Sleeve),
            ] {
                mesh.vertices.par_iter_mut().for_each(|v| *v = to_frame(*v));
                parts.push(Part::in_frame(
                    path,
                    role,
                    mesh,
                    sha,
                    manifest,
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
                outline_fit: None,
                zero: None,
            };
            (spool, sleeve, report, None)
        }
    };
    phase("read, frame, closedness and axis checks");
    check_pair_with(&spool, &sleeve, manifest, fitted, depth)?;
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
    // A scan's rims are ragged by its in-plane noise (snapping removed the radial part): in
    // the fitted frame every outline is replaced by its least-squares lines and arcs.
    let (sleeve_ops, spool_ops, mut frame_report) = match (manifest.fit_axis, fitted) {
        (true, Some(f)) => {
            let ((b_ops, bp, bw, bo, bs, br, bc), (s_ops, sp, sw, so, ss, sr, sc)) = rayon::join(
                || denoise_openings(sleeve_ops, f.sigma_bore, opts.simplify_tol),
                || denoise_openings(spool_ops, f.sigma_spool, opts.simplify_tol),
            );
            let mut report = frame_report;
            report.outline_fit = Some(OutlineFitReport {
                primitives: (sp, bp),
                worst_residual_um: (sw * 1e6, bw * 1e6),
                sigma_um: (ss * 1e6, bs * 1e6),
                outliers: (so, bo),
                kept_raw: (sr, br),
                non_convex: (sc, bc),
            });
            (b_ops, s_ops, report)
        }
        _ => (sleeve_ops, spool_ops, frame_report),
    };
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
            return Err(GeometryError::InvalidGeometry {
                path: manifest_path.into(),
                message: format!(
                    "port '{}' (band z {:.3} .. {:.3} mm) has no sleeve opening in its band: \
                     check the band against the sleeve's holes, or remove the port",
                    b.name,
                    b.z_min * 1e3,
                    b.z_max * 1e3
                ),
            });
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
        return Err(GeometryError::InvalidGeometry {
            path: spool_path.into(),
            message: "the spool has no opening (groove or drilling) at the interface".into(),
        });
    }
    phase("ports and tank rays");
    // The angular zero: the meshes' relative position, or a stated feature's edge.
    let shift = match &manifest.zero {
        None => 0.0,
        Some(z) => {
            let r = feature_zero(z, r_i, &spool_open, &sleeve_open, &names, manifest_path)?;
            let s = r.shift_deg.to_radians();
            frame_report.zero = Some(r);
            s
        }
    };
    let radians: Vec<f64> = angle_list.iter().map(|a| a.to_radians() + shift).collect();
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

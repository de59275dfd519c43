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

/// Connections every table has, in this order (zeros if never open, LS-T also when the
/// manifest has no LS port).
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
            "{} neither opens nor closes within ±60° of the meshes' relative position: name a \
             connection that has an edge",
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

/// The first sense of the fitted axis with both parts snapped (metres), checked for
/// ambiguous openings and the sleeve sliced, and the second sense as far as it is known
/// without recomputing it. The fit fixes the axis line only: its sign is the one that puts a
/// sleeve opening in every port band of the manifest (the bands are measured from the lower
/// end of the sleeve's bore along the axis).
///
/// The second sense is the first turned half a turn about its x axis: (x, y, z) →
/// (x, −y, L − z), with L the distance between the two frames' origins along the axis. Both
/// senses snap and slice the same cylinders of the same meshes, so the ambiguity check (a
/// property of the surfaces) runs once, and the second sense's sleeve openings, for its rank,
/// are the first's mirrored ([`mirror_opening`]). It is snapped and sliced from the meshes
/// only when it ranks higher and its own table is the one written.
fn sense_candidates(
    frame: &FittedFrame,
    paths: [&Path; 2],
    raw: [&Mesh; 2],
    manifest: &Manifest,
    depth: f64,
    tol: f64,
) -> Result<(SenseCandidate, OtherSense)> {
    let unit = manifest.unit.metres;
    let [spool_path, sleeve_path] = paths;
    let flipped = {
        let (mut fs, mut fb) = (frame.spool, frame.sleeve);
        fs.axis_dir = fs.axis_dir.map(|c| -c);
        fb.axis_dir = fb.axis_dir.map(|c| -c);
        fb.axial_range = (-fb.axial_range.1, -fb.axial_range.0);
        scan::valve_frame_from_fits(spool_path, fs, sleeve_path, fb, &FrameHint::default())?
    };
    let (s, b, ns, nb) = scan::snapped_pair_in_frame(frame, raw[0], raw[1]);
    check_ambiguities(&s, &b, frame, [spool_path, sleeve_path], depth / unit)?;
    let first = sliced_candidate(frame, s, b, (ns, nb), manifest, depth, tol, sleeve_path)?;
    let shift = (0..3)
        .map(|k| (flipped.origin[k] - frame.origin[k]) * frame.axis_dir[k])
        .sum::<f64>()
        * unit;
    let mirrored: Vec<_> = first
        .sliced
        .0
        .iter()
        .map(|o| mirror_opening(o, manifest.interface_radius, shift))
        .collect();
    let (score, all) = band_score(&mirrored, manifest);
    Ok((
        first,
        OtherSense {
            frame: flipped,
            rank: (all, score),
            shift,
        },
    ))
}

/// The second sense of the fitted axis, before it is computed from the meshes.
struct OtherSense {
    frame: FittedFrame,
    /// Its rank, from the first sense's sleeve openings mirrored.
    rank: (bool, usize),
    /// L of the mirror (x, −y, L − z) from the first sense to this one, metres.
    shift: f64,
}

/// Sleeve openings whose centre lies in a port band, and whether every band holds one.
fn band_score(ops: &[super::openings::Opening], manifest: &Manifest) -> (usize, bool) {
    let in_band = |z: f64| manifest.ports.iter().any(|p| z >= p.z_min && z <= p.z_max);
    let score = ops.iter().filter(|o| in_band(o.centre()[1])).count();
    let all = manifest.ports.iter().all(|p| {
        ops.iter()
            .any(|o| (p.z_min..=p.z_max).contains(&o.centre()[1]))
    });
    (score, all)
}

/// One sense from its snapped parts (mesh unit): scaled to metres and the sleeve sliced.
#[allow(clippy::too_many_arguments)]
fn sliced_candidate(
    f: &FittedFrame,
    mut s: Mesh,
    mut b: Mesh,
    snapped: (usize, usize),
    manifest: &Manifest,
    depth: f64,
    tol: f64,
    sleeve_path: &Path,
) -> Result<SenseCandidate> {
    let unit = manifest.unit.metres;
    s.transform(|p| p.map(|c| c * unit));
    b.transform(|p| p.map(|c| c * unit));
    let sliced = openings(
        &b,
        f.radius_bore * unit + depth,
        manifest.interface_radius,
        tol,
        sleeve_path,
    )?;
    let (score, all) = band_score(&sliced.0, manifest);
    Ok(SenseCandidate {
        score,
        all,
        frame: *f,
        spool: s,
        sleeve: b,
        snapped,
        sliced,
    })
}

/// An unrolled outline (x = R·θ, z) seen from the other sense of the axis: θ → −θ and
/// z → `shift` − z (half a turn about the frame's x axis, so still counter-clockwise), with
/// its mean angle put back in [0, 2π) as the slicer does.
fn mirror_opening(
    o: &super::openings::Opening,
    r_unroll: f64,
    shift: f64,
) -> super::openings::Opening {
    let tau = std::f64::consts::TAU;
    let n = o.polygon.len().max(1) as f64;
    let mean = -o.polygon.iter().map(|p| p[0]).sum::<f64>() / n / r_unroll;
    let turn = tau * (mean / tau).floor() * r_unroll;
    super::openings::Opening::new(
        o.polygon
            .iter()
            .map(|p| [-p[0] - turn, shift - p[1]])
            .collect(),
    )
}

/// Both parts in the valve frame (metres) checked on their own ([`Part::in_frame`]), in
/// parallel, each closed where its slicing cylinder (`slices`: spool, sleeve radius, metres)
/// cuts it; the spool's error, if any, comes first, and its warnings before the sleeve's.
fn parts_in_frame(
    paths: [&Path; 2],
    meshes: [Mesh; 2],
    sha: [String; 2],
    manifest: &Manifest,
    slices: [f64; 2],
    warnings: &mut Vec<String>,
) -> Result<(Part, Part)> {
    let [spool_path, sleeve_path] = paths;
    let [spool_mesh, sleeve_mesh] = meshes;
    let [spool_sha, sleeve_sha] = sha;
    let [spool_slice, sleeve_slice] = slices;
    let check = |path, role, mesh, sha, slice| {
        let mut w = Vec::new();
        Part::in_frame(path, role, mesh, sha, manifest, slice, &mut w).map(|p| (p, w))
    };
    let (spool, sleeve) = rayon::join(
        || check(spool_path, Role::Spool, spool_mesh, spool_sha, spool_slice),
        || {
            check(
                sleeve_path,
                Role::Sleeve,
                sleeve_mesh,
                sleeve_sha,
                sleeve_slice,
            )
        },
    );
    let (spool, ws) = spool?;
    let (sleeve, wb) = sleeve?;
    warnings.extend(ws);
    warnings.extend(wb);
    Ok((spool, sleeve))
}

/// How the parts are put in the valve frame: the manifest's axis (the meshes as read), or
/// one sense of the fitted axis (snapped, the sleeve already sliced), with the L of the
/// mirror (x, −y, L − z, metres) to the other sense when its table is wanted too (a tie).
enum Placed {
    Declared(Mesh, Mesh),
    Fitted(Box<SenseCandidate>, Option<f64>),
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
    // Where `flow_table_sensed` slices in the fitted frame: just outside the fitted surfaces.
    let unit = manifest.unit.metres;
    let slices = [
        c.frame.radius_spool * unit - depth,
        c.frame.radius_bore * unit + depth,
    ];
    let (spool, sleeve) =
        parts_in_frame(paths, [c.spool, c.sleeve], sha, manifest, slices, warnings)?;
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

/// Most angles a sweep may have. At the default ±15° this is a step of 0.0003°, which moves a
/// 17.5 mm interface by 0.09 µm: far below the chord error of any usable mesh (≥ 1 µm), so a
/// finer step adds no information, only time (the sweep clips every connection at every
/// angle) and memory (the step 1e-7° asked for 3·10⁸ angles, gigabytes before the first one).
pub const MAX_ANGLES: usize = 100_001;

/// Fewest angles a table written for the simulator may have: `steer` interpolates the table
/// and refuses one with fewer than two rows, so a range of 0 (one row) would write a table it
/// cannot use. [`angles`] itself allows the single angle of a range 0 (benchmarks time one
/// angle that way); `flowareas mesh` checks this before sweeping.
pub const MIN_TABLE_ANGLES: usize = 2;

/// Angles −range..=range by `step` (degrees); the range must be a whole number of steps and
/// give at most [`MAX_ANGLES`] angles. The messages name the options `--step` and `--range`
/// of `flowareas mesh`.
pub fn angles(step_deg: f64, range_deg: f64) -> std::result::Result<Vec<f64>, String> {
    if !(step_deg > 0.0 && step_deg.is_finite()) {
        return Err(format!(
            "--step {step_deg}: the angle step must be a positive number of degrees (default 0.05)"
        ));
    }
    if !(0.0..=180.0).contains(&range_deg) {
        return Err(format!(
            "--range {range_deg}: the half range must be 0° to 180° (the table covers \
             −range..=+range)"
        ));
    }
    let n = range_deg / step_deg;
    // Counted in f64 first: a tiny step must be refused before anything is allocated.
    let count = 2.0 * n.round() + 1.0;
    if count > MAX_ANGLES as f64 {
        return Err(format!(
            "--step {step_deg}: over ±{range_deg}° it would give {count:.0} angles; at most \
             {MAX_ANGLES} are allowed (a step of at least {:.2e}° here), because a finer step \
             than that moves the interface by less than the chord error of any mesh and only \
             costs time and memory",
            2.0 * range_deg / (MAX_ANGLES - 1) as f64
        ));
    }
    if (n - n.round()).abs() > 1e-6 {
        return Err(format!(
            "--range {range_deg}: the range is not a whole number of steps of {step_deg}° \
             (--step): choose a step that divides the range"
        ));
    }
    let n = n.round() as i64;
    Ok((-n..=n).map(|i| i as f64 * step_deg).collect())
}

/// An angle in degrees put in [0°, 360°) as it prints with `decimals` decimals: an opening
/// centred a hair below a full turn (the slicer's θ is in [0, 2π)) is at 0.00°, not 360.00°.
fn degrees_in_a_turn(deg: f64, decimals: i32) -> f64 {
    let d = deg.rem_euclid(360.0);
    let scale = 10f64.powi(decimals);
    if (d * scale).round() >= 360.0 * scale {
        0.0
    } else {
        d
    }
}

/// Ports a steering unit's table needs: the first six [`STANDARD`] connections (metering in,
/// out to the cylinder lines, return of the other line) are its passages, and without any one
/// of them it cannot steer one way (the simulator refuses such a table), so a manifest that
/// lacks P, LG, RG, L or R, e.g. a port renamed or left out, is an error before anything is
/// computed, rather than a table missing columns. LS is optional (LS-T is then zeros).
fn check_standard_ports(manifest: &Manifest, path: &Path) -> Result<()> {
    let names = manifest.port_names();
    let missing: Vec<&str> = ["P", "LG", "RG", "L", "R"]
        .into_iter()
        .filter(|p| !names.iter().any(|n| n == p))
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let lost: Vec<&str> = STANDARD
        .into_iter()
        .filter(|c| c.split('-').any(|p| missing.contains(&p)))
        .collect();
    Err(GeometryError::Config {
        path: path.into(),
        field: "port".into(),
        message: format!(
            "no [[port]] named {} (the manifest declares {}): a steering unit's table needs \
             the connections {}, which need port{} {}. Declare every port P, LG, RG, L, R (LS \
             optional; T is the spool bore) with name = \"...\" spelled so and its band",
            missing.join(", "),
            names.join(", "),
            lost.join(", "),
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", ")
        ),
    })
}

/// Read both parts and the manifest and compute the table.
///
/// With the axis declared in the manifest, the parts are put in that frame (the manifest
/// wins); the cylinder fit still gives the radii for the interpenetration check and the noise
/// band. With `axis = "fit"`, the frame is fitted from the parts (`scan::fit_valve_frame`),
/// the interfaces are snapped onto the fitted cylinders in memory, openings made ambiguous by
/// a defect are an error, and the sense of the axis is the one that puts a sleeve opening in
/// every port band; when both senses do (symmetric bands), both tables are computed (the
/// second from the first's outlines seen from the other end of the axis) and must agree (a
/// mirror-symmetric valve), else the manifest must declare the axis. In both cases
/// the slice depth is the manifest's or the fitted noise band, whichever is larger.
pub fn flow_table(
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
) -> Result<FlowTable> {
    let phase = profiler();
    let mut inputs = read_inputs(spool_path, sleeve_path, manifest_path, opts, &phase)?;
    // The meshes as read leave `inputs` once placed: neither copy is kept longer than needed.
    let take_raw = |i: &mut Inputs| {
        (
            std::mem::take(&mut i.spool_raw),
            std::mem::take(&mut i.sleeve_raw),
        )
    };
    let sensed = |inputs: &Inputs, placed| {
        flow_table_sensed(
            inputs,
            spool_path,
            sleeve_path,
            manifest_path,
            opts,
            placed,
            &phase,
        )
    };
    let frame = match inputs.fit {
        Some(f) if inputs.manifest.fit_axis => f,
        _ => {
            let (s, b) = take_raw(&mut inputs);
            return sensed(&inputs, Placed::Declared(s, b)).map(|t| t.0);
        }
    };
    let depth = slice_depth(&inputs);
    let (first, second) = sense_candidates(
        &frame,
        [spool_path, sleeve_path],
        [&inputs.spool_raw, &inputs.sleeve_raw],
        &inputs.manifest,
        depth,
        opts.simplify_tol,
    )?;
    phase("first axis sense: snapped, ambiguity checks, sleeve sliced");
    if first.rank() != second.rank {
        if first.rank() > second.rank {
            drop(take_raw(&mut inputs));
            return sensed(&inputs, Placed::Fitted(Box::new(first), None)).map(|t| t.0);
        }
        drop(first);
        let (s, b, ns, nb) = {
            let (s, b) = take_raw(&mut inputs);
            scan::snapped_pair_in_frame(&second.frame, &s, &b)
        };
        let c = sliced_candidate(
            &second.frame,
            s,
            b,
            (ns, nb),
            &inputs.manifest,
            depth,
            opts.simplify_tol,
            sleeve_path,
        )?;
        phase("second axis sense: snapped, sleeve sliced");
        return sensed(&inputs, Placed::Fitted(Box::new(c), None)).map(|t| t.0);
    }
    // Both senses put the sleeve's openings into the bands: both tables, which must agree;
    // the second from the first's outlines mirrored.
    drop(take_raw(&mut inputs));
    let (a, b) = sensed(&inputs, Placed::Fitted(Box::new(first), Some(second.shift)))?;
    let b = b.expect("a mirror was asked for");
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
    check_standard_ports(&manifest, manifest_path)?;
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
    // Before the frame fit: an inside-out part turns its outer surface into a bore for the
    // fit, which then blames the other part or the interface radius.
    for (path, mesh, role) in [
        (spool_path, &spool_raw, "spool"),
        (sleeve_path, &sleeve_raw, "sleeve"),
    ] {
        if mesh.is_inside_out() {
            return Err(GeometryError::InvalidGeometry {
                path: path.into(),
                message: format!(
                    "the {role} mesh is inside out: {}",
                    crate::mesh::INSIDE_OUT_ADVICE
                ),
            });
        }
    }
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
            use std::io::Write as _;
            // A closed stderr must not abort the sweep (eprintln! would panic on EPIPE).
            let _ = writeln!(
                std::io::stderr(),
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
    placed: Placed,
    phase: &dyn Fn(&str),
) -> Result<(FlowTable, Option<FlowTable>)> {
    let manifest = &inputs.manifest;
    let angle_list = inputs.angle_list.clone();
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
    let mut mirror = None;
    let (spool, sleeve, frame_report, sleeve_sliced) = match placed {
        Placed::Fitted(c, m) => {
            mirror = m;
            let (spool, sleeve, sliced, report) = fitted_pair(
                *c,
                [spool_path, sleeve_path],
                [spool_sha, sleeve_sha],
                manifest,
                depth,
                &mut warnings,
            )?;
            (spool, sleeve, report, Some(sliced))
        }
        Placed::Declared(mut spool_mesh, mut sleeve_mesh) => {
            let to_frame = manifest.to_valve_frame();
            for mesh in [&mut spool_mesh, &mut sleeve_mesh] {
                mesh.vertices.par_iter_mut().for_each(|v| *v = to_frame(*v));
            }
            let (spool, sleeve) = parts_in_frame(
                [spool_path, sleeve_path],
                [spool_mesh, sleeve_mesh],
                [spool_sha, sleeve_sha],
                manifest,
                [r_i - depth, r_i + depth],
                &mut warnings,
            )?;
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
    let (sleeve_ops, spool_ops, frame_report) = match (manifest.fit_axis, fitted) {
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
    let tank = reaches_bore(&spool.mesh, &spool_ops, s_spool, r_i);
    let ctx = Tabulate {
        manifest,
        angle_list: &angle_list,
        paths: [spool_path, sleeve_path, manifest_path],
        slice_radii: (s_sleeve, s_spool),
        triangles: (spool.mesh.triangle_count(), sleeve.mesh.triangle_count()),
        sha: [spool.sha256.clone(), sleeve.sha256.clone()],
    };
    // The other sense of a tie: the same outlines seen from the other end of the axis.
    let other = mirror.map(|shift| {
        let flip = |ops: &[super::openings::Opening]| -> Vec<super::openings::Opening> {
            ops.iter().map(|o| mirror_opening(o, r_i, shift)).collect()
        };
        (
            flip(&sleeve_ops),
            flip(&spool_ops),
            tank.clone(),
            frame_report.clone(),
        )
    });
    let table = tabulate(
        &ctx,
        sleeve_ops,
        spool_ops,
        tank,
        warnings,
        frame_report,
        phase,
    )?;
    let other = match other {
        Some((b, s, t, r)) => Some(tabulate(&ctx, b, s, t, Vec::new(), r, &|_| {})?),
        None => None,
    };
    Ok((table, other))
}

/// What the tabulation of one set of openings shares with the other sense's.
struct Tabulate<'a> {
    manifest: &'a Manifest,
    angle_list: &'a [f64],
    /// Spool, sleeve and manifest files.
    paths: [&'a Path; 3],
    /// Slice radii of the sleeve and the spool, metres.
    slice_radii: (f64, f64),
    triangles: (usize, usize),
    sha: [String; 2],
}

/// Sleeve openings to ports by band, spool openings to grooves or tank, the angular zero,
/// the sweep and the table's columns.
fn tabulate(
    ctx: &Tabulate,
    sleeve_ops: Vec<super::openings::Opening>,
    spool_ops: Vec<super::openings::Opening>,
    tank: Vec<bool>,
    mut warnings: Vec<String>,
    mut frame_report: FrameReport,
    phase: &dyn Fn(&str),
) -> Result<FlowTable> {
    let manifest = ctx.manifest;
    let [spool_path, sleeve_path, manifest_path] = ctx.paths;
    let (s_sleeve, s_spool) = ctx.slice_radii;
    let r_i = manifest.interface_radius;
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
                degrees_in_a_turn((o.centre()[0] / r_i).to_degrees(), 2),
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
            // The stated edge must be an angle of the table: outside it the shift moves the
            // whole table away from the feature (edge −200° shifted the table by 197.5° and
            // left P-LG shut at every angle), which no user means.
            let (first, last) = (
                ctx.angle_list.first().copied().unwrap_or(0.0),
                ctx.angle_list.last().copied().unwrap_or(0.0),
            );
            let edge_deg = z.edge.to_degrees();
            if !(first - 1e-9..=last + 1e-9).contains(&edge_deg) {
                return Err(GeometryError::Config {
                    path: manifest_path.into(),
                    field: "zero.edge".into(),
                    message: format!(
                        "{edge_deg:.3}° lies outside the table's angles {first:.3}° .. {last:.3}° \
                         (--range): the edge of {} where the zero is stated must be an angle \
                         the table shows, typically a few degrees from neutral \
                         (e.g. edge = \"-2.5 deg\")",
                        z.connection
                    ),
                });
            }
            let r = feature_zero(z, r_i, &spool_open, &sleeve_open, &names, manifest_path)?;
            let s = r.shift_deg.to_radians();
            frame_report.zero = Some(r);
            s
        }
    };
    let radians: Vec<f64> = ctx
        .angle_list
        .iter()
        .map(|a| a.to_radians() + shift)
        .collect();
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
    // The seven standard columns always, in this order: the ports of the first six are
    // required (`check_standard_ports`), and LS-T without an LS port is zeros, as a
    // connection that never opens.
    let mut keys: Vec<Option<(usize, usize)>> = Vec::new();
    let mut columns: Vec<String> = Vec::new();
    for s in STANDARD {
        let (a, b) = s.split_once('-').unwrap();
        let index = |p: &str| {
            if p == TANK {
                Some(n)
            } else {
                names.iter().position(|q| q == p)
            }
        };
        keys.push(match (index(a), index(b)) {
            (Some(ia), Some(ib)) => Some((ia.min(ib), ia.max(ib))),
            _ => None,
        });
        columns.push(s.to_string());
    }
    let mut extra: Vec<(usize, usize)> = sweep.iter().flat_map(|m| m.keys().copied()).collect();
    extra.sort();
    extra.dedup();
    for k in extra {
        if !keys.contains(&Some(k)) {
            keys.push(Some(k));
            columns.push(name(k.0, k.1));
        }
    }
    let rows = sweep
        .iter()
        .map(|m| {
            keys.iter()
                .map(|k| k.and_then(|k| m.get(&k).copied()).unwrap_or_default())
                .collect()
        })
        .collect();
    let spool_grooves = spool_open.iter().filter(|o| !o.to_tank).count();
    if spool_grooves == 0 {
        // not an error: a spool may meter through drillings only; but a slice below the
        // grooves' bottom gives the same table of zeros for every groove connection
        warnings.push(format!(
            "the spool slice at radius {:.3} mm cuts no groove, so every connection through a \
             spool groove (P-LG, LG-L, ...) is zero: if the spool has grooves, the manifest's \
             slice_depth is deeper than they are; make it smaller than the groove depth",
            s_spool * 1e3
        ));
    }
    let summary = OpeningsSummary {
        sleeve_per_port: names.iter().cloned().zip(per_port).collect(),
        spool_grooves,
        spool_tank_openings: spool_open.iter().filter(|o| o.to_tank).count(),
        sleeve_slice_radius_mm: s_sleeve * 1e3,
        spool_slice_radius_mm: s_spool * 1e3,
        triangles: ctx.triangles,
    };
    Ok(FlowTable {
        angles_deg: ctx.angle_list.to_vec(),
        connections: columns,
        rows,
        warnings,
        summary,
        mesh_sha256: ctx.sha.clone(),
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

    #[test]
    fn too_fine_a_step_is_refused_before_allocating() {
        let e = angles(1e-7, 15.0).unwrap_err();
        assert!(
            e.contains("--step") && e.contains("300000001 angles") && e.contains("100001"),
            "{e}"
        );
        assert_eq!(angles(3e-4, 15.0).unwrap().len(), MAX_ANGLES);
        assert_eq!(angles(0.05, 0.0).unwrap(), vec![0.0]);
    }

    /// The reference valve with `axis = "fit"` ties the two senses (symmetric bands): the
    /// second sense's table, from the first's outlines mirrored, agrees with the first; with
    /// the spool turned 1° off its neutral position the two senses see it turned opposite
    /// ways, and the mismatch is the error that asks for a declared axis.
    #[test]
    fn a_tie_of_the_axis_senses_compares_the_mirrored_table() {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../meshes/reference_valve.toml");
        let params = super::super::ValveParams::read(&p).unwrap();
        let v =
            super::super::reference_valve(&params, &super::super::SynthOptions::default()).unwrap();
        let mut m = v.manifest.clone();
        m.fit_axis = true;
        let dir = tempfile::tempdir().unwrap();
        let run = |spool: &Mesh| {
            let paths = [
                dir.path().join("spool.stl"),
                dir.path().join("sleeve.stl"),
                dir.path().join("valve.manifest.toml"),
            ];
            crate::mesh::write_stl(&paths[0], spool).unwrap();
            crate::mesh::write_stl(&paths[1], &v.sleeve).unwrap();
            std::fs::write(&paths[2], m.to_toml()).unwrap();
            flow_table(&paths[0], &paths[1], &paths[2], &SweepOptions::default())
        };
        let t = run(&v.spool).expect("the reference valve is mirror-symmetric");
        assert!(
            t.frame.axis_sign.starts_with("either sense"),
            "{}",
            t.frame.axis_sign
        );
        let mut turned = v.spool.clone();
        let (c, s) = (1f64.to_radians().cos(), 1f64.to_radians().sin());
        turned.transform(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]);
        let e = run(&turned).expect_err("a turned spool is not mirror-symmetric");
        assert!(e.to_string().contains("different tables"), "{e}");
    }

    #[test]
    fn the_other_sense_sees_an_outline_mirrored_in_angle_and_axial_position() {
        let r = 0.010;
        // A 1 mm square at x 1..2 mm, z 3..4 mm; the other frame's origin is 10 mm along.
        let sq = vec![[1e-3, 3e-3], [2e-3, 3e-3], [2e-3, 4e-3], [1e-3, 4e-3]];
        let o = super::super::openings::Opening::new(sq.clone());
        let m = mirror_opening(&o, r, 10e-3);
        let tau_r = std::f64::consts::TAU * r;
        let want = [tau_r - 2e-3, 6e-3, tau_r - 1e-3, 7e-3];
        for k in 0..4 {
            assert!(
                (m.bbox[k] - want[k]).abs() < 1e-15,
                "{:?} vs {want:?}",
                m.bbox
            );
        }
        assert!((m.area - o.area).abs() < 1e-18 && (m.perimeter - o.perimeter).abs() < 1e-15);
        // Half a turn keeps the outline counter-clockwise: no reversal by Opening::new.
        assert_eq!(m.polygon[0], [tau_r - 1e-3, 7e-3]);
        // Twice is the identity.
        let back = mirror_opening(&m, r, 10e-3);
        for (p, q) in back.polygon.iter().zip(&sq) {
            assert!((p[0] - q[0]).abs() < 1e-15 && (p[1] - q[1]).abs() < 1e-15);
        }
    }
}

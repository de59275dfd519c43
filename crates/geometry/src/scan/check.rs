//! The mesh-health check of `flowareas check`: everything [`health`](super::health) finds,
//! the interface cylinder fitted, the openings extracted as the flow-area pipeline would see
//! them, each defect located in valve coordinates (θ, z, r), and a verdict: a mesh is
//! unusable when it is inside out (negative enclosed volume), when no interface cylinder
//! fits, when an opening's outline is ambiguous (a hole, a non-manifold seam or a duplicate
//! on an opening's edge), when triangles cross each other at the slicing cylinder, or (for a
//! pair) when the parts are not coaxial or interpenetrate.
//! Everything else is a warning naming its place.

use super::cylinder_fit::{CylinderFit, FitHint, Surface, fit_cylinder};
use super::health::{Findings, Intersection, Topology, self_intersections, topology};
use super::interface_outline::{
    Ambiguity, InterfaceOutline, interface_outline, max_sagitta, snap_to_interface,
};
use super::unrolled::{Mark, MarkKind, write_unrolled_svg};
use super::valve_frame::{FittedFrame, FrameHint, recommended_band, valve_frame_from_fits};
use super::vec3::{cross, dot, norm, normalize, perpendicular_basis, scale, sub};
use crate::error::Result;
use crate::mesh::Mesh;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// What a part is, which decides the interface surface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Role {
    /// Interface = outer surface.
    Spool,
    /// Interface = bore.
    Sleeve,
    /// Both surfaces are checked.
    Unknown,
}

impl Role {
    /// The role a file name suggests ("…spool…", "…sleeve…"), else `Unknown`.
    pub fn from_file_name(path: &Path) -> Role {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if name.contains("spool") {
            Role::Spool
        } else if name.contains("sleeve") {
            Role::Sleeve
        } else {
            Role::Unknown
        }
    }

    fn surfaces(self) -> Vec<Surface> {
        match self {
            Role::Spool => vec![Surface::Outer],
            Role::Sleeve => vec![Surface::Bore],
            Role::Unknown => vec![Surface::Outer, Surface::Bore],
        }
    }
}

/// An opening found on the slicing cylinder.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OpeningFound {
    /// Centroid angle, degrees.
    pub theta_deg: f64,
    /// Centroid axial position (frame z).
    pub z: f64,
    /// Area on the slicing cylinder, unit².
    pub area: f64,
    /// Perimeter, unit.
    pub perimeter: f64,
}

/// A place in the part's frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Place {
    /// What is there.
    pub what: String,
    /// Angle, degrees.
    pub theta_deg: f64,
    /// Axial position.
    pub z: f64,
    /// Distance from the axis.
    pub r: f64,
}

/// The check of one interface surface.
#[derive(Debug, Clone, serde::Serialize)]
pub struct InterfaceCheck {
    /// Which surface.
    pub surface: Surface,
    /// Its fitted cylinder.
    pub fit: CylinderFit,
    /// Snapping band half-width (6σ).
    pub band: f64,
    /// Vertices moved onto the cylinder.
    pub snapped_vertices: usize,
    /// Radius of the slicing cylinder.
    pub slice_radius: f64,
    /// Openings (closed outlines of positive area).
    pub openings: Vec<OpeningFound>,
    /// Loops that go around the axis (rims of circumferential grooves, part ends).
    pub circumferential_loops: usize,
    /// Closed outlines of negative area (islands of material inside an opening).
    pub islands: usize,
    /// Where an outline cannot be followed.
    pub ambiguities: Vec<Ambiguity>,
    /// Crossing triangles near the interface.
    pub self_intersections: Findings<Intersection>,
    /// The outlines, for the picture.
    #[serde(skip)]
    pub outline: InterfaceOutline,
    /// Axial extent of the part in the frame.
    pub z_range: (f64, f64),
}

/// The check of one mesh.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PartCheck {
    /// The file.
    pub path: PathBuf,
    /// Its role.
    pub role: Role,
    /// Size and topology.
    pub topology: Topology,
    /// One entry per interface surface checked.
    pub interfaces: Vec<InterfaceCheck>,
    /// Defects located in the part's frame (holes, seams, duplicates, crossings).
    pub places: Vec<Place>,
    /// Reasons the mesh cannot be used (empty when usable).
    pub errors: Vec<String>,
    /// Defects that are tolerated, with where they are.
    pub warnings: Vec<String>,
}

/// The check of all meshes given.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CheckReport {
    /// Unit of the coordinates (declared, or guessed).
    pub unit: String,
    /// One entry per mesh.
    pub parts: Vec<PartCheck>,
    /// With one spool and one sleeve: their common fitted frame.
    pub frame: Option<FittedFrame>,
    /// Pair-level errors (not coaxial, interpenetrating).
    pub pair_errors: Vec<String>,
    /// No error anywhere.
    pub usable: bool,
}

/// A cylindrical frame: origin, axis, angular zero.
#[derive(Debug, Clone, Copy)]
struct Frame {
    origin: [f64; 3],
    z: [f64; 3],
    x: [f64; 3],
}

impl Frame {
    fn from_fit(fit: &CylinderFit, hint: &FrameHint) -> Frame {
        let z = fit.axis_dir;
        let origin = match hint.origin {
            Some(o) => {
                let t = dot(sub(o, fit.axis_point), z);
                super::vec3::add(fit.axis_point, scale(z, t))
            }
            // A stated feature: the lower end of the fitted surface.
            None => super::vec3::add(fit.axis_point, scale(z, fit.axial_range.0)),
        };
        let x = Some(hint.x_dir.unwrap_or([1.0, 0.0, 0.0]))
            .map(|d| sub(d, scale(z, dot(d, z))))
            .filter(|d| norm(*d) > 1e-9)
            .map(normalize)
            .unwrap_or_else(|| perpendicular_basis(z).0);
        Frame { origin, z, x }
    }

    fn local(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.origin);
        let y = cross(self.z, self.x);
        [dot(d, self.x), dot(d, y), dot(d, self.z)]
    }

    fn cyl(&self, p: [f64; 3]) -> (f64, f64, f64) {
        let q = self.local(p);
        (
            q[1].atan2(q[0]).to_degrees(),
            q[2],
            (q[0] * q[0] + q[1] * q[1]).sqrt(),
        )
    }
}

fn place(frame: &Frame, what: String, p: [f64; 3]) -> Place {
    let (theta_deg, z, r) = frame.cyl(p);
    Place {
        what,
        theta_deg,
        z,
        r,
    }
}

fn fmt_place(p: &Place, unit: &str) -> String {
    format!(
        "θ = {:.2}°, z = {:.3} {unit}, r = {:.3} {unit}",
        p.theta_deg, p.z, p.r
    )
}

/// What [`check_part`] finds at the part's interface surfaces: errors, warnings, places,
/// the interfaces and the frame that locates the places.
type InterfaceFindings = (
    Vec<String>,
    Vec<String>,
    Vec<Place>,
    Vec<InterfaceCheck>,
    Option<Frame>,
);

/// Fit, snap and slice each interface surface of the part's role, and look for ambiguous
/// outlines and self-intersections near it.
fn check_interfaces(
    path: &Path,
    mesh: &Mesh,
    role: Role,
    hint: &FrameHint,
    unit: &str,
) -> InterfaceFindings {
    let mut errors = Vec::new();
    let mut warnings = Vec::new();
    let mut places = Vec::new();
    let mut interfaces = Vec::new();
    let mut frame_for_places: Option<Frame> = None;
    for surface in role.surfaces() {
        let fit = match fit_cylinder(
            path,
            mesh,
            surface,
            &FitHint {
                axis_dir: hint.axis_dir,
            },
        ) {
            Ok(f) => f,
            Err(e) => {
                errors.push(e.to_string());
                continue;
            }
        };
        let frame = Frame::from_fit(&fit, hint);
        frame_for_places.get_or_insert(frame);
        let mut local = Mesh {
            vertices: mesh.vertices.par_iter().map(|&p| frame.local(p)).collect(),
            triangles: mesh.triangles.clone(),
        };
        let r = fit.radius;
        let band = recommended_band(fit.sigma, r);
        let snapped = snap_to_interface(&mut local, r, band);
        let delta = 2.0 * max_sagitta(&local, r) + 1e-6 * r;
        let slice = match surface {
            Surface::Outer => r - delta,
            Surface::Bore => r + delta,
        };
        let outline = interface_outline(&local, slice);
        let z_range = local
            .bounding_box()
            .map(|(lo, hi)| (lo[2], hi[2]))
            .unwrap_or((0.0, 1.0));
        // Triangles near the slicing cylinder, except those lying wholly on the snapped
        // interface (exactly on r = R, they cannot cross the slice): the walls near the rims.
        let si_band = 3.0 * band + delta;
        let near = |t: usize| {
            let rho = local
                .corners(t)
                .map(|p| (p[0] * p[0] + p[1] * p[1]).sqrt() - r);
            rho.iter().any(|d| d.abs() < si_band) && rho.iter().any(|d| d.abs() > 1e-9 * r)
        };
        let crossings = self_intersections(&local, near);
        let sname = match surface {
            Surface::Outer => "outer surface",
            Surface::Bore => "bore",
        };
        if !outline.ambiguities.is_empty() {
            let list: Vec<String> = outline
                .ambiguities
                .iter()
                .take(5)
                .map(|a| {
                    format!(
                        "θ = {:.2}°, z = {:.3} {unit} ({})",
                        a.theta_deg,
                        a.z,
                        if a.triangles_on_edge < 2 {
                            "hole in the mesh"
                        } else {
                            "non-manifold seam or duplicated triangle"
                        }
                    )
                })
                .collect();
            errors.push(format!(
                "{}: the outline of an opening on the {sname} (r = {slice:.4} {unit}) is broken \
                 at {} place(s): {}{}. A defect on an opening's edge makes the opening's shape \
                 unknown there, so no flow area would be right. Repair the mesh at these places \
                 (fill the hole or re-merge the scans there) and check again.",
                path.display(),
                outline.ambiguities.len(),
                list.join("; "),
                if outline.ambiguities.len() > 5 {
                    "; ..."
                } else {
                    ""
                }
            ));
            for a in &outline.ambiguities {
                places.push(Place {
                    what: "broken opening outline".into(),
                    theta_deg: a.theta_deg,
                    z: a.z,
                    r: slice,
                });
            }
        }
        for hit in &crossings.examples {
            let p = place(&frame, "crossing triangles".into(), hit.location);
            let at_slice = (p.r - slice).abs() < band + delta;
            let msg = format!(
                "{}: triangles {} and {} cross each other at {}",
                path.display(),
                hit.triangles[0],
                hit.triangles[1],
                fmt_place(&p, unit)
            );
            if at_slice {
                errors.push(format!(
                    "{msg}, on the slicing cylinder of the {sname}: inside and outside are \
                     ambiguous there. Remove the self-intersection (re-mesh the region) and \
                     check again."
                ));
            } else {
                warnings.push(format!(
                    "{msg}, near the {sname} but off the slicing cylinder"
                ));
            }
            places.push(p);
        }
        let tiny = 1e-4 * r * r;
        let openings: Vec<OpeningFound> = outline
            .openings()
            .map(|l| OpeningFound {
                theta_deg: l.centroid[0],
                z: l.centroid[1],
                area: l.area,
                perimeter: l.perimeter,
            })
            .collect();
        let n_tiny = openings.iter().filter(|o| o.area < tiny).count();
        if n_tiny > 0 {
            warnings.push(format!(
                "{}: {n_tiny} opening(s) on the {sname} smaller than {tiny:.2e} {unit}²: check \
                 in the picture whether they are real or noise",
                path.display()
            ));
        }
        interfaces.push(InterfaceCheck {
            surface,
            fit,
            band,
            snapped_vertices: snapped,
            slice_radius: slice,
            openings,
            circumferential_loops: outline.loops.iter().filter(|l| l.wraps).count(),
            islands: outline
                .loops
                .iter()
                .filter(|l| l.closed && !l.wraps && l.area < 0.0)
                .count(),
            ambiguities: outline.ambiguities.clone(),
            self_intersections: crossings,
            outline,
            z_range,
        });
    }
    (errors, warnings, places, interfaces, frame_for_places)
}

/// Check one mesh; see the module documentation. `unit` only labels lengths in messages.
pub fn check_part(path: &Path, mesh: &Mesh, role: Role, hint: &FrameHint, unit: &str) -> PartCheck {
    // The topology and the interfaces do not depend on each other: both at once.
    let (topo, (mut errors, mut warnings, mut places, interfaces, frame_for_places)) = rayon::join(
        || topology(mesh),
        || check_interfaces(path, mesh, role, hint, unit),
    );
    let frame = frame_for_places.unwrap_or(Frame {
        origin: [0.0; 3],
        z: [0.0, 0.0, 1.0],
        x: [1.0, 0.0, 0.0],
    });
    for h in &topo.holes.examples {
        let p = place(
            &frame,
            format!(
                "hole, {} edges, {:.3} {unit} across",
                h.edges, h.equivalent_diameter
            ),
            h.centroid,
        );
        warnings.push(format!(
            "{}: hole in the mesh (boundary loop of {} edges, {:.3} {unit} across, perimeter \
             {:.3} {unit}) at {}: tolerated, it does not cut an opening's outline",
            path.display(),
            h.edges,
            h.equivalent_diameter,
            h.perimeter,
            fmt_place(&p, unit)
        ));
        places.push(p);
    }
    if topo.holes.count > topo.holes.examples.len() {
        warnings.push(format!(
            "{}: {} more holes not listed",
            path.display(),
            topo.holes.count - topo.holes.examples.len()
        ));
    }
    let mut kinds: Vec<(&str, usize, Vec<[f64; 3]>)> = vec![
        (
            "duplicated triangle(s)",
            topo.duplicated.count,
            topo.duplicated
                .examples
                .iter()
                .map(|d| d.location)
                .collect(),
        ),
        (
            "degenerate triangle(s)",
            topo.degenerate.count,
            topo.degenerate
                .examples
                .iter()
                .map(|d| d.location)
                .collect(),
        ),
        (
            "non-manifold edge(s)",
            topo.non_manifold_edges.count,
            topo.non_manifold_edges
                .examples
                .iter()
                .map(|d| d.location)
                .collect(),
        ),
        (
            "edge(s) with inconsistent orientation",
            topo.inconsistent_edges.count,
            topo.inconsistent_edges
                .examples
                .iter()
                .map(|d| d.location)
                .collect(),
        ),
    ];
    for (what, count, locs) in kinds.drain(..) {
        if count == 0 {
            continue;
        }
        let ps: Vec<Place> = locs
            .iter()
            .map(|&l| place(&frame, what.into(), l))
            .collect();
        let listed: Vec<String> = ps.iter().take(3).map(|p| fmt_place(p, unit)).collect();
        warnings.push(format!(
            "{}: {count} {what}, e.g. at {}{}: tolerated away from the openings",
            path.display(),
            listed.join("; "),
            if count > 3 { "; ..." } else { "" }
        ));
        places.extend(ps);
    }
    if mesh.is_inside_out() {
        // Put first: it explains the interface findings above (a bore read as an outer
        // surface and the reverse).
        errors.insert(
            0,
            format!(
                "{}: the mesh is inside out: {}",
                path.display(),
                crate::mesh::INSIDE_OUT_ADVICE
            ),
        );
    }
    if topo.unused_vertices > 0 {
        warnings.push(format!(
            "{}: {} vertices are used by no triangle",
            path.display(),
            topo.unused_vertices
        ));
    }
    PartCheck {
        path: path.into(),
        role,
        topology: topo,
        interfaces,
        places,
        errors,
        warnings,
    }
}

/// Check every mesh, and with exactly one spool and one sleeve, fit their common frame.
/// `unit` is the declared unit, if any (otherwise guessed from the first mesh's size).
pub fn check_meshes(
    inputs: &[(PathBuf, Mesh, Role)],
    hint: &FrameHint,
    unit: Option<&str>,
) -> CheckReport {
    let unit = unit.map(str::to_string).unwrap_or_else(|| {
        inputs
            .first()
            .map(|(_, m, _)| {
                let t = m.bounding_box().unwrap_or(([0.0; 3], [0.0; 3]));
                super::health::guess_unit((0..3).map(|k| t.1[k] - t.0[k]).fold(0.0, f64::max))
            })
            .unwrap_or_else(|| "unit".into())
    });
    let short = unit.split_whitespace().next().unwrap_or("").to_string();
    // The parts at the same time: each check is partly serial (hole chaining, outline
    // chaining, the vertex buckets of the topology).
    let parts: Vec<PartCheck> = inputs
        .par_iter()
        .map(|(p, m, r)| check_part(p, m, *r, hint, &short))
        .collect();
    let mut frame = None;
    let mut pair_errors = Vec::new();
    let spools: Vec<&PartCheck> = parts.iter().filter(|p| p.role == Role::Spool).collect();
    let sleeves: Vec<&PartCheck> = parts.iter().filter(|p| p.role == Role::Sleeve).collect();
    if spools.len() == 1 && sleeves.len() == 1 {
        // The fits made for each part are reused (fitting again would give the same).
        if let (Some(fs), Some(fb)) = (spools[0].interfaces.first(), sleeves[0].interfaces.first())
        {
            match valve_frame_from_fits(&spools[0].path, fs.fit, &sleeves[0].path, fb.fit, hint) {
                Ok(f) => frame = Some(f),
                Err(e) => pair_errors.push(e.to_string()),
            }
        }
    }
    let usable = pair_errors.is_empty() && parts.iter().all(|p| p.errors.is_empty());
    CheckReport {
        unit,
        parts,
        frame,
        pair_errors,
        usable,
    }
}

impl CheckReport {
    /// A human-readable summary, one line per finding.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let u = self.unit.split_whitespace().next().unwrap_or("");
        for p in &self.parts {
            let t = &p.topology;
            s += &format!(
                "{} ({:?}): {} triangles, {} vertices, box [{:.3}, {:.3}, {:.3}]..[{:.3}, {:.3}, {:.3}], unit {}\n",
                p.path.display(),
                p.role,
                t.triangles,
                t.vertices,
                t.bbox.0[0],
                t.bbox.0[1],
                t.bbox.0[2],
                t.bbox.1[0],
                t.bbox.1[1],
                t.bbox.1[2],
                if self.unit.contains(' ') {
                    self.unit.clone()
                } else {
                    format!("{} ", self.unit) + "(declared or guessed)"
                },
            );
            s += &format!(
                "  watertight: {}; holes {}, non-manifold edges {}, inconsistent edges {}, duplicated {}, degenerate {}\n",
                if t.watertight { "yes" } else { "no" },
                t.holes.count,
                t.non_manifold_edges.count,
                t.inconsistent_edges.count,
                t.duplicated.count,
                t.degenerate.count
            );
            for i in &p.interfaces {
                let f = &i.fit;
                s += &format!(
                    "  {:?} cylinder: radius {:.5} {u}, axis point [{:.4}, {:.4}, {:.4}], direction [{:.6}, {:.6}, {:.6}], residual RMS {:.2e} {u} (σ {:.2e}), {} vertices\n",
                    i.surface,
                    f.radius,
                    f.axis_point[0],
                    f.axis_point[1],
                    f.axis_point[2],
                    f.axis_dir[0],
                    f.axis_dir[1],
                    f.axis_dir[2],
                    f.rms_residual,
                    f.sigma,
                    f.inliers
                );
                s += &format!(
                    "  interface sliced at r = {:.5} {u} after snapping {} vertices within ±{:.2e} {u}: {} openings (total {:.4} {u}²), {} circumferential loops, {} islands, {} ambiguities, {} self-intersections\n",
                    i.slice_radius,
                    i.snapped_vertices,
                    i.band,
                    i.openings.len(),
                    i.openings.iter().map(|o| o.area).sum::<f64>(),
                    i.circumferential_loops,
                    i.islands,
                    i.ambiguities.len(),
                    i.self_intersections.count
                );
            }
            for w in &p.warnings {
                s += &format!("  warning: {w}\n");
            }
            for e in &p.errors {
                s += &format!("  ERROR: {e}\n");
            }
        }
        if let Some(f) = &self.frame {
            s += &format!(
                "pair: spool radius {:.5} {u}, bore radius {:.5} {u}, clearance {:.2e} {u}, axes {:.4}° apart and {:.2e} {u} apart, noise σ {:.2e} {u}, band ±{:.2e} {u}\n",
                f.radius_spool,
                f.radius_bore,
                f.radius_bore - f.radius_spool,
                f.axis_angle_deg,
                f.axis_offset,
                f.noise_sigma,
                f.band
            );
        }
        for e in &self.pair_errors {
            s += &format!("ERROR: {e}\n");
        }
        s += if self.usable {
            "verdict: usable\n"
        } else {
            "verdict: NOT usable (see the errors above)\n"
        };
        s
    }

    /// Write `check.json` and one picture per interface (`<file stem>_<surface>_unrolled.svg`)
    /// into `out`; returns the files written.
    pub fn write(&self, out: &Path) -> Result<Vec<PathBuf>> {
        let mut written = Vec::new();
        let u = self.unit.split_whitespace().next().unwrap_or("");
        for p in &self.parts {
            let stem = p
                .path
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "mesh".into());
            for i in &p.interfaces {
                let name = format!(
                    "{stem}_{}_unrolled.svg",
                    match i.surface {
                        Surface::Outer => "outer",
                        Surface::Bore => "bore",
                    }
                );
                let marks: Vec<Mark> = p
                    .places
                    .iter()
                    .map(|pl| Mark {
                        theta_deg: pl.theta_deg,
                        z: pl.z,
                        kind: if pl.what.starts_with("hole") {
                            MarkKind::Hole
                        } else if pl.what.starts_with("broken") {
                            MarkKind::Ambiguity
                        } else if pl.what.starts_with("crossing") {
                            MarkKind::SelfIntersection
                        } else {
                            MarkKind::Other
                        },
                        label: pl.what.clone(),
                    })
                    .collect();
                let title = format!(
                    "{}: {:?} at r = {:.4} {u}, {} openings",
                    p.path.display(),
                    i.surface,
                    i.slice_radius,
                    i.openings.len()
                );
                let path = out.join(name);
                write_unrolled_svg(&path, &title, &i.outline, &marks, i.z_range, u)?;
                written.push(path);
            }
        }
        let json = serde_json::to_string_pretty(self)
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
        let path = out.join("check.json");
        crate::output::write_bytes_atomic(&path, json.as_bytes())?;
        written.push(path);
        Ok(written)
    }
}

//! Meshes and manifest of the reference geroler, from its parameters.
//!
//! All parts are prisms along z, written in millimetres:
//! * rotor (internal gear, N−1 teeth): the conjugate outline of [`ReferenceGerotor`],
//!   z ∈ [0, b], as assembled at gear angle 0 (its axis at (e, 0));
//! * stator (ring with the N rollers, one solid: the rollers' exposed arcs and the bore between
//!   them form the cavity outline), z ∈ [0, b], outside radius `outer_radius`;
//! * port-plate openings: one round passage per chamber, in the valley between two rollers,
//!   z ∈ [−plate, 0];
//! * commutator IN and OUT ports (annular sectors, 2(N−1) alternating, turning with the gear),
//!   z ∈ [−plate − commutator, −plate], as they lie at gear angle 0.
//!
//! Commutator phase: chamber c (valley angle α_c = (c+½)·2π/N) fills (dV/dθ > 0 for positive
//! θ) while the disc-frame angle of its opening, α_c − θ, lies in (0, π/(N−1)) modulo
//! 2π/(N−1), so the IN ports are centred at π/(2(N−1)) + j·2π/(N−1) and the OUT ports half a
//! pitch earlier; the land between them is wider than an opening, so no chamber is ever open
//! to both.

use super::params::{GerotorParams, WidthSpec};
use super::profile::{P2, ReferenceGerotor};
use crate::error::GeometryError;
use crate::mesh::{Mesh, write_stl};
use crate::output::write_atomic;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

/// A prism from a 2D point set: `loops` (indices, material on the left) give the side walls,
/// `caps` (counter-clockwise seen from +z) the two end faces.
fn extrude(points: &[P2], loops: &[Vec<usize>], caps: &[[usize; 3]], z0: f64, z1: f64) -> Mesh {
    let n = points.len();
    let mut vertices = Vec::with_capacity(2 * n);
    for z in [z0, z1] {
        vertices.extend(points.iter().map(|p| [p[0], p[1], z]));
    }
    let mut triangles = Vec::new();
    for &[a, b, c] in caps {
        triangles.push([(a + n) as u32, (b + n) as u32, (c + n) as u32]);
        triangles.push([a as u32, c as u32, b as u32]);
    }
    for l in loops {
        for i in 0..l.len() {
            let (p, q) = (l[i], l[(i + 1) % l.len()]);
            triangles.push([p as u32, q as u32, (q + n) as u32]);
            triangles.push([p as u32, (q + n) as u32, (p + n) as u32]);
        }
    }
    Mesh {
        vertices,
        triangles,
    }
}

/// A solid prism of an outline star-shaped about `centre`.
fn fan_prism(outline: &[P2], centre: P2, z0: f64, z1: f64) -> Mesh {
    let mut pts = outline.to_vec();
    pts.push(centre);
    let c = outline.len();
    let caps: Vec<[usize; 3]> = (0..c).map(|i| [c, i, (i + 1) % c]).collect();
    extrude(&pts, &[(0..c).collect()], &caps, z0, z1)
}

/// A band between an inner and an outer polyline of equal length (paired vertices):
/// closed (a ring) or open (an annular sector).
fn band_prism(inner: &[P2], outer: &[P2], closed: bool, z0: f64, z1: f64) -> Mesh {
    let k = inner.len();
    let mut pts = inner.to_vec();
    pts.extend_from_slice(outer);
    let quads = if closed { k } else { k - 1 };
    let mut caps = Vec::new();
    for j in 0..quads {
        let (i0, i1, o0, o1) = (j, (j + 1) % k, k + j, k + (j + 1) % k);
        caps.push([i0, o0, o1]);
        caps.push([i0, o1, i1]);
    }
    let loops = if closed {
        vec![(k..2 * k).collect(), (0..k).rev().collect()]
    } else {
        let mut l: Vec<usize> = (k..2 * k).collect();
        l.extend((0..k).rev());
        vec![l]
    };
    extrude(&pts, &loops, &caps, z0, z1)
}

fn to_mm(mut m: Mesh) -> Mesh {
    m.transform(|v| [v[0] * 1e3, v[1] * 1e3, v[2] * 1e3]);
    m
}

/// What [`write_reference`] wrote and the figures of the design.
#[derive(Debug, Clone)]
pub struct SynthReport {
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Face width (m).
    pub width: f64,
    /// Closed-form displacement N(N−1)·b·(A_max − A_min), m³/rev.
    pub closed_form_displacement: f64,
    /// (A_min, A_max) of one chamber, m².
    pub chamber_area_extremes: (f64, f64),
}

/// The five meshes of the reference geroler (rotor, stator, openings, IN ports, OUT ports),
/// millimetres, and the face width (m).
pub fn reference_meshes(p: &GerotorParams, g: &ReferenceGerotor, width: f64) -> [Mesh; 5] {
    let n = p.rollers;
    let e = p.eccentricity;
    let rotor_outline: Vec<P2> = g
        .rotor_outline(p.rotor_segments_per_tooth)
        .into_iter()
        .map(|q| [q[0] + e, q[1]])
        .collect();
    let rotor = fan_prism(&rotor_outline, [e, 0.0], 0.0, width);
    let inner = g.stator_outline(p.roller_segments, p.bore_segments);
    let outer: Vec<P2> = inner
        .iter()
        .map(|q| {
            let a = q[1].atan2(q[0]);
            [p.outer_radius * a.cos(), p.outer_radius * a.sin()]
        })
        .collect();
    let stator = band_prism(&inner, &outer, true, 0.0, width);
    let mut openings = Mesh::default();
    for c in 0..n {
        let a = (c as f64 + 0.5) * TAU / n as f64;
        let centre = [
            p.opening_pitch_radius * a.cos(),
            p.opening_pitch_radius * a.sin(),
        ];
        let circle: Vec<P2> = (0..p.opening_segments)
            .map(|i| {
                let b = TAU * i as f64 / p.opening_segments as f64;
                [
                    centre[0] + p.opening_radius * b.cos(),
                    centre[1] + p.opening_radius * b.sin(),
                ]
            })
            .collect();
        openings.append(&fan_prism(&circle, centre, -p.plate_thickness, 0.0));
    }
    let pitch = TAU / (n - 1) as f64;
    let (z0, z1) = (
        -p.plate_thickness - p.commutator_thickness,
        -p.plate_thickness,
    );
    let (r_in, r_out) = (
        p.opening_pitch_radius - 0.5 * p.commutator_port_radial_width,
        p.opening_pitch_radius + 0.5 * p.commutator_port_radial_width,
    );
    let sector = |mid: f64| {
        let k = p.commutator_port_segments;
        let a = |j: usize| {
            mid - 0.5 * p.commutator_port_angle + p.commutator_port_angle * j as f64 / k as f64
        };
        let inner: Vec<P2> = (0..=k)
            .map(|j| [r_in * a(j).cos(), r_in * a(j).sin()])
            .collect();
        let outer: Vec<P2> = (0..=k)
            .map(|j| [r_out * a(j).cos(), r_out * a(j).sin()])
            .collect();
        band_prism(&inner, &outer, false, z0, z1)
    };
    let mut ports_in = Mesh::default();
    let mut ports_out = Mesh::default();
    for j in 0..n - 1 {
        let mid = PI / (2.0 * (n - 1) as f64) + j as f64 * pitch;
        ports_in.append(&sector(mid));
        ports_out.append(&sector(mid - PI / (n - 1) as f64));
    }
    [rotor, stator, openings, ports_in, ports_out].map(to_mm)
}

/// Read `params`, build the reference geroler and write its meshes (binary STL, mm) and
/// manifest into `out_dir`, named `gerotor_<name>_*.stl` and `gerotor_<name>.manifest.toml`.
pub fn write_reference(params: &Path, out_dir: &Path) -> Result<SynthReport, GeometryError> {
    let p = GerotorParams::from_file(params)?;
    let g = ReferenceGerotor::new(&p, params)?;
    let (a_min, a_max) = g.chamber_area_extremes();
    let per_width = (p.rollers * (p.rollers - 1)) as f64 * (a_max - a_min);
    let (width, nominal) = match p.width {
        WidthSpec::Displacement(v) => (v / per_width, Some(v)),
        WidthSpec::Width(b) => (b, None),
    };
    let closed_form = per_width * width;
    let stem = format!("gerotor_{}", p.name);
    let names = [
        "rotor",
        "stator",
        "openings",
        "commutator_in",
        "commutator_out",
    ];
    let meshes = reference_meshes(&p, &g, width);
    let mut files = Vec::new();
    for (name, mesh) in names.iter().zip(meshes.iter()) {
        let path = out_dir.join(format!("{stem}_{name}.stl"));
        write_stl(&path, mesh)?;
        files.push(path);
    }
    let mm = |x: f64| format!("\"{:.6} mm\"", x * 1e3);
    let mut t = String::new();
    t.push_str(&format!(
        "# Orbit motor (geroler) for `flowareas gerotor`, written by `flowareas synth {}`.\n\
         # Paths are relative to this file. See docs/gerotor.md.\n",
        params.display()
    ));
    t.push_str(&format!(
        "name = \"{}\"\nunit = \"mm\"\nteeth_internal = {}\nteeth_external = {}\n\n",
        p.name,
        p.rollers - 1,
        p.rollers
    ));
    t.push_str("[kinematics]\n# Stator axis and the rotor's own axis (gear angle 0) in the mesh frame; the stator is fixed,\n# positive gear angle is counter-clockwise seen from +z, orbit angle = -(N-1) x gear angle.\n");
    t.push_str(&format!("stator_axis = [\"0 mm\", \"0 mm\"]\nrotor_axis = [{}, \"0 mm\"]\nfirst_lobe_angle = \"0 deg\"\n\n", mm(p.eccentricity)));
    t.push_str("[commutation]\n# Fixed port-plate openings, one per chamber; commutator ports turning with the gear.\n");
    t.push_str(&format!(
        "plate_openings = \"{stem}_openings.stl\"\ncommutator_in = \"{stem}_commutator_in.stl\"\ncommutator_out = \"{stem}_commutator_out.stl\"\n\n"
    ));
    t.push_str("[checks]\ncontact_tolerance = \"0.005 mm\"\n\n");
    t.push_str("[nominal]\n# From the generator; informational, copied to the table's metadata.\n");
    if let Some(v) = nominal {
        t.push_str(&format!(
            "displacement = \"{} cm³\"\n",
            (v * 1e12).round() / 1e6
        ));
    }
    t.push_str(&format!(
        "closed_form_displacement = \"{:.6} cm³\"\nface_width = {}\npitch_radius = {}\nroller_radius = {}\neccentricity = {}\nbore_radius = {}\nchamber_area_min = \"{:.6} mm²\"\nchamber_area_max = \"{:.6} mm²\"\n",
        closed_form * 1e6,
        mm(width),
        mm(p.pitch_radius),
        mm(p.roller_radius),
        mm(p.eccentricity),
        mm(p.bore_radius),
        a_min * 1e6,
        a_max * 1e6
    ));
    let manifest = out_dir.join(format!("{stem}.manifest.toml"));
    write_atomic(&manifest, |w| w.write_all(t.as_bytes()))?;
    files.push(manifest);
    Ok(SynthReport {
        files,
        width,
        closed_form_displacement: closed_form,
        chamber_area_extremes: (a_min, a_max),
    })
}

/// Whether a TOML parameter file is a gerotor one (has a top-level `[gerotor]` table).
pub fn is_gerotor_params(text: &str) -> bool {
    text.parse::<toml::Table>()
        .map(|t| t.get("gerotor").is_some_and(|v| v.is_table()))
        .unwrap_or(false)
}

//! Commutation areas: at each gear angle, the overlap of each chamber's port-plate opening
//! (fixed in the stator frame) with the commutator's IN and OUT ports (turning with the gear
//! by θ about the stator axis), with the wetted perimeter of that overlap.
//!
//! Geometry comes from three meshes named in the manifest, each cut at its own mid-height:
//! `plate_openings` (the fluid passages through the port plate, one or more per chamber,
//! assigned to the chamber whose valley sector holds their centroid), `commutator_in` and
//! `commutator_out` (the passages of the commutator, as they lie at gear angle 0). The passages
//! are taken as prismatic along z: the flow area is the overlap of their sections in the
//! interface plane.
//!
//! Overlap: Sutherland–Hodgman clipping of the (rotated) port polygon, of any shape, by the
//! opening polygon, which must be convex (round holes and slots are); the area by the shoelace
//! formula, the perimeter as the length of the clipped polygon's boundary. Pairs whose bounding
//! circles do not meet are skipped.

use super::manifest::GerotorManifest;
use super::profile::P2;
use super::slice::slice_at_z;
use crate::error::GeometryError;
use crate::mesh::Mesh;
use crate::polygon::{clip_convex, perimeter, signed_area};
use std::f64::consts::TAU;
use std::path::Path;

/// A polygon with its bounding circle and, when it does not surround the stator axis, the
/// interval of polar angles it covers about that axis (a cheap test that rejects most
/// opening/port pairs at a given gear angle).
#[derive(Debug, Clone)]
struct Shape {
    pts: Vec<P2>,
    centre: P2,
    radius: f64,
    /// (polar angle of the centroid, half-width of the covered interval), rad.
    sector: Option<(f64, f64)>,
}

impl Shape {
    fn new(mut pts: Vec<P2>) -> Self {
        if signed_area(&pts) < 0.0 {
            pts.reverse();
        }
        let k = pts.len() as f64;
        let centre = [
            pts.iter().map(|p| p[0]).sum::<f64>() / k,
            pts.iter().map(|p| p[1]).sum::<f64>() / k,
        ];
        let radius = pts
            .iter()
            .map(|p| (p[0] - centre[0]).hypot(p[1] - centre[1]))
            .fold(0.0, f64::max);
        let c_angle = centre[1].atan2(centre[0]);
        let half = pts
            .iter()
            .map(|p| {
                (p[1].atan2(p[0]) - c_angle + std::f64::consts::PI).rem_euclid(TAU)
                    - std::f64::consts::PI
            })
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let around_axis = super::chambers::winding_contains(&pts, [0.0, 0.0]);
        let sector = (!around_axis && half < 0.45 * TAU).then_some((c_angle, half));
        Shape {
            pts,
            centre,
            radius,
            sector,
        }
    }

    fn is_convex(&self) -> bool {
        crate::polygon::is_convex(&self.pts)
    }
}

/// Openings and ports, ready for any gear angle.
#[derive(Debug, Clone)]
pub struct Commutation {
    /// Openings of each chamber (stator frame, m).
    openings: Vec<Vec<Shape>>,
    ports_in: Vec<Shape>,
    ports_out: Vec<Shape>,
}

/// Commutation of one chamber at one angle (m², m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Opening {
    /// Overlap area with the IN ports.
    pub in_area: f64,
    /// Wetted perimeter of that overlap.
    pub in_perimeter: f64,
    /// Overlap area with the OUT ports.
    pub out_area: f64,
    /// Wetted perimeter of that overlap.
    pub out_perimeter: f64,
}

fn cut(mesh: &Mesh, path: &Path, m: &GerotorManifest) -> Result<Vec<Shape>, GeometryError> {
    let (lo, hi) = mesh
        .bounding_box()
        .ok_or_else(|| GeometryError::EmptyMesh { path: path.into() })?;
    let z = 0.5 * (lo[2] + hi[2]);
    let s = m.unit_scale;
    let loops = slice_at_z(mesh, z, path)?;
    if loops.is_empty() {
        return Err(GeometryError::InvalidGeometry {
            path: path.into(),
            message: format!("no passage section at its mid-height z = {z}"),
        });
    }
    Ok(loops
        .into_iter()
        .map(|l| {
            Shape::new(
                l.into_iter()
                    .map(|p| [p[0] * s - m.stator_axis[0], p[1] * s - m.stator_axis[1]])
                    .collect(),
            )
        })
        .collect())
}

impl Commutation {
    /// Cut the three passage meshes and assign the openings to chambers.
    pub fn from_meshes(
        openings: (&Mesh, &Path),
        ports_in: (&Mesh, &Path),
        ports_out: (&Mesh, &Path),
        manifest: &GerotorManifest,
    ) -> Result<Self, GeometryError> {
        let n = manifest.teeth_external;
        let sector = TAU / n as f64;
        let mut per_chamber: Vec<Vec<Shape>> = vec![Vec::new(); n];
        for shape in cut(openings.0, openings.1, manifest)? {
            if !shape.is_convex() {
                return Err(GeometryError::InvalidGeometry {
                    path: openings.1.into(),
                    message: format!(
                        "the opening around ({:.4}, {:.4}) m from the stator axis is not convex: \
                         port-plate openings must be convex (round holes, slots)",
                        shape.centre[0], shape.centre[1]
                    ),
                });
            }
            let a = (shape.centre[1].atan2(shape.centre[0]) - manifest.first_lobe_angle)
                .rem_euclid(TAU);
            let c = ((a / sector) as usize).min(n - 1);
            per_chamber[c].push(shape);
        }
        if let Some(c) = per_chamber.iter().position(|v| v.is_empty()) {
            return Err(GeometryError::InvalidGeometry {
                path: openings.1.into(),
                message: format!(
                    "chamber {} (between lobes {} and {}) has no port-plate opening: every chamber \
                     needs one",
                    c + 1,
                    c + 1,
                    (c + 1) % n + 1
                ),
            });
        }
        Ok(Commutation {
            openings: per_chamber,
            ports_in: cut(ports_in.0, ports_in.1, manifest)?,
            ports_out: cut(ports_out.0, ports_out.1, manifest)?,
        })
    }

    /// Overlaps of every chamber at gear angle θ.
    pub fn at(&self, theta: f64) -> Vec<Opening> {
        let (s, c) = theta.sin_cos();
        let turn = |p: P2| [c * p[0] - s * p[1], s * p[0] + c * p[1]];
        let sum = |opening: &Shape, ports: &[Shape]| {
            let mut area = 0.0;
            let mut perim = 0.0;
            for port in ports {
                if let (Some((a, ha)), Some((b, hb))) = (opening.sector, port.sector) {
                    let gap = (b + theta - a + std::f64::consts::PI).rem_euclid(TAU)
                        - std::f64::consts::PI;
                    if gap.abs() >= ha + hb + 1e-9 {
                        continue;
                    }
                }
                let pc = turn(port.centre);
                if (pc[0] - opening.centre[0]).hypot(pc[1] - opening.centre[1])
                    >= port.radius + opening.radius
                {
                    continue;
                }
                let subject: Vec<P2> = port.pts.iter().map(|&p| turn(p)).collect();
                let clipped = clip_convex(&subject, &opening.pts);
                if clipped.len() >= 3 {
                    let a = signed_area(&clipped);
                    if a > 0.0 {
                        area += a;
                        perim += perimeter(&clipped);
                    }
                }
            }
            (area, perim)
        };
        self.openings
            .iter()
            .map(|ops| {
                let mut o = Opening::default();
                for op in ops {
                    let (a, p) = sum(op, &self.ports_in);
                    o.in_area += a;
                    o.in_perimeter += p;
                    let (a, p) = sum(op, &self.ports_out);
                    o.out_area += a;
                    o.out_perimeter += p;
                }
                o
            })
            .collect()
    }

    /// Total area of the openings of each chamber (m²).
    pub fn opening_areas(&self) -> Vec<f64> {
        self.openings
            .iter()
            .map(|v| v.iter().map(|s| signed_area(&s.pts)).sum())
            .collect()
    }
}

//! The valve frame fitted from the spool and the sleeve themselves, and the tolerance band
//! that the noise of a scan asks for.
//!
//! The valve frame has its z axis on the valve axis, its origin on that axis and its x axis
//! at the angular zero. [`fit_valve_frame`] fits the spool's outer surface and the sleeve's
//! bore independently ([`fit_cylinder`]), checks that they are coaxial and do not
//! interpenetrate, and takes the mean of the two axes as the valve axis. The fit fixes the
//! axis line only: the axial origin and the angular zero come from the [`FrameHint`] (the
//! manifest's declared frame, projected onto the fitted axis) or, without one, from stated
//! features (origin at the lower end of the sleeve's bore, x along the file's x axis as
//! nearly as it is perpendicular to the axis). The sign of the axis follows the hint.

use super::cylinder_fit::{CylinderFit, FitHint, Surface, axis_angle_deg, fit_cylinder};
use super::vec3::{add, cross, dot, norm, normalize, perpendicular_basis, scale, sub};
use crate::error::{GeometryError, Result};
use crate::mesh::Mesh;
use rayon::prelude::*;
use std::path::Path;

/// Number of noise standard deviations in the snapping band: with Gaussian noise the
/// chance that a vertex of the interface surface lies outside ±6σ is 2·10⁻⁹, so even a
/// 5-million-triangle part is expected to keep none outside.
pub const BAND_SIGMAS: f64 = 6.0;

/// What the caller knows of the frame (usually the manifest's declaration) and how far the
/// two parts may disagree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameHint {
    /// Approximate axis direction (sign kept), within about 15° of the truth.
    pub axis_dir: Option<[f64; 3]>,
    /// A point whose projection onto the fitted axis is the origin (axial zero).
    pub origin: Option<[f64; 3]>,
    /// A direction whose component perpendicular to the axis is the angular zero (x axis).
    pub x_dir: Option<[f64; 3]>,
    /// Largest angle between the spool's and the sleeve's axes before the pair is rejected,
    /// degrees (default 0.5).
    pub max_axis_angle_deg: f64,
    /// Largest distance between the two axes, as a fraction of the bore radius, before the
    /// pair is rejected (default 0.01: 0.17 mm on a 17 mm bore).
    pub max_axis_offset_rel: f64,
}

impl Default for FrameHint {
    fn default() -> Self {
        FrameHint {
            axis_dir: None,
            origin: None,
            x_dir: None,
            max_axis_angle_deg: 0.5,
            max_axis_offset_rel: 0.01,
        }
    }
}

/// The fitted valve frame, in the meshes' coordinates and unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FittedFrame {
    /// Fit of the spool's outer surface.
    pub spool: CylinderFit,
    /// Fit of the sleeve's bore.
    pub sleeve: CylinderFit,
    /// Origin of the valve frame (on the valve axis).
    pub origin: [f64; 3],
    /// Unit valve axis (z of the frame).
    pub axis_dir: [f64; 3],
    /// Unit angular zero (x of the frame), perpendicular to the axis.
    pub x_dir: [f64; 3],
    /// Radius of the spool's outer surface.
    pub radius_spool: f64,
    /// Radius of the sleeve's bore.
    pub radius_bore: f64,
    /// Angle between the two parts' axes, degrees.
    pub axis_angle_deg: f64,
    /// Distance between the two parts' axes at the origin.
    pub axis_offset: f64,
    /// Noise estimate: the larger robust σ of the two fits.
    pub noise_sigma: f64,
    /// Recommended half-width of the snapping band: `BAND_SIGMAS·σ`, at least `1e-6·R`.
    pub band: f64,
}

impl FittedFrame {
    /// Coordinates of mesh point `p` in the valve frame.
    pub fn to_valve(&self, p: [f64; 3]) -> [f64; 3] {
        let y = sub(p, self.origin);
        let ydir = cross(self.axis_dir, self.x_dir);
        [dot(y, self.x_dir), dot(y, ydir), dot(y, self.axis_dir)]
    }

    /// A copy of `mesh` in the valve frame.
    pub fn mesh_to_valve(&self, mesh: &Mesh) -> Mesh {
        Mesh {
            vertices: mesh
                .vertices
                .par_iter()
                .map(|&p| self.to_valve(p))
                .collect(),
            triangles: mesh.triangles.clone(),
        }
    }
}

/// Half-width of the snapping band for noise of standard deviation `sigma` on an interface
/// of radius `radius`.
pub fn recommended_band(sigma: f64, radius: f64) -> f64 {
    (BAND_SIGMAS * sigma).max(1e-6 * radius.abs())
}

/// Fit the valve frame from the spool (outer surface) and the sleeve (bore); see the
/// module documentation. Errors name the file and what to do when a part has no usable
/// cylinder, the axes disagree beyond the hint's limits, or the spool is larger than the
/// bore.
pub fn fit_valve_frame(
    spool_path: &Path,
    spool: &Mesh,
    sleeve_path: &Path,
    sleeve: &Mesh,
    hint: &FrameHint,
) -> Result<FittedFrame> {
    let fh = FitHint {
        axis_dir: hint.axis_dir,
    };
    // The sleeve is fitted independently (and at the same time), its sign aligned on the
    // spool's afterwards, so the angle between the axes is a real check.
    let (fs, fb) = rayon::join(
        || fit_cylinder(spool_path, spool, Surface::Outer, &fh),
        || fit_cylinder(sleeve_path, sleeve, Surface::Bore, &fh),
    );
    let (fs, fb) = (fs?, fb?);
    valve_frame_from_fits(spool_path, fs, sleeve_path, fb, hint)
}

/// [`fit_valve_frame`] from fits already made: `fs` of the spool's outer surface, `fb` of
/// the sleeve's bore.
pub fn valve_frame_from_fits(
    spool_path: &Path,
    fs: CylinderFit,
    sleeve_path: &Path,
    mut fb: CylinderFit,
    hint: &FrameHint,
) -> Result<FittedFrame> {
    if dot(fb.axis_dir, fs.axis_dir) < 0.0 {
        fb.axis_dir = scale(fb.axis_dir, -1.0);
    }
    let angle = axis_angle_deg(fs.axis_dir, fb.axis_dir);
    let axis_dir = normalize(add(fs.axis_dir, fb.axis_dir));
    let mid = scale(add(fs.axis_point, fb.axis_point), 0.5);
    let on_line = |p: [f64; 3], a: [f64; 3], x: [f64; 3]| add(p, scale(a, dot(sub(x, p), a)));
    let point = scale(
        add(
            on_line(fs.axis_point, fs.axis_dir, mid),
            on_line(fb.axis_point, fb.axis_dir, mid),
        ),
        0.5,
    );
    let origin_seed = hint.origin.unwrap_or_else(|| {
        // Lower end of the sleeve's bore along the fitted axis.
        add(fb.axis_point, scale(fb.axis_dir, fb.axial_range.0))
    });
    let origin = on_line(point, axis_dir, origin_seed);
    let offset = norm(sub(
        on_line(fs.axis_point, fs.axis_dir, origin),
        on_line(fb.axis_point, fb.axis_dir, origin),
    ));
    let x_dir = {
        let want = hint.x_dir.unwrap_or([1.0, 0.0, 0.0]);
        let perp = sub(want, scale(axis_dir, dot(want, axis_dir)));
        if norm(perp) > 1e-3 * norm(want) {
            normalize(perp)
        } else if hint.x_dir.is_some() {
            return Err(GeometryError::InvalidGeometry {
                path: sleeve_path.into(),
                message: "the declared angular zero (x direction) is parallel to the fitted \
                          axis: declare a direction perpendicular to the axis"
                    .into(),
            });
        } else {
            perpendicular_basis(axis_dir).0
        }
    };
    let both = format!("{} and {}", spool_path.display(), sleeve_path.display());
    if angle > hint.max_axis_angle_deg || offset > hint.max_axis_offset_rel * fb.radius {
        return Err(GeometryError::InvalidGeometry {
            path: both.into(),
            message: format!(
                "the spool's and the sleeve's axes disagree by {angle:.3}° and {offset:.4} \
                 (file unit) at the origin (limits {}° and {:.4}): the parts are not in \
                 their assembled position. Align the two scans on each other (or export both \
                 from the assembly) and check again.",
                hint.max_axis_angle_deg,
                hint.max_axis_offset_rel * fb.radius
            ),
        });
    }
    let noise = fs.sigma.max(fb.sigma);
    let margin = 3.0 * (fs.sigma * fs.sigma + fb.sigma * fb.sigma).sqrt() + 1e-6 * fb.radius;
    if fs.radius > fb.radius + margin {
        return Err(GeometryError::InvalidGeometry {
            path: both.into(),
            message: format!(
                "the spool's outer radius {:.4} exceeds the sleeve's bore radius {:.4} by \
                 {:.4} (file unit): the parts interpenetrate. Check that the two files are \
                 the spool and the sleeve of the same valve, in the same unit.",
                fs.radius,
                fb.radius,
                fs.radius - fb.radius
            ),
        });
    }
    Ok(FittedFrame {
        spool: fs,
        sleeve: fb,
        origin,
        axis_dir,
        x_dir,
        radius_spool: fs.radius,
        radius_bore: fb.radius,
        axis_angle_deg: angle,
        axis_offset: offset,
        noise_sigma: noise,
        band: recommended_band(noise, fb.radius),
    })
}

/// The spool and the sleeve moved into the fitted valve frame (mesh unit, axis = z, origin
/// and angular zero from the frame) with their interface surfaces snapped onto the fitted
/// cylinders (band [`FittedFrame::band`], see
/// [`snap_to_interface`](super::interface_outline::snap_to_interface)). A flow-area pipeline
/// that slices at the interface radius ± a fixed depth can use them as they are, with an
/// identity axis in its manifest: the lands and the bore are exact cylinders again, so
/// neither the slicing nor a vertex-based interpenetration check meets the noise. Returns the
/// two meshes and the number of vertices snapped on each.
pub fn snapped_pair_in_frame(
    frame: &FittedFrame,
    spool: &Mesh,
    sleeve: &Mesh,
) -> (Mesh, Mesh, usize, usize) {
    let in_frame = |mesh: &Mesh, radius: f64| {
        let mut m = frame.mesh_to_valve(mesh);
        let n = super::interface_outline::snap_to_interface(&mut m, radius, frame.band);
        (m, n)
    };
    let ((s, ns), (b, nb)) = rayon::join(
        || in_frame(spool, frame.radius_spool),
        || in_frame(sleeve, frame.radius_bore),
    );
    (s, b, ns, nb)
}

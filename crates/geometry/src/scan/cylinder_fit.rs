//! Robust least-squares fit of a cylinder to one surface of a part: the spool's outer
//! surface or the sleeve's bore, ignoring holes, slots, grooves and end faces.
//!
//! # Method
//!
//! 1. **Direction.** The normals `n` of a cylinder's side are perpendicular to its axis, so
//!    the axis is the eigenvector of least eigenvalue of `M = Σ area·n nᵀ` over the
//!    side triangles. Without a hint, the three eigenvectors of `M` over all triangles are
//!    tried and the one with most triangle area at `|n·a| < sin 6°` wins; then `M` is rebuilt
//!    four times from the triangles with `|n·a| < sin 15°` only (end faces, groove walls
//!    and the axial part of hole walls drop out).
//! 2. **Surface selection.** Triangles whose normal points away from the axis
//!    (`n·r̂ > cos 25°`, [`Surface::Outer`]) or towards it (`n·r̂ < −cos 25°`,
//!    [`Surface::Bore`]) are kept, the centre being refined by an algebraic circle fit
//!    (Kåsa). An area-weighted histogram of their radii (bins of 0.25% of the largest
//!    radius) gives the surface: the outermost (outer) or innermost (bore) peak holding at
//!    least 10% of the kept area. The lands of a spool are its outermost large surface,
//!    the bore of a sleeve its innermost one; groove floors and hole walls are elsewhere.
//! 3. **Robust Gauss–Newton.** The vertices of the selected triangles within three bins of
//!    the peak, weighted by a third of their triangles' area, are fitted with the residual
//!    `d = |(x − p) − ((x − p)·a) a| − R` over the five parameters (two for the direction,
//!    two for the axis point, the radius), iteratively reweighted with Huber's weight at
//!    `1.5 s` and points beyond `5 s` dropped, `s = 1.4826·MAD` of the residuals. The fit
//!    is repeated once on the vertices within `max(6 s, 2 bins)` of the first fit.
//!
//! Vertices are used, not triangle centroids, because a faceted CAD cylinder has its
//! vertices on the true surface while its centroids sit inside by two thirds of the
//! sagitta. Noise along the normal is symmetric, so it widens the residual but does not bias
//! the axis or the radius.
//!
//! # Limits
//! The surface must cover enough of the turn for the axis to be defined (a few tens of
//! degrees at least) and be the outermost (outer) or innermost (bore) surface holding 10% of
//! the outward (inward) facing area. The direction's sign is arbitrary without a hint (then
//! its largest component is made positive).

use super::vec3::{
    add, cross, dot, norm, normalize, perpendicular_basis, scale, sub, triangle_cross,
};
use crate::error::{GeometryError, Result};
use crate::mesh::Mesh;
use nalgebra::{Matrix3, Matrix5, Vector5};
use rayon::prelude::*;
use std::path::Path;

/// Which surface of a part is the spool-sleeve interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub enum Surface {
    /// The outermost surface whose normals point away from the axis (the spool's lands).
    Outer,
    /// The innermost surface whose normals point towards the axis (the sleeve's bore).
    Bore,
}

/// Optional prior knowledge of the axis (e.g. from the manifest). With a direction hint the
/// fit starts from it (it must be within about 15° of the truth) and the fitted direction has
/// its sign.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FitHint {
    /// Approximate axis direction (any length but zero).
    pub axis_dir: Option<[f64; 3]>,
}

/// A fitted cylinder, in the mesh's coordinates and unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CylinderFit {
    /// Which surface was fitted.
    pub surface: Surface,
    /// The point of the axis nearest to the weighted centroid of the inlier vertices.
    pub axis_point: [f64; 3],
    /// Unit axis direction.
    pub axis_dir: [f64; 3],
    /// Radius.
    pub radius: f64,
    /// Area-weighted RMS of the inliers' radial residuals.
    pub rms_residual: f64,
    /// Noise estimate: 1.4826 × median absolute deviation of the radial residuals of all
    /// vertices within max(6σ, 0.75% of R) of the fitted cylinder.
    pub sigma: f64,
    /// Largest |residual| among the inliers.
    pub max_abs_residual: f64,
    /// Vertices used in the final fit.
    pub inliers: usize,
    /// Surface area of the triangles that were candidates for the final fit.
    pub inlier_area: f64,
    /// Axial extent of the inliers, relative to `axis_point` along `axis_dir`.
    pub axial_range: (f64, f64),
    /// Gauss–Newton iterations, both rounds.
    pub iterations: usize,
}

impl CylinderFit {
    /// Signed radial residual of point `x` (positive outside the cylinder).
    pub fn residual(&self, x: [f64; 3]) -> f64 {
        radial_distance(x, self.axis_point, self.axis_dir) - self.radius
    }
}

/// Distance from `x` to the line through `p` with unit direction `a`.
pub fn radial_distance(x: [f64; 3], p: [f64; 3], a: [f64; 3]) -> f64 {
    let y = sub(x, p);
    norm(sub(y, scale(a, dot(y, a))))
}

/// Triangles used by the estimation passes before the final fit: at most about this many
/// (every k-th triangle), which is plenty to locate the surface and keeps a 5-million-triangle
/// part fast; the final Gauss–Newton round uses every vertex.
const SAMPLE_TRIANGLES: usize = 400_000;

fn stride(mesh: &Mesh) -> usize {
    (mesh.triangles.len() / SAMPLE_TRIANGLES).max(1)
}

/// The normals, areas and centroids of every `stride`-th triangle, computed once: the
/// estimation passes (about a dozen) then scan one compact array instead of gathering three
/// scattered vertices per triangle each time (the whole fit of a 5 M-triangle part: 0.54 →
/// 0.31 CPU-s).
/// Element `j` is triangle `j·stride`.
fn sample(mesh: &Mesh) -> Vec<TriNormal> {
    mesh.triangles
        .par_iter()
        .step_by(stride(mesh))
        .map(|t| tri_normal(mesh, t))
        .collect()
}

struct TriNormal {
    unit: [f64; 3],
    area: f64,
    centroid: [f64; 3],
}

fn tri_normal(mesh: &Mesh, t: &[u32; 3]) -> TriNormal {
    let (p, q, r) = (
        mesh.vertices[t[0] as usize],
        mesh.vertices[t[1] as usize],
        mesh.vertices[t[2] as usize],
    );
    let c = triangle_cross(p, q, r);
    let len = norm(c);
    TriNormal {
        unit: if len > 0.0 { scale(c, 1.0 / len) } else { c },
        area: 0.5 * len,
        centroid: scale(add(add(p, q), r), 1.0 / 3.0),
    }
}

/// `Σ area · n nᵀ` over the sampled triangles passing `keep`.
fn normal_tensor(tris: &[TriNormal], keep: impl Fn(&TriNormal) -> bool + Sync) -> Matrix3<f64> {
    tris.par_iter()
        .fold(Matrix3::zeros, |mut m, tn| {
            if tn.area > 0.0 && keep(tn) {
                let n = nalgebra::Vector3::from(tn.unit);
                m += n * n.transpose() * tn.area;
            }
            m
        })
        .reduce(Matrix3::zeros, |a, b| a + b)
}

fn smallest_eigenvector(m: &Matrix3<f64>) -> [f64; 3] {
    let e = nalgebra::SymmetricEigen::new(*m);
    let mut k = 0;
    for i in 1..3 {
        if e.eigenvalues[i] < e.eigenvalues[k] {
            k = i;
        }
    }
    let v = e.eigenvectors.column(k);
    normalize([v[0], v[1], v[2]])
}

fn side_area(tris: &[TriNormal], a: [f64; 3], sin_max: f64) -> f64 {
    tris.par_iter()
        .map(|tn| {
            if dot(tn.unit, a).abs() < sin_max {
                tn.area
            } else {
                0.0
            }
        })
        .sum()
}

/// Estimate the axis direction from the sampled triangles' normals (step 1 of the module
/// doc).
fn axis_direction(tris: &[TriNormal], hint: Option<[f64; 3]>) -> [f64; 3] {
    let mut a = match hint {
        Some(h) => normalize(h),
        None => {
            let m = normal_tensor(tris, |_| true);
            let e = nalgebra::SymmetricEigen::new(m);
            let cands: Vec<[f64; 3]> = (0..3)
                .map(|k| {
                    let v = e.eigenvectors.column(k);
                    normalize([v[0], v[1], v[2]])
                })
                .collect();
            let sin6 = 6f64.to_radians().sin();
            let mut best = cands[0];
            let mut best_area = -1.0;
            for c in cands {
                let s = side_area(tris, c, sin6);
                if s > best_area {
                    best_area = s;
                    best = c;
                }
            }
            best
        }
    };
    let sin15 = 15f64.to_radians().sin();
    for _ in 0..4 {
        let a0 = a;
        let m = normal_tensor(tris, |tn| dot(tn.unit, a0).abs() < sin15);
        let mut na = smallest_eigenvector(&m);
        if dot(na, a0) < 0.0 {
            na = scale(na, -1.0);
        }
        a = na;
    }
    match hint {
        Some(h) if dot(a, h) < 0.0 => scale(a, -1.0),
        Some(_) => a,
        None => canonical_sign(a),
    }
}

fn canonical_sign(a: [f64; 3]) -> [f64; 3] {
    let mut k = 0;
    for i in 1..3 {
        if a[i].abs() > a[k].abs() {
            k = i;
        }
    }
    if a[k] < 0.0 { scale(a, -1.0) } else { a }
}

fn is_selected(tn: &TriNormal, surface: Surface, a: [f64; 3], center: [f64; 3]) -> bool {
    if tn.area <= 0.0 {
        return false;
    }
    let y = sub(tn.centroid, center);
    let radial = sub(y, scale(a, dot(y, a)));
    let r = norm(radial);
    if r <= 0.0 {
        return false;
    }
    let c = dot(tn.unit, radial) / r;
    let cos25 = 25f64.to_radians().cos();
    match surface {
        Surface::Outer => c > cos25,
        Surface::Bore => c < -cos25,
    }
}

/// Centre of the selected surface on a plane perpendicular to `a` (step 2), returned as a
/// 3-D point.
fn axis_center(tris: &[TriNormal], surface: Surface, a: [f64; 3]) -> Result<[f64; 3], String> {
    let (e1, e2) = perpendicular_basis(a);
    let sin15 = 15f64.to_radians().sin();
    // Start: area-weighted centroid of the side triangles.
    let (sum, area) = tris
        .par_iter()
        .fold(
            || ([0.0; 3], 0.0),
            |(s, w), tn| {
                if tn.area > 0.0 && dot(tn.unit, a).abs() < sin15 {
                    (add(s, scale(tn.centroid, tn.area)), w + tn.area)
                } else {
                    (s, w)
                }
            },
        )
        .reduce(|| ([0.0; 3], 0.0), |x, y| (add(x.0, y.0), x.1 + y.1));
    if area <= 0.0 {
        return Err("no triangle faces sideways from the axis".into());
    }
    let mut center = scale(sum, 1.0 / area);
    for _ in 0..3 {
        let c0 = center;
        // Kåsa: minimise Σ w (u² + v² + D u + E v + F)² in plane coordinates (u, v).
        let (m, rhs) = tris
            .par_iter()
            .fold(
                || (Matrix3::<f64>::zeros(), nalgebra::Vector3::<f64>::zeros()),
                |(mut m, mut rhs), tn| {
                    if dot(tn.unit, a).abs() < sin15 && is_selected(tn, surface, a, c0) {
                        let y = sub(tn.centroid, c0);
                        let (u, v) = (dot(y, e1), dot(y, e2));
                        let row = nalgebra::Vector3::new(u, v, 1.0);
                        m += row * row.transpose() * tn.area;
                        rhs -= row * ((u * u + v * v) * tn.area);
                    }
                    (m, rhs)
                },
            )
            .reduce(
                || (Matrix3::zeros(), nalgebra::Vector3::zeros()),
                |x, y| (x.0 + y.0, x.1 + y.1),
            );
        let sol = m
            .lu()
            .solve(&rhs)
            .ok_or_else(|| "the selected surface does not define a circle".to_string())?;
        let (cu, cv) = (-sol[0] / 2.0, -sol[1] / 2.0);
        center = add(c0, add(scale(e1, cu), scale(e2, cv)));
    }
    Ok(center)
}

/// Fit the cylinder of `surface` of `mesh`; `path` names the mesh in errors.
pub fn fit_cylinder(
    path: &Path,
    mesh: &Mesh,
    surface: Surface,
    hint: &FitHint,
) -> Result<CylinderFit> {
    fit_cylinder_inner(mesh, surface, hint).map_err(|message| GeometryError::InvalidGeometry {
        path: path.into(),
        message: format!(
            "cannot fit the {} cylinder: {message}. The part must be a body of revolution \
             around one axis (spool or sleeve), with its interface surface covering most of \
             the turn; if the file holds several parts, export them separately.",
            match surface {
                Surface::Outer => "outer",
                Surface::Bore => "bore",
            }
        ),
    })
}

fn fit_cylinder_inner(
    mesh: &Mesh,
    surface: Surface,
    hint: &FitHint,
) -> Result<CylinderFit, String> {
    if mesh.triangles.is_empty() {
        return Err("the mesh has no triangles".into());
    }
    let tris = sample(mesh);
    let a = axis_direction(&tris, hint.axis_dir);
    let center = axis_center(&tris, surface, a)?;
    let r0 = radius_peak(&tris, surface, a, center)?;
    let bin = r0.1;
    // First round: vertices of the sampled selected triangles near the peak.
    let pts = gather(
        mesh,
        Which::Sampled(&tris, stride(mesh)),
        surface,
        a,
        center,
        r0.0,
        3.0 * bin,
    );
    drop(tris);
    if pts.len() < 10 {
        return Err(format!(
            "only {} vertices on the {surface:?} surface",
            pts.len()
        ));
    }
    let mut fit = gauss_newton(&pts, a, center, r0.0)?;
    // Second round: reselect around the fitted cylinder.
    let band = (6.0 * fit.sigma).max(2.0 * bin);
    let pts2 = gather(
        mesh,
        Which::Every,
        surface,
        fit.axis_dir,
        fit.axis_point,
        fit.radius,
        band,
    );
    if pts2.len() >= 10 {
        let it1 = fit.iterations;
        fit = gauss_newton(&pts2, fit.axis_dir, fit.axis_point, fit.radius)?;
        fit.iterations += it1;
        fit.inlier_area = pts2.iter().map(|p| p.1).sum::<f64>();
    }
    fit.sigma = noise_sigma(mesh, &fit, bin);
    fit.surface = surface;
    if let Some(h) = hint.axis_dir {
        if dot(fit.axis_dir, h) < 0.0 {
            fit.axis_dir = scale(fit.axis_dir, -1.0);
        }
    } else {
        fit.axis_dir = canonical_sign(fit.axis_dir);
    }
    Ok(fit)
}

/// The radius of the selected surface's peak and the histogram bin width.
fn radius_peak(
    tris: &[TriNormal],
    surface: Surface,
    a: [f64; 3],
    center: [f64; 3],
) -> Result<(f64, f64), String> {
    let sel: Vec<(f64, f64)> = tris
        .par_iter()
        .filter_map(|tn| {
            if is_selected(tn, surface, a, center) {
                Some((radial_distance(tn.centroid, center, a), tn.area))
            } else {
                None
            }
        })
        .collect();
    if sel.is_empty() {
        return Err(format!(
            "no triangle faces {} the axis",
            if surface == Surface::Outer {
                "away from"
            } else {
                "towards"
            }
        ));
    }
    let rmax = sel.iter().map(|s| s.0).fold(0.0, f64::max);
    let bin = 0.0025 * rmax;
    let nb = (rmax / bin) as usize + 2;
    let mut hist = vec![0.0; nb];
    let total: f64 = sel.iter().map(|s| s.1).sum();
    for &(r, w) in &sel {
        hist[((r / bin) as usize).min(nb - 1)] += w;
    }
    let window = |i: usize| -> f64 {
        let lo = i.saturating_sub(1);
        let hi = (i + 1).min(nb - 1);
        hist[lo..=hi].iter().sum()
    };
    let substantial = |i: usize| window(i) >= 0.1 * total;
    let order: Vec<usize> = match surface {
        Surface::Outer => (0..nb).rev().collect(),
        Surface::Bore => (0..nb).collect(),
    };
    let mut k = *order
        .iter()
        .find(|&&i| substantial(i))
        .ok_or_else(|| "no surface of revolution holds 10% of the side area".to_string())?;
    // Climb to the top of the peak, towards the inside of the part.
    loop {
        let next = match surface {
            Surface::Outer if k > 0 => k - 1,
            Surface::Bore if k + 1 < nb => k + 1,
            _ => break,
        };
        if hist[next] > hist[k] {
            k = next;
        } else {
            break;
        }
    }
    let c = (k as f64 + 0.5) * bin;
    let (s, w) = sel
        .iter()
        .filter(|s| (s.0 - c).abs() <= 2.0 * bin)
        .fold((0.0, 0.0), |acc, s| (acc.0 + s.0 * s.1, acc.1 + s.1));
    Ok((if w > 0.0 { s / w } else { c }, bin))
}

/// The noise σ as 1.4826 × MAD of the radial residuals of every vertex near the fitted
/// cylinder, whatever its triangles' normals: the fit's own inliers are chosen by normal
/// direction, and on a noisy fine mesh the triangles whose normals tilt most (those with the
/// largest residuals) fail that test, so their σ is biased low (by 17% at 20 µm on 0.12 mm
/// triangles). The window starts at three bins and widens to 6σ until σ settles.
fn noise_sigma(mesh: &Mesh, fit: &CylinderFit, bin: f64) -> f64 {
    let step = (mesh.vertices.len() / 400_000).max(1);
    let res: Vec<f64> = mesh
        .vertices
        .par_iter()
        .step_by(step)
        .map(|&v| fit.residual(v))
        .collect();
    let mut sigma = fit.sigma;
    for _ in 0..8 {
        let band = (6.0 * sigma).max(3.0 * bin);
        let mut near: Vec<f64> = res.iter().copied().filter(|r| r.abs() <= band).collect();
        if near.len() < 10 {
            return sigma;
        }
        let med = median(&mut near);
        near.iter_mut().for_each(|x| *x = (*x - med).abs());
        let next = (1.4826 * median(&mut near)).max(fit.sigma.min(1e-9 * fit.radius));
        let settled = (next - sigma).abs() <= 0.01 * sigma;
        sigma = next;
        if settled {
            break;
        }
    }
    sigma
}

/// Which triangles [`gather`] looks at.
enum Which<'a> {
    /// The sampled triangles (element `j` is triangle `j·stride`), already computed.
    Sampled(&'a [TriNormal], usize),
    /// Every triangle of the mesh.
    Every,
}

/// Vertices of the selected triangles within `band` of the cylinder, with area weights.
fn gather(
    mesh: &Mesh,
    which: Which,
    surface: Surface,
    a: [f64; 3],
    p: [f64; 3],
    r: f64,
    band: f64,
) -> Vec<([f64; 3], f64)> {
    let keep = |tn: &TriNormal| {
        is_selected(tn, surface, a, p) && (radial_distance(tn.centroid, p, a) - r).abs() <= band
    };
    // The selection in parallel; the weights summed in triangle order, as f32, so the result
    // does not depend on the number of threads.
    let third = |tn: &TriNormal| (tn.area / 3.0) as f32;
    let chosen: Vec<(usize, f32)> = match which {
        Which::Sampled(tris, k) => tris
            .par_iter()
            .enumerate()
            .filter_map(|(j, tn)| keep(tn).then(|| (j * k, third(tn))))
            .collect(),
        Which::Every => mesh
            .triangles
            .par_iter()
            .enumerate()
            .filter_map(|(t, tri)| {
                let tn = tri_normal(mesh, tri);
                keep(&tn).then(|| (t, third(&tn)))
            })
            .collect(),
    };
    let mut weight = vec![0f32; mesh.vertices.len()];
    for (t, w) in chosen {
        for &i in &mesh.triangles[t] {
            weight[i as usize] += w;
        }
    }
    weight
        .par_iter()
        .enumerate()
        .filter(|(i, w)| **w > 0.0 && (radial_distance(mesh.vertices[*i], p, a) - r).abs() <= band)
        .map(|(i, w)| (mesh.vertices[i], *w as f64))
        .collect()
}

fn median(v: &mut [f64]) -> f64 {
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    *m
}

/// Iteratively reweighted Gauss–Newton on the points (step 3 of the module doc).
fn gauss_newton(
    pts: &[([f64; 3], f64)],
    a0: [f64; 3],
    p0: [f64; 3],
    r0: f64,
) -> Result<CylinderFit, String> {
    // Work relative to the weighted centroid, for conditioning.
    let wsum: f64 = pts.iter().map(|p| p.1).sum();
    let origin = scale(
        pts.iter().fold([0.0; 3], |s, p| add(s, scale(p.0, p.1))),
        1.0 / wsum,
    );
    let mut a = normalize(a0);
    let mut p = sub(p0, origin);
    p = sub(p, scale(a, dot(p, a)));
    let mut r = r0;
    let floor = 1e-9 * r0.abs().max(1e-30);
    let mut iterations = 0;
    let mut scale_s = f64::INFINITY;
    let mut med = 0.0;
    let mut resid: Vec<f64> = vec![0.0; pts.len()];
    for it in 0..40 {
        iterations = it + 1;
        resid
            .par_iter_mut()
            .zip(pts.par_iter())
            .for_each(|(res, (x, _))| {
                *res = radial_distance(sub(*x, origin), p, a) - r;
            });
        // The robust scale from at most ~200 000 residuals: enough for a 1% estimate.
        let k = (resid.len() / 200_000).max(1);
        let mut tmp: Vec<f64> = resid.iter().step_by(k).copied().collect();
        med = median(&mut tmp);
        tmp.iter_mut().for_each(|x| *x = (*x - med).abs());
        scale_s = (1.4826 * median(&mut tmp)).max(floor);
        let c_huber = 1.5 * scale_s;
        let c_drop = 5.0 * scale_s;
        let (e1, e2) = perpendicular_basis(a);
        let (jtj, jtr) = pts
            .par_iter()
            .zip(resid.par_iter())
            .fold(
                || (Matrix5::<f64>::zeros(), Vector5::<f64>::zeros()),
                |(mut m, mut g), ((x, w), &res)| {
                    // Weights from the deviation to the median, so that a common offset
                    // (the radius not yet converged) drops nothing.
                    let ares = (res - med).abs();
                    if ares > c_drop {
                        return (m, g);
                    }
                    let hw = if ares <= c_huber { 1.0 } else { c_huber / ares };
                    let y = sub(sub(*x, origin), p);
                    let t = dot(y, a);
                    let wv = sub(y, scale(a, t));
                    let rho = norm(wv);
                    if rho <= 0.0 {
                        return (m, g);
                    }
                    let wh = scale(wv, 1.0 / rho);
                    let (w1, w2) = (dot(wh, e1), dot(wh, e2));
                    let j = Vector5::new(-t * w1, -t * w2, -w1, -w2, -1.0);
                    let ww = w * hw;
                    m += j * j.transpose() * ww;
                    g += j * (res * ww);
                    (m, g)
                },
            )
            .reduce(
                || (Matrix5::zeros(), Vector5::zeros()),
                |x, y| (x.0 + y.0, x.1 + y.1),
            );
        let mut damped = jtj;
        for k in 0..5 {
            damped[(k, k)] *= 1.0 + 1e-9;
        }
        let delta = damped.cholesky().map(|c| c.solve(&(-jtr))).ok_or_else(|| {
            "the fit is singular: the surface does not define an axis".to_string()
        })?;
        a = normalize(add(a, add(scale(e1, delta[0]), scale(e2, delta[1]))));
        p = add(p, add(scale(e1, delta[2]), scale(e2, delta[3])));
        p = sub(p, scale(a, dot(p, a)));
        r += delta[4];
        let step = delta[0].abs().max(delta[1].abs())
            + (delta[2].abs().max(delta[3].abs()).max(delta[4].abs())) / r.abs();
        // 1e-11 rad and 1e-11·R: far below any tolerance (0.2 pm on a 17 mm bore).
        if it >= 2 && step < 1e-11 {
            break;
        }
    }
    // Final statistics.
    let mut sw = 0.0;
    let mut s2 = 0.0;
    let mut max_abs: f64 = 0.0;
    let mut n = 0;
    let (mut tmin, mut tmax) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut centroid = [0.0; 3];
    for (x, w) in pts {
        let xr = sub(*x, origin);
        let res = radial_distance(xr, p, a) - r;
        if (res - med).abs() > 5.0 * scale_s {
            continue;
        }
        n += 1;
        sw += w;
        s2 += w * res * res;
        max_abs = max_abs.max(res.abs());
        centroid = add(centroid, scale(xr, *w));
    }
    if n == 0 || sw <= 0.0 {
        return Err("no vertex is left within the tolerance band".into());
    }
    let centroid = scale(centroid, 1.0 / sw);
    let axis_point = add(p, scale(a, dot(sub(centroid, p), a)));
    for (x, _) in pts {
        let t = dot(sub(sub(*x, origin), axis_point), a);
        tmin = tmin.min(t);
        tmax = tmax.max(t);
    }
    Ok(CylinderFit {
        surface: Surface::Outer,
        axis_point: add(axis_point, origin),
        axis_dir: a,
        radius: r,
        rms_residual: (s2 / sw).sqrt(),
        sigma: scale_s,
        max_abs_residual: max_abs,
        inliers: n,
        inlier_area: wsum,
        axial_range: (tmin, tmax),
        iterations,
    })
}

/// Angle between two axes in degrees, ignoring their sign (0..90).
pub fn axis_angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let c = dot(normalize(a), normalize(b)).abs();
    let s = norm(cross(normalize(a), normalize(b)));
    s.atan2(c).to_degrees()
}

/// Distance from point `x` to the line through `p` with direction `a`.
pub fn distance_to_axis(x: [f64; 3], p: [f64; 3], a: [f64; 3]) -> f64 {
    radial_distance(x, p, normalize(a))
}

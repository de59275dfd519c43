//! Chamber areas and volumes of a rotor turning and orbiting in a stator, from the outlines
//! of their meshes.
//!
//! Both meshes are cut once by the mid plane of the rotor's face width ([`slice_at_z`]): the
//! rotor gives one outline (in its own frame, star-shaped about its axis), the stator two (its
//! outside and the cavity outline). Per gear angle θ everything is 2D and O(outline size):
//!
//! 1. Place the rotor: a point x of the rotor frame is at O(θ) + Rot(θ)·x in the stator
//!    frame, O(θ) = e·u(ψ₀ − (N−1)θ) (a fixed stator: the rotor's pitch circle rolls inside the
//!    stator's).
//! 2. Sealing points: for every stator outline vertex s, the radial gap to the rotor seen from
//!    the rotor axis, g(s) = |s − O| − ρ_rotor(angle of s − O in the rotor frame). In each lobe
//!    sector (±180°/N about lobe k) the vertices whose gap is within τ = e/200 of the least
//!    gap mark the contact; the ray from the rotor axis through their gap-weighted centroid is
//!    the sealing line of lobe k, cut with the stator and the rotor outlines. (The line moves
//!    continuously with θ, so dV/dθ carries no vertex-to-vertex jumps.)
//! 3. Chamber c (between lobes c and c+1): the closed loop stator contact c → stator outline
//!    → stator contact c+1 → rotor contact c+1 → rotor outline backwards → rotor contact c.
//!    Its area by the shoelace formula, with prefix sums of the outline cross products so that
//!    a chamber costs O(1) once the contacts are known (the cross products of the rotor outline
//!    are invariant under rotation; translation adds O × (end − start)).
//!
//! Volume = area × face width (the rotor mesh's axial extent). The chambers partition
//! cavity − rotor by construction; the gap function also gives the largest interpenetration
//! (negative gap) and the largest gap at a sealing point, which tell a rotor that does not fit
//! its stator.

use super::manifest::GerotorManifest;
use super::profile::P2;
use super::slice::slice_at_z;
use crate::error::GeometryError;
use crate::mesh::Mesh;
use crate::polygon::signed_area;
use std::f64::consts::TAU;
use std::path::Path;

fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// A cheap monotone stand-in for the polar angle of a direction, in [0, 4): the rotor
/// outline is looked up by it once per stator vertex and gear angle, and atan2 would be most
/// of the cost.
fn pseudo_angle(d: P2) -> f64 {
    let p = d[1] / (d[0].abs() + d[1].abs());
    if d[0] < 0.0 {
        2.0 - p
    } else if d[1] < 0.0 {
        4.0 + p
    } else {
        p
    }
}

/// Prefix sums of the cross products of consecutive vertices of a closed polygon:
/// `c[j] = Σ_{l<j} p_l × p_{l+1}`, `c[len]` the whole loop (twice its area).
fn prefix_cross(p: &[P2]) -> Vec<f64> {
    let mut c = Vec::with_capacity(p.len() + 1);
    let mut s = 0.0;
    c.push(0.0);
    for j in 0..p.len() {
        s += cross(p[j], p[(j + 1) % p.len()]);
        c.push(s);
    }
    c
}

/// Σ p_l × p_{l+1} from vertex a to vertex b going forward (wrapping).
fn path_cross(c: &[f64], a: usize, b: usize) -> f64 {
    let total = c[c.len() - 1];
    if b >= a {
        c[b] - c[a]
    } else {
        total - c[a] + c[b]
    }
}

/// The rotor and stator sections, ready for any gear angle.
#[derive(Debug, Clone)]
pub struct GerotorSection {
    /// N, chambers and stator lobes.
    pub n: usize,
    /// Stator cavity outline, stator frame (stator axis at the origin), counter-clockwise, m.
    pub stator: Vec<P2>,
    stator_cum: Vec<f64>,
    /// Lobe sector of each stator vertex.
    stator_lobe: Vec<usize>,
    /// Rotor outline, rotor frame (rotor axis at the origin, gear angle 0), counter-clockwise,
    /// polar angle strictly increasing, m.
    pub rotor: Vec<P2>,
    rotor_angle: Vec<f64>,
    rotor_cum: Vec<f64>,
    lookup: Vec<u32>,
    bin: f64,
    /// Eccentricity (m).
    pub eccentricity: f64,
    /// Orbit angle of the rotor axis at gear angle 0 (rad).
    pub psi0: f64,
    /// Polar angle of lobe 1 (rad).
    pub first_lobe_angle: f64,
    /// Face width (m), from the rotor mesh.
    pub width: f64,
    /// Rotor outline area (m²).
    pub rotor_area: f64,
    /// Stator cavity outline area (m²).
    pub cavity_area: f64,
    /// Area inside the stator's outside outline (m²).
    pub stator_outside_area: f64,
    /// Rotor body volume: its mesh's volume (divergence theorem) plus its bore (the shaft
    /// fills it), m³.
    pub rotor_volume: f64,
    /// Stator solid volume: its mesh's volume plus any holes that are not the cavity (bolt
    /// holes), m³.
    pub stator_volume: f64,
    /// Stator axial length, m.
    pub stator_width: f64,
}

/// Chamber areas at one gear angle and how well the rotor fits there.
#[derive(Debug, Clone, PartialEq)]
pub struct ChamberState {
    /// Area of each chamber (m²), chamber c between lobes c and c+1.
    pub areas: Vec<f64>,
    /// Smallest radial gap between any stator vertex and the rotor (m); negative means the
    /// rotor overlaps the stator.
    pub min_gap: f64,
    /// Largest of the N sealing-point gaps (m).
    pub max_contact_gap: f64,
}

impl GerotorSection {
    /// Cut the meshes (coordinates in manifest units) and prepare the outlines.
    pub fn from_meshes(
        rotor: &Mesh,
        rotor_path: &Path,
        stator: &Mesh,
        stator_path: &Path,
        manifest: &GerotorManifest,
    ) -> Result<Self, GeometryError> {
        let s = manifest.unit_scale;
        let invalid = |path: &Path, message: String| GeometryError::InvalidGeometry {
            path: path.into(),
            message,
        };
        let (rlo, rhi) = rotor
            .bounding_box()
            .ok_or_else(|| GeometryError::EmptyMesh {
                path: rotor_path.into(),
            })?;
        let (slo, shi) = stator
            .bounding_box()
            .ok_or_else(|| GeometryError::EmptyMesh {
                path: stator_path.into(),
            })?;
        let width = (rhi[2] - rlo[2]) * s;
        let stator_width = (shi[2] - slo[2]) * s;
        if width <= 0.0 {
            return Err(invalid(
                rotor_path,
                "the rotor mesh is flat in z: the gear axis must be the z axis".into(),
            ));
        }
        if (stator_width - width).abs() > 0.01 * width {
            return Err(invalid(
                stator_path,
                format!(
                    "the stator is {:.4} mm long in z but the rotor {:.4} mm: rotor and stator of one \
                     gear set have the same face width (is the axis z? are both in {}?)",
                    stator_width * 1e3,
                    width * 1e3,
                    manifest.unit
                ),
            ));
        }
        let z_mid = 0.5 * (rlo[2] + rhi[2]);
        let scale_shift = |loops: Vec<Vec<P2>>, c: P2| -> Vec<Vec<P2>> {
            loops
                .into_iter()
                .map(|l| {
                    l.into_iter()
                        .map(|p| [p[0] * s - c[0], p[1] * s - c[1]])
                        .collect()
                })
                .collect()
        };
        let rotor_loops = scale_shift(slice_at_z(rotor, z_mid, rotor_path)?, manifest.rotor_axis);
        let stator_loops = scale_shift(
            slice_at_z(stator, z_mid, stator_path)?,
            manifest.stator_axis,
        );
        // The rotor: its outer outline (largest area); holes (a spline bore) are part of the
        // gear body, not of a chamber.
        let rotor_holes: f64 = rotor_loops
            .iter()
            .map(|l| signed_area(l))
            .filter(|&a| a < 0.0)
            .map(f64::abs)
            .sum();
        let rotor_outline = rotor_loops
            .into_iter()
            .max_by(|a, b| signed_area(a).total_cmp(&signed_area(b)))
            .ok_or_else(|| {
                invalid(
                    rotor_path,
                    format!("the mid plane z = {z_mid} does not cut the rotor"),
                )
            })?;
        if signed_area(&rotor_outline) <= 0.0 {
            return Err(invalid(
                rotor_path,
                "the rotor's outline is clockwise: its triangles face inwards; flip the normals"
                    .into(),
            ));
        }
        // The stator: the outline that contains the rotor axis with positive area is its outside;
        // the cavity is the hole (clockwise loop) around the stator axis.
        // Other holes (bolt holes) are part of the housing's solid, not of the cavity.
        // Inside out (winding reversed), the outer outline turns clockwise and the cavity
        // anticlockwise, and the cavity would be taken for the outside: the largest loop around
        // the axis must be anticlockwise.
        let largest_around_axis = stator_loops
            .iter()
            .filter(|l| winding_contains(l, [0.0, 0.0]))
            .map(|l| signed_area(l))
            .max_by(|a, b| a.abs().total_cmp(&b.abs()));
        if largest_around_axis.is_some_and(|a| a < 0.0) {
            return Err(invalid(
                stator_path,
                "the stator's outer outline is clockwise: its triangles face inwards; flip the \
                 normals"
                    .into(),
            ));
        }
        let mut outside = None;
        let mut cavity = None;
        let mut stator_holes = 0.0;
        for l in stator_loops {
            let a = signed_area(&l);
            if winding_contains(&l, [0.0, 0.0]) {
                if a > 0.0 {
                    outside = Some(l);
                } else {
                    cavity = Some(l);
                }
            } else if a < 0.0 {
                stator_holes += -a;
            }
        }
        let outside = outside.ok_or_else(|| invalid(stator_path, "no outer outline of the stator around the declared stator axis: check kinematics.stator_axis and the unit".into()))?;
        let mut cavity = cavity.ok_or_else(|| invalid(stator_path, "the stator has no cavity around the declared stator axis (no hole in its section): is this the stator?".into()))?;
        cavity.reverse();
        let n = manifest.teeth_external;
        let first_lobe_angle = manifest.first_lobe_angle;
        let sector = TAU / n as f64;
        let stator_lobe = cavity
            .iter()
            .map(|p| {
                let a = (p[1].atan2(p[0]) - first_lobe_angle + 0.5 * sector).rem_euclid(TAU);
                ((a / sector) as usize).min(n - 1)
            })
            .collect::<Vec<_>>();
        for k in 0..n {
            if !stator_lobe.contains(&k) {
                return Err(invalid(
                    stator_path,
                    format!(
                        "no cavity outline in the sector of lobe {} (about {:.2} deg): does teeth_external = {n} match the stator?",
                        k + 1,
                        (first_lobe_angle + k as f64 * sector).to_degrees()
                    ),
                ));
            }
        }
        // Rotor polar angles must increase strictly: star-shaped about its axis.
        let a0 = rotor_outline[0][1].atan2(rotor_outline[0][0]);
        let mut prev = a0;
        for w in 1..rotor_outline.len() {
            let p = rotor_outline[w];
            let mut a = p[1].atan2(p[0]);
            while a <= prev - 1e-12 {
                a += TAU;
            }
            if a - prev > 0.5 * std::f64::consts::PI || cross(rotor_outline[w - 1], p) <= 0.0 {
                return Err(invalid(
                    rotor_path,
                    format!(
                        "the rotor outline is not star-shaped about the rotor axis near ({:.4}, {:.4}) {}: check kinematics.rotor_axis",
                        p[0] / s,
                        p[1] / s,
                        manifest.unit
                    ),
                ));
            }
            prev = a;
        }
        if prev - a0 >= TAU {
            return Err(invalid(rotor_path, "the rotor outline winds more than once around the rotor axis: check kinematics.rotor_axis".into()));
        }
        // The same order by pseudo-angle, unwrapped to increase from vertex 0.
        let m = rotor_outline.len();
        let mut rotor_angle = Vec::with_capacity(m);
        let q0 = pseudo_angle(rotor_outline[0]);
        for p in &rotor_outline {
            let mut q = pseudo_angle(*p);
            if q < q0 {
                q += 4.0;
            }
            rotor_angle.push(q);
        }
        if rotor_angle.windows(2).any(|w| w[1] <= w[0]) {
            return Err(invalid(rotor_path, "the rotor outline is not star-shaped about the rotor axis: check kinematics.rotor_axis".into()));
        }
        let bins = 4 * m;
        let bin = 4.0 / bins as f64;
        let mut lookup = Vec::with_capacity(bins);
        let mut j = 0usize;
        for b in 0..bins {
            let start = q0 + b as f64 * bin;
            while j + 1 < m && rotor_angle[j + 1] <= start {
                j += 1;
            }
            lookup.push(j as u32);
        }
        let d = [
            manifest.rotor_axis[0] - manifest.stator_axis[0],
            manifest.rotor_axis[1] - manifest.stator_axis[1],
        ];
        Ok(GerotorSection {
            n,
            stator_cum: prefix_cross(&cavity),
            rotor_cum: prefix_cross(&rotor_outline),
            rotor_area: signed_area(&rotor_outline),
            cavity_area: signed_area(&cavity),
            stator_outside_area: signed_area(&outside),
            stator: cavity,
            stator_lobe,
            rotor: rotor_outline,
            rotor_angle,
            lookup,
            bin,
            eccentricity: manifest.eccentricity(),
            psi0: d[1].atan2(d[0]),
            first_lobe_angle,
            width,
            rotor_volume: rotor.signed_volume() * s * s * s + rotor_holes * width,
            stator_volume: stator.signed_volume() * s * s * s + stator_holes * stator_width,
            stator_width,
        })
    }

    /// Rotor axis at gear angle θ, stator frame.
    pub fn rotor_centre(&self, theta: f64) -> P2 {
        let psi = self.psi0 - (self.n - 1) as f64 * theta;
        [self.eccentricity * psi.cos(), self.eccentricity * psi.sin()]
    }

    /// Rotor outline segment crossed by the ray from the rotor axis along the rotor-frame
    /// unit vector `u`, and the distance to it.
    fn rotor_radius(&self, u: P2) -> (usize, f64) {
        let q0 = self.rotor_angle[0];
        let mut q = pseudo_angle(u);
        if q < q0 {
            q += 4.0;
        }
        let m = self.rotor.len();
        let mut j =
            self.lookup[(((q - q0) / self.bin) as usize).min(self.lookup.len() - 1)] as usize;
        while j + 1 < m && self.rotor_angle[j + 1] <= q {
            j += 1;
        }
        let (p, r) = (self.rotor[j], self.rotor[(j + 1) % m]);
        let d = [r[0] - p[0], r[1] - p[1]];
        let den = cross(u, d);
        let s = if den.abs() > 0.0 {
            -cross(u, p) / den
        } else {
            0.0
        };
        let x = [p[0] + s * d[0], p[1] + s * d[1]];
        (j, x[0] * u[0] + x[1] * u[1])
    }

    /// Radial gap of stator vertex j to the rotor at axis `o`, turned by (sin θ, cos θ).
    fn gap(&self, j: usize, o: P2, st: f64, ct: f64) -> f64 {
        let s = self.stator[j];
        let d = [s[0] - o[0], s[1] - o[1]];
        let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let u = [(ct * d[0] + st * d[1]) / r, (ct * d[1] - st * d[0]) / r];
        r - self.rotor_radius(u).1
    }

    /// Chamber areas at gear angle θ (rad).
    pub fn state_at(&self, theta: f64) -> ChamberState {
        let n = self.n;
        let ms = self.stator.len();
        let o = self.rotor_centre(theta);
        let (st, ct) = theta.sin_cos();
        let mut best = vec![(f64::INFINITY, 0usize); n];
        let mut gaps = Vec::with_capacity(ms);
        let mut min_gap = f64::INFINITY;
        for j in 0..ms {
            let g = self.gap(j, o, st, ct);
            gaps.push(g);
            min_gap = min_gap.min(g);
            let k = self.stator_lobe[j];
            if g < best[k].0 {
                best[k] = (g, j);
            }
        }
        let max_contact_gap = best.iter().map(|b| b.0).fold(f64::NEG_INFINITY, f64::max);
        // Sealing lines that move continuously with θ: the ray from the rotor axis through
        // the centroid of the stator vertices of the lobe whose gap is within τ of the lobe's
        // least gap, weighted by (g_min + τ − g)². Picking the least-gap vertex itself would
        // make the chamber boundary jump from vertex to vertex and put noise of order
        // (gap × vertex spacing)/step into dV/dθ.
        let tau = self.eccentricity / 200.0;
        let mut acc = vec![([0.0f64; 2], 0.0f64); n];
        for ((&k, &g), p) in self.stator_lobe.iter().zip(&gaps).zip(&self.stator) {
            let w = best[k].0 + tau - g;
            if w > 0.0 {
                let w = w * w;
                acc[k].0[0] += w * p[0];
                acc[k].0[1] += w * p[1];
                acc[k].1 += w;
            }
        }
        struct Contact {
            seg: usize, // stator segment (seg, seg+1) holding the point
            s: P2,      // stator-side point, stator frame
            x: P2,      // rotor partner, rotor frame
            p: P2,      // rotor partner, stator frame
            rseg: usize,
        }
        let contacts: Vec<Contact> = (0..n)
            .map(|k| {
                let j = best[k].1;
                let c = [acc[k].0[0] / acc[k].1, acc[k].0[1] / acc[k].1];
                let dir = [c[0] - o[0], c[1] - o[1]];
                let l = dir[0].hypot(dir[1]);
                let u = [dir[0] / l, dir[1] / l];
                // The stator segment near vertex j that the ray crosses.
                let mut hit = (j, self.stator[j]);
                let mut best_t = f64::INFINITY;
                for off in 0..ms.min(64) {
                    for seg in [(j + off) % ms, (j + ms - off) % ms] {
                        let (a, b) = (self.stator[seg], self.stator[(seg + 1) % ms]);
                        let (ra, rb) = ([a[0] - o[0], a[1] - o[1]], [b[0] - o[0], b[1] - o[1]]);
                        let (ca, cb) = (cross(u, ra), cross(u, rb));
                        if (ca <= 0.0) != (cb <= 0.0) {
                            let f = ca / (ca - cb);
                            let q = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                            let t = (q[0] - o[0]) * u[0] + (q[1] - o[1]) * u[1];
                            if t > 0.0 && (t - l).abs() < best_t {
                                best_t = (t - l).abs();
                                hit = (seg, q);
                            }
                        }
                    }
                    if best_t.is_finite() {
                        break;
                    }
                }
                let (seg, s) = hit;
                let ur = [ct * u[0] + st * u[1], ct * u[1] - st * u[0]];
                let (rseg, rho) = self.rotor_radius(ur);
                let x = [rho * ur[0], rho * ur[1]];
                let p = [o[0] + ct * x[0] - st * x[1], o[1] + st * x[0] + ct * x[1]];
                Contact { seg, s, x, p, rseg }
            })
            .collect();
        let m = self.rotor.len();
        let areas = (0..n)
            .map(|c| {
                let (a, b) = (&contacts[c], &contacts[(c + 1) % n]);
                let sa = (a.seg + 1) % ms;
                let stator_path = cross(a.s, self.stator[sa])
                    + path_cross(&self.stator_cum, sa, b.seg)
                    + cross(self.stator[b.seg], b.s);
                let ra = (a.rseg + 1) % m;
                let rotor_path = cross(a.x, self.rotor[ra])
                    + path_cross(&self.rotor_cum, ra, b.rseg)
                    + cross(self.rotor[b.rseg], b.x);
                let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
                let translation = cross(o, [ct * dx[0] - st * dx[1], st * dx[0] + ct * dx[1]]);
                let twice =
                    stator_path + cross(b.s, b.p) - (rotor_path + translation) + cross(a.p, a.s);
                0.5 * twice
            })
            .collect();
        ChamberState {
            areas,
            min_gap,
            max_contact_gap,
        }
    }

    /// Housing cavity volume from the stator mesh: its outside section × its length − its
    /// volume (m³).
    pub fn housing_cavity_volume(&self) -> f64 {
        self.stator_outside_area * self.stator_width - self.stator_volume
    }
}

/// Non-zero winding number of `p` about polygon `poly`.
pub fn winding_contains(poly: &[P2], p: P2) -> bool {
    let mut w = 0i32;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let side = cross([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
        if a[1] <= p[1] {
            if b[1] > p[1] && side > 0.0 {
                w += 1;
            }
        } else if b[1] <= p[1] && side < 0.0 {
            w -= 1;
        }
    }
    w != 0
}

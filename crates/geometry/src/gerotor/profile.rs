//! The reference geroler in closed form: the stator (N rollers of radius r on pitch radius R,
//! a bore between them), the conjugate rotor (N−1 teeth) and the exact chamber area.
//!
//! Kinematics (the convention of the whole module): the stator is fixed with its axis at the
//! origin; roller k has its centre at C_k = R·u(2πk/N). The rotor's own rotation is θ
//! (counter-clockwise seen from +z); its centre is O(θ) = e·u(ψ) with the orbit angle
//! ψ = −(N−1)·θ, i.e. the rotor's pitch circle, radius (N−1)e, rolls without slipping
//! inside the stator's pitch circle, radius N·e. At θ = 0 the rotor centre is at (e, 0).
//!
//! Conjugate profile: seen from the rotor, roller k's centre runs along the epitrochoid
//! z(t) = R·u(t) − e·u(N t) (t = 2πk/N − θ); the rotor outline is the envelope of the rollers,
//! the inner offset Γ(t) = z(t) − r·n(t) (n the outward unit normal of z). Every roller then
//! touches the rotor at one point at every angle (Camus: on the line from C_k to the pitch
//! point I = N e·u(ψ)), so the N chambers seal. A cusp-free envelope needs r below the
//! smallest convex radius of curvature of z, which [`ReferenceGerotor::new`] checks.
//!
//! Chamber c (0-based) lies between rollers c and c+1, around the valley at angle
//! (c + ½)·2π/N. [`ReferenceGerotor::chamber_area`] integrates its boundary exactly (roller and
//! bore arcs in closed form, the rotor arc by a 4000-point polyline): it is the reference the
//! mesh-based chamber volumes are tested against, and the source of the closed-form
//! displacement V_rev = N(N−1)·b·(A_max − A_min).

use super::params::GerotorParams;
use crate::error::GeometryError;
use crate::polygon::signed_area;
use std::f64::consts::TAU;
use std::path::Path;

/// A 2D point or vector.
pub type P2 = [f64; 2];

fn u(a: f64) -> P2 {
    [a.cos(), a.sin()]
}
fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn norm(a: P2) -> f64 {
    a[0].hypot(a[1])
}
fn rot(a: P2, t: f64) -> P2 {
    let (s, c) = t.sin_cos();
    [c * a[0] - s * a[1], s * a[0] + c * a[1]]
}

/// The reference geroler's 2D geometry, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceGerotor {
    /// N, rollers (external lobes).
    pub n: usize,
    /// R, roller pitch radius (m).
    pub pitch_radius: f64,
    /// r, roller radius (m).
    pub roller_radius: f64,
    /// e, eccentricity (m).
    pub eccentricity: f64,
    /// Bore radius between the rollers (m).
    pub bore_radius: f64,
    /// Half-angle (about a roller's centre, from its outward radial direction) where the
    /// roller meets the bore: the exposed arc runs from φ_k + δ to φ_k + 2π − δ.
    junction: f64,
}

impl ReferenceGerotor {
    /// Build and check the profile: no cusp, a rotor that is star-shaped about its axis and
    /// clears the bore, every contact on the exposed arc of its roller.
    pub fn new(p: &GerotorParams, path: &Path) -> Result<Self, GeometryError> {
        let cfg = |field: &str, message: String| GeometryError::Config {
            path: path.into(),
            field: format!("gerotor.{field}"),
            message,
        };
        let (rr, r, b) = (p.pitch_radius, p.roller_radius, p.bore_radius);
        let cos_j = (b * b - rr * rr - r * r) / (2.0 * rr * r);
        if !(-1.0..1.0).contains(&cos_j) {
            return Err(cfg(
                "bore_radius",
                "the bore does not cut the rollers: it must lie between R − r and √(R²−r²)".into(),
            ));
        }
        let g = ReferenceGerotor {
            n: p.rollers,
            pitch_radius: rr,
            roller_radius: r,
            eccentricity: p.eccentricity,
            bore_radius: b,
            junction: cos_j.acos(),
        };
        let rho = g.min_convex_curvature_radius();
        if r >= rho {
            return Err(cfg(
                "roller_radius",
                format!(
                    "{:.4} mm is not below the smallest convex curvature radius of the trochoid, \
                     {:.4} mm: the rotor would have cusps (undercut). Use smaller rollers or a \
                     smaller eccentricity.",
                    r * 1e3,
                    rho * 1e3
                ),
            ));
        }
        // Star-shaped rotor: polar angle strictly increasing along the outline.
        let samples = 20_000;
        let mut prev = g.rotor_point(0.0);
        let mut reach: f64 = 0.0;
        for i in 1..=samples {
            let q = g.rotor_point(TAU * i as f64 / samples as f64);
            if cross(prev, q) <= 0.0 {
                return Err(cfg(
                    "eccentricity",
                    "the rotor outline is not star-shaped about its axis with these parameters"
                        .into(),
                ));
            }
            reach = reach.max(norm(q));
            prev = q;
        }
        if reach + g.eccentricity >= b {
            return Err(cfg(
                "bore_radius",
                format!(
                    "the rotor tips reach {:.4} mm from the stator axis, beyond the bore {:.4} mm",
                    (reach + g.eccentricity) * 1e3,
                    b * 1e3
                ),
            ));
        }
        for i in 0..720 {
            let theta = TAU * i as f64 / 720.0;
            for k in 0..g.n {
                if g.contact_roller_angle(k, theta).is_none() {
                    return Err(cfg(
                        "bore_radius",
                        format!(
                            "at gear angle {:.2} deg roller {} touches the rotor outside its \
                             exposed arc: lower the bore radius",
                            theta.to_degrees(),
                            k + 1
                        ),
                    ));
                }
            }
        }
        Ok(g)
    }

    /// Rotor centre O(θ) in the stator frame.
    pub fn rotor_centre(&self, theta: f64) -> P2 {
        let a = u(-((self.n - 1) as f64) * theta);
        [self.eccentricity * a[0], self.eccentricity * a[1]]
    }

    /// Centre of roller k.
    pub fn roller_centre(&self, k: usize) -> P2 {
        let a = u(TAU * k as f64 / self.n as f64);
        [self.pitch_radius * a[0], self.pitch_radius * a[1]]
    }

    fn trochoid_derivs(&self, t: f64) -> (P2, P2, P2) {
        let (rr, e, n) = (self.pitch_radius, self.eccentricity, self.n as f64);
        let (c1, s1) = (t.cos(), t.sin());
        let (cn, sn) = ((n * t).cos(), (n * t).sin());
        let z = [rr * c1 - e * cn, rr * s1 - e * sn];
        let d1 = [-rr * s1 + e * n * sn, rr * c1 - e * n * cn];
        let d2 = [-rr * c1 + e * n * n * cn, -rr * s1 + e * n * n * sn];
        (z, d1, d2)
    }

    /// Smallest radius of curvature over the convex parts of the trochoid.
    pub fn min_convex_curvature_radius(&self) -> f64 {
        let samples = 20_000;
        (0..samples)
            .map(|i| {
                let (_, d1, d2) = self.trochoid_derivs(TAU * i as f64 / samples as f64);
                let k = cross(d1, d2);
                if k > 0.0 {
                    norm(d1).powi(3) / k
                } else {
                    f64::INFINITY
                }
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Rotor outline point at trochoid parameter t, rotor frame (rotor axis at the origin,
    /// gear angle 0).
    pub fn rotor_point(&self, t: f64) -> P2 {
        let (z, d1, _) = self.trochoid_derivs(t);
        let l = norm(d1);
        let n_out = [d1[1] / l, -d1[0] / l];
        [
            z[0] - self.roller_radius * n_out[0],
            z[1] - self.roller_radius * n_out[1],
        ]
    }

    /// Rotor outline, rotor frame, counter-clockwise, `segments_per_tooth × (N−1)` vertices.
    pub fn rotor_outline(&self, segments_per_tooth: usize) -> Vec<P2> {
        let m = segments_per_tooth * (self.n - 1);
        (0..m)
            .map(|i| self.rotor_point(TAU * i as f64 / m as f64))
            .collect()
    }

    /// Stator inner outline (cavity boundary: exposed roller arcs and bore arcs), stator
    /// frame, counter-clockwise.
    pub fn stator_outline(&self, roller_segments: usize, bore_segments: usize) -> Vec<P2> {
        let mut out = Vec::with_capacity(self.n * (roller_segments + bore_segments));
        let r = self.roller_radius;
        for k in 0..self.n {
            let phi = TAU * k as f64 / self.n as f64;
            let c = self.roller_centre(k);
            let (from, to) = (phi + TAU - self.junction, phi + self.junction);
            for j in 0..=roller_segments {
                let b = from + (to - from) * j as f64 / roller_segments as f64;
                out.push([c[0] + r * b.cos(), c[1] + r * b.sin()]);
            }
            let a0 = self.junction_polar_angle(k, true);
            let a1 = self.junction_polar_angle((k + 1) % self.n, false);
            let a1 = if a1 < a0 { a1 + TAU } else { a1 };
            for j in 1..bore_segments {
                let a = a0 + (a1 - a0) * j as f64 / bore_segments as f64;
                out.push([self.bore_radius * a.cos(), self.bore_radius * a.sin()]);
            }
        }
        out
    }

    /// Polar angle (about the stator axis) of the point where roller k meets the bore, on
    /// its counter-clockwise side (`leading`) or the other.
    fn junction_polar_angle(&self, k: usize, leading: bool) -> f64 {
        let phi = TAU * k as f64 / self.n as f64;
        let b = if leading {
            phi + self.junction
        } else {
            phi - self.junction
        };
        let c = self.roller_centre(k);
        let p = [
            c[0] + self.roller_radius * b.cos(),
            c[1] + self.roller_radius * b.sin(),
        ];
        p[1].atan2(p[0]).rem_euclid(TAU)
    }

    /// Angle about roller k's centre of its contact with the rotor at gear angle θ, in
    /// [φ_k + δ, φ_k + 2π − δ]; `None` if the contact falls outside the exposed arc.
    fn contact_roller_angle(&self, k: usize, theta: f64) -> Option<f64> {
        let psi = -((self.n - 1) as f64) * theta;
        let pitch_point = [
            self.n as f64 * self.eccentricity * psi.cos(),
            self.n as f64 * self.eccentricity * psi.sin(),
        ];
        let d = sub(pitch_point, self.roller_centre(k));
        let phi = TAU * k as f64 / self.n as f64;
        let b = phi + (d[1].atan2(d[0]) - phi).rem_euclid(TAU);
        (b >= phi + self.junction && b <= phi + TAU - self.junction).then_some(b)
    }

    /// As [`Self::contact_roller_angle`], clamped to the exposed arc ([`Self::new`] has
    /// checked that the contact stays on it).
    fn contact_roller_angle_clamped(&self, k: usize, theta: f64) -> f64 {
        self.contact_roller_angle(k, theta).unwrap_or_else(|| {
            let phi = TAU * k as f64 / self.n as f64;
            let d = sub(
                [
                    self.n as f64 * self.eccentricity * (-((self.n - 1) as f64) * theta).cos(),
                    self.n as f64 * self.eccentricity * (-((self.n - 1) as f64) * theta).sin(),
                ],
                self.roller_centre(k),
            );
            let b = phi + (d[1].atan2(d[0]) - phi).rem_euclid(TAU);
            b.clamp(phi + self.junction, phi + TAU - self.junction)
        })
    }

    /// Contact point of roller k and the rotor at gear angle θ (stator frame), from the
    /// pitch point (Camus); [`Self::rotor_point`] at t = 2πk/N − θ gives the same point.
    pub fn contact_point(&self, k: usize, theta: f64) -> Option<P2> {
        let b = self.contact_roller_angle(k, theta)?;
        let c = self.roller_centre(k);
        Some([
            c[0] + self.roller_radius * b.cos(),
            c[1] + self.roller_radius * b.sin(),
        ])
    }

    /// Area of chamber c (between rollers c and c+1) at gear angle θ, m², from the exact
    /// boundary.
    pub fn chamber_area(&self, c: usize, theta: f64) -> f64 {
        let n = self.n;
        let (ka, kb) = (c % n, (c + 1) % n);
        let r = self.roller_radius;
        // ∮ p × dp along a circle arc, centre q, radius ρ, angle a → b.
        let arc = |q: P2, rho: f64, a: f64, b: f64| {
            rho * (q[0] * (b.sin() - a.sin()) - q[1] * (b.cos() - a.cos())) + rho * rho * (b - a)
        };
        let phi_a = TAU * ka as f64 / n as f64;
        let beta_a = self.contact_roller_angle_clamped(ka, theta);
        let beta_b = self.contact_roller_angle_clamped(kb, theta);
        // Roller a: from the contact down to its leading junction (clockwise about its centre).
        let mut twice = arc(self.roller_centre(ka), r, beta_a, phi_a + self.junction);
        let a0 = self.junction_polar_angle(ka, true);
        let mut a1 = self.junction_polar_angle(kb, false);
        if a1 < a0 {
            a1 += TAU;
        }
        twice += arc([0.0, 0.0], self.bore_radius, a0, a1);
        let phi_kb = TAU * kb as f64 / n as f64;
        twice += arc(
            self.roller_centre(kb),
            r,
            phi_kb + TAU - self.junction,
            beta_b,
        );
        // Rotor, counter-clockwise from contact a to contact b, subtracted.
        let o = self.rotor_centre(theta);
        let (t0, t1) = (phi_a - theta, phi_a - theta + TAU / n as f64);
        let steps = 4000;
        let mut prev = self.rotor_point(t0);
        let first = prev;
        let mut rotor = 0.0;
        for i in 1..=steps {
            let q = self.rotor_point(t0 + (t1 - t0) * i as f64 / steps as f64);
            rotor += cross(prev, q);
            prev = q;
        }
        rotor += cross(o, rot(sub(prev, first), theta));
        0.5 * (twice - rotor)
    }

    /// (A_min, A_max) of one chamber over a cycle, m².
    pub fn chamber_area_extremes(&self) -> (f64, f64) {
        let period = TAU / (self.n - 1) as f64;
        let samples = 240;
        let f = |t: f64| self.chamber_area(0, t);
        let values: Vec<f64> = (0..samples)
            .map(|i| f(period * i as f64 / samples as f64))
            .collect();
        let h = period / samples as f64;
        let refine = |i: usize, sign: f64| {
            // Golden-section search of sign·f on [θ_i − h, θ_i + h].
            let (mut a, mut b) = (i as f64 * h - h, i as f64 * h + h);
            let g = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..60 {
                let (x1, x2) = (b - g * (b - a), a + g * (b - a));
                if sign * f(x1) < sign * f(x2) {
                    b = x2;
                } else {
                    a = x1;
                }
            }
            f(0.5 * (a + b))
        };
        let imin = (0..samples)
            .min_by(|&a, &b| values[a].total_cmp(&values[b]))
            .unwrap();
        let imax = (0..samples)
            .max_by(|&a, &b| values[a].total_cmp(&values[b]))
            .unwrap();
        (refine(imin, 1.0), refine(imax, -1.0))
    }

    /// Closed-form displacement per metre of face width, N(N−1)(A_max − A_min), m³/m.
    pub fn displacement_per_width(&self) -> f64 {
        let (lo, hi) = self.chamber_area_extremes();
        (self.n * (self.n - 1)) as f64 * (hi - lo)
    }

    /// Area of the stator's cavity outline, m² (exact, for tests).
    pub fn cavity_area(&self) -> f64 {
        // Disc of the bore minus the parts of the rollers inside it, by the polygon of a fine
        // outline (closed-form circle segments would do, the fine polygon is simpler).
        let pts = self.stator_outline(20_000, 2_000);
        signed_area(&pts)
    }
}

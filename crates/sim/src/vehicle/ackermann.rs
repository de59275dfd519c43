//! Planar Ackermann steering linkage driven by two cylinders.
//!
//! Rigid bodies: the axle (ground), the left and right knuckles (each a revolute joint at its
//! king pin), the tie rod (revolute joints at both steering-arm ends) and the two cylinders
//! (revolute joints on the axle and on the knuckles). The closed loop leaves one degree of
//! freedom, the left wheel angle `q = δ_L`; the loop-closure constraint and its derivative are
//! solved in closed form, so the mechanism enters the model as one generalised coordinate:
//!
//! ```text
//! |A_L(δ_L) − A_R(δ_R)| = ℓ_tie                     (tie-rod loop closure)
//! dδ_R/dδ_L = (d·A_L′) / (d·A_R′),  d = A_L − A_R,  A′ = ∂A/∂δ
//! l_i = |C_i(δ_i) − B_i|,  dl_i/dδ_i = (C_i − B_i)·C_i′ / l_i   (cylinder lengths)
//! J_eff q̈ = Σ F_i dl_i/dq + M_L + M_R dδ_R/dq − T_kp(δ̇_L) − T_kp(δ̇_R) dδ_R/dq
//! J_eff = J_L + J_R (dδ_R/dq)²
//! ```
//! (virtual work; the velocity term ½ dJ_eff/dq q̇² is added by [`crate::vehicle::load`]: it is
//! small against the cylinder torque, but without it a fast swing's energy balance misses by
//! 1.5 %). Frame: x forward, y to the left, z up; δ > 0 turns left (counter-
//! clockwise from above). Steering arms point back and inward by the Ackermann angle γ.
//! Cylinder 1 acts on the left knuckle and extends for a right turn; cylinder 2 acts on the
//! right knuckle and extends for a left turn. So the L line (steer left) feeds the head of
//! cylinder 2 and the rod side of cylinder 1, and the R line the other two chambers.
//!
//! Parameters: king-pin spacing `w` (m, default 1.8, > 0), steering-arm length `r_arm`
//! (m, default 0.2), Ackermann angle `γ` (rad, default atan(w/2 / wheelbase)), cylinder arm
//! `r_cyl` (m, distance from the king pin of the cylinder's knuckle joint along the arm,
//! default 0.2), cylinder length at centre `l_mid` (m, the mounting puts the cylinder across
//! the arm at δ = 0), cylinder retracted length `l_min` (m), knuckle inertia (kg·m², default
//! 40 per side: wheel, hub and tyre about the king pin).

use crate::real::{Real, c};

/// Geometry of the linkage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AckermannLinkage {
    /// Distance between the king pins (m).
    pub kingpin_spacing: f64,
    /// Steering-arm length, king pin to tie-rod joint (m).
    pub arm_length: f64,
    /// Angle by which the arms point inward from straight back (rad).
    pub ackermann_angle: f64,
    /// Distance from the king pin to the cylinder's knuckle joint, along the arm (m).
    pub cylinder_arm: f64,
    /// Cylinder length (joint to joint) with the wheels straight (m).
    pub cylinder_length_mid: f64,
    /// Cylinder length fully retracted (m); position x = l − l_min.
    pub cylinder_length_min: f64,
    /// Inertia of one knuckle with its wheel about the king pin (kg·m²).
    pub knuckle_inertia: f64,
}

/// The mechanism's configuration at one value of the coordinate, with the derivatives the
/// equation of motion needs.
#[derive(Debug, Clone, Copy)]
pub struct LinkageState<T> {
    /// Left wheel angle (rad).
    pub delta_left: T,
    /// Right wheel angle (rad).
    pub delta_right: T,
    /// dδ_R/dδ_L.
    pub ratio_right: T,
    /// Cylinder positions from fully retracted (m): [cylinder 1 (left), cylinder 2 (right)].
    pub cylinder_position: [T; 2],
    /// d(cylinder position)/dδ_L (m/rad).
    pub cylinder_lever: [T; 2],
    /// Effective inertia about δ_L (kg·m²).
    pub inertia: T,
}

type V2<T> = [T; 2];

fn rot<T: Real>(v: [f64; 2], angle: T) -> V2<T> {
    let (s, co) = angle.sin_cos();
    [co * v[0] - s * v[1], s * v[0] + co * v[1]]
}

fn perp<T: Real>(v: V2<T>) -> V2<T> {
    [-v[1], v[0]]
}

fn dot<T: Real>(a: V2<T>, b: V2<T>) -> T {
    a[0] * b[0] + a[1] * b[1]
}

impl AckermannLinkage {
    fn kingpin(&self, left: bool) -> [f64; 2] {
        [0.0, if left { 0.5 } else { -0.5 } * self.kingpin_spacing]
    }

    /// Unit direction of a steering arm at δ = 0 (back and inward).
    fn arm_dir(&self, left: bool) -> [f64; 2] {
        let (s, co) = self.ackermann_angle.sin_cos();
        if left { [-co, -s] } else { [-co, s] }
    }

    fn tie_length(&self) -> f64 {
        self.kingpin_spacing - 2.0 * self.arm_length * self.ackermann_angle.sin()
    }

    /// Axle-side joint of a cylinder: across the arm, toward the centre of the axle.
    fn cylinder_base(&self, left: bool) -> [f64; 2] {
        let k = self.kingpin(left);
        let d = self.arm_dir(left);
        let inward = if left { -1.0 } else { 1.0 };
        [
            k[0] + self.cylinder_arm * d[0],
            k[1] + self.cylinder_arm * d[1] + inward * self.cylinder_length_mid,
        ]
    }

    /// Right wheel angle from the left one by the tie-rod loop closure.
    pub fn right_angle<T: Real>(&self, delta_left: T) -> T {
        let kl = self.kingpin(true);
        let kr = self.kingpin(false);
        let a = rot(self.arm_dir(true), delta_left);
        let al = [
            a[0] * self.arm_length + kl[0],
            a[1] * self.arm_length + kl[1],
        ];
        // Circle about K_R of radius r_arm meets circle about A_L of radius ℓ_tie.
        let d = [al[0] - kr[0], al[1] - kr[1]];
        let dist2 = dot(d, d);
        let dist = dist2.sqrt();
        let r = self.arm_length;
        let l = self.tie_length();
        let along = (dist2 + r * r - l * l) / (dist * 2.0);
        // Past the toggle position (tie rod in line with the arm) the loop cannot close; the
        // wheel-angle end stops lie well inside it, and clamping keeps a solver's trial step
        // there finite instead of NaN.
        let h2 = -(along * along) + r * r;
        let h = if h2.re() > 1e-12 {
            h2.sqrt()
        } else {
            c::<T>(1e-6)
        };
        let u = [d[0] / dist, d[1] / dist];
        // Of the two intersections take the one behind the axle (the arm points back).
        let arm1 = [u[0] * along - u[1] * h, u[1] * along + u[0] * h];
        let arm2 = [u[0] * along + u[1] * h, u[1] * along - u[0] * h];
        let arm = if arm1[0].re() < arm2[0].re() {
            arm1
        } else {
            arm2
        };
        let d0 = self.arm_dir(false);
        // Angle from the zero-steer arm direction to the current one.
        let cross = arm[1] * d0[0] - arm[0] * d0[1];
        let along0 = arm[0] * d0[0] + arm[1] * d0[1];
        cross.atan2(along0)
    }

    /// Configuration and derivatives at left wheel angle `delta_left` (rad).
    pub fn state<T: Real>(&self, delta_left: T) -> LinkageState<T> {
        let delta_right = self.right_angle(delta_left);
        let (kl, kr) = (self.kingpin(true), self.kingpin(false));
        let al_dir = rot(self.arm_dir(true), delta_left);
        let ar_dir = rot(self.arm_dir(false), delta_right);
        let al = [
            al_dir[0] * self.arm_length + kl[0],
            al_dir[1] * self.arm_length + kl[1],
        ];
        let ar = [
            ar_dir[0] * self.arm_length + kr[0],
            ar_dir[1] * self.arm_length + kr[1],
        ];
        let d = [al[0] - ar[0], al[1] - ar[1]];
        let dal = perp([al_dir[0] * self.arm_length, al_dir[1] * self.arm_length]);
        let dar = perp([ar_dir[0] * self.arm_length, ar_dir[1] * self.arm_length]);
        let ratio_right = dot(d, dal) / dot(d, dar);
        let mut position = [c::<T>(0.0); 2];
        let mut lever = [c::<T>(0.0); 2];
        for (i, (left, delta, dir)) in [(true, delta_left, al_dir), (false, delta_right, ar_dir)]
            .into_iter()
            .enumerate()
        {
            let _ = delta;
            let k = self.kingpin(left);
            let b = self.cylinder_base(left);
            let joint = [
                dir[0] * self.cylinder_arm + k[0],
                dir[1] * self.cylinder_arm + k[1],
            ];
            let v = [joint[0] - b[0], joint[1] - b[1]];
            let len = dot(v, v).sqrt();
            let dj = perp([dir[0] * self.cylinder_arm, dir[1] * self.cylinder_arm]);
            position[i] = len - self.cylinder_length_min;
            let dl = dot(v, dj) / len;
            lever[i] = if left { dl } else { dl * ratio_right };
        }
        LinkageState {
            delta_left,
            delta_right,
            ratio_right,
            cylinder_position: position,
            cylinder_lever: lever,
            inertia: (ratio_right * ratio_right + 1.0) * self.knuckle_inertia,
        }
    }

    /// Mean of the two wheel angles (rad): the front steer angle of the single-track model.
    pub fn mean_angle<T: Real>(s: &LinkageState<T>) -> T {
        (s.delta_left + s.delta_right) * 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linkage() -> AckermannLinkage {
        AckermannLinkage {
            kingpin_spacing: 1.8,
            arm_length: 0.2,
            ackermann_angle: (0.9f64 / 2.8).atan(),
            cylinder_arm: 0.2,
            cylinder_length_mid: 0.45,
            cylinder_length_min: 0.325,
            knuckle_inertia: 40.0,
        }
    }

    #[test]
    fn straight_ahead_is_symmetric() {
        let s = linkage().state(0.0f64);
        assert!(s.delta_right.abs() < 1e-12, "{}", s.delta_right);
        assert!((s.ratio_right - 1.0).abs() < 1e-9, "{}", s.ratio_right);
        // Both cylinders at mid-length: 0.45 − 0.325 = 0.125 m.
        for x in s.cylinder_position {
            assert!((x - 0.125).abs() < 1e-12, "{x}");
        }
        // Across the arm at δ = 0: dl/dδ = ∓ r_cyl · (perpendicular component) = ∓ 0.2 cos γ.
        let g = (0.9f64 / 2.8).atan();
        // Cylinder 1 shortens and cylinder 2 lengthens for a left turn.
        assert!(
            (s.cylinder_lever[0] + 0.2 * g.cos()).abs() < 1e-9,
            "{:?}",
            s.cylinder_lever
        );
        assert!(
            (s.cylinder_lever[1] - 0.2 * g.cos()).abs() < 1e-9,
            "{:?}",
            s.cylinder_lever
        );
    }

    #[test]
    fn tie_rod_length_is_kept_and_inner_wheel_turns_more() {
        let l = linkage();
        for deg in [-30.0f64, -20.0, 10.0, 30.0, 45.0] {
            let dl = deg.to_radians();
            let dr = l.right_angle(dl);
            let al = rot(l.arm_dir(true), dl);
            let ar = rot(l.arm_dir(false), dr);
            let pl = [al[0] * 0.2, al[1] * 0.2 + 0.9];
            let pr = [ar[0] * 0.2, ar[1] * 0.2 - 0.9];
            let len = ((pl[0] - pr[0]).powi(2) + (pl[1] - pr[1]).powi(2)).sqrt();
            assert!((len - l.tie_length()).abs() < 1e-12, "{deg}: {len}");
            // Turning left the left wheel is inner and turns more, and vice versa.
            assert_eq!(dl.abs() > dr.abs(), deg > 0.0, "{deg}: {}", dr.to_degrees());
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let l = linkage();
        let q = 0.3f64;
        let h = 1e-6;
        let (a, b, s) = (l.state(q - h), l.state(q + h), l.state(q));
        let fd_ratio = (b.delta_right - a.delta_right) / (2.0 * h);
        assert!(
            (s.ratio_right - fd_ratio).abs() < 1e-7,
            "{} {}",
            s.ratio_right,
            fd_ratio
        );
        for i in 0..2 {
            let fd = (b.cylinder_position[i] - a.cylinder_position[i]) / (2.0 * h);
            assert!(
                (s.cylinder_lever[i] - fd).abs() < 1e-7,
                "{i}: {} {fd}",
                s.cylinder_lever[i]
            );
        }
    }
}

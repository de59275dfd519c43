//! Single-track (bicycle) vehicle model with two degrees of freedom and linear tyres (paper
//! Eq. 5), plus the aligning moment the front tyres return to the king pins.
//!
//! ```text
//! α_f = δ − β − l_f r / v,        α_r = −β + l_r r / v
//! F_yf = C_f α_f,                 F_yr = C_r α_r           (axle cornering stiffness)
//! m v (β̇ + r) = F_yf cos δ + F_yr
//! I_z ṙ       = l_f F_yf cos δ − l_r F_yr
//! a_y = v (β̇ + r)
//! M_z,wheel = −(F_yf / 2)(t_p + t_c) − F_z,wheel · d_kpi · sin σ · sin δ_wheel
//! ```
//! (The aligning moment acts about each king pin against the steer angle: the lateral force
//! behind the contact patch through the pneumatic trail t_p and the caster trail
//! t_c = r_dyn tan τ, and the weight lifted by the king-pin inclination σ with the scrub
//! offset d_kpi, which dominates at low speed.)
//!
//! States: side slip β (rad), yaw rate r (rad/s). Inputs: front steer angle δ (rad), forward
//! speed v (m/s, > 0.5: the linear model is singular at standstill). Parameters (physics.md
//! ranges): mass m (kg, 7500–9800), yaw inertia I_z (kg·m², ≈15 000), wheelbase L (m,
//! 2.7–2.95), front share of weight (–, 0.38–0.45) giving l_f = L(1 − share), l_r = L·share,
//! front and rear axle cornering stiffness C_f, C_r (N/rad, 2 × 80–160 kN/rad per front tyre),
//! pneumatic trail t_p (m, 0.05–0.08), caster τ (rad, ≈6°), king-pin inclination σ (rad, ≈7°),
//! scrub offset d_kpi (m, ≈0.1), dynamic tyre radius r_dyn (m, ≈0.8).

use crate::real::Real;

/// Vehicle and tyre parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingleTrack {
    /// Mass (kg).
    pub mass: f64,
    /// Yaw inertia about the centre of mass (kg·m²).
    pub yaw_inertia: f64,
    /// Centre of mass to front axle (m).
    pub lf: f64,
    /// Centre of mass to rear axle (m).
    pub lr: f64,
    /// Front axle cornering stiffness (N/rad, both tyres).
    pub cf: f64,
    /// Rear axle cornering stiffness (N/rad, both tyres).
    pub cr: f64,
    /// Pneumatic trail (m).
    pub pneumatic_trail: f64,
    /// Caster trail (m).
    pub caster_trail: f64,
    /// King-pin inclination (rad).
    pub kingpin_inclination: f64,
    /// Scrub offset at the ground (m).
    pub scrub_offset: f64,
}

/// Forces and rates of the single-track model at one instant.
#[derive(Debug, Clone, Copy)]
pub struct SingleTrackRates<T> {
    /// dβ/dt (rad/s).
    pub beta_dot: T,
    /// dr/dt (rad/s²).
    pub yaw_accel: T,
    /// Front axle lateral force (N).
    pub front_force: T,
    /// Lateral acceleration (m/s²).
    pub lateral_accel: T,
}

impl SingleTrack {
    /// Wheelbase (m).
    pub fn wheelbase(&self) -> f64 {
        self.lf + self.lr
    }

    /// Static load on one front wheel (N).
    pub fn front_wheel_load(&self) -> f64 {
        self.mass * 9.81 * self.lr / self.wheelbase() / 2.0
    }

    /// Understeer gradient K (rad per m/s² of lateral acceleration):
    /// δ = L/R + K a_y, K = m (l_r C_r − l_f C_f) / (L C_f C_r).
    pub fn understeer_gradient(&self) -> f64 {
        self.mass * (self.lr * self.cr - self.lf * self.cf) / (self.wheelbase() * self.cf * self.cr)
    }

    /// Steady-state yaw rate (rad/s) at steer angle δ and speed v of this linear model.
    pub fn steady_yaw_rate(&self, delta: f64, speed: f64) -> f64 {
        speed * delta / (self.wheelbase() + self.understeer_gradient() * speed * speed)
    }

    /// Steady cornering (β, r) at front steer angle `delta` (rad) and speed `v` (m/s): the
    /// side slip and yaw rate at which [`SingleTrack::rates`] gives β̇ = ṙ = 0, from its two
    /// linear equations (cos δ kept, unlike [`SingleTrack::steady_yaw_rate`]).
    pub fn steady_state(&self, delta: f64, v: f64) -> (f64, f64) {
        let c = self.cf * delta.cos();
        let (lf, lr, cr) = (self.lf, self.lr, self.cr);
        // ṙ = 0:  β (l_r C_r − l_f c) − r (l_f² c + l_r² C_r)/v = −l_f c δ
        // β̇ = 0:  −β (c + C_r) + r ((l_r C_r − l_f c)/v − m v) = −c δ
        let (a11, a12, b1) = (
            lr * cr - lf * c,
            -(lf * lf * c + lr * lr * cr) / v,
            -lf * c * delta,
        );
        let (a21, a22, b2) = (
            -(c + cr),
            (lr * cr - lf * c) / v - self.mass * v,
            -c * delta,
        );
        let det = a11 * a22 - a12 * a21;
        ((b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det)
    }

    /// State derivatives at side slip `beta`, yaw rate `r`, steer `delta`, speed `v`.
    pub fn rates<T: Real>(&self, beta: T, r: T, delta: T, v: f64) -> SingleTrackRates<T> {
        let alpha_f = delta - beta - r * (self.lf / v);
        let alpha_r = -beta + r * (self.lr / v);
        let fyf = alpha_f * self.cf;
        let fyr = alpha_r * self.cr;
        let fyf_body = fyf * delta.cos();
        let lat = (fyf_body + fyr) / self.mass;
        SingleTrackRates {
            beta_dot: lat / v - r,
            yaw_accel: (fyf_body * self.lf - fyr * self.lr) / self.yaw_inertia,
            front_force: fyf,
            lateral_accel: lat,
        }
    }

    /// Aligning moment (N·m) about one king pin, for the front axle force `front_force` (N)
    /// and that wheel's steer angle (rad); it opposes the steer angle.
    pub fn aligning_moment<T: Real>(&self, front_force: T, wheel_angle: T) -> T {
        let trail = self.pneumatic_trail + self.caster_trail;
        let lift = self.front_wheel_load() * self.scrub_offset * self.kingpin_inclination.sin();
        -(front_force * (0.5 * trail)) - wheel_angle.sin() * lift
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tractor() -> SingleTrack {
        // 8500 kg, L = 2.8 m, 42 % on the front axle: l_f = 1.624, l_r = 1.176.
        SingleTrack {
            mass: 8500.0,
            yaw_inertia: 15_000.0,
            lf: 2.8 * 0.58,
            lr: 2.8 * 0.42,
            cf: 2.0 * 120e3,
            cr: 2.0 * 160e3,
            pneumatic_trail: 0.06,
            caster_trail: 0.8 * 6f64.to_radians().tan(),
            kingpin_inclination: 7f64.to_radians(),
            scrub_offset: 0.1,
        }
    }

    #[test]
    fn steady_state_has_no_rates_and_the_closed_form_yaw_rate() {
        let t = tractor();
        for (kmh, deg) in [(30.0, 0.5), (30.0, 10.0), (5.0, -30.0)] {
            let (v, delta) = (kmh / 3.6, f64::to_radians(deg));
            let (beta, r) = t.steady_state(delta, v);
            let rates = t.rates(beta, r, delta, v);
            assert!(
                rates.beta_dot.abs() < 1e-12,
                "{kmh} km/h {deg}°: β̇ {}",
                rates.beta_dot
            );
            assert!(
                rates.yaw_accel.abs() < 1e-12,
                "{kmh} km/h {deg}°: ṙ {}",
                rates.yaw_accel
            );
            // the closed form takes cos δ = 1: within 1 − cos δ of it
            let closed = t.steady_yaw_rate(delta, v);
            assert!(
                (r - closed).abs() <= 1.5 * (1.0 - delta.cos()) * closed.abs() + 1e-12,
                "{kmh} km/h {deg}°: r {r} against {closed}"
            );
        }
    }

    #[test]
    fn steady_state_by_hand() {
        let t = tractor();
        // K = 8500 (1.176·320e3 − 1.624·240e3) / (2.8 · 240e3 · 320e3)
        //   = 8500 · (376320 − 389760) / 2.1504e11 = −5.3125e-4 rad/(m/s²) (slight oversteer
        //   with this weight split and these stiffnesses).
        assert!((t.understeer_gradient() + 5.3125e-4).abs() < 1e-9);
        // Integrate to steady state at 30 km/h and compare with the closed form, which takes
        // cos δ = 1: at δ = 0.5° that is 4e-5, below the 1e-4 asserted.
        let (v, delta) = (30.0 / 3.6, 0.5f64.to_radians());
        let (mut beta, mut r) = (0.0, 0.0);
        let dt = 1e-4;
        for _ in 0..200_000 {
            let k = t.rates(beta, r, delta, v);
            beta += dt * k.beta_dot;
            r += dt * k.yaw_accel;
        }
        let expected = t.steady_yaw_rate(delta, v);
        assert!((r / expected - 1.0).abs() < 1e-4, "{r} {expected}");
        // Kinematic yaw rate v tan δ / L = 0.025974 rad/s; the model's differs by the
        // (small) understeer term only.
        let kinematic = v * delta.tan() / t.wheelbase();
        assert!(
            (expected / kinematic - 1.0).abs() < 0.02,
            "{expected} {kinematic}"
        );
    }

    #[test]
    fn aligning_moment_by_hand() {
        let t = tractor();
        // Front wheel load: 8500·9.81·1.176/2.8/2 = 17 511 N; lift term at 10°:
        // 17511·0.1·sin 7°·sin 10° = 17511·0.1·0.121869·0.173648 = 37.06 N·m.
        // Force term: 5000 N · (0.06 + 0.084083)/2 = 360.21 N·m.
        let m: f64 = t.aligning_moment(5000.0, 10f64.to_radians());
        assert!((m + 360.21 + 37.06).abs() < 0.05, "{m}");
    }
}

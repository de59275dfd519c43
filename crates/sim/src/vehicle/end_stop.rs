//! End stop of a steered wheel at its maximum angle: a stiff, damped contact, smooth so the
//! stiff solver sees a finite slope.
//!
//! ```text
//! e = sp(s·δ − δ_max),   g = step(s·δ − δ_max)       (s = +1: stop at +δ_max, −1: at −δ_max)
//! T = −s · (k · e + c · s·δ̇ · g)
//! sp(x) = w ln(1 + e^(x/w)),   step(x) = (1 + tanh(x/w))/2
//! ```
//! Port: the wheel's king-pin joint (angle δ, rate δ̇, torque T on the wheel).
//! Parameters: `δ_max` (rad, default 55°, 20–70°), stiffness `k` (N·m/rad, default 1e6: a
//! 1000 N·m push moves the wheel 1 mm at a 1 m radius), damping `c` (N·m·s/rad, default 1e4,
//! about 0.6 of critical with 80 kg·m² on the linkage), smoothing `w` (rad, default 0.1°).
//! Outside the stop the leak is k·w·e^(−gap/w): below 0.1 N·m one degree away.

use crate::real::{Real, smooth_step, softplus};

/// One-sided stiff damped stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStop {
    /// Angle at which contact starts (rad, > 0).
    pub max_angle: f64,
    /// Contact stiffness (N·m/rad).
    pub stiffness: f64,
    /// Contact damping (N·m·s/rad).
    pub damping: f64,
    /// Smoothing width (rad).
    pub width: f64,
}

impl EndStop {
    /// Torque (N·m) on the wheel at angle `delta` and rate `rate`; `side` = +1 for the stop at
    /// +δ_max (left wheel, turning left), −1 for −δ_max (right wheel, turning right).
    #[inline]
    pub fn torque<T: Real>(&self, delta: T, rate: T, side: f64) -> T {
        let over = delta * side - self.max_angle;
        let e = softplus(over, self.width);
        let g = smooth_step(over, self.width);
        -(e * self.stiffness + rate * side * g * self.damping) * side
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_by_hand() {
        let s = EndStop {
            max_angle: 55f64.to_radians(),
            stiffness: 1e6,
            damping: 1e4,
            width: 0.1f64.to_radians(),
        };
        // 1° into the stop (10 widths): e = 1° + w·ln(1 + e^-10) ≈ 0.0174533 + 7.9e-8 rad,
        // g ≈ 1 − 2e-9: T = −(17453.3 + 0.08) − 1e4·0.1 = −18453.4 N·m at δ̇ = 0.1 rad/s.
        let t: f64 = s.torque(56f64.to_radians(), 0.1, 1.0);
        assert!((t + 18_453.4).abs() < 0.1, "{t}");
        // Mirror for the right wheel's stop at −55°.
        let m: f64 = s.torque(-56f64.to_radians(), -0.1, -1.0);
        assert!((m - 18_453.4).abs() < 0.1, "{m}");
        // One degree clear: only the smooth leak, below 0.1 N·m.
        let free: f64 = s.torque(54f64.to_radians(), 0.0, 1.0);
        assert!(free.abs() < 0.1 && free < 0.0, "{free}");
    }
}

//! Pin stop between spool and sleeve at |Δθ| = θ_max: a stiff, damped, smooth contact.
//!
//! ```text
//! δ₊ = sp(Δθ − θ_max), δ₋ = sp(−Δθ − θ_max)          sp = smooth positive part (width ε)
//! T_pin = k (δ₊ − δ₋) + c Δω (σ(Δθ − θ_max) + σ(−Δθ − θ_max))      σ = smooth step (width ε)
//! ```
//! Ports: spool flange (receives −T_pin), sleeve flange (receives +T_pin); Δθ = θ_spool −
//! θ_sleeve, Δω its rate.
//! Parameters: `θ_max` (rad, default 15°, bounds (0, 30°]), contact stiffness `k` (N·m/rad,
//! default 2000 N·m/rad ≈ 35 N·m/°, > 0), contact damping `c` (N·m·s/rad, default 2, ≥ 0),
//! smoothing width ε (rad, default 0.02°).

use crate::real::{Real, smooth_step, softplus};

/// Smooth pin stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinStop {
    /// Free travel each way (rad).
    pub max_angle: f64,
    /// Contact stiffness (N·m/rad).
    pub stiffness: f64,
    /// Contact damping (N·m·s/rad).
    pub damping: f64,
    /// Smoothing width (rad).
    pub width: f64,
}

impl PinStop {
    /// Contact torque (N·m) at relative angle `delta` (rad) and relative speed `rate` (rad/s).
    #[inline]
    pub fn torque<T: Real>(&self, delta: T, rate: T) -> T {
        let over = delta - self.max_angle;
        let under = -delta - self.max_angle;
        let spring = (softplus(over, self.width) - softplus(under, self.width)) * self.stiffness;
        let engaged = smooth_step(over, self.width) + smooth_step(under, self.width);
        spring + rate * engaged * self.damping
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_inside_stiff_outside_by_hand() {
        let p = PinStop {
            max_angle: 15f64.to_radians(),
            stiffness: 2000.0,
            damping: 2.0,
            width: 0.02f64.to_radians(),
        };
        let t: f64 = p.torque(10f64.to_radians(), 1.0);
        assert!(t.abs() < 1e-12, "{t}");
        // 0.5° past the stop, at rest: 2000·0.5·π/180 = 17.4533 N·m (smoothing adds e^-25·ε).
        let t: f64 = p.torque(15.5f64.to_radians(), 0.0);
        assert!((t - 17.453293).abs() < 1e-5, "{t}");
        let t: f64 = p.torque(-15.5f64.to_radians(), -0.1);
        assert!((t + 17.453293 + 0.2).abs() < 1e-5, "{t}");
    }
}

//! Rotational friction with static (breakaway), Coulomb and viscous parts, in a smooth form a
//! stiff solver tolerates:
//!
//! ```text
//! T(ω) = sqrt(2e)·(T_brk − T_C)·exp(−(ω/ω_St)²)·(ω/ω_St) + T_C·tanh(ω/ω_Coul) + c·ω
//! ```
//! Ports: two flanges with relative speed ω (rad/s); torque T opposes ω.
//! Parameters: breakaway `T_brk` (N·m, default 0.1, ≥ T_C), Coulomb `T_C` (N·m, default 0.08,
//! ≥ 0), viscous `c` (N·m·s/rad, default 0.002, ≥ 0), Stribeck speed `ω_St` (rad/s, default
//! 0.1, > 0), Coulomb speed `ω_Coul` (rad/s, default ω_St/10, > 0). The Stribeck term peaks at
//! ω = ω_St/√2 where, for ω_Coul ≪ ω_St, the total is ≈ T_brk.

use crate::real::{Real, tanh};

/// Smooth Stribeck friction law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Breakaway torque (N·m).
    pub breakaway: f64,
    /// Coulomb torque (N·m).
    pub coulomb: f64,
    /// Viscous coefficient (N·m·s/rad).
    pub viscous: f64,
    /// Stribeck speed (rad/s).
    pub stribeck_speed: f64,
    /// Coulomb smoothing speed (rad/s).
    pub coulomb_speed: f64,
}

impl Friction {
    /// No friction.
    pub const NONE: Friction = Friction {
        breakaway: 0.0,
        coulomb: 0.0,
        viscous: 0.0,
        stribeck_speed: 1.0,
        coulomb_speed: 1.0,
    };

    /// Friction torque (N·m), signed like ω.
    #[inline]
    pub fn torque<T: Real>(&self, omega: T) -> T {
        let s = omega / self.stribeck_speed;
        let stribeck = (-(s * s)).exp()
            * s
            * ((2.0 * std::f64::consts::E).sqrt() * (self.breakaway - self.coulomb));
        stribeck + tanh(omega / self.coulomb_speed) * self.coulomb + omega * self.viscous
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_by_hand() {
        let f = Friction {
            breakaway: 0.3,
            coulomb: 0.2,
            viscous: 0.01,
            stribeck_speed: 0.1,
            coulomb_speed: 0.01,
        };
        // ω = 0.05: s = 0.5, sqrt(2e)·0.1·e^(−0.25)·0.5 = 2.33164·0.1·0.778801·0.5 = 0.090794;
        // 0.2·tanh(5) = 0.199982; 0.01·0.05 = 0.0005 → 0.291276 N·m.
        let t: f64 = f.torque(0.05);
        assert!((t - 0.291276).abs() < 2e-6, "{t}");
        // peak of the Stribeck term at s = 1/√2 equals T_brk − T_C exactly
        let peak = f.torque(0.1 / 2f64.sqrt())
            - 0.2 * (0.1 / 2f64.sqrt() / 0.01f64).tanh()
            - 0.01 * 0.1 / 2f64.sqrt();
        assert!((peak - 0.1).abs() < 1e-12, "{peak}");
        assert_eq!(f.torque(-0.05), -t);
    }
}

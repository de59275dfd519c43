//! Rotary inertia (spool with steering column and wheel; sleeve with cardan and gear).
//!
//! ```text
//! J · dω/dt = Σ T,   dθ/dt = ω
//! ```
//! Port: one flange (θ, ω; the sum of torques applied). Parameter: `J` (kg·m², > 0; wheel +
//! column + spool ≈ 0.03–0.05, sleeve + cardan + gear ≈ 1e-4).

use crate::real::Real;

/// A rigid rotating body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotaryInertia {
    /// Moment of inertia (kg·m²).
    pub inertia: f64,
}

impl RotaryInertia {
    /// Angular acceleration (rad/s²) for a net torque (N·m).
    #[inline]
    pub fn acceleration<T: Real>(&self, torque: T) -> T {
        torque / self.inertia
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_by_hand() {
        let j = RotaryInertia { inertia: 0.03 };
        assert!((j.acceleration(1.5f64) - 50.0).abs() < 1e-12);
    }
}

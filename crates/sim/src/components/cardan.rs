//! Cardan shaft between the orbit's internal gear and the sleeve (paper Eq. 3).
//!
//! ```text
//! ω_sleeve / ω_gear = i(φ) = cos α / (1 − sin²α · cos²φ)     φ = gear angle
//! tan θ_sleeve = tan φ / cos α   (its integral), so θ_sleeve = φ + atan2((1−cos α) sin φ cos φ,
//!                                                              cos α cos²φ + sin²φ)
//! torque on the sleeve = T_gear / i(φ)   (power balance of a lossless joint)
//! ```
//! Ports: gear flange (angle φ), sleeve flange (angle θ). Parameter: joint angle `α` (rad,
//! default atan(e/L) ≈ 3°, bounds [0, 20°]); α = 0 gives a rigid 1:1 coupling.

use crate::real::Real;

/// Single Hooke joint with bend angle α.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cardan {
    /// Bend angle α (rad).
    pub angle: f64,
}

impl Cardan {
    /// Gear angle φ for sleeve angle θ (the inverse map, tan φ = cos α · tan θ), continuous
    /// over many turns.
    #[inline]
    pub fn gear_angle<T: Real>(&self, sleeve: T) -> T {
        let ca = self.angle.cos();
        let (s, co) = sleeve.sin_cos();
        sleeve + (s * co * (ca - 1.0)).atan2(co * co + s * s * ca)
    }

    /// Transmission ratio i = ω_sleeve/ω_gear at gear angle φ.
    #[inline]
    pub fn ratio<T: Real>(&self, gear: T) -> T {
        let sa = self.angle.sin();
        let co = gear.cos();
        (-(co * co) * (sa * sa) + 1.0).recip() * self.angle.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_and_angle_by_hand() {
        let c = Cardan {
            angle: 3f64.to_radians(),
        };
        // φ = 0: i = cos 3° / (1 − sin²3°) = 1/cos 3° = 1.001372; φ = 90°: i = cos 3° = 0.998630
        assert!((c.ratio(0.0f64) - 1.001_372).abs() < 1e-6);
        assert!((c.ratio(std::f64::consts::FRAC_PI_2) - 0.998_630).abs() < 1e-6);
        // θ = 45°: tan φ = cos 3° → φ = 44.960712°
        let phi: f64 = c.gear_angle(45f64.to_radians()).to_degrees();
        assert!((phi - 44.960712).abs() < 1e-5, "{phi}");
        // continuous over turns: 2 revolutions map to 2 revolutions
        let phi: f64 = c.gear_angle(720f64.to_radians()).to_degrees();
        assert!((phi - 720.0).abs() < 1e-9);
        // dφ/dθ = 1/i(φ), by central difference
        let th = 0.3f64;
        let h = 1e-6;
        let d = (c.gear_angle(th + h) - c.gear_angle(th - h)) / (2.0 * h);
        assert!((d - 1.0 / c.ratio(c.gear_angle(th))).abs() < 1e-8);
    }
}

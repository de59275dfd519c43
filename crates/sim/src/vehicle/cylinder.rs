//! Double-acting differential steering cylinder.
//!
//! ```text
//! A_head = π D²/4,   A_rod = π (D² − d²)/4
//! V_head = V_dead + A_head · x,        V_rod = V_dead + A_rod · (s − x)
//! Q_head = A_head · ẋ (into the head chamber),  Q_rod = −A_rod · ẋ
//! F = p_head · A_head − p_rod · A_rod              (on the rod, positive extending)
//! ```
//! Ports: hydraulic `head` and `rod` (pressure, flow), mechanical `rod end` (position x from
//! fully retracted, force F). Parameters: bore `D` (m, default 56 mm, 20–150 mm), rod `d` (m,
//! default 28 mm, 0 < d < D), stroke `s` (m, default 250 mm), dead volume `V_dead` per chamber
//! (m³, default 20 cm³, > 0: the ports and the hose end, never zero so dp/dt stays finite).
//! The differential areas are why the volume to steer out differs from the volume to realign.

use crate::real::Real;

/// Geometry of one differential cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Bore (m).
    pub bore: f64,
    /// Rod diameter (m).
    pub rod: f64,
    /// Stroke (m).
    pub stroke: f64,
    /// Dead volume of each chamber at its end of stroke (m³).
    pub dead_volume: f64,
}

impl Cylinder {
    /// Piston area on the head side (m²).
    pub fn head_area(&self) -> f64 {
        std::f64::consts::PI * self.bore * self.bore / 4.0
    }

    /// Annulus area on the rod side (m²).
    pub fn rod_area(&self) -> f64 {
        std::f64::consts::PI * (self.bore * self.bore - self.rod * self.rod) / 4.0
    }

    /// Head-chamber volume (m³) at position `x` (m from fully retracted).
    pub fn head_volume<T: Real>(&self, x: T) -> T {
        x * self.head_area() + self.dead_volume
    }

    /// Rod-chamber volume (m³) at position `x`.
    pub fn rod_volume<T: Real>(&self, x: T) -> T {
        (-x + self.stroke) * self.rod_area() + self.dead_volume
    }

    /// Force on the rod (N, positive extending) from the two chamber pressures (Pa).
    pub fn force<T: Real>(&self, p_head: T, p_rod: T) -> T {
        p_head * self.head_area() - p_rod * self.rod_area()
    }

    /// Swept volume of the head side over the whole stroke (m³).
    pub fn head_swept(&self) -> f64 {
        self.head_area() * self.stroke
    }

    /// Swept volume of the rod side over the whole stroke (m³).
    pub fn rod_swept(&self) -> f64 {
        self.rod_area() * self.stroke
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const C: Cylinder = Cylinder {
        bore: 0.056,
        rod: 0.028,
        stroke: 0.25,
        dead_volume: 20e-6,
    };

    #[test]
    fn areas_volumes_and_force_by_hand() {
        // π·0.056²/4 = 2.46301e-3 m²; annulus π(0.056² − 0.028²)/4 = 1.84726e-3 m².
        assert!((C.head_area() - 2.463_009e-3).abs() < 1e-8);
        assert!((C.rod_area() - 1.847_256e-3).abs() < 1e-8);
        // Half stroke: head 20 cm³ + 2.46301e-3·0.125 = 327.876 cm³.
        let v: f64 = C.head_volume(0.125);
        assert!((v - 327.876e-6).abs() < 1e-9, "{v}");
        // 100 bar on the head, 20 bar on the rod: 24630.1 − 3694.5 = 20935.6 N.
        let f: f64 = C.force(100e5, 20e5);
        assert!((f - 20_935.6).abs() < 0.5, "{f}");
        // Head + rod swept: the pair's lock-to-lock volume (physics.md: ≈1080 cm³).
        let pair = C.head_swept() + C.rod_swept();
        assert!((pair - 1077.57e-6).abs() < 1e-8, "{pair}");
    }
}

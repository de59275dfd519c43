//! Shift valve that isolates the large orbit set when the supply pressure is too low.
//!
//! ```text
//! s = σ(p_P − p_set),  σ(x) = (1 + tanh(x / w))/2
//! A(LG→LG2) = A(RG→RG2) = s · A_open,    A(LG2→RG2) = (1 − s) · A_open
//! ```
//! With supply (s ≈ 1) the large set's galleries LG2/RG2 join LG/RG; without supply (s ≈ 0)
//! they are short-circuited, so the large set idles and the small set alone works as a hand
//! pump. Ports: P (pilot), LG, RG, LG2, RG2. Parameters: setting `p_set` (Pa, default 7.5 bar,
//! bounds 2–20 bar), transition width `w` (Pa, default 1 bar), open area `A_open` (m², default
//! 30 mm²) with hydraulic diameter `D_h` (m, default 3 mm).

use crate::real::{Real, smooth_step};

/// Smooth shift valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftValve {
    /// Switching pressure (Pa).
    pub setting: f64,
    /// Transition width (Pa).
    pub width: f64,
    /// Area of each open passage (m²).
    pub area: f64,
    /// Hydraulic diameter of each passage (m).
    pub dh: f64,
}

impl ShiftValve {
    /// Connected fraction s ∈ (0, 1) at supply pressure `p_p`.
    #[inline]
    pub fn connected<T: Real>(&self, p_p: T) -> T {
        smooth_step(p_p - self.setting, self.width)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn switching_by_hand() {
        let v = ShiftValve {
            setting: 7.5e5,
            width: 1e5,
            area: 30e-6,
            dh: 3e-3,
        };
        // p = 9 bar: (1 + tanh(1.5))/2 = 0.952574
        assert!((v.connected(9e5f64) - 0.952574).abs() < 1e-6);
        assert!(v.connected(0.0f64) < 1e-6);
        assert!((v.connected(20e5f64) - 1.0).abs() < 1e-10);
    }
}

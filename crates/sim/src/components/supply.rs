//! Supply of the test rig: a constant flow source into P with a load-sensing bypass (a 3-way
//! flow compensator) and a maximum-pressure relief, both spilling to tank.
//!
//! ```text
//! Q_P = Q_s − G_b · sp(p_P − p_LS − Δp_margin) − G_r · sp(p_P − p_max)
//! ```
//! so p_P ≈ p_LS + Δp_margin whenever the unit takes less than Q_s (stand-by at Δp_margin when
//! LS is drained, closed centre). Ports: P (out), LS (signal), T (spill).
//! Parameters: `Q_s` (m³/s, default 20 L/min, > 0), `Δp_margin` (Pa, default 20 bar, 5–40 bar),
//! `p_max` (Pa, default 200 bar), bypass gain `G_b` and relief gain `G_r` (m³/(s·Pa), default
//! Q_s over 2 bar).

use crate::components::pressure_valve::PressureValve;
use crate::real::Real;

/// Flow source with compensator bypass and relief.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supply {
    /// Source flow (m³/s).
    pub flow: f64,
    /// Load-sensing bypass: cracking = margin above LS.
    pub bypass: PressureValve,
    /// Maximum-pressure relief.
    pub relief: PressureValve,
}

impl Supply {
    /// (flow delivered into P, flow spilled to tank), m³/s.
    #[inline]
    pub fn flows<T: Real>(&self, p_p: T, p_ls: T, p_t: f64) -> (T, T) {
        let spill = self.bypass.flow(p_p - p_ls) + self.relief.flow(p_p - p_t);
        (-spill + self.flow, spill)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bypass_by_hand() {
        let g = 20e-3 / 60.0 / 2e5;
        let s = Supply {
            flow: 20e-3 / 60.0,
            bypass: PressureValve {
                cracking: 20e5,
                gain: g,
                width: 0.2e5,
            },
            relief: PressureValve {
                cracking: 200e5,
                gain: g,
                width: 0.2e5,
            },
        };
        // p_P − p_LS = 21 bar, 1 bar over the margin; smoothed: 0.2 bar·ln(1 + e^5) = 1.0013430
        // bar → spill 10.013430 L/min (g = 10 L/min/bar), 9.986570 L/min into P.
        let (into_p, spill): (f64, f64) = s.flows(121e5, 100e5, 0.0);
        assert!((spill * 60e3 - 10.013430).abs() < 1e-5, "{}", spill * 60e3);
        assert!((into_p * 60e3 - 9.986570).abs() < 1e-5, "{}", into_p * 60e3);
    }
}

//! Pressure-operated valves: relief valves and anti-cavitation check valves, as smooth
//! linear-overpressure laws.
//!
//! ```text
//! Q = G · sp(Δp − p_crack),   sp(x) = ε ln(1 + e^(x/ε))   (smooth max(x, 0))
//! ```
//! Relief: Δp = p_in − p_out (flow to tank when the line exceeds the cracking pressure);
//! check valve: Δp = p_in − p_out with a small cracking pressure (flow from tank to a line
//! that would cavitate). Ports: `in`, `out` (pressures), flow Q from in to out, never back.
//! Parameters: cracking pressure `p_crack` (Pa, relief 10–250 bar, check 0.2–1 bar), flow gain
//! `G` (m³/(s·Pa); default for a relief: 20 L/min over 5 bar override), smoothing ε (Pa,
//! default 0.2 bar).

use crate::real::{Real, softplus};

/// A smooth one-way pressure valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureValve {
    /// Cracking pressure (Pa).
    pub cracking: f64,
    /// Flow gain above cracking (m³/(s·Pa)).
    pub gain: f64,
    /// Smoothing width (Pa).
    pub width: f64,
}

impl PressureValve {
    /// Flow (m³/s) from in to out for pressure difference `dp` = p_in − p_out.
    #[inline]
    pub fn flow<T: Real>(&self, dp: T) -> T {
        softplus(dp - self.cracking, self.width) * self.gain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relief_value_by_hand() {
        // 20 L/min per 5 bar = 3.3333e-4 m³/s / 5e5 Pa = 6.6667e-10 m³/(s·Pa).
        let r = PressureValve {
            cracking: 100e5,
            gain: 20e-3 / 60.0 / 5e5,
            width: 0.2e5,
        };
        // 2 bar over: 6.6667e-10 · 2e5 = 1.33333e-4 m³/s (8 L/min)
        let q: f64 = r.flow(102e5);
        assert!((q - 1.333_333e-4).abs() < 1e-9, "{q}");
        // 5 bar below cracking: ε ln(1+e^-25) ≈ 2.8e-7 bar → 1.9e-17 m³/s
        let q: f64 = r.flow(95e5);
        assert!(q < 1e-15, "{q}");
    }
}

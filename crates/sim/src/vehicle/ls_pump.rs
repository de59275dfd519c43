//! Load-sensing variable-displacement pump: margin compensator, pressure cut-off and a
//! first-order displacement response.
//!
//! ```text
//! ε_cmd = s((Δp_margin − (p_P − p_LS)) / Δp_band + ½) · s((p_max − p_P) / Δp_band + ½)
//! dε/dt = (ε_cmd − ε) / τ
//! Q = ε · D_max · n_engine · i_pump
//! s(x) = smooth clamp of x to [0, 1]
//! ```
//! Ports: delivery `P` (pressure p_P, flow Q out), load-sense `LS` (pressure p_LS, no flow).
//! State: displacement fraction ε (–, 0..1). Inputs: engine speed n (rad/s).
//! Parameters: maximum displacement `D_max` (m³/rad, default 45 cm³/rev), drive ratio
//! (–, default 1), margin `Δp_margin` (Pa, default 20 bar, 15–30 bar), compensator band
//! `Δp_band` (Pa, default 2 bar: the pressure change that takes the pump from zero to full
//! stroke), cut-off `p_max` (Pa, default 190 bar, 175–210 bar), response time `τ` (s, default
//! 0.03). The band is what makes the compensator a proportional controller: in steady state
//! p_P − p_LS = Δp_margin − Δp_band (ε − ½).

use crate::real::{Real, smooth_step};

/// Smooth clamp to [0, 1] built from two smooth steps, so the law has a finite slope.
fn clamp01<T: Real>(x: T) -> T {
    // x·step(x) − (x − 1)·step(x − 1) equals clamp(x, 0, 1) away from the corners.
    let w = 0.02;
    x * smooth_step(x, w) - (x - 1.0) * smooth_step(x - 1.0, w)
}

/// Pump parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadSensingPump {
    /// Maximum displacement (m³/rad).
    pub max_displacement: f64,
    /// Pump speed per engine speed (–).
    pub drive_ratio: f64,
    /// Load-sensing margin (Pa).
    pub margin: f64,
    /// Compensator proportional band (Pa).
    pub band: f64,
    /// Pressure cut-off (Pa).
    pub cutoff: f64,
    /// First-order response time of the swash plate (s).
    pub time_constant: f64,
}

impl LoadSensingPump {
    /// Displacement fraction the compensators ask for.
    pub fn commanded_fraction<T: Real>(&self, p_pump: T, p_ls: T) -> T {
        let margin_error = (-(p_pump - p_ls) + self.margin) / self.band + 0.5;
        let cutoff_error = (-p_pump + self.cutoff) / self.band + 0.5;
        clamp01(margin_error) * clamp01(cutoff_error)
    }

    /// dε/dt.
    pub fn fraction_rate<T: Real>(&self, fraction: T, p_pump: T, p_ls: T) -> T {
        (self.commanded_fraction(p_pump, p_ls) - fraction) / self.time_constant
    }

    /// Delivered flow (m³/s) at displacement fraction `fraction` and engine speed (rad/s).
    pub fn flow<T: Real>(&self, fraction: T, engine_speed: f64) -> T {
        fraction * (self.max_displacement * engine_speed * self.drive_ratio)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PUMP: LoadSensingPump = LoadSensingPump {
        max_displacement: 45e-6 / (2.0 * std::f64::consts::PI),
        drive_ratio: 1.0,
        margin: 20e5,
        band: 2e5,
        cutoff: 190e5,
        time_constant: 0.03,
    };

    #[test]
    fn compensator_by_hand() {
        // Margin met exactly: half stroke. 2 bar short of the margin: full stroke.
        let half: f64 = PUMP.commanded_fraction(120e5, 100e5);
        assert!((half - 0.5).abs() < 1e-6, "{half}");
        let full: f64 = PUMP.commanded_fraction(119e5, 100e5);
        assert!((full - 1.0).abs() < 1e-6, "{full}");
        let none: f64 = PUMP.commanded_fraction(122e5, 100e5);
        assert!(none.abs() < 1e-6, "{none}");
        // Cut-off: with LS far above, delivery at 190 bar is held to half stroke.
        let cut: f64 = PUMP.commanded_fraction(190e5, 250e5);
        assert!((cut - 0.5).abs() < 1e-6, "{cut}");
        // 45 cm³/rev at 2100 rpm, full stroke: 94.5 L/min.
        let q: f64 = PUMP.flow(1.0, 2100.0 * std::f64::consts::PI / 30.0);
        assert!((q * 60_000.0 - 94.5).abs() < 1e-9, "{}", q * 60_000.0);
    }
}

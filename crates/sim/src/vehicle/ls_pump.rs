//! Load-sensing variable-displacement pump: margin compensator, pressure cut-off and a
//! first-order displacement response.
//!
//! ```text
//! ε_cmd = s((Δp_margin − (p_P − p_LS)) / Δp_band + ½) · s((p_max − p_P) / Δp_band + ½)
//! dε/dt = (ε_cmd − ε) / τ
//! Q = ε · D_max · n_engine · i_pump − k_leak · (p_P − p_T)
//! s(x) = smooth clamp of x to [0, 1]
//! ```
//! Ports: delivery `P` (pressure p_P, flow Q out), load-sense `LS` (pressure p_LS, no flow).
//! State: displacement fraction ε (–, 0..1). Inputs: engine speed n (rad/s).
//! Parameters: maximum displacement `D_max` (m³/rad, default 45 cm³/rev), drive ratio
//! (–, default 1), margin `Δp_margin` (Pa, default 20 bar, 15–30 bar), compensator band
//! `Δp_band` (Pa, default 2 bar: the pressure change that takes the pump from zero to full
//! stroke), cut-off `p_max` (Pa, default 190 bar, 175–210 bar), response time `τ` (s, default
//! 0.03), case leakage `k_leak` (m³/(s·Pa), tractor.toml default 0). The band is what makes
//! the compensator a proportional controller: in steady state
//! p_P − p_LS = Δp_margin − Δp_band (ε − ½).
//!
//! Why the leakage: without it a pump at zero stroke cannot lower its own delivery pressure.
//! When the steering unit closed at a reversal, the pressure the compensator's lag had built
//! stayed trapped in the pump line (24–53 bar against a stand-by of ≈ 21 bar, for 0.4 s at
//! each reversal of the paper's sine, with no flow) and was discharged into P when the next
//! turn began. A real pump's case leakage, ≈ 3 % of
//! its full flow at its cut-off (0.015 L/min/bar: 2.8 of 94.5 L/min at 190 bar), brings the
//! line back to stand-by within ≈ 0.1 s (V / (B k) with the 100 cm³ line). It is off in the
//! shipped tractor: with it, the point symmetry of the sine's periodic loop went from 0.35 %
//! to 1.45 % of the peak (0.42 % at 0.005, 0.25 % at 0.05 L/min/bar), through the phase of
//! the pump line's ringing (±1.5 bar while steering, with or without leakage: a 30 ms swash
//! plate on a 2 bar band against a 100 cm³ line is lightly damped; the load line's ≈ 16 Hz
//! ringing reaches it through LS too), not through anything the leakage does by itself
//! (docs/vehicle.md).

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
    /// Case leakage per pressure over the case (tank) pressure (m³/(s·Pa)).
    pub leakage: f64,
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

    /// Delivered flow (m³/s) at displacement fraction `fraction`, engine speed (rad/s) and
    /// delivery pressure over the case `p_over_case` (Pa): the swept flow less the case
    /// leakage, negative when a destroked pump drains its line.
    pub fn flow<T: Real>(&self, fraction: T, engine_speed: f64, p_over_case: T) -> T {
        fraction * (self.max_displacement * engine_speed * self.drive_ratio)
            - p_over_case * self.leakage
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
        leakage: 0.015e-3 / 60.0 / 1e5,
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
        // 45 cm³/rev at 2100 rpm, full stroke: 94.5 L/min; less 0.015 L/min/bar × 190 bar of
        // case leakage: 91.65 L/min. Destroked at 100 bar: 1.5 L/min drawn from the line.
        let n = 2100.0 * std::f64::consts::PI / 30.0;
        let q: f64 = PUMP.flow(1.0, n, 0.0);
        assert!((q * 60_000.0 - 94.5).abs() < 1e-9, "{}", q * 60_000.0);
        let q: f64 = PUMP.flow(1.0, n, 190e5);
        assert!((q * 60_000.0 - 91.65).abs() < 1e-9, "{}", q * 60_000.0);
        let q: f64 = PUMP.flow(0.0, n, 100e5);
        assert!((q * 60_000.0 + 1.5).abs() < 1e-9, "{}", q * 60_000.0);
    }
}

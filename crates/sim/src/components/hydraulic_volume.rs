//! Hydraulic volume (node) with an effective bulk modulus of oil, walls and entrained air.
//!
//! ```text
//! dp/dt = B_eff(p) / V · (Σ Q_in − dV/dt)
//! 1/B_eff = 1/B_oil + 1/B_wall + (V_gas/V) / B_gas
//! V_gas/V = x_air · (p_atm / p_abs)^(1/n),   B_gas = n · p_abs,   p_abs = p + p_atm
//! ```
//! Port: one hydraulic port (pressure `p`, gauge, Pa; net inflow `Σ Q_in`, m³/s).
//! Parameters: volume `V` (m³, > 0), wall modulus `B_wall` (Pa, > 0; hoses 0.3–1 GPa, steel
//! bores effectively infinite), and from [`Fluid`]: `B_oil` (Pa, default 1.6 GPa), air fraction
//! at atmospheric pressure `x_air` (–, default 0.002, bounds [0, 0.1]), polytropic exponent `n`
//! (default 1.4). The absolute pressure is floored smoothly at 0.05 bar so that a cavitating
//! node stays finite.

use crate::real::{Real, c, softplus};

/// Atmospheric pressure (Pa): gauge pressures are relative to it.
pub const P_ATM: f64 = 1.013e5;

/// Oil properties shared by all volumes and restrictors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fluid {
    /// Density (kg/m³).
    pub density: f64,
    /// Kinematic viscosity (m²/s).
    pub viscosity: f64,
    /// Bulk modulus of the oil without air (Pa).
    pub bulk_modulus: f64,
    /// Volume fraction of undissolved air at atmospheric pressure (–).
    pub air_fraction: f64,
    /// Polytropic exponent of the air (–).
    pub polytropic: f64,
}

impl Fluid {
    /// Effective bulk modulus (Pa) at gauge pressure `p` in a container of wall modulus `wall`.
    #[inline]
    pub fn effective_bulk_modulus<T: Real>(&self, p: T, wall: f64) -> T {
        let mut inv = 1.0 / self.bulk_modulus + 1.0 / wall;
        let inv_t: T = if self.air_fraction > 0.0 {
            let p_abs = softplus(p + (P_ATM - 5e3), 1e3) + 5e3;
            let gas_fraction = (p_abs / P_ATM).powf(-1.0 / self.polytropic) * self.air_fraction;
            gas_fraction / (p_abs * self.polytropic) + inv
        } else {
            inv = inv.max(0.0);
            c(inv)
        };
        inv_t.recip()
    }
}

/// A node of constant volume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicVolume {
    /// Volume (m³).
    pub volume: f64,
    /// Wall (container) bulk modulus (Pa); `f64::INFINITY` for a rigid bore.
    pub wall_modulus: f64,
}

impl HydraulicVolume {
    /// Pressure rate (Pa/s) for a net inflow `q_in` (m³/s).
    #[inline]
    pub fn pressure_rate<T: Real>(&self, fluid: &Fluid, p: T, q_in: T) -> T {
        fluid.effective_bulk_modulus(p, self.wall_modulus) * q_in / self.volume
    }

    /// Capacitance `V / B_eff` (m³/Pa): fluid stored per unit pressure rise.
    pub fn capacitance(&self, fluid: &Fluid, p: f64) -> f64 {
        self.volume / fluid.effective_bulk_modulus(p, self.wall_modulus)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const OIL: Fluid = Fluid {
        density: 870.0,
        viscosity: 32e-6,
        bulk_modulus: 1.6e9,
        air_fraction: 0.0,
        polytropic: 1.4,
    };

    #[test]
    fn series_moduli_by_hand() {
        // 1/B = 1/1.6e9 + 1/0.4e9 = 3.125e-9 → B = 0.32 GPa; 10 cm³ fed 1 cm³/s:
        // dp/dt = 0.32e9 · 1e-6 / 1e-5 = 3.2e7 Pa/s (320 bar/s).
        let v = HydraulicVolume {
            volume: 1e-5,
            wall_modulus: 0.4e9,
        };
        let r: f64 = v.pressure_rate(&OIL, 50e5, 1e-6);
        assert!((r - 3.2e7).abs() < 1e-3, "{r}");
    }

    #[test]
    fn air_softens_at_low_pressure_by_hand() {
        // x_air = 1 %, n = 1.4, p = 0 gauge: gas term 0.01/(1.4·1.013e5) = 7.0517e-8 /Pa,
        // oil 6.25e-10 → B_eff = 1/(7.1137e-8) = 14.0574 MPa (the 0.05 bar floor is far away).
        let air = Fluid {
            air_fraction: 0.01,
            ..OIL
        };
        let b: f64 = air.effective_bulk_modulus(0.0, f64::INFINITY);
        assert!((b - 1.40574e7).abs() < 50.0, "{b}");
        // at 100 bar the air is compressed to 0.01·(1.013/101.013)^(1/1.4) = 3.7e-5 of V.
        let b100: f64 = air.effective_bulk_modulus(100e5, f64::INFINITY);
        let gas = 0.01 * (1.013e5 / 101.013e5f64).powf(1.0 / 1.4) / (1.4 * 101.013e5);
        assert!((b100 - 1.0 / (gas + 6.25e-10)).abs() < 1.0, "{b100}");
    }
}

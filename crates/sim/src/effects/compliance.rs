//! Hose and oil compliance: capacitance the node volumes of the model do not have (hose
//! swelling, a larger line volume, a pocket of free air), on the cylinder lines L and R and on
//! the supply P.
//!
//! ```text
//! C₀ = V / B_eff(p)                                   the node's own capacitance (model)
//! C_air = V_air · (p_atm / p_abs)^(1/n) / (n · p_abs)  free air, V_air at atmospheric pressure
//! dp/dt = (Σ Q_in) / (C₀ + C_x)   ⇔   scale = C₀ / (C₀ + C_x)
//! ```
//! with C_x = `lines` + C_air on L and R, C_x = `supply` on P; p_abs is floored smoothly at
//! 0.05 bar like the model's own air term, n is the oil's polytropic exponent.
//!
//! Parameters:
//! - `lines` (mm³/bar; default 0, bounds [0, 5000 mm³/bar], scale 50 mm³/bar): extra constant
//!   capacitance of each of L and R (a hose of volume V and modulus B adds V/B: 200 cm³ at
//!   0.5 GPa is 40 mm³/bar).
//! - `line_air` (cm³; default 0, bounds [0, 50 cm³], scale 1 cm³): free air in each of L and R,
//!   measured at atmospheric pressure.
//! - `supply` (mm³/bar; default 0, bounds [0, 5000 mm³/bar], scale 50 mm³/bar): extra
//!   capacitance on P.
//!
//! Signature: lost motion at the start of a stroke (ΔV = C Δp must be filled before the
//! pressure reaches the relief), a slower pressure rise, phase lag growing with frequency;
//! with air, much softer at low pressure.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::components::hydraulic_volume::P_ATM;
use crate::real::{Real, softplus};
use crate::units::Kind;

const MM3_PER_BAR: f64 = 1e-9 / 1e5;

/// Extra capacitance on L, R and P.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Compliance {
    /// Extra capacitance of each of L and R (m³/Pa).
    pub lines: f64,
    /// Free air in each of L and R at atmospheric pressure (m³).
    pub line_air: f64,
    /// Extra capacitance of P (m³/Pa).
    pub supply: f64,
}

impl Compliance {
    /// Capacitance (m³/Pa) of `v_air` m³ of free air (at atmospheric pressure) at gauge `p`.
    pub fn air_capacitance<T: Real>(v_air: f64, polytropic: f64, p: T) -> T {
        let p_abs = softplus(p + (P_ATM - 5e3), 1e3) + 5e3;
        (p_abs / P_ATM).powf(-1.0 / polytropic) / (p_abs * polytropic) * v_air
    }
}

impl CandidateEffect for Compliance {
    const NAME: &'static str = "compliance";
    const DESCRIPTION: &'static str =
        "extra hose/oil/air capacitance on L, R and P: lost motion at stroke start, phase lag";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "lines",
            unit: "mm³/bar",
            kind: Kind::Capacitance,
            lower: 0.0,
            upper: 5000.0 * MM3_PER_BAR,
            scale: 50.0 * MM3_PER_BAR,
            fitted: true,
            doc: "extra capacitance of each cylinder line L and R",
        },
        ParamSpec {
            name: "line_air",
            unit: "cm³",
            kind: Kind::Volume,
            lower: 0.0,
            upper: 50e-6,
            scale: 1e-6,
            fitted: true,
            doc: "free air in each of L and R, at atmospheric pressure",
        },
        ParamSpec {
            name: "supply",
            unit: "mm³/bar",
            kind: Kind::Capacitance,
            lower: 0.0,
            upper: 5000.0 * MM3_PER_BAR,
            scale: 50.0 * MM3_PER_BAR,
            fitted: true,
            doc: "extra capacitance of the supply line P",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.lines, self.line_air, self.supply][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.lines, &mut self.line_air, &mut self.supply][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        let m = inputs.model;
        let mut add = |node: usize, extra: T| {
            let v = &m.volumes[node];
            let c0 = m
                .fluid
                .effective_bulk_modulus(inputs.p[node], v.wall_modulus)
                .recip()
                * v.volume;
            out.pressure_rate_scale[node] *= c0 / (c0 + extra);
        };
        if self.lines != 0.0 || self.line_air != 0.0 {
            for node in [4, 5] {
                let mut extra = T::from(self.lines);
                if self.line_air != 0.0 {
                    extra +=
                        Self::air_capacitance(self.line_air, m.fluid.polytropic, inputs.p[node]);
                }
                add(node, extra);
            }
        }
        if self.supply != 0.0 {
            add(0, T::from(self.supply));
        }
    }
}

//! Pressure-dependent friction: radial hydraulic imbalance of spool and sleeve and the loads on
//! the cardan press the parts together, so friction grows with the load pressure.
//!
//! ```text
//! p_load = softplus(max_ε(p_L, p_R) − p_T, 0.1 bar)      max_ε(a, b) = b + softplus(a − b, 0.1 bar)
//! T_column      = μ_c  · p_load · tanh(ω_column / ω_ε)     (column against the housing)
//! T_spool_sleeve = μ_ss · p_load · tanh(ω_rel / ω_ε)        (spool against the sleeve)
//! ```
//! ω_ε = 0.01 rad/s, the Coulomb smoothing speed of the baseline friction. The smooth maximum
//! over-reads by at most 0.07 bar when p_L = p_R, which is negligible against any load.
//!
//! Parameters:
//! - `column` μ_c (N·m/bar; default 0, bounds [0, 0.05 N·m/bar], scale 1e-3 N·m/bar).
//! - `spool_sleeve` μ_ss (N·m/bar; default 0, bounds [0, 0.05 N·m/bar], scale 1e-3 N·m/bar).
//!
//! Signature: at constant speed the torque offset and the loop width grow with the load
//! pressure (relief setting), in both directions alike; the spool–sleeve part shows at
//! reversals, where the relative speed changes sign.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::real::{Real, softplus, tanh};
use crate::units::Kind;

/// Smoothing of the maximum and of the floor at tank pressure (Pa).
const P_EPS: f64 = 1e4;
/// Coulomb smoothing speed (rad/s).
const OMEGA_EPS: f64 = 0.01;
const PER_BAR: f64 = 1e-5;

/// Friction torque proportional to the load pressure.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PressureFriction {
    /// Column friction per load pressure μ_c (N·m/Pa).
    pub column: f64,
    /// Spool–sleeve friction per load pressure μ_ss (N·m/Pa).
    pub spool_sleeve: f64,
}

impl PressureFriction {
    /// The load pressure p_load above tank (Pa) seen by the friction.
    pub fn load_pressure<T: Real>(p_l: T, p_r: T, p_t: T) -> T {
        let max = p_r + softplus(p_l - p_r, P_EPS);
        softplus(max - p_t, P_EPS)
    }
}

impl CandidateEffect for PressureFriction {
    const NAME: &'static str = "pressure_friction";
    const DESCRIPTION: &'static str = "friction rising with the load pressure max(p_L, p_R): offset and loop width grow with pressure";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "column",
            unit: "N·m/bar",
            kind: Kind::TorquePerPressure,
            lower: 0.0,
            upper: 0.05 * PER_BAR,
            scale: 1e-3 * PER_BAR,
            fitted: true,
            doc: "column friction per bar of load pressure",
        },
        ParamSpec {
            name: "spool_sleeve",
            unit: "N·m/bar",
            kind: Kind::TorquePerPressure,
            lower: 0.0,
            upper: 0.05 * PER_BAR,
            scale: 1e-3 * PER_BAR,
            fitted: true,
            doc: "spool–sleeve friction per bar of load pressure",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.column, self.spool_sleeve][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.column, &mut self.spool_sleeve][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        if self.column == 0.0 && self.spool_sleeve == 0.0 {
            return;
        }
        let p = inputs.p;
        let (n_l, n_r) = (4, 5);
        let load = Self::load_pressure(p[n_l], p[n_r], p[crate::model::TANK]);
        if self.column != 0.0 {
            out.column_torque += load * tanh(inputs.column_speed / OMEGA_EPS) * self.column;
        }
        if self.spool_sleeve != 0.0 {
            out.spool_sleeve_torque += load * tanh(inputs.rate / OMEGA_EPS) * self.spool_sleeve;
        }
    }
}

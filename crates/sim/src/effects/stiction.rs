//! Stiction with a Stribeck dip: static friction above the Coulomb level that falls away once
//! the parts slide, on the column and between spool and sleeve.
//!
//! ```text
//! T = sqrt(2e) · ΔT_s · exp(−(ω/ω_St)²) · (ω/ω_St)
//! ```
//! added to the baseline friction law (which already has its own Coulomb and viscous parts);
//! it peaks at exactly ΔT_s at ω = ω_St/√2 and is < 1 % of it beyond ω = 3 ω_St.
//!
//! Parameters:
//! - `column` ΔT_s,c (N·m; default 0, bounds [0, 2 N·m], scale 0.1 N·m): extra breakaway
//!   torque of the column against the housing, on the column speed.
//! - `spool_sleeve` ΔT_s,ss (N·m; default 0, bounds [0, 2 N·m], scale 0.1 N·m): extra
//!   breakaway between spool and sleeve, on their relative speed.
//! - setting `stribeck_speed` ω_St (rad/s; default 0.05, bounds [1e-3, 2]; not fitted).
//!
//! Signature: a step of about twice the breakaway torque at each reversal, a dip of the
//! torque just after breakaway, stick-slip at 1 rpm (0.1 rad/s is near ω_St); no change at
//! steady high speed.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::real::Real;
use crate::units::Kind;

/// Extra breakaway torque decaying with speed (Stribeck).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stiction {
    /// Extra breakaway torque of the column ΔT_s,c (N·m).
    pub column: f64,
    /// Extra breakaway torque between spool and sleeve ΔT_s,ss (N·m).
    pub spool_sleeve: f64,
    /// Stribeck speed ω_St (rad/s).
    pub stribeck_speed: f64,
}

impl Default for Stiction {
    fn default() -> Self {
        Self {
            column: 0.0,
            spool_sleeve: 0.0,
            stribeck_speed: 0.05,
        }
    }
}

impl Stiction {
    /// The Stribeck hump for breakaway `t_s` (N·m) at speed `omega` (rad/s).
    pub fn hump<T: Real>(&self, t_s: f64, omega: T) -> T {
        let s = omega / self.stribeck_speed;
        (-(s * s)).exp() * s * ((2.0 * std::f64::consts::E).sqrt() * t_s)
    }
}

impl CandidateEffect for Stiction {
    const NAME: &'static str = "stiction";
    const DESCRIPTION: &'static str =
        "extra breakaway friction with a Stribeck dip: reversal steps, stick-slip at low speed";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "column",
            unit: "N·m",
            kind: Kind::Torque,
            lower: 0.0,
            upper: 2.0,
            scale: 0.1,
            fitted: true,
            doc: "extra breakaway torque of the column against the housing",
        },
        ParamSpec {
            name: "spool_sleeve",
            unit: "N·m",
            kind: Kind::Torque,
            lower: 0.0,
            upper: 2.0,
            scale: 0.1,
            fitted: true,
            doc: "extra breakaway torque between spool and sleeve",
        },
        ParamSpec {
            name: "stribeck_speed",
            unit: "rad/s",
            kind: Kind::AngularSpeed,
            lower: 1e-3,
            upper: 2.0,
            scale: 0.05,
            fitted: false,
            doc: "speed at which the stiction has decayed (peak at ω_St/√2)",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.column, self.spool_sleeve, self.stribeck_speed][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[
            &mut self.column,
            &mut self.spool_sleeve,
            &mut self.stribeck_speed,
        ][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        if self.column != 0.0 {
            out.column_torque += self.hump(self.column, inputs.column_speed);
        }
        if self.spool_sleeve != 0.0 {
            out.spool_sleeve_torque += self.hump(self.spool_sleeve, inputs.rate);
        }
    }
}

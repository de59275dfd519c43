//! Spring asymmetry and preload offset: the leaf-spring pack centres the valve about an angle
//! other than the hydraulic neutral, and is stiffer one way than the other.
//!
//! ```text
//! T_spring,new(Δθ) = T_spring(Δθ − θ₀) · (1 + r · tanh((Δθ − θ₀)/ε))
//! T_extra          = T_spring,new(Δθ) − T_spring(Δθ)          (spool–sleeve torque)
//! ```
//! `T_spring` is the model's leaf-spring table, Δθ = spool − sleeve, ε = 0.1° (the width of the
//! table's preload ramp, so the factor changes sign where the torque does).
//!
//! Parameters:
//! - `offset` θ₀ (deg; default 0, bounds ±5°, scale 1°): angle of the spring's zero. In the
//!   linear part of the characteristic it shifts the torque by −k·θ₀ in both directions, so the
//!   driver needs |T| + k·θ₀ steering one way and |T| − k·θ₀ the other.
//! - `stiffness_ratio` r (–; default 0, bounds ±0.5, scale 0.1): the spring is (1 + r) times the
//!   model's for Δθ > θ₀ and (1 − r) times for Δθ < θ₀.
//!
//! Signature: a direction-dependent step in the steering torque (clockwise ≠ anticlockwise),
//! the same at every speed and pressure for `offset`, growing with the valve deflection (so with
//! speed) for `stiffness_ratio`. Paper Table 2's CW − CCW split of 0.41–0.53 N·m is of this kind:
//! clockwise steering (Δθ < 0) needs more torque, i.e. θ₀ > 0 (≈ 0.25 N·m / k ≈ 1.7° at the
//! baseline's k = 0.15 N·m/°) or r < 0.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::real::{Real, tanh};
use crate::units::Kind;

const DEG: f64 = std::f64::consts::PI / 180.0;
/// Width of the sign change of the stiffness factor (rad).
const EPS: f64 = 0.1 * DEG;

/// Offset of the spring's zero and a direction-dependent stiffness.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SpringAsymmetry {
    /// Angle of the spring's zero θ₀ (rad).
    pub offset: f64,
    /// Relative stiffness difference r between the two directions (–).
    pub stiffness_ratio: f64,
}

impl CandidateEffect for SpringAsymmetry {
    const NAME: &'static str = "spring_asymmetry";
    const DESCRIPTION: &'static str =
        "leaf-spring zero offset and direction-dependent stiffness: a CW/CCW torque step";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "offset",
            unit: "deg",
            kind: Kind::Angle,
            lower: -5.0 * DEG,
            upper: 5.0 * DEG,
            scale: 1.0 * DEG,
            fitted: true,
            doc: "angle of the spring's zero against the hydraulic neutral",
        },
        ParamSpec {
            name: "stiffness_ratio",
            unit: "",
            kind: Kind::Ratio,
            lower: -0.5,
            upper: 0.5,
            scale: 0.1,
            fitted: true,
            doc: "spring is (1 + r)× stiffer for positive, (1 − r)× for negative deflection",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.offset, self.stiffness_ratio][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.offset, &mut self.stiffness_ratio][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        if self.offset == 0.0 && self.stiffness_ratio == 0.0 {
            return;
        }
        let spring = &inputs.model.spring;
        let shifted = inputs.delta - self.offset;
        let factor = tanh(shifted / EPS) * self.stiffness_ratio + 1.0;
        out.spool_sleeve_torque += spring.torque(shifted) * factor - spring.torque(inputs.delta);
    }
}

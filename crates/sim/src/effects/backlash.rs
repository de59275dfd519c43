//! Cardan / spline backlash between the orbit gear and the sleeve: the gear follows the sleeve
//! with a lag of half the play, on the side the transmitted torque presses the teeth against.
//!
//! ```text
//! lag   = (b/2) · tanh(Δθ / ε)          gear input angle = θ_sleeve − lag
//! d lag/dt = (b/2) · (1 − tanh²(Δθ/ε)) · ω_rel / ε
//! ```
//! Why the deflection Δθ = spool − sleeve and not the sleeve speed decides the side: the
//! cardan carries the torque that holds the sleeve back against the leaf spring, whose sign is
//! that of Δθ; the sleeve speed has the same sign while steering but the contact changes side
//! when the spring torque does. Using the state Δθ also makes the lag's time derivative known
//! (`cardan_lag_rate`), so the orbit chambers can see the gear's true speed.
//!
//! Parameters:
//! - `width` b (deg; default 0, bounds [0, 3°], scale 0.5°): the total angular play.
//! - setting `transition` ε (deg; default 0.1°, bounds [0.01°, 2°]; not fitted): deflection
//!   over which the teeth move from one flank to the other (the width of the spring preload
//!   ramp).
//!
//! Signature: a flat spot in the feedback at each reversal (0.2–1° of steering-wheel angle
//! where the sleeve moves without the gear, so the valve does not open), the same at every
//! speed and pressure; no change during steady steering.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::real::{Real, tanh};
use crate::units::Kind;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Angular play in the cardan drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backlash {
    /// Total play b (rad).
    pub width: f64,
    /// Deflection over which the contact changes flank ε (rad).
    pub transition: f64,
}

impl Default for Backlash {
    fn default() -> Self {
        Self {
            width: 0.0,
            transition: 0.1 * DEG,
        }
    }
}

impl CandidateEffect for Backlash {
    const NAME: &'static str = "backlash";
    const DESCRIPTION: &'static str = "cardan/spline play: the gear lags the sleeve by b/2, a flat spot in the feedback at reversal";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "width",
            unit: "deg",
            kind: Kind::Angle,
            lower: 0.0,
            upper: 3.0 * DEG,
            scale: 0.5 * DEG,
            fitted: true,
            doc: "total angular play between orbit gear and sleeve",
        },
        ParamSpec {
            name: "transition",
            unit: "deg",
            kind: Kind::Angle,
            lower: 0.01 * DEG,
            upper: 2.0 * DEG,
            scale: 0.1 * DEG,
            fitted: false,
            doc: "spool–sleeve deflection over which the contact changes flank",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.width, self.transition][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.width, &mut self.transition][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        if self.width == 0.0 {
            return;
        }
        let half = 0.5 * self.width;
        let s = tanh(inputs.delta / self.transition);
        out.cardan_lag += s * half;
        out.cardan_lag_rate += (-(s * s) + 1.0) * inputs.rate * (half / self.transition);
    }
}

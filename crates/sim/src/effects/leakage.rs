//! Internal leakage: laminar flow through the clearances of the spool lands and across the
//! gerotor, in parallel with the baseline's passages.
//!
//! ```text
//! Q_P→T   = G_PT · (p_P − p_T)        spool lands between supply and return
//! Q_L→R   = G_LR · (p_L − p_R)        spool lands between the cylinder ports
//! Q_LG→RG = G_g  · (p_LG − p_RG)      gerotor cross-port (and the same G_g between LG2 and RG2)
//! ```
//! Laminar gap flow, G = w h³ / (12 μ l) for a gap of width w, height h and length l, so every
//! G scales as 1/ν with temperature; the parameters are the values at the model's oil.
//!
//! Parameters (L/min/bar; default 0, bounds [0, 1 L/min/bar], scale 0.01 L/min/bar):
//! - `spool_pt` G_PT, `spool_lr` G_LR, `gerotor` G_g.
//!
//! Signature: flow that is not metered. Across the gerotor it bypasses the meter, so the valve
//! must open further for the same speed (torque rising with pressure); P→T raises the supply
//! flow the pump must give at a given load (∝ Δp); L↔R gives less wheel travel per
//! steering-wheel turn as pressure rises and creep under side load.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::model::TANK;
use crate::real::Real;
use crate::units::Kind;

const LPM_PER_BAR: f64 = 1e-3 / 60.0 / 1e5;

/// Laminar internal leaks.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Leakage {
    /// Conductance P→T (m³/(s·Pa)).
    pub spool_pt: f64,
    /// Conductance L↔R (m³/(s·Pa)).
    pub spool_lr: f64,
    /// Conductance LG↔RG and LG2↔RG2 (m³/(s·Pa)).
    pub gerotor: f64,
}

const fn spec(name: &'static str, doc: &'static str) -> ParamSpec {
    ParamSpec {
        name,
        unit: "L/min/bar",
        kind: Kind::FlowGain,
        lower: 0.0,
        upper: LPM_PER_BAR,
        scale: 0.01 * LPM_PER_BAR,
        fitted: true,
        doc,
    }
}

impl CandidateEffect for Leakage {
    const NAME: &'static str = "leakage";
    const DESCRIPTION: &'static str =
        "laminar internal leakage P→T, L↔R (spool lands) and LG↔RG (gerotor), ∝ Δp/μ";
    const PARAMETERS: &'static [ParamSpec] = &[
        spec(
            "spool_pt",
            "laminar conductance of the spool lands from P to T",
        ),
        spec(
            "spool_lr",
            "laminar conductance of the spool lands between L and R",
        ),
        spec(
            "gerotor",
            "laminar cross-port conductance of each gerotor set (LG↔RG, LG2↔RG2)",
        ),
    ];

    fn get(&self, index: usize) -> f64 {
        [self.spool_pt, self.spool_lr, self.gerotor][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.spool_pt, &mut self.spool_lr, &mut self.gerotor][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        let p = inputs.p;
        // node indices of crate::model::NODES: P, LS, LG, RG, L, R, LG2, RG2
        let mut leak = |a: usize, b: usize, g: f64| {
            if g != 0.0 {
                let q = (p[a] - p[b]) * g;
                out.flow_into[a] -= q;
                out.flow_into[b] += q;
            }
        };
        leak(0, TANK, self.spool_pt);
        leak(4, 5, self.spool_lr);
        leak(2, 3, self.gerotor);
        leak(6, 7, self.gerotor);
    }
}

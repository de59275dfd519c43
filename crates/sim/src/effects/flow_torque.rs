//! Flow (jet) torque on the spool: the momentum of the oil jets through the metering passages
//! pushes on their edges, tending to close each opening.
//!
//! ```text
//! F_k = ρ Q_k² / A_k · cos θ_jet   (= 2 Cq² A_k Δp_k cos θ_jet)
//! T   = r · Σ_k o_k · ρ Q_k² / A_k        r = lever × cos θ_jet
//! ```
//! over every passage k of the valve table, with Q_k from the model's orifice law at the
//! table's A_k(Δθ), D_h,k(Δθ) and the node pressures; o_k = +1 if passage k opens towards
//! positive Δθ (A_k(+15°) > A_k(−15°)), −1 if towards negative, 0 if symmetric. The torque acts
//! between spool and sleeve in the spring's sign convention, so a passage opening with
//! positive Δθ pushes back towards neutral.
//!
//! Parameters:
//! - `lever` r (mm; default 0, bounds [0, 20 mm], scale 1 mm): effective radius of the jet
//!   forces times the cosine of the jet angle (≈ 12 mm × cos 69° ≈ 4 mm for a sharp edge).
//!
//! Signature: looks like a stiffer spring at high flow: the torque grows with Q·sqrt(Δp) of
//! the metering passages, so with speed (flow) and with the pressure drop across the valve, in
//! both directions alike.

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::model::node_index;
use crate::real::{Real, c};
use crate::units::Kind;

/// Jet-force torque of the metering passages.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlowTorque {
    /// Effective lever r = radius × cos θ_jet (m).
    pub lever: f64,
}

impl FlowTorque {
    /// Σ_k o_k ρ Q_k²/A_k (N): the net closing jet force of the valve, before the lever.
    pub fn jet_force<T: Real>(inputs: &EffectInputs<T>) -> T {
        let m = inputs.model;
        let vt = &m.valve_table;
        let table = &vt.table;
        let x = table.x();
        let ends = (table.locate(x[0]), table.locate(x[x.len() - 1]));
        let loc = table.locate(inputs.delta);
        let mut force = c::<T>(0.0);
        for pass in &vt.passages {
            let (Some(a), Some(b)) = (node_index(&pass.from), node_index(&pass.to)) else {
                continue;
            };
            let open_neg: f64 = table.at(pass.area_col, &ends.0);
            let open_pos: f64 = table.at(pass.area_col, &ends.1);
            let orientation = if open_pos > open_neg {
                1.0
            } else if open_pos < open_neg {
                -1.0
            } else {
                continue;
            };
            let area = table.at(pass.area_col, &loc);
            if area.re() <= 0.0 {
                continue;
            }
            let dh = table.at(pass.dh_col, &loc);
            let q = m
                .orifice
                .flow(&m.fluid, area, dh, inputs.p[a] - inputs.p[b]);
            force += q * q / area * (orientation * m.fluid.density);
        }
        force
    }
}

impl CandidateEffect for FlowTorque {
    const NAME: &'static str = "flow_torque";
    const DESCRIPTION: &'static str =
        "jet-force torque of the metering passages, r·Σ ρQ²/A: a stiffer spring at high flow";
    const PARAMETERS: &'static [ParamSpec] = &[ParamSpec {
        name: "lever",
        unit: "mm",
        kind: Kind::Length,
        lower: 0.0,
        upper: 0.02,
        scale: 1e-3,
        fitted: true,
        doc: "effective lever of the jet forces (radius × cos of the jet angle)",
    }];

    fn get(&self, index: usize) -> f64 {
        [self.lever][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.lever][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        if self.lever == 0.0 {
            return;
        }
        out.spool_sleeve_torque += Self::jet_force(inputs) * self.lever;
    }
}

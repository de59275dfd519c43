//! Viscous (Couette) drag in the annular clearances, proportional to the oil's viscosity.
//!
//! ```text
//! T = μ · G · ω,    μ = ρ ν (dynamic viscosity of the model's oil),   G = 2π r³ L / h
//! ```
//! for a journal of radius r, length L and radial clearance h (laminar shear across the gap).
//! Written with the geometry factor G so that a colder (more viscous) oil raises the drag
//! through the model's `oil.viscosity` alone. Example: r = 16 mm, L = 50 mm, h = 10 µm gives
//! G = 0.129 m³ and, with VG32 at 45 °C (μ = 0.028 Pa·s), 0.0036 N·m·s/rad.
//!
//! Parameters:
//! - `column` G_c (m³; default 0, bounds [0, 20 m³], scale 0.2 m³): clearances turning at the
//!   column speed (spool journals, column bearing) against the housing.
//! - `spool_sleeve` G_ss (m³; default 0, bounds [0, 20 m³], scale 0.2 m³): the spool–sleeve
//!   clearance, on their relative speed.
//!
//! Signature: a torque term linear in the steering speed, the same in both directions and at
//! every pressure, larger with cold oil (∝ ν).

use super::{CandidateEffect, EffectInputs, EffectOutputs, ParamSpec};
use crate::real::Real;
use crate::units::Kind;

/// Laminar clearance drag.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ViscousDrag {
    /// Geometry factor 2π r³ L / h of the column's clearances G_c (m³).
    pub column: f64,
    /// Geometry factor of the spool–sleeve clearance G_ss (m³).
    pub spool_sleeve: f64,
}

impl CandidateEffect for ViscousDrag {
    const NAME: &'static str = "viscous_drag";
    const DESCRIPTION: &'static str = "laminar drag in the clearances, μ·(2πr³L/h)·ω: torque linear in speed, larger with cold oil";
    const PARAMETERS: &'static [ParamSpec] = &[
        ParamSpec {
            name: "column",
            unit: "m³",
            kind: Kind::Volume,
            lower: 0.0,
            upper: 20.0,
            scale: 0.2,
            fitted: true,
            doc: "geometry factor 2π r³ L / h of the clearances turning with the column",
        },
        ParamSpec {
            name: "spool_sleeve",
            unit: "m³",
            kind: Kind::Volume,
            lower: 0.0,
            upper: 20.0,
            scale: 0.2,
            fitted: true,
            doc: "geometry factor 2π r³ L / h of the spool–sleeve clearance",
        },
    ];

    fn get(&self, index: usize) -> f64 {
        [self.column, self.spool_sleeve][index]
    }

    fn set(&mut self, index: usize, value: f64) {
        *[&mut self.column, &mut self.spool_sleeve][index] = value;
    }

    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        let fluid = &inputs.model.fluid;
        let mu = fluid.density * fluid.viscosity;
        if self.column != 0.0 {
            out.column_torque += inputs.column_speed * (mu * self.column);
        }
        if self.spool_sleeve != 0.0 {
            out.spool_sleeve_torque += inputs.rate * (mu * self.spool_sleeve);
        }
    }
}

//! Candidate physical effects that a simple model misses (physics.md section 4): each a
//! switchable part of the model with its own parameters, off by default.
//!
//! The rig and tractor right-hand side ([`crate::system::System::rhs`]) calls
//! [`Effects::apply`] once per evaluation with the instantaneous mechanical and hydraulic
//! state and adds what the effects return: torques, extra flows between nodes, a lag of the
//! cardan input, and a scale of each node's pressure rate (extra compliance). Everything is
//! generic over the scalar so the dual-number Jacobian covers the effects with no extra code.

use crate::model::{Model, TANK};
use crate::real::{Real, c};

/// What an effect may read (SI; angles in rad, pressures in Pa absolute like the nodes).
#[derive(Debug, Clone, Copy)]
pub struct EffectInputs<'a, T> {
    /// Time (s).
    pub t: f64,
    /// Spool minus sleeve angle (rad).
    pub delta: T,
    /// Spool minus sleeve speed (rad/s).
    pub rate: T,
    /// Column (wheel + spool) speed (rad/s).
    pub column_speed: T,
    /// Sleeve angle (rad).
    pub sleeve_angle: T,
    /// Sleeve speed (rad/s).
    pub sleeve_speed: T,
    /// Node pressures in [`crate::model::NODES`] order, tank last (Pa).
    pub p: &'a [T; TANK + 1],
    /// The model (tables, volumes, orifice law, fluid).
    pub model: &'a Model,
}

/// What the effects add to the baseline equations.
#[derive(Debug, Clone, Copy)]
pub struct EffectOutputs<T> {
    /// Torque between spool and sleeve (N·m), same sign convention as the leaf spring: it is
    /// subtracted from the column's balance and added to the sleeve's.
    pub spool_sleeve_torque: T,
    /// Extra resisting torque on the column (N·m), subtracted like the column friction.
    pub column_torque: T,
    /// Extra resisting torque on the sleeve (N·m), subtracted like the sleeve friction.
    pub sleeve_torque: T,
    /// Extra flow into each node (m³/s), tank last; a leak from a to b adds −q at a, +q at b.
    pub flow_into: [T; TANK + 1],
    /// Angle subtracted from the sleeve angle before the cardan (rad): backlash lag.
    pub cardan_lag: T,
    /// Factor on each node's pressure rate (1 = baseline; < 1 = extra compliance).
    pub pressure_rate_scale: [T; TANK],
}

impl<T: Real> Default for EffectOutputs<T> {
    fn default() -> Self {
        Self {
            spool_sleeve_torque: c(0.0),
            column_torque: c(0.0),
            sleeve_torque: c(0.0),
            flow_into: [c(0.0); TANK + 1],
            cardan_lag: c(0.0),
            pressure_rate_scale: [c(1.0); TANK],
        }
    }
}

/// The switched-on effects of a model (none by default).
#[derive(Debug, Clone, Default)]
pub struct Effects {}

impl Effects {
    /// True when no effect is on (the baseline model).
    pub fn is_empty(&self) -> bool {
        true
    }

    /// Add every switched-on effect's contribution to `out`.
    pub fn apply<T: Real>(&self, _inputs: &EffectInputs<T>, _out: &mut EffectOutputs<T>) {}
}

//! Tank: a node held at constant pressure (gauge, Pa; default 0 bar), the sink of every
//! return, relief and spill flow and the source of the anti-cavitation check valves.
//! Port: one hydraulic port. Parameter: pressure `p_T` (Pa, default 0, bounds 0–10 bar).

/// Constant-pressure reservoir.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tank {
    /// Pressure (Pa, gauge).
    pub pressure: f64,
}

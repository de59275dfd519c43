//! Lumped-parameter dynamic model of a hydrostatic steering unit (rotary valve, spool and
//! sleeve, orbit motors) on its test rig, integrated with a stiff BDF solver.
#![warn(missing_docs)]

pub mod calibration;
pub mod components;
pub mod effects;
pub mod error;
pub mod measurement;
pub mod model;
pub mod orbit_table;
pub mod output;
pub mod profile;
pub mod real;
pub mod reference_solver;
pub mod rig;
pub mod solver;
pub mod staleness;
pub mod study;
pub mod synthetic;
pub mod system;
pub mod table;
pub mod units;
pub mod valve_table;
pub mod vehicle;

pub use error::SimError;

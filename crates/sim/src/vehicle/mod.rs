//! The tractor around the steering unit (issue 6): load-sensing supply (pump and priority
//! valve), two differential cylinders on an Ackermann linkage with king-pin friction and end
//! stops, a single-track vehicle with the aligning moment, manoeuvre files and the metrics of
//! a torque–angle loop. [`load::TractorLoad`] is the piece the system RHS calls; docs/vehicle.md
//! gives the conventions and the integration plan.

pub mod ackermann;
pub mod config;

pub mod cylinder;
pub mod end_stop;
pub mod load;
pub mod loop_metrics;
pub mod ls_pump;
pub mod manoeuvre;
pub mod priority_valve;
pub mod run;
pub mod single_track;

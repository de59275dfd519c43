//! The rotary valve: the parametric reference valve and the flow areas between spool and
//! sleeve.
//!
//! * [`params`], [`synth`], [`tube_mesher`]: the reference valve's parameter file and the
//!   generator of its spool and sleeve meshes and manifest.
//! * [`manifest`]: what `flowareas mesh` reads besides the meshes (unit, axis, interface
//!   radius, port bands).
//! * [`part`]: a mesh read into the valve frame and checked (closed, round about the axis, in
//!   the declared unit, not interpenetrating).
//! * [`openings`]: slicing at the interface cylinder into unrolled polygons.
//! * [`flow_area`]: overlaps at each relative angle, parallel and series combination.
//! * [`table`]: the sweep into `areas/rotary_valve.csv` and its metadata.
//! * [`units`]: "17.5 mm", "1.5 deg".

pub mod flow_area;
pub mod manifest;
pub mod openings;
pub mod params;
pub mod part;
pub mod synth;
pub mod table;
pub mod tube_mesher;
pub mod units;

pub use flow_area::Passage;
pub use manifest::Manifest;
pub use params::ValveParams;
pub use synth::{MANIFEST_FILE, SynthOptions, reference_valve, write_reference_valve};
pub use table::{FlowTable, SweepOptions, flow_table, write_table};

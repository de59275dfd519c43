//! The orbit motor: the parametric reference gerotor and its chamber volumes and commutation
//! areas.
//!
//! * [`params`]: the `[gerotor]` parameter file of the reference geroler;
//! * [`profile`]: its closed-form geometry (conjugate rotor, stator, exact chamber area and
//!   the closed-form displacement);
//! * [`synth`]: its meshes and manifest;
//! * [`manifest`]: what a gear set's manifest declares (unit, teeth, axes, commutation meshes);
//! * [`slice`](mod@slice): cutting a mesh with a plane into outlines;
//! * [`chambers`]: chamber areas from the rotor and stator outlines at any gear angle;
//! * [`commutation`]: IN/OUT overlap areas and wetted perimeters at any gear angle;
//! * [`pipeline`]: from files to the table and its metadata;
//! * [`table`]: the sweep over a revolution, its summary and the CSV writer;
//! * [`units`]: values with units in configuration files.
//!
//! Everything inside is SI; the tables are written in mm, mm², mm³. See `docs/gerotor.md`.

pub mod chambers;
pub mod commutation;
pub mod manifest;
pub mod params;
pub mod pipeline;
pub mod profile;
pub mod slice;
pub mod synth;
pub mod table;
pub mod units;

pub use chambers::{ChamberState, GerotorSection};
pub use commutation::{Commutation, Opening};
pub use manifest::GerotorManifest;
pub use params::GerotorParams;
pub use profile::ReferenceGerotor;
pub use table::{OrbitSummary, OrbitTable};

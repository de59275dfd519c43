//! Geometry of hydrostatic steering units, computed from meshes.
//!
//! * [`mesh`]: reading STL (binary and ASCII) and OBJ files into one indexed triangle mesh,
//!   with errors that name the file and the place that is wrong; writing them back.
//! * [`output`]: tables and metadata written atomically (temporary file, then rename), and
//!   the content hashes that let the simulator tell a stale table.
//! * [`valve`]: the parametric reference rotary valve and the flow areas of a spool and a
//!   sleeve at every relative angle.
//! * [`gerotor`]: the parametric reference orbit motor and the chamber volumes and
//!   commutation areas of a rotor and a stator.
#![warn(missing_docs)]

pub mod csv_lines;
pub mod error;
mod fast_hash;
pub mod gerotor;
pub mod mesh;
pub mod output;
pub mod polygon;
pub mod scan;
pub mod units;
pub mod valve;

pub use error::GeometryError;
pub use mesh::Mesh;

//! Scanned meshes made first-class: axis fitting, noise-tolerant openings, mesh health,
//! scan-like test meshes and the picture of the unrolled interface.
//!
//! * [`check`]: the mesh-health check behind `flowareas check`, with its verdict.
//! * [`cylinder_fit`]: robust cylinder fit of one surface (spool lands, sleeve bore).
//! * [`valve_frame`]: the valve frame fitted from both parts, coaxiality and interpenetration
//!   checks, and the noise band.
//! * [`interface_outline`]: snapping the interface onto its cylinder, and the opening
//!   outlines on a slicing cylinder, with the places where they are ambiguous.
//! * [`rim_fit`]: in-plane denoising of opening outlines by line and arc primitives.
//! * [`health`]: the mesh-health report (size, unit, holes, non-manifold edges, duplicates,
//!   degenerate triangles, self-intersections).
//! * [`remesh`]: isotropic, feature-preserving remeshing (the density of the scan-like meshes).
//! * [`scanlike`]: scan-like versions of clean meshes (density, noise, holes, rigid motion).
//! * [`grid_tube`]: a valve-like tube on a (θ, z) grid with closed-form opening areas.
//! * [`unrolled`]: SVG picture of the unrolled interface with the openings found.
//! * [`prng`]: the deterministic generator behind the scan-like meshes.

pub mod check;
pub mod cylinder_fit;
pub mod grid_tube;
pub mod health;
pub mod interface_outline;
pub mod prng;
pub mod remesh;
pub mod rim_fit;
pub mod scanlike;
pub mod unrolled;
pub mod valve_frame;
mod vec3;

pub use cylinder_fit::{CylinderFit, FitHint, Surface, fit_cylinder};
pub use interface_outline::{InterfaceOutline, interface_outline, snap_to_interface};
pub use scanlike::{PunchedHole, RigidMotion, ScanLikeOptions, scan_like};
pub use valve_frame::{
    FittedFrame, FrameHint, fit_valve_frame, recommended_band, snapped_pair_in_frame,
    valve_frame_from_fits,
};

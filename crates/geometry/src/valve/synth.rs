//! The parametric reference valve: spool and sleeve meshes and their manifest, from a
//! [`ValveParams`] file.
//!
//! The spool is a tube (bore = tank) with axial grooves cut into its surface and tank holes
//! and slots through to its bore; the sleeve is a tube with circular holes through its wall,
//! each opening into one housing groove (port band). Both are meshed by
//! [`tube_mesh`](super::tube_mesher::tube_mesh) in millimetres, axis = z through the origin.

use super::manifest::Manifest;
use super::params::ValveParams;
use super::tube_mesher::{Cut, Depth, Footprint, TubeSpec, tube_mesh_named};
use super::units::length_unit;
use crate::error::Result;
use crate::mesh::{Mesh, write_obj, write_stl};
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

/// How finely to mesh and what to write.
#[derive(Debug, Clone, Default)]
pub struct SynthOptions {
    /// Override of the parameter file's chord error, metres.
    pub chord_error: Option<f64>,
    /// Refine (more meridians) until each part has at least this many triangles.
    pub min_triangles: Option<usize>,
    /// Also write OBJ files (binary STL is always written).
    pub write_obj: bool,
    /// Largest vertex spacing along the straight axial sides of grooves and slots, metres
    /// (`None`: corners only, as a CAD export). Scan-like test meshes set it, so that every
    /// opening rim is sampled about as densely as a scan samples it.
    pub rim_spacing: Option<f64>,
}

/// The generated parts, coordinates in millimetres.
#[derive(Debug, Clone)]
pub struct ReferenceValve {
    /// The spool mesh.
    pub spool: Mesh,
    /// The sleeve mesh.
    pub sleeve: Mesh,
    /// Its manifest (unit mm, axis z).
    pub manifest: Manifest,
}

fn sector_angle(p: &ValveParams, k: usize, local: f64) -> f64 {
    (k as f64 + 0.5) * TAU / p.sectors as f64 + local
}

/// Cuts of one part, each with the parameter file entry it comes from.
#[derive(Default)]
struct Cuts {
    cuts: Vec<Cut>,
    /// e.g. `spool.groove[2] ("C P-LG") in sector 1 of 4`.
    entries: Vec<String>,
}

impl Cuts {
    fn push(&mut self, cut: Cut, entry: String, label: &str, k: usize, sectors: usize) {
        let label = if label.is_empty() {
            String::new()
        } else {
            format!(" ({label:?})")
        };
        self.cuts.push(cut);
        self.entries
            .push(format!("{entry}{label} in sector {} of {sectors}", k + 1));
    }
}

/// The spool's and the sleeve's cuts, all sectors.
fn cuts(p: &ValveParams) -> (Cuts, Cuts) {
    let r_s = p.spool_radius();
    let mut spool = Cuts::default();
    let mut sleeve = Cuts::default();
    let n = p.sectors;
    for k in 0..p.sectors {
        for (i, g) in p.grooves.iter().enumerate() {
            spool.push(
                Cut {
                    footprint: Footprint::Rect {
                        theta0: sector_angle(p, k, g.angle_min),
                        theta1: sector_angle(p, k, g.angle_max),
                        z0: g.z_min,
                        z1: g.z_max,
                    },
                    depth: Depth::Groove {
                        bottom_radius: r_s - g.depth,
                    },
                },
                format!("spool.groove[{i}]"),
                &g.name,
                k,
                n,
            );
        }
        for (i, s) in p.tank_slots.iter().enumerate() {
            spool.push(
                Cut {
                    footprint: Footprint::Rect {
                        theta0: sector_angle(p, k, s.angle_min),
                        theta1: sector_angle(p, k, s.angle_max),
                        z0: s.z_min,
                        z1: s.z_max,
                    },
                    depth: Depth::Through,
                },
                format!("spool.tank_slot[{i}]"),
                &s.name,
                k,
                n,
            );
        }
        for (i, h) in p.tank_holes.iter().enumerate() {
            spool.push(
                Cut {
                    footprint: Footprint::Circle {
                        theta: sector_angle(p, k, h.angle),
                        z: h.z,
                        radius: h.diameter / 2.0,
                    },
                    depth: Depth::Through,
                },
                format!("spool.tank_hole[{i}]"),
                "",
                k,
                n,
            );
        }
        for (i, h) in p.sleeve_holes.iter().enumerate() {
            sleeve.push(
                Cut {
                    footprint: Footprint::Circle {
                        theta: sector_angle(p, k, h.angle),
                        z: h.z,
                        radius: h.diameter / 2.0,
                    },
                    depth: Depth::Through,
                },
                format!("sleeve.hole[{i}]"),
                &format!("port {}", h.port),
                k,
                n,
            );
        }
    }
    (spool, sleeve)
}

/// Generate the reference valve.
pub fn reference_valve(p: &ValveParams, opts: &SynthOptions) -> Result<ReferenceValve> {
    let chord_error = opts.chord_error.unwrap_or(p.chord_error);
    let (spool_cuts, sleeve_cuts) = cuts(p);
    let spool_spec = TubeSpec {
        r_in: p.spool_bore_radius,
        r_out: p.spool_radius(),
        z0: p.spool_z.0,
        z1: p.spool_z.1,
        r_ref: p.interface_radius,
        chord_error,
        min_meridians: 0,
        rim_spacing: opts.rim_spacing.unwrap_or(0.0),
    };
    let sleeve_spec = TubeSpec {
        r_in: p.interface_radius,
        r_out: p.sleeve_outer_radius,
        z0: p.sleeve_z.0,
        z1: p.sleeve_z.1,
        r_ref: p.interface_radius,
        chord_error,
        min_meridians: 0,
        rim_spacing: opts.rim_spacing.unwrap_or(0.0),
    };
    let build = |spec: &TubeSpec, named: &Cuts| -> Result<Mesh> {
        let (cuts, entries) = (&named.cuts[..], &named.entries);
        let name = |k: usize| entries[k].clone();
        let mut spec = spec.clone();
        let mut m = tube_mesh_named(&spec, cuts, &name)?;
        if let Some(target) = opts.min_triangles {
            // Triangles grow about linearly with the meridians: scale, then top up.
            while m.triangle_count() < target {
                let meridians = super::tube_mesher::uniform_meridians(spec.r_out, spec.chord_error)
                    .max(spec.min_meridians);
                let factor = target as f64 / m.triangle_count() as f64;
                spec.min_meridians =
                    ((meridians as f64 * factor * 1.02).ceil() as usize).max(meridians + 1);
                m = tube_mesh_named(&spec, cuts, &name)?;
            }
        }
        m.transform(|v| [v[0] * 1e3, v[1] * 1e3, v[2] * 1e3]);
        Ok(m)
    };
    let spool = build(&spool_spec, &spool_cuts)?;
    let sleeve = build(&sleeve_spec, &sleeve_cuts)?;
    let manifest = Manifest {
        unit: length_unit("mm").expect("mm"),
        interface_radius: p.interface_radius,
        slice_depth: p.slice_depth,
        origin: [0.0; 3],
        direction: [0.0, 0.0, 1.0],
        reference: [1.0, 0.0, 0.0],
        ports: p.ports.clone(),
        description: p.description.clone(),
        fit_axis: false,
        zero: None,
    };
    Ok(ReferenceValve {
        spool,
        sleeve,
        manifest,
    })
}

/// File name of the manifest written beside the meshes (and looked for there by default).
pub const MANIFEST_FILE: &str = "valve.manifest.toml";

/// Write `spool.stl`, `sleeve.stl` (binary), optionally `spool.obj`, `sleeve.obj`, and
/// [`MANIFEST_FILE`] into `out`; returns the paths written.
pub fn write_reference_valve(
    v: &ReferenceValve,
    out: &Path,
    opts: &SynthOptions,
) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (name, mesh) in [("spool", &v.spool), ("sleeve", &v.sleeve)] {
        let p = out.join(format!("{name}.stl"));
        write_stl(&p, mesh)?;
        written.push(p);
        if opts.write_obj {
            let p = out.join(format!("{name}.obj"));
            write_obj(&p, mesh)?;
            written.push(p);
        }
    }
    let p = out.join(MANIFEST_FILE);
    crate::output::write_bytes_atomic(&p, v.manifest.to_toml().as_bytes())?;
    written.push(p);
    Ok(written)
}

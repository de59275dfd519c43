//! A spool or sleeve read from its mesh file, put in the valve frame (metres, axis = z) and
//! checked: closed where it matters, round about the declared axis, in the declared unit,
//! and not interpenetrating its partner.

use super::manifest::Manifest;
use crate::error::{GeometryError, Result};
use crate::mesh::{Mesh, read_mesh};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Which part a mesh is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The inner, rotating part with grooves and tank drillings to its bore.
    Spool,
    /// The outer part with holes through its wall into the housing grooves.
    Sleeve,
}

impl Role {
    /// "spool" or "sleeve".
    pub fn name(self) -> &'static str {
        match self {
            Role::Spool => "spool",
            Role::Sleeve => "sleeve",
        }
    }
}

/// A part in the valve frame.
#[derive(Debug, Clone)]
pub struct Part {
    /// Spool or sleeve.
    pub role: Role,
    /// The file it came from.
    pub path: PathBuf,
    /// The mesh, valve frame, metres.
    pub mesh: Mesh,
    /// Smallest and largest vertex distance from the axis, metres.
    pub radius_range: (f64, f64),
    /// Axial extent, metres.
    pub z_range: (f64, f64),
    /// SHA-256 of the file's bytes as they were read (lower-case hex).
    pub sha256: String,
}

/// Read a mesh file once: hash its bytes chunk by chunk as they arrive (each chunk still in
/// cache), then parse the same bytes, so the table's metadata names exactly the content it
/// was computed from without a second pass over the file in memory.
pub fn read_and_hash(path: &Path) -> Result<(Mesh, String)> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let parse: fn(&Path, &[u8]) -> Result<Mesh> = match ext.as_deref() {
        Some("stl") => crate::mesh::parse_stl,
        Some("obj") => crate::mesh::parse_obj,
        // Any other extension: the general reader (and its message when it refuses).
        _ => {
            let mesh = read_mesh(path)?;
            return Ok((mesh, crate::output::sha256_file(path)?));
        }
    };
    let (bytes, hash) = read_hashing(path)?;
    Ok((parse(path, &bytes)?, hash))
}

/// The whole file and the lower-case hex SHA-256 of its bytes, hashed while reading.
fn read_hashing(path: &Path) -> Result<(Vec<u8>, String)> {
    use sha2::{Digest, Sha256};
    use std::io::Read;
    let err = |e: std::io::Error| GeometryError::io(path, "reading", e);
    let mut file = std::fs::File::open(path).map_err(err)?;
    let size = file.metadata().map(|m| m.len() as usize).unwrap_or(0);
    // One byte more than the size, so a file that has not grown is read with no reallocation.
    let mut bytes = Vec::with_capacity(size + 1);
    let mut hasher = Sha256::new();
    const CHUNK: usize = 4 << 20;
    loop {
        let start = bytes.len();
        let n = (&mut file)
            .take(CHUNK as u64)
            .read_to_end(&mut bytes)
            .map_err(err)?;
        if n == 0 {
            break;
        }
        hasher.update(&bytes[start..]);
    }
    let hex = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>();
    Ok((bytes, hex))
}

fn mm(m: f64) -> String {
    format!("{:.4} mm", m * 1e3)
}

impl Part {
    /// Read `path`, move it into the valve frame of `manifest` and check it on its own, as
    /// sliced at the manifest's interface radius ± slice depth. Warnings (a gap that cuts no
    /// opening's outline) are pushed to `warnings`.
    pub fn read(
        path: &Path,
        role: Role,
        manifest: &Manifest,
        warnings: &mut Vec<String>,
    ) -> Result<Part> {
        let (mut mesh, sha256) = read_and_hash(path)?;
        let to_frame = manifest.to_valve_frame();
        mesh.vertices.par_iter_mut().for_each(|v| *v = to_frame(*v));
        let slice_radius = match role {
            Role::Spool => manifest.interface_radius - manifest.slice_depth,
            Role::Sleeve => manifest.interface_radius + manifest.slice_depth,
        };
        Part::in_frame(path, role, mesh, sha256, manifest, slice_radius, warnings)
    }

    /// Check a part already moved into the valve frame (metres, axis = z) on its own:
    /// round about the axis, in the declared unit, closed where the cylinder of radius
    /// `slice_radius` (metres) cuts it, which is where its openings' outlines are taken.
    pub fn in_frame(
        path: &Path,
        role: Role,
        mesh: Mesh,
        sha256: String,
        manifest: &Manifest,
        slice_radius: f64,
        warnings: &mut Vec<String>,
    ) -> Result<Part> {
        let (lo, hi) = mesh
            .bounding_box()
            .ok_or_else(|| GeometryError::EmptyMesh { path: path.into() })?;
        let (rmin, rmax) = mesh
            .vertices
            .par_iter()
            .map(|v| {
                let r = (v[0] * v[0] + v[1] * v[1]).sqrt();
                (r, r)
            })
            .reduce(|| (f64::INFINITY, 0.0), |a, b| (a.0.min(b.0), a.1.max(b.1)));
        let part = Part {
            role,
            path: path.into(),
            mesh,
            radius_range: (rmin, rmax),
            z_range: (lo[2], hi[2]),
            sha256,
        };
        let invalid = |message: String| GeometryError::InvalidGeometry {
            path: path.into(),
            message,
        };
        // First, as it explains every later symptom: an inside-out part has its surfaces
        // the wrong way round, so the radius and opening checks would blame the other part.
        if part.mesh.is_inside_out() {
            return Err(invalid(format!(
                "the {} mesh is inside out: {}",
                role.name(),
                crate::mesh::INSIDE_OUT_ADVICE
            )));
        }
        // Round about the axis: the box across the axis is centred and as wide as the part.
        let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let half = [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0];
        let off = (centre[0].powi(2) + centre[1].powi(2)).sqrt();
        let unit = manifest.unit.metres;
        if off > 0.02 * rmax
            || (half[0] - rmax).abs() > 0.02 * rmax
            || (half[1] - rmax).abs() > 0.02 * rmax
        {
            return Err(invalid(format!(
                "the {} is not around the declared axis: across the axis its bounding box is centred \
                 {} off it (at x = {}, y = {} in the valve frame) and spans {} × {} while the part \
                 reaches {} from the axis. Fix [axis] origin/direction in the manifest (mesh units, \
                 {}), or export the part in the valve's frame.",
                role.name(),
                mm(off),
                mm(centre[0]),
                mm(centre[1]),
                mm(2.0 * half[0]),
                mm(2.0 * half[1]),
                mm(rmax),
                manifest.unit.name
            )));
        }
        // The unit: the interface radius must be where the manifest says.
        let measured = match role {
            Role::Sleeve => rmin,
            Role::Spool => rmax,
        };
        let r_i = manifest.interface_radius;
        if !(0.8..=1.25).contains(&(measured / r_i)) {
            let raw = measured / unit;
            let guess = super::units::LENGTH_UNITS.iter().find(|u| {
                u.name != manifest.unit.name && (0.8..=1.25).contains(&(raw * u.metres / r_i))
            });
            let what = match role {
                Role::Sleeve => "bore radius",
                Role::Spool => "outer radius",
            };
            let hint = match guess {
                Some(u) => format!(
                    "The coordinates look like {}, not {}: set unit = \"{}\" in the manifest.",
                    u.name, manifest.unit.name, u.name
                ),
                None => {
                    "Check the manifest's unit and interface_radius, and that spool and sleeve \
                         are not swapped on the command line."
                        .to_string()
                }
            };
            return Err(invalid(format!(
                "the {} {what} measures {:.6} in the file's coordinates, that is {} with \
                 unit = \"{}\", but the manifest's interface_radius is {}. {hint}",
                role.name(),
                raw,
                mm(measured),
                manifest.unit.name,
                mm(r_i)
            )));
        }
        part.check_closed(manifest, slice_radius, warnings)?;
        Ok(part)
    }

    /// Every edge must be used by exactly two triangles, once in each direction. A bad edge
    /// that the slicing cylinder r = `slice` crosses is an error: it cuts an opening's
    /// outline, which then cannot be followed. Anywhere else it is a warning, even on the
    /// interface surface itself (a hole in a land): the outlines, and so every flow area,
    /// come from the slice only, as `flowareas check` says of such a hole.
    fn check_closed(
        &self,
        manifest: &Manifest,
        slice: f64,
        warnings: &mut Vec<String>,
    ) -> Result<()> {
        // Edges grouped by their lower vertex (counting sort), then checked per vertex: each
        // undirected edge must appear exactly twice, once in each direction.
        let tris = &self.mesh.triangles;
        let nv = self.mesh.vertices.len();
        let mut start = vec![0u32; nv + 1];
        for t in tris {
            for k in 0..3 {
                start[t[k].min(t[(k + 1) % 3]) as usize + 1] += 1;
            }
        }
        for i in 0..nv {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut entries = vec![0u64; 3 * tris.len()];
        for t in tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let (lo, hi, dir) = if a < b { (a, b, 0u64) } else { (b, a, 1u64) };
                entries[fill[lo as usize] as usize] = (hi as u64) << 1 | dir;
                fill[lo as usize] += 1;
            }
        }
        let mut bad: Vec<(u64, usize)> = Vec::new();
        for lo in 0..nv {
            let list = &mut entries[start[lo] as usize..start[lo + 1] as usize];
            list.sort_unstable();
            let mut i = 0;
            while i < list.len() {
                let hi = list[i] >> 1;
                let mut j = i;
                while j < list.len() && list[j] >> 1 == hi {
                    j += 1;
                }
                if !(j - i == 2 && list[i] & 1 == 0 && list[i + 1] & 1 == 1) {
                    bad.push(((lo as u64) << 32 | hi, j - i));
                }
                i = j;
            }
        }
        if bad.is_empty() {
            return Ok(());
        }
        let s = 1.0 / manifest.unit.metres;
        let describe = |&(edge, uses): &(u64, usize)| {
            let (a, b) = ((edge >> 32) as usize, (edge & 0xffff_ffff) as usize);
            let (p, q) = (self.mesh.vertices[a], self.mesh.vertices[b]);
            let r = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1]).sqrt();
            let near = r(p).min(r(q)) <= slice && r(p).max(r(q)) >= slice;
            let mid = [
                (p[0] + q[0]) / 2.0 * s,
                (p[1] + q[1]) / 2.0 * s,
                (p[2] + q[2]) / 2.0 * s,
            ];
            let kind = match uses {
                1 => "used by one triangle only (a gap)",
                2 => "used twice in the same direction (flipped triangles)",
                _ => "shared by more than two triangles",
            };
            (
                near,
                format!(
                    "edge from vertex {} to {} near ({:.4}, {:.4}, {:.4}) {} in the valve frame, \
                 radius {} .. {}, {kind}",
                    a + 1,
                    b + 1,
                    mid[0],
                    mid[1],
                    mid[2],
                    manifest.unit.name,
                    mm(r(p).min(r(q))),
                    mm(r(p).max(r(q)))
                ),
            )
        };
        let described: Vec<(bool, String)> = bad.iter().map(describe).collect();
        let near: Vec<&String> = described.iter().filter(|d| d.0).map(|d| &d.1).collect();
        if !near.is_empty() {
            return Err(GeometryError::InvalidGeometry {
                path: self.path.clone(),
                message: format!(
                    "the {} mesh is not watertight at the spool-sleeve interface: {} bad edge(s) \
                     cut the slicing cylinder r = {} and so an opening's outline, first: {}. \
                     Repair the mesh (close the gap, fix the orientation) or re-export it as a \
                     closed solid.",
                    self.role.name(),
                    near.len(),
                    mm(slice),
                    near[0]
                ),
            });
        }
        warnings.push(format!(
            "{}: the {} mesh is not watertight ({} bad edge(s), first: {}): tolerated, none \
             cuts the slicing cylinder r = {}, so it does not cut an opening's outline and the \
             flow areas do not depend on it, but check the export",
            self.path.display(),
            self.role.name(),
            described.len(),
            described[0].1,
            mm(slice)
        ));
        Ok(())
    }
}

/// Radii of the spool's outer surface and the sleeve's bore fitted from the meshes
/// (`scan::fit_valve_frame`), metres, with the robust noise σ of each fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedRadii {
    /// Spool outer radius.
    pub spool: f64,
    /// Sleeve bore radius.
    pub bore: f64,
    /// Noise σ of the spool fit.
    pub sigma_spool: f64,
    /// Noise σ of the bore fit.
    pub sigma_bore: f64,
}

/// Spool and sleeve must not interpenetrate where they overlap axially, and the interface
/// radius must lie between them within the slicing depth `depth`. With `fitted` radii (a
/// scan), interpenetration means a fitted spool radius above the fitted bore radius by more
/// than 3σ (σ of both fits combined); without them, the largest spool vertex radius and the
/// smallest bore vertex radius are compared, which only a noise-free mesh passes.
pub fn check_pair_with(
    spool: &Part,
    sleeve: &Part,
    manifest: &Manifest,
    fitted: Option<FittedRadii>,
    depth: f64,
) -> Result<()> {
    let Some(f) = fitted else {
        return check_pair_depth(spool, sleeve, manifest, depth);
    };
    overlap(spool, sleeve)?;
    let r_i = manifest.interface_radius;
    let margin = 3.0 * f.sigma_spool.hypot(f.sigma_bore) + 1e-6 * r_i;
    if f.spool > f.bore + margin {
        return Err(GeometryError::InvalidGeometry {
            path: spool.path.clone(),
            message: format!(
                "spool and sleeve interpenetrate: the fitted spool radius {} exceeds the fitted \
                 bore radius {} by more than 3σ ({}). Both parts must be exported in the same \
                 frame, in the same unit, with the spool inside.",
                mm(f.spool),
                mm(f.bore),
                mm(margin)
            ),
        });
    }
    if f.bore >= r_i + depth || f.spool <= r_i - depth {
        return Err(GeometryError::InvalidGeometry {
            path: sleeve.path.clone(),
            message: format!(
                "the interface radius {} of the manifest is not between the fitted spool radius \
                 ({}) and the fitted sleeve bore ({}) within the slice depth {}: set \
                 interface_radius to the sleeve bore",
                mm(r_i),
                mm(f.spool),
                mm(f.bore),
                mm(depth)
            ),
        });
    }
    Ok(())
}

fn overlap(spool: &Part, sleeve: &Part) -> Result<(f64, f64)> {
    let (z0, z1) = (
        spool.z_range.0.max(sleeve.z_range.0),
        spool.z_range.1.min(sleeve.z_range.1),
    );
    if z1 <= z0 {
        return Err(GeometryError::InvalidGeometry {
            path: spool.path.clone(),
            message: format!(
                "the spool (z {} .. {}) and the sleeve (z {} .. {}) do not overlap along the axis: \
                 check the manifest's axis and the parts' positions",
                mm(spool.z_range.0),
                mm(spool.z_range.1),
                mm(sleeve.z_range.0),
                mm(sleeve.z_range.1)
            ),
        });
    }
    Ok((z0, z1))
}

/// [`check_pair_with`] on vertex extremes, with the manifest's slice depth.
pub fn check_pair(spool: &Part, sleeve: &Part, manifest: &Manifest) -> Result<()> {
    check_pair_depth(spool, sleeve, manifest, manifest.slice_depth)
}

fn check_pair_depth(spool: &Part, sleeve: &Part, manifest: &Manifest, d: f64) -> Result<()> {
    let (z0, z1) = overlap(spool, sleeve)?;
    let radius = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    let far = spool
        .mesh
        .vertices
        .par_iter()
        .filter(|v| v[2] >= z0 && v[2] <= z1)
        .map(|v| (radius(v), *v))
        .reduce(|| (0.0, [0.0; 3]), |a, b| if b.0 > a.0 { b } else { a });
    let bore = sleeve
        .mesh
        .vertices
        .par_iter()
        .filter(|v| v[2] >= z0 && v[2] <= z1)
        .map(radius)
        .reduce(|| f64::INFINITY, f64::min);
    let r_i = manifest.interface_radius;
    if far.0 > bore + 1e-6 * r_i {
        let s = 1.0 / manifest.unit.metres;
        return Err(GeometryError::InvalidGeometry {
            path: spool.path.clone(),
            message: format!(
                "spool and sleeve interpenetrate: the spool reaches {} from the axis at \
                 ({:.4}, {:.4}, {:.4}) {} (valve frame) while the sleeve bore is {}. Both parts must \
                 be exported in the same frame, around the manifest's axis, with the spool inside.",
                mm(far.0),
                far.1[0] * s,
                far.1[1] * s,
                far.1[2] * s,
                manifest.unit.name,
                mm(bore)
            ),
        });
    }
    if bore >= r_i + d || far.0 <= r_i - d {
        return Err(GeometryError::InvalidGeometry {
            path: manifest_path_hint(sleeve),
            message: format!(
                "the interface radius {} of the manifest is not between the spool surface ({}) \
                 and the sleeve bore ({}) within the slice depth {}: set interface_radius to the \
                 sleeve bore, and slice_depth larger than the radial clearance",
                mm(r_i),
                mm(far.0),
                mm(bore),
                mm(d)
            ),
        });
    }
    Ok(())
}

fn manifest_path_hint(p: &Part) -> PathBuf {
    p.path.clone()
}

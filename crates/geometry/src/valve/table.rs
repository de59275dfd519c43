//! `areas/rotary_valve.csv` and its metadata: from two mesh files and a manifest to the table
//! of flow areas, perimeters and hydraulic diameters of every connection at every angle.

use super::flow_area::{Passage, SleeveOpening, SpoolOpening, is_convex, sweep};
use super::manifest::{Manifest, TANK};
use super::openings::{openings, reaches_bore};
use super::part::{Part, Role, check_pair};
use crate::error::{GeometryError, Result};
use crate::output::write_bytes_atomic;
use std::path::{Path, PathBuf};

/// Connections every table has (when their ports are declared), in this order.
pub const STANDARD: [&str; 7] = ["P-LG", "P-RG", "LG-L", "RG-R", "L-T", "R-T", "LS-T"];

/// Sweep settings.
#[derive(Debug, Clone, Copy)]
pub struct SweepOptions {
    /// Angle step, degrees (default 0.05).
    pub step_deg: f64,
    /// Half range, degrees: angles −range..=+range (default 15).
    pub range_deg: f64,
    /// Polygon simplification tolerance, metres (default 0.2 µm, far below any usable
    /// mesh's chord error).
    pub simplify_tol: f64,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            step_deg: 0.05,
            range_deg: 15.0,
            simplify_tol: 0.2e-6,
        }
    }
}

/// What was found at the interface (for the metadata and messages).
#[derive(Debug, Clone, serde::Serialize)]
pub struct OpeningsSummary {
    /// Sleeve openings per port, in port order.
    pub sleeve_per_port: Vec<(String, usize)>,
    /// Spool grooves.
    pub spool_grooves: usize,
    /// Spool openings to the bore (tank).
    pub spool_tank_openings: usize,
    /// Slice radius used on the sleeve, mm.
    pub sleeve_slice_radius_mm: f64,
    /// Slice radius used on the spool, mm.
    pub spool_slice_radius_mm: f64,
    /// Triangles of each part.
    pub triangles: (usize, usize),
}

/// The computed table.
#[derive(Debug, Clone)]
pub struct FlowTable {
    /// Relative angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Connection names ("P-LG"), column order.
    pub connections: Vec<String>,
    /// `rows[i][c]`: connection c at angle i.
    pub rows: Vec<Vec<Passage>>,
    /// Non-fatal findings.
    pub warnings: Vec<String>,
    /// What was found.
    pub summary: OpeningsSummary,
    /// SHA-256 of the spool and sleeve files as read.
    pub mesh_sha256: [String; 2],
}

impl FlowTable {
    /// Column index of a connection.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.connections.iter().position(|c| c == name)
    }
}

/// Angles −range..=range by `step` (degrees); the range must be a whole number of steps.
pub fn angles(step_deg: f64, range_deg: f64) -> std::result::Result<Vec<f64>, String> {
    if !(step_deg > 0.0 && step_deg.is_finite() && (0.0..=180.0).contains(&range_deg)) {
        return Err(format!(
            "step {step_deg}° must be positive and range {range_deg}° in 0..180"
        ));
    }
    let n = range_deg / step_deg;
    if (n - n.round()).abs() > 1e-6 {
        return Err(format!(
            "the range {range_deg}° is not a whole number of steps of {step_deg}°"
        ));
    }
    let n = n.round() as i64;
    Ok((-n..=n).map(|i| i as f64 * step_deg).collect())
}

/// Read both parts and the manifest and compute the table.
pub fn flow_table(
    spool_path: &Path,
    sleeve_path: &Path,
    manifest_path: &Path,
    opts: &SweepOptions,
) -> Result<FlowTable> {
    // FLOWAREAS_PROFILE=1 prints the time of each phase to stderr (for benchmarks).
    let profile = std::env::var_os("FLOWAREAS_PROFILE").is_some();
    let t0 = std::time::Instant::now();
    let phase = |name: &str| {
        if profile {
            eprintln!(
                "profile: {name} done at {:.3} s",
                t0.elapsed().as_secs_f64()
            );
        }
    };
    let manifest = Manifest::read(manifest_path)?;
    let angle_list = angles(opts.step_deg, opts.range_deg).map_err(|m| GeometryError::Config {
        path: manifest_path.into(),
        field: "--step/--range".into(),
        message: m,
    })?;
    let (spool, sleeve) = rayon::join(
        || {
            let mut w = Vec::new();
            Part::read(spool_path, Role::Spool, &manifest, &mut w).map(|p| (p, w))
        },
        || {
            let mut w = Vec::new();
            Part::read(sleeve_path, Role::Sleeve, &manifest, &mut w).map(|p| (p, w))
        },
    );
    let ((spool, mut warnings), (sleeve, w2)) = (spool?, sleeve?);
    warnings.extend(w2);
    phase("read, frame, closedness and axis checks");
    check_pair(&spool, &sleeve, &manifest)?;
    let r_i = manifest.interface_radius;
    let (s_sleeve, s_spool) = (r_i + manifest.slice_depth, r_i - manifest.slice_depth);
    let (sl, sp) = rayon::join(
        || openings(&sleeve.mesh, s_sleeve, r_i, opts.simplify_tol, sleeve_path),
        || openings(&spool.mesh, s_spool, r_i, opts.simplify_tol, spool_path),
    );
    let ((sleeve_ops, sleeve_around), (spool_ops, spool_around)) = (sl?, sp?);
    phase("pair check and slicing");
    for (n, role, path) in [
        (sleeve_around, "sleeve", sleeve_path),
        (spool_around, "spool", spool_path),
    ] {
        if n > 2 {
            warnings.push(format!(
                "{}: {n} loops around the whole circumference at the interface (2 are the part's \
                 ends): annular grooves there are not openings of this tool and are ignored",
                path.display()
            ));
            let _ = role;
        }
    }
    // Sleeve openings to ports by axial band.
    let bands = &manifest.ports;
    let names = manifest.port_names();
    let mut sleeve_open = Vec::new();
    for o in sleeve_ops {
        let z = o.centre()[1];
        match bands.iter().find(|p| z >= p.z_min && z <= p.z_max) {
            Some(b) => {
                let port = names.iter().position(|n| *n == b.name).expect("declared");
                sleeve_open.push(SleeveOpening {
                    convex: is_convex(&o.polygon),
                    opening: o,
                    port,
                });
            }
            None => warnings.push(format!(
                "{}: a sleeve opening at θ = {:.2}°, z = {:.3} mm lies in no port band of the \
                 manifest and is ignored",
                sleeve_path.display(),
                (o.centre()[0] / r_i).to_degrees(),
                z * 1e3
            )),
        }
    }
    for b in bands {
        let found = sleeve_open.iter().any(|s| {
            let z = s.opening.centre()[1];
            z >= b.z_min && z <= b.z_max
        });
        if !found {
            return Err(GeometryError::InvalidGeometry {
                path: manifest_path.into(),
                message: format!(
                    "port '{}' (band z {:.3} .. {:.3} mm) has no sleeve opening in its band: \
                     check the band against the sleeve's holes, or remove the port",
                    b.name,
                    b.z_min * 1e3,
                    b.z_max * 1e3
                ),
            });
        }
    }
    let mut per_port = vec![0usize; names.len()];
    for s in &sleeve_open {
        per_port[s.port] += 1;
    }
    let tank = reaches_bore(&spool.mesh, &spool_ops, s_spool, r_i);
    let spool_open: Vec<SpoolOpening> = spool_ops
        .into_iter()
        .zip(tank)
        .map(|(opening, to_tank)| SpoolOpening {
            convex: is_convex(&opening.polygon),
            opening,
            to_tank,
        })
        .collect();
    if spool_open.is_empty() {
        return Err(GeometryError::InvalidGeometry {
            path: spool_path.into(),
            message: "the spool has no opening (groove or drilling) at the interface".into(),
        });
    }
    phase("ports and tank rays");
    let radians: Vec<f64> = angle_list.iter().map(|a| a.to_radians()).collect();
    let n = names.len();
    let sweep = sweep(&radians, r_i, &spool_open, &sleeve_open, n);
    phase("sweep");
    // Names and columns.
    let port_name = |i: usize| {
        if i == n {
            TANK.to_string()
        } else {
            names[i].clone()
        }
    };
    let name = |a: usize, b: usize| {
        let (x, y) = (port_name(a), port_name(b));
        let fwd = format!("{x}-{y}");
        let rev = format!("{y}-{x}");
        if STANDARD.contains(&rev.as_str()) {
            rev
        } else {
            fwd
        }
    };
    let mut keys: Vec<(usize, usize)> = Vec::new();
    for s in STANDARD {
        let (a, b) = s.split_once('-').unwrap();
        let ia = if a == TANK {
            Some(n)
        } else {
            names.iter().position(|p| p == a)
        };
        let ib = if b == TANK {
            Some(n)
        } else {
            names.iter().position(|p| p == b)
        };
        if let (Some(ia), Some(ib)) = (ia, ib) {
            keys.push((ia.min(ib), ia.max(ib)));
        }
    }
    let mut extra: Vec<(usize, usize)> = sweep.iter().flat_map(|m| m.keys().copied()).collect();
    extra.sort();
    extra.dedup();
    for k in extra {
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let rows = sweep
        .iter()
        .map(|m| {
            keys.iter()
                .map(|k| m.get(k).copied().unwrap_or_default())
                .collect()
        })
        .collect();
    let summary = OpeningsSummary {
        sleeve_per_port: names.iter().cloned().zip(per_port).collect(),
        spool_grooves: spool_open.iter().filter(|o| !o.to_tank).count(),
        spool_tank_openings: spool_open.iter().filter(|o| o.to_tank).count(),
        sleeve_slice_radius_mm: s_sleeve * 1e3,
        spool_slice_radius_mm: s_spool * 1e3,
        triangles: (spool.mesh.triangle_count(), sleeve.mesh.triangle_count()),
    };
    Ok(FlowTable {
        angles_deg: angle_list,
        connections: keys.iter().map(|&(a, b)| name(a, b)).collect(),
        rows,
        warnings,
        summary,
        mesh_sha256: [spool.sha256.clone(), sleeve.sha256.clone()],
    })
}

/// The CSV text: `angle_deg`, then `C_area_mm2`, `C_perimeter_mm`, `C_dh_mm` per connection.
pub fn csv_text(t: &FlowTable) -> String {
    let mut s = String::from("angle_deg");
    for c in &t.connections {
        s.push_str(&format!(",{c}_area_mm2,{c}_perimeter_mm,{c}_dh_mm"));
    }
    s.push('\n');
    for (a, row) in t.angles_deg.iter().zip(&t.rows) {
        s.push_str(&format!("{}", (a * 1e6).round() / 1e6));
        for p in row {
            s.push_str(&format!(
                ",{:.6},{:.6},{:.6}",
                p.area * 1e6,
                p.perimeter * 1e3,
                p.hydraulic_diameter() * 1e3
            ));
        }
        s.push('\n');
    }
    s
}

/// Write `rotary_valve.csv` and `rotary_valve.meta.json` into `out`. Both are prepared in
/// memory first, so a failure leaves neither half-written.
pub fn write_table(
    t: &FlowTable,
    out: &Path,
    inputs: [&Path; 3],
    opts: &SweepOptions,
    tool_version: &str,
) -> Result<Vec<PathBuf>> {
    let csv = csv_text(t);
    let manifest_text = std::fs::read_to_string(inputs[2])
        .map_err(|e| GeometryError::io(inputs[2], "reading", e))?;
    let manifest_json: serde_json::Value = toml::from_str::<toml::Value>(&manifest_text)
        .ok()
        .and_then(|v| serde_json::to_value(v).ok())
        .unwrap_or(serde_json::Value::Null);
    std::fs::create_dir_all(out).map_err(|e| GeometryError::io(out, "creating the folder", e))?;
    let mut ins = Vec::new();
    let hashes = [
        t.mesh_sha256[0].clone(),
        t.mesh_sha256[1].clone(),
        crate::output::sha256_hex(manifest_text.as_bytes()),
    ];
    for ((role, p), h) in ["spool", "sleeve", "manifest"]
        .iter()
        .zip(inputs)
        .zip(hashes)
    {
        // Named relative to the meta file's folder, so a checkout anywhere can re-hash them.
        let rel = crate::output::path_relative_to(out, p);
        ins.push(serde_json::json!({"role": role, "path": rel.display().to_string(), "sha256": h}));
    }
    let meta = serde_json::json!({
        "table": "rotary_valve.csv",
        "tool": {"name": "flowareas", "version": tool_version},
        // What the simulator prints when the table is stale.
        "command": format!(
            "flowareas mesh {} {} --manifest {} --step {} --range {} --out {}",
            inputs[0].display(),
            inputs[1].display(),
            inputs[2].display(),
            opts.step_deg,
            opts.range_deg,
            out.display()
        ),
        "created": crate::output::utc_now_rfc3339(),
        "inputs": ins,
        "manifest": manifest_json,
        "manifest_text": manifest_text,
        "step_deg": opts.step_deg,
        "range_deg": opts.range_deg,
        "rows": t.angles_deg.len(),
        "connections": t.connections,
        "angle_convention": "angle_deg = spool angle minus sleeve angle about the manifest axis \
            (right-hand rule); negative = steering right",
        "method": "openings sliced at the interface cylinder and unrolled (x = R·θ, z); overlap \
            windows by polygon intersection; holes in parallel add; a groove between two ports \
            is two windows in series (1/A² = 1/A1² + 1/A2², D_h of the smaller window); tank \
            openings (spool drillings to the bore) connect directly",
        "simplify_tolerance_mm": opts.simplify_tol * 1e3,
        "openings": t.summary,
        "warnings": t.warnings,
    });
    let meta_text = serde_json::to_string_pretty(&meta).expect("json") + "\n";
    let csv_path = out.join("rotary_valve.csv");
    let meta_path = out.join("rotary_valve.meta.json");
    write_bytes_atomic(&csv_path, csv.as_bytes())?;
    write_bytes_atomic(&meta_path, meta_text.as_bytes())?;
    Ok(vec![csv_path, meta_path])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_angles_are_601_from_minus_15() {
        let a = angles(0.05, 15.0).unwrap();
        assert_eq!(a.len(), 601);
        assert_eq!(a[0], -15.0);
        assert_eq!(a[300], 0.0);
        assert!((a[600] - 15.0).abs() < 1e-12);
        assert!(angles(0.07, 15.0).is_err());
    }
}

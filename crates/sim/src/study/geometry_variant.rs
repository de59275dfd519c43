//! A geometry variant: the reference valve's parameter text (after the sweep's overrides) →
//! spool and sleeve meshes ([`hydrosteer_geometry::valve::reference_valve`]) → the flow-area
//! table ([`hydrosteer_geometry::valve::flow_table`], the `flowareas mesh` pipeline) at the
//! base table's step and range. Results are kept under `<cache>/geometry/<key>/` (key: the
//! parameter text, step, range and the build), so variants that share a geometry mesh it
//! once; a folder is built under a temporary name and renamed into place when complete.

use std::path::{Path, PathBuf};

use hydrosteer_geometry::valve::{self, SweepOptions, SynthOptions, ValveParams};

use super::materialise::build_fingerprint;
use super::record::sha256_hex;
use crate::error::SimError;

/// Step and range (deg) of a table, from its meta (`step_deg`, `range_deg`), else 0.05 / 15.
pub fn sweep_of(table: &Path) -> (f64, f64) {
    let meta = crate::staleness::meta_path(table);
    let v: Option<serde_json::Value> = std::fs::read_to_string(meta)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok());
    let get = |k: &str, d: f64| v.as_ref().and_then(|v| v[k].as_f64()).unwrap_or(d);
    (get("step_deg", 0.05), get("range_deg", 15.0))
}

fn geo_err(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message: format!("geometry variant: {e}"),
    }
}

/// Meshes and table of the valve described by `params_text` into `dir` (which must exist):
/// `spool.stl`, `sleeve.stl`, `valve.manifest.toml`, `rotary_valve.csv`, `rotary_valve.meta.json`.
pub fn generate(
    params_text: &str,
    params_path: &Path,
    step_deg: f64,
    range_deg: f64,
    dir: &Path,
) -> Result<PathBuf, SimError> {
    let params =
        ValveParams::parse(params_path, params_text).map_err(|e| geo_err(params_path, e))?;
    let opts = SynthOptions {
        write_obj: false,
        ..Default::default()
    };
    let v = valve::reference_valve(&params, &opts).map_err(|e| geo_err(params_path, e))?;
    valve::write_reference_valve(&v, dir, &opts).map_err(|e| geo_err(dir, e))?;
    let (spool, sleeve, manifest) = (
        dir.join("spool.stl"),
        dir.join("sleeve.stl"),
        dir.join(valve::MANIFEST_FILE),
    );
    let sweep = SweepOptions {
        step_deg,
        range_deg,
        ..Default::default()
    };
    let table =
        valve::flow_table(&spool, &sleeve, &manifest, &sweep).map_err(|e| geo_err(dir, e))?;
    valve::write_table(
        &table,
        dir,
        [&spool, &sleeve, &manifest],
        &sweep,
        env!("CARGO_PKG_VERSION"),
    )
    .map_err(|e| geo_err(dir, e))?;
    Ok(dir.join("rotary_valve.csv"))
}

/// The table of a geometry variant, from the cache or generated into it.
pub fn cached_table(
    params_text: &str,
    params_path: &Path,
    step_deg: f64,
    range_deg: f64,
    cache: &Path,
) -> Result<PathBuf, SimError> {
    let key = sha256_hex(
        format!(
            "geometry\n{}\nstep {step_deg}\nrange {range_deg}\n{params_text}",
            build_fingerprint()
        )
        .as_bytes(),
    );
    let root = cache.join("geometry");
    let dir = root.join(&key);
    let table = dir.join("rotary_valve.csv");
    if table.is_file() {
        return Ok(table);
    }
    std::fs::create_dir_all(&root).map_err(|e| SimError::Io {
        path: root.clone(),
        source: e,
    })?;
    let tmp = tempfile::Builder::new()
        .prefix(".building-")
        .tempdir_in(&root)
        .map_err(|e| SimError::Io {
            path: root.clone(),
            source: e,
        })?;
    generate(params_text, params_path, step_deg, range_deg, tmp.path())?;
    let built = tmp.keep();
    // Another worker may have finished the same geometry first: keep its folder.
    if std::fs::rename(&built, &dir).is_err() {
        let _ = std::fs::remove_dir_all(&built);
        if !table.is_file() {
            return Err(SimError::Output {
                path: dir,
                message: "could not move the generated geometry into the cache".into(),
            });
        }
    }
    Ok(table)
}

//! Stale tables regenerated before a run: from a geometry edit to the loop in one command.
//!
//! [`ensure_tables_fresh`] takes a steering-unit model or a tractor file (whose `base` it
//! follows), and for every table the model names (the valve table, the orbit tables):
//!
//! 1. if the valve meshes were generated from a parameter file, i.e. `valve.synth.json` lies
//!    beside the table's manifest (written by [`synthesise_reference_valve`]), and the
//!    parameter file has changed since while the meshes are still the generated ones, the
//!    meshes and manifest are generated again ([`hydrosteer_geometry::valve::reference_valve`]);
//!    meshes replaced by hand are never overwritten;
//! 2. the table is checked with [`crate::staleness::check_table`]; when an input recorded in
//!    its meta has changed, the pipeline that the meta's `command` names is run again through
//!    the geometry library (`flowareas mesh` → [`hydrosteer_geometry::valve::flow_table`] and
//!    `write_table`; `flowareas gerotor` → [`hydrosteer_geometry::gerotor::pipeline::run`]) on
//!    the inputs, step and range recorded in the meta, writing the table and its meta in place.
//!
//! When no `valve.synth.json` exists yet but a `reference_valve.toml` lies beside the
//! manifest, its meshes are generated in a temporary folder and compared: when they are the
//! meshes on disk, the provenance file is written so that later edits are followed; when they
//! differ nothing is touched (the meshes may be a user's own) and a note is returned.

use std::path::{Path, PathBuf};

use hydrosteer_geometry::valve::{self, SweepOptions, SynthOptions, ValveParams};
use serde::{Deserialize, Serialize};

use super::record::sha256_hex;
use crate::error::SimError;
use crate::staleness::{check_table, meta_path};

/// File name of the provenance record beside generated valve meshes.
pub const SYNTH_RECORD: &str = "valve.synth.json";

/// What [`ensure_tables_fresh`] did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FreshnessReport {
    /// Tables (and meshes) written again.
    pub regenerated: Vec<PathBuf>,
    /// Things the user should know (e.g. meshes that do not follow their parameter file).
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct SynthRecord {
    params: String,
    params_sha256: String,
    outputs: Vec<SynthOutput>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct SynthOutput {
    path: String,
    sha256: String,
}

#[derive(Debug, Deserialize)]
struct Meta {
    #[serde(default)]
    command: String,
    #[serde(default)]
    inputs: Vec<MetaInput>,
    step_deg: Option<f64>,
    range_deg: Option<f64>,
}

#[derive(Debug, Deserialize)]
struct MetaInput {
    path: String,
    #[serde(default)]
    role: Option<String>,
}

fn io(path: &Path, e: std::io::Error) -> SimError {
    SimError::Io {
        path: path.to_path_buf(),
        source: e,
    }
}

fn geo(path: &Path, e: impl std::fmt::Display) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message: format!("regenerating: {e}"),
    }
}

fn hash_file(p: &Path) -> Result<String, SimError> {
    Ok(sha256_hex(&std::fs::read(p).map_err(|e| io(p, e))?))
}

/// Generate the reference valve of `params` into `out` (spool.stl, sleeve.stl, the manifest,
/// and the OBJ copies if `out` has them: `flowareas synth` writes both, and an OBJ left from
/// the old parameters would give another table than the regenerated one) and record the
/// provenance in `out/valve.synth.json`; returns the files written.
pub fn synthesise_reference_valve(params: &Path, out: &Path) -> Result<Vec<PathBuf>, SimError> {
    let text = std::fs::read_to_string(params).map_err(|e| io(params, e))?;
    let p = ValveParams::parse(params, &text).map_err(|e| geo(params, e))?;
    let opts = SynthOptions {
        write_obj: ["spool.obj", "sleeve.obj"]
            .iter()
            .any(|f| out.join(f).is_file()),
        ..SynthOptions::default()
    };
    let v = valve::reference_valve(&p, &opts).map_err(|e| geo(params, e))?;
    let written = valve::write_reference_valve(&v, out, &opts).map_err(|e| geo(out, e))?;
    write_synth_record(params, out, &text, &written)?;
    Ok(written)
}

fn write_synth_record(
    params: &Path,
    out: &Path,
    text: &str,
    written: &[PathBuf],
) -> Result<(), SimError> {
    let rel = |p: &Path| {
        hydrosteer_geometry::output::path_relative_to(out, p)
            .display()
            .to_string()
    };
    let rec = SynthRecord {
        params: rel(params),
        params_sha256: sha256_hex(text.as_bytes()),
        outputs: written
            .iter()
            .map(|p| {
                Ok(SynthOutput {
                    path: rel(p),
                    sha256: hash_file(p)?,
                })
            })
            .collect::<Result<_, SimError>>()?,
    };
    let json = serde_json::to_string_pretty(&rec).expect("json") + "\n";
    crate::output::write_text_atomic(&out.join(SYNTH_RECORD), &json)
}

/// Step 1 of the module doc for the meshes in `mesh_dir`.
fn follow_parameter_file(mesh_dir: &Path, report: &mut FreshnessReport) -> Result<(), SimError> {
    let rec_path = mesh_dir.join(SYNTH_RECORD);
    if let Ok(text) = std::fs::read_to_string(&rec_path) {
        let rec: SynthRecord = serde_json::from_str(&text)
            .map_err(|e| geo(&rec_path, format!("bad provenance record: {e}")))?;
        let params = mesh_dir.join(&rec.params);
        let Ok(now) = hash_file(&params) else {
            report.notes.push(format!(
                "{}: parameter file {} is gone; the meshes are used as they are",
                rec_path.display(),
                params.display()
            ));
            return Ok(());
        };
        if now == rec.params_sha256 {
            return Ok(());
        }
        for o in &rec.outputs {
            let p = mesh_dir.join(&o.path);
            if hash_file(&p).ok().as_deref() != Some(o.sha256.as_str()) {
                report.notes.push(format!(
                    "{} changed but {} was replaced since it was generated: the meshes are not regenerated (run `flowareas synth {} --out {}` to start from the parameters again)",
                    params.display(),
                    p.display(),
                    params.display(),
                    mesh_dir.display()
                ));
                return Ok(());
            }
        }
        report
            .regenerated
            .extend(synthesise_reference_valve(&params, mesh_dir)?);
        return Ok(());
    }
    let params = mesh_dir.join("reference_valve.toml");
    if !params.is_file() {
        return Ok(());
    }
    // No record yet: start following the parameter file only if it gives these very meshes.
    let tmp = tempfile::tempdir().map_err(|e| io(mesh_dir, e))?;
    let written = synthesise_reference_valve(&params, tmp.path())?;
    let same = written.iter().all(|w| {
        let here = mesh_dir.join(w.file_name().expect("file name"));
        hash_file(w).ok().is_some() && hash_file(w).ok() == hash_file(&here).ok()
    });
    if same {
        let text = std::fs::read_to_string(&params).map_err(|e| io(&params, e))?;
        let in_place: Vec<PathBuf> = written
            .iter()
            .map(|w| mesh_dir.join(w.file_name().expect("file name")))
            .collect();
        write_synth_record(&params, mesh_dir, &text, &in_place)?;
    } else {
        report.notes.push(format!(
            "the meshes in {} are not those {} generates: they are used as they are (if you edited the parameter file, run `flowareas synth {} --out {}`)",
            mesh_dir.display(),
            params.display(),
            params.display(),
            mesh_dir.display()
        ));
    }
    Ok(())
}

/// Run the pipeline of the table's meta again (step 2 of the module doc).
fn regenerate(table: &Path) -> Result<Vec<PathBuf>, SimError> {
    let mp = meta_path(table);
    let text = std::fs::read_to_string(&mp).map_err(|e| io(&mp, e))?;
    let meta: Meta =
        serde_json::from_str(&text).map_err(|e| geo(&mp, format!("bad metadata: {e}")))?;
    let folder = mp.parent().unwrap_or(Path::new("."));
    let input = |role: &str, fallback: usize| -> Result<PathBuf, SimError> {
        meta.inputs
            .iter()
            .find(|i| i.role.as_deref() == Some(role))
            .or_else(|| meta.inputs.get(fallback))
            .map(|i| folder.join(&i.path))
            .ok_or_else(|| geo(&mp, format!("the meta has no {role} input")))
    };
    let out = table.parent().unwrap_or(Path::new("."));
    let stem = table
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_default()
        .to_string();
    if meta.command.starts_with("flowareas mesh") {
        if table.file_name().and_then(|n| n.to_str()) != Some("rotary_valve.csv") {
            return Err(geo(
                table,
                format!(
                    "the valve pipeline writes rotary_valve.csv; run `{}` by hand",
                    meta.command
                ),
            ));
        }
        let (spool, sleeve, manifest) = (
            input("spool", 0)?,
            input("sleeve", 1)?,
            input("manifest", 2)?,
        );
        let opts = SweepOptions {
            step_deg: meta.step_deg.unwrap_or(0.05),
            range_deg: meta.range_deg.unwrap_or(15.0),
            ..Default::default()
        };
        let t = valve::flow_table(&spool, &sleeve, &manifest, &opts).map_err(|e| geo(table, e))?;
        valve::write_table(
            &t,
            out,
            [&spool, &sleeve, &manifest],
            &opts,
            env!("CARGO_PKG_VERSION"),
        )
        .map_err(|e| geo(table, e))
    } else if meta.command.starts_with("flowareas gerotor") {
        let rotor = input("rotor", 0)?;
        let stator = input("stator", 1)?;
        let manifest = meta
            .inputs
            .iter()
            .find(|i| i.path.ends_with(".manifest.toml"))
            .map(|i| folder.join(&i.path))
            .ok_or_else(|| geo(&mp, "the meta has no manifest input"))?;
        let r = hydrosteer_geometry::gerotor::pipeline::run(
            &rotor,
            &stator,
            &manifest,
            meta.step_deg.unwrap_or(0.1),
            out,
            Some(&stem),
            env!("CARGO_PKG_VERSION"),
        )
        .map_err(|e| geo(table, e))?;
        Ok(vec![r.csv, r.meta])
    } else {
        Err(geo(
            table,
            format!(
                "stale, and its meta names no pipeline this tool can rerun (`{}`): regenerate it by hand",
                meta.command
            ),
        ))
    }
}

/// The table paths of a model file (or of a tractor file's base model).
pub fn model_tables(model_path: &Path) -> Result<Vec<PathBuf>, SimError> {
    let text = std::fs::read_to_string(model_path).map_err(|e| io(model_path, e))?;
    let doc: toml::Table = toml::from_str(&text).map_err(|e| SimError::Toml {
        path: model_path.to_path_buf(),
        message: e.message().trim().to_string(),
    })?;
    let dir = model_path.parent().unwrap_or(Path::new("."));
    if let Some(base) = doc.get("base").and_then(|b| b.as_str()) {
        return model_tables(&dir.join(base));
    }
    let mut out = Vec::new();
    if let Some(t) = doc
        .get("valve")
        .and_then(|v| v.get("table"))
        .and_then(|t| t.as_str())
    {
        out.push(dir.join(t));
    }
    if let Some(orbits) = doc.get("orbit").and_then(|o| o.as_table()) {
        for o in orbits.values() {
            if let Some(t) = o.get("table").and_then(|t| t.as_str()) {
                out.push(dir.join(t));
            }
        }
    }
    Ok(out)
}

/// Check the model's tables and regenerate the stale ones (module doc); returns what was
/// written again and notes for the user.
pub fn ensure_tables_fresh_report(model_path: &Path) -> Result<FreshnessReport, SimError> {
    let mut report = FreshnessReport::default();
    for (k, table) in model_tables(model_path)?.iter().enumerate() {
        // The valve table (first) may stand on meshes generated from a parameter file.
        if k == 0
            && let Ok(text) = std::fs::read_to_string(meta_path(table))
            && let Ok(meta) = serde_json::from_str::<Meta>(&text)
            && meta.command.starts_with("flowareas mesh")
            && let Some(m) = meta
                .inputs
                .iter()
                .find(|i| i.role.as_deref() == Some("manifest"))
        {
            let manifest = meta_path(table)
                .parent()
                .unwrap_or(Path::new("."))
                .join(&m.path);
            if let Some(dir) = manifest.parent() {
                follow_parameter_file(dir, &mut report)?;
            }
        }
        match check_table(table) {
            Ok(_) => {}
            Err(SimError::StaleTable { .. }) => {
                report.regenerated.extend(regenerate(table)?);
                // the pictures `flowareas plot` drew of the old table stay behind
                let stem = table.file_stem().unwrap_or_default().to_string_lossy();
                let pictures: Vec<PathBuf> = ["svg", "png"]
                    .iter()
                    .map(|e| table.with_extension(e))
                    .chain([table.with_file_name(format!("{stem}_panels.svg"))])
                    .filter(|p| p.is_file())
                    .collect();
                if !pictures.is_empty() {
                    report.notes.push(format!(
                        "{} still show the table before it was regenerated: run `flowareas plot {} --out {}` to draw them again",
                        pictures
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                        table.display(),
                        table.parent().unwrap_or(Path::new(".")).display()
                    ));
                }
            }
            Err(e) => return Err(e),
        }
    }
    Ok(report)
}

/// [`ensure_tables_fresh_report`], returning the files written again.
pub fn ensure_tables_fresh(model_path: &Path) -> Result<Vec<PathBuf>, SimError> {
    Ok(ensure_tables_fresh_report(model_path)?.regenerated)
}

//! A variant as files, and its cache key.
//!
//! The base tractor, steering-unit model and manoeuvre are read as TOML documents; a variant's
//! document overrides are applied; every table path left in them is made absolute (relative to
//! the file it was written in); geometry changes give a generated valve table
//! ([`super::geometry_variant`]); flow-area and spring transforms give `rotary_valve.csv` and
//! `leaf_spring.csv` beside the documents. The files are then `model.toml`, `tractor.toml`
//! (whose `base` is `model.toml`), `manoeuvre.toml` and the transformed tables, in memory.
//!
//! The cache key is the SHA-256 of the build (the executable's own hash, so a rebuilt
//! simulator never reuses an old result), every file's name and bytes, and the bytes of every
//! table the documents still point to outside (valve table, spring, orbit tables, a manoeuvre's
//! CSV): any input that can change a result changes the key.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use super::overrides::{self, Op};
use super::quantity_text::QuantityText;
use super::record::sha256_hex;
use super::spring_csv::SpringCsv;
use super::sweep_file::{Change, Doc, OpKind, SpringKind, TableKind, Target};
use super::valve_csv::{Transform, ValveCsv};
use crate::error::SimError;

/// SHA-256 of the running executable and the crate version, computed once: part of every key.
pub fn build_fingerprint() -> &'static str {
    static FP: OnceLock<String> = OnceLock::new();
    FP.get_or_init(|| {
        let exe = std::env::current_exe()
            .ok()
            .and_then(|p| std::fs::read(p).ok())
            .map(|b| sha256_hex(&b))
            .unwrap_or_else(|| "unknown-executable".into());
        format!("hydrosteer-sim {} exe {exe}", env!("CARGO_PKG_VERSION"))
    })
}

fn read_doc(path: &Path) -> Result<toml::Table, SimError> {
    // The loaders give the precise messages; here the file only has to be TOML.
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    toml::from_str(&text).map_err(|e| SimError::Toml {
        path: path.to_path_buf(),
        message: e.message().trim().to_string(),
    })
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The base files of a sweep, read once.
#[derive(Debug)]
pub struct Base {
    /// The tractor file.
    pub tractor_path: PathBuf,
    tractor_doc: toml::Table,
    /// The steering-unit model (the tractor's `base`).
    pub model_path: PathBuf,
    model_doc: toml::Table,
    /// The manoeuvre file.
    pub manoeuvre_path: PathBuf,
    manoeuvre_doc: toml::Table,
    /// The reference-valve parameter file and its document, when given.
    pub geometry: Option<(PathBuf, toml::Table)>,
    /// Generate the valve table from the geometry file even without a geometry change (a
    /// design given as a parameter file, `steer compare-designs`).
    pub generate_geometry: bool,
    hashes: Mutex<HashMap<PathBuf, String>>,
}

/// The valve table a materialised run folder uses (its `model.toml`'s `valve.table`).
pub fn valve_table_of_run(dir: &Path) -> Result<PathBuf, SimError> {
    let p = dir.join("model.toml");
    let doc = read_doc(&p)?;
    let t = overrides::get(&doc, "valve.table")
        .and_then(|v| v.as_str())
        .ok_or_else(|| SimError::value(&p, "valve.table", "missing"))?;
    Ok(dir.join(t))
}

/// A variant's input files (name in the run folder → bytes) and its key.
#[derive(Debug, Clone)]
pub struct Materialised {
    /// Cache key.
    pub key: String,
    /// `model.toml`, `tractor.toml`, `manoeuvre.toml` and any transformed tables.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Materialised {
    /// Write the files into `dir`.
    pub fn write(&self, dir: &Path) -> Result<(), SimError> {
        for (name, bytes) in &self.files {
            crate::output::write_bytes_atomic(&dir.join(name), bytes)?;
        }
        Ok(())
    }
}

fn set_str(doc: &mut toml::Table, path: &str, s: &str) {
    overrides::apply(doc, path, &Op::Set(toml::Value::String(s.to_string())))
        .expect("a path that was just read");
}

/// The document override of a change: its value set, added or scaling.
fn doc_op(c: &Change, file: &Path, path: &str) -> Result<Op, SimError> {
    Ok(match c.op {
        OpKind::Set => Op::Set(c.value.clone()),
        OpKind::Add | OpKind::Scale => {
            let q = QuantityText::from_value(&c.value).ok_or_else(|| {
                SimError::value(file, path, format!("{} is not a number", c.value))
            })?;
            if c.op == OpKind::Add {
                Op::Add(q)
            } else {
                Op::Scale(q)
            }
        }
    })
}

impl Base {
    /// Check `changes` without running or meshing anything: the documents as they change
    /// them must load with the ordinary loaders (every key, unit and bound of a model,
    /// tractor or manoeuvre file), the table transforms must apply, and a changed geometry
    /// file must parse. Costs a few milliseconds: a sweep checks every value before its first
    /// run, so that a misspelt key is one error instead of one failed run per variant.
    pub fn check(&self, changes: &[Change]) -> Result<(), String> {
        let is_geometry = |c: &&Change| {
            matches!(
                c.target,
                Target::Doc {
                    doc: Doc::Geometry,
                    ..
                }
            )
        };
        if let Some((gp, doc)) = &self.geometry {
            let mut geometry = doc.clone();
            let mut changed = false;
            for c in changes.iter().filter(is_geometry) {
                if let Target::Doc { path, .. } = &c.target {
                    let op = doc_op(c, gp, path).map_err(|e| e.to_string())?;
                    overrides::apply(&mut geometry, path, &op)
                        .map_err(|m| format!("{}: key `{path}`: {m}", gp.display()))?;
                    changed = true;
                }
            }
            if changed {
                let text = toml::to_string(&geometry).map_err(|e| e.to_string())?;
                hydrosteer_geometry::valve::ValveParams::parse(gp, &text)
                    .map_err(|e| format!("{} as this change writes it: {e}", gp.display()))?;
            }
        }
        let rest: Vec<Change> = changes
            .iter()
            .filter(|c| !is_geometry(c))
            .cloned()
            .collect();
        let plain = Base {
            generate_geometry: false,
            geometry: None,
            hashes: Mutex::new(HashMap::new()),
            tractor_path: self.tractor_path.clone(),
            tractor_doc: self.tractor_doc.clone(),
            model_path: self.model_path.clone(),
            model_doc: self.model_doc.clone(),
            manoeuvre_path: self.manoeuvre_path.clone(),
            manoeuvre_doc: self.manoeuvre_doc.clone(),
        };
        let tmp = tempfile::tempdir().map_err(|e| format!("a temporary folder: {e}"))?;
        let loaded = || -> Result<(), SimError> {
            plain
                .materialise(&rest, Path::new("unused: no geometry is generated"))?
                .write(tmp.path())?;
            crate::model::Model::load(&tmp.path().join("model.toml"))?;
            crate::vehicle::config::TractorConfig::load(&tmp.path().join("tractor.toml"))?;
            crate::vehicle::manoeuvre::Manoeuvre::load(&tmp.path().join("manoeuvre.toml"))?;
            Ok(())
        };
        // the loaders' messages name the checked copy: name the base file instead
        loaded().map_err(|e| {
            let mut text = e.to_string();
            for (name, base) in [
                ("model.toml", &self.model_path),
                ("tractor.toml", &self.tractor_path),
                ("manoeuvre.toml", &self.manoeuvre_path),
            ] {
                text = text.replace(
                    &tmp.path().join(name).display().to_string(),
                    &format!("{} as this change writes it", base.display()),
                );
            }
            // a line and column of the rewritten copy point nowhere in the base file
            if let Some(at) = text.find(" as this change writes it: line ")
                && let Some(end) = text[at + 32..].find(": ")
            {
                let start = at + " as this change writes it".len();
                text.replace_range(start..at + 32 + end, "");
            }
            text
        })
    }

    /// Read the tractor (and its base model), the manoeuvre and the optional geometry file.
    pub fn load(
        tractor: &Path,
        manoeuvre: &Path,
        geometry: Option<&Path>,
    ) -> Result<Self, SimError> {
        let tractor_doc = read_doc(tractor)?;
        let base = tractor_doc
            .get("base")
            .and_then(|v| v.as_str())
            .ok_or_else(|| {
                SimError::value(
                    tractor,
                    "base",
                    "a tractor file names its steering-unit model: base = \"<model>.toml\"",
                )
            })?;
        let model_path = absolute(&tractor.parent().unwrap_or(Path::new(".")).join(base));
        let model_doc = read_doc(&model_path)?;
        let manoeuvre_doc = read_doc(manoeuvre)?;
        let geometry = match geometry {
            Some(g) => Some((absolute(g), read_doc(g)?)),
            None => None,
        };
        Ok(Base {
            tractor_path: absolute(tractor),
            tractor_doc,
            model_path,
            model_doc,
            manoeuvre_path: absolute(manoeuvre),
            manoeuvre_doc,
            geometry,
            generate_geometry: false,
            hashes: Mutex::new(HashMap::new()),
        })
    }

    fn file_hash(&self, p: &Path) -> Result<String, SimError> {
        if let Some(h) = self.hashes.lock().expect("hash memo").get(p) {
            return Ok(h.clone());
        }
        let bytes = std::fs::read(p).map_err(|e| SimError::Io {
            path: p.to_path_buf(),
            source: e,
        })?;
        let h = sha256_hex(&bytes);
        self.hashes
            .lock()
            .expect("hash memo")
            .insert(p.to_path_buf(), h.clone());
        Ok(h)
    }

    /// The files of a variant with `changes` (in order); `cache` holds generated geometry.
    pub fn materialise(&self, changes: &[Change], cache: &Path) -> Result<Materialised, SimError> {
        let mut tractor = self.tractor_doc.clone();
        let mut model = self.model_doc.clone();
        let mut manoeuvre = self.manoeuvre_doc.clone();
        let mut geometry = self.geometry.as_ref().map(|(_, d)| d.clone());
        let mut geometry_changed = false;
        let mut table_changes = Vec::new();
        let mut spring_changes = Vec::new();
        for c in changes {
            match &c.target {
                Target::Doc { doc, path } => {
                    let (file, d) = match doc {
                        Doc::Tractor => (&self.tractor_path, &mut tractor),
                        Doc::Model => (&self.model_path, &mut model),
                        Doc::Manoeuvre => (&self.manoeuvre_path, &mut manoeuvre),
                        Doc::Geometry => {
                            geometry_changed = true;
                            let (p, _) = self.geometry.as_ref().ok_or_else(|| {
                                SimError::value(
                                    Path::new("sweep"),
                                    "geometry",
                                    "geometry.* keys need a geometry file",
                                )
                            })?;
                            (p, geometry.as_mut().expect("geometry document"))
                        }
                    };
                    overrides::apply(d, path, &doc_op(c, file, path)?)
                        .map_err(|m| SimError::value(file, path, m))?;
                }
                Target::Table { connection, kind } => {
                    table_changes.push((connection, *kind, &c.value))
                }
                Target::Spring(kind) => spring_changes.push((*kind, &c.value)),
            }
        }
        // Table paths absolute, relative to the file they are written in.
        let model_dir = self.model_path.parent().unwrap_or(Path::new("."));
        let mut table_keys = vec!["valve.table".to_string(), "valve.spring".to_string()];
        if let Some(orbits) = model.get("orbit").and_then(|o| o.as_table()) {
            table_keys.extend(orbits.keys().map(|k| format!("orbit.{k}.table")));
        }
        for k in &table_keys {
            if let Some(s) = overrides::get(&model, k).and_then(|v| v.as_str()) {
                let p = absolute(&model_dir.join(s));
                set_str(&mut model, k, &p.to_string_lossy());
            }
        }
        let man_dir = self.manoeuvre_path.parent().unwrap_or(Path::new("."));
        if let Some(s) = overrides::get(&manoeuvre, "wheel.file").and_then(|v| v.as_str()) {
            let p = absolute(&man_dir.join(s));
            set_str(&mut manoeuvre, "wheel.file", &p.to_string_lossy());
        }
        let str_at = |doc: &toml::Table, k: &str| -> Result<PathBuf, SimError> {
            overrides::get(doc, k)
                .and_then(|v| v.as_str())
                .map(PathBuf::from)
                .ok_or_else(|| SimError::value(&self.model_path, k, "missing"))
        };
        let mut files: Vec<(String, Vec<u8>)> = Vec::new();
        if geometry_changed || (self.generate_geometry && self.geometry.is_some()) {
            let (gp, _) = self.geometry.as_ref().expect("geometry file");
            let text = toml::to_string(geometry.as_ref().expect("geometry document"))
                .map_err(|e| SimError::value(gp, "(file)", e.to_string()))?;
            let (step, range) = super::geometry_variant::sweep_of(&str_at(&model, "valve.table")?);
            let t = super::geometry_variant::cached_table(&text, gp, step, range, cache)?;
            // absolute like every other table path here: the model file is read from the
            // run's own folder, where a relative cache path (`--cache out/cache`) would not
            // resolve
            set_str(&mut model, "valve.table", &absolute(&t).to_string_lossy());
        }
        if !table_changes.is_empty() {
            let src = str_at(&model, "valve.table")?;
            let mut t = ValveCsv::read(&src)?;
            for (conn, kind, v) in table_changes {
                let q = QuantityText::from_value(v).expect("checked when the sweep was loaded");
                let tr = match kind {
                    TableKind::Shift => Transform::Shift(q.degrees().expect("checked")),
                    TableKind::Scale => Transform::Scale(q.ratio().expect("checked")),
                    TableKind::Stretch => Transform::Stretch(q.ratio().expect("checked")),
                };
                t.transform(conn, tr).map_err(|m| SimError::Table {
                    path: src.clone(),
                    message: m,
                })?;
            }
            files.push(("rotary_valve.csv".into(), t.csv_text().into_bytes()));
            set_str(&mut model, "valve.table", "rotary_valve.csv");
        }
        if !spring_changes.is_empty() {
            let src = str_at(&model, "valve.spring")?;
            let mut s = SpringCsv::read(&src)?;
            for (kind, v) in spring_changes {
                let q = QuantityText::from_value(v).expect("checked when the sweep was loaded");
                match kind {
                    SpringKind::Scale => s.scale(q.ratio().expect("checked")),
                    SpringKind::Stiffness => s.stiffness(q.ratio().expect("checked")),
                    SpringKind::NeutralWidth => s.neutral_width(q.degrees().expect("checked")),
                }
                .map_err(|m| SimError::Table {
                    path: src.clone(),
                    message: m,
                })?;
            }
            files.push(("leaf_spring.csv".into(), s.csv_text().into_bytes()));
            set_str(&mut model, "valve.spring", "leaf_spring.csv");
        }
        set_str(&mut tractor, "base", "model.toml");
        let text = |d: &toml::Table, p: &Path| {
            toml::to_string(d).map_err(|e| SimError::value(p, "(file)", e.to_string()))
        };
        files.push((
            "model.toml".into(),
            text(&model, &self.model_path)?.into_bytes(),
        ));
        files.push((
            "tractor.toml".into(),
            text(&tractor, &self.tractor_path)?.into_bytes(),
        ));
        files.push((
            "manoeuvre.toml".into(),
            text(&manoeuvre, &self.manoeuvre_path)?.into_bytes(),
        ));
        files.sort();
        // The key: build, own files, then every outside table still referred to.
        let mut h = format!("hydrosteer study run 1\n{}\n", build_fingerprint());
        for (name, bytes) in &files {
            h.push_str(&format!("file {name} {}\n", sha256_hex(bytes)));
        }
        let mut outside: Vec<PathBuf> = table_keys
            .iter()
            .filter_map(|k| overrides::get(&model, k).and_then(|v| v.as_str()))
            .map(PathBuf::from)
            .filter(|p| p.is_absolute())
            .collect();
        if let Some(s) = overrides::get(&manoeuvre, "wheel.file").and_then(|v| v.as_str()) {
            outside.push(PathBuf::from(s));
        }
        for p in outside {
            h.push_str(&format!(
                "outside {} {}\n",
                p.display(),
                self.file_hash(&p)?
            ));
        }
        Ok(Materialised {
            key: sha256_hex(h.as_bytes()),
            files,
        })
    }
}

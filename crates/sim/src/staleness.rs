//! Is a generated table still the one its inputs give? Each table has a `<name>.meta.json`
//! beside it listing its inputs (`inputs: [{path, sha256}]`, paths relative to the meta's
//! folder); re-hashing those inputs tells whether a mesh or manifest changed since.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::error::SimError;

#[derive(Debug, Deserialize)]
struct Meta {
    #[serde(default)]
    inputs: Vec<MetaInput>,
    #[serde(default)]
    command: Option<String>,
}

#[derive(Debug, Deserialize)]
struct MetaInput {
    path: String,
    sha256: String,
}

/// Lower-case hex of a digest.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Outcome of a staleness check that did not fail.
#[derive(Debug, Clone, PartialEq)]
pub enum Freshness {
    /// All inputs hash as recorded.
    Fresh {
        /// Number of inputs checked.
        inputs: usize,
    },
    /// There is no meta file, so the table cannot be checked (a warning, not an error).
    Unchecked(String),
}

/// The meta path of a table: `x/rotary_valve.csv` → `x/rotary_valve.meta.json`.
pub fn meta_path(table: &Path) -> PathBuf {
    table.with_extension("meta.json")
}

/// Check that `table` exists and that every input in its meta still has the recorded hash.
/// A missing table, a changed or missing input is an error that says how to regenerate.
pub fn check_table(table: &Path) -> Result<Freshness, SimError> {
    if !table.is_file() {
        return Err(SimError::Table {
            path: table.to_path_buf(),
            message: "table not found: generate it with `flowareas` (see README) or point the model file at an existing table".into(),
        });
    }
    let meta_file = meta_path(table);
    let text = match std::fs::read_to_string(&meta_file) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Freshness::Unchecked(format!(
                "{}: no {} beside it; cannot tell whether it is stale",
                table.display(),
                meta_file.display()
            )));
        }
        // there but unreadable (not UTF-8, no permission): as bad as unparsable JSON
        Err(e) => {
            return Err(SimError::Table {
                path: meta_file.clone(),
                message: format!(
                    "bad metadata: cannot read it as text ({e}); regenerate the table with `flowareas` (see README) to rewrite it"
                ),
            });
        }
    };
    let meta: Meta = serde_json::from_str(&text).map_err(|e| SimError::Table {
        path: meta_file.clone(),
        message: format!("bad metadata: {e}"),
    })?;
    let folder = meta_file.parent().unwrap_or(Path::new("."));
    let regenerate = meta
        .command
        .clone()
        .unwrap_or_else(|| "flowareas mesh ... (the command in the README, with the manifest recorded in the meta file)".into());
    for input in &meta.inputs {
        let p = folder.join(&input.path);
        let bytes = std::fs::read(&p).map_err(|_| SimError::StaleTable {
            message: format!(
                "table {} is stale: its input {} is missing; restore it or regenerate the table with `{regenerate}`",
                table.display(),
                p.display()
            ),
        })?;
        let hash = hex(&Sha256::digest(&bytes));
        if !hash.eq_ignore_ascii_case(input.sha256.trim()) {
            return Err(SimError::StaleTable {
                message: format!(
                    "table {} is stale: mesh {} changed since it was generated; regenerate with `{regenerate}`",
                    table.display(),
                    p.display()
                ),
            });
        }
    }
    Ok(Freshness::Fresh {
        inputs: meta.inputs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_changed_and_missing_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let mesh = dir.path().join("meshes/spool.stl");
        std::fs::create_dir_all(mesh.parent().unwrap()).unwrap();
        std::fs::write(&mesh, b"solid a").unwrap();
        let areas = dir.path().join("areas");
        std::fs::create_dir_all(&areas).unwrap();
        let table = areas.join("rotary_valve.csv");
        std::fs::write(&table, "angle_deg\n").unwrap();
        let hash = hex(&Sha256::digest(b"solid a"));
        let meta = format!(r#"{{"inputs":[{{"path":"../meshes/spool.stl","sha256":"{hash}"}}]}}"#);
        std::fs::write(meta_path(&table), meta).unwrap();
        assert_eq!(check_table(&table).unwrap(), Freshness::Fresh { inputs: 1 });
        std::fs::write(&mesh, b"solid b").unwrap();
        let e = check_table(&table).unwrap_err().to_string();
        assert!(
            e.contains("stale") && e.contains("spool.stl") && e.contains("regenerate"),
            "{e}"
        );
        std::fs::write(&mesh, b"solid a").unwrap();
        assert_eq!(check_table(&table).unwrap(), Freshness::Fresh { inputs: 1 });
        std::fs::remove_file(&mesh).unwrap();
        assert!(
            check_table(&table)
                .unwrap_err()
                .to_string()
                .contains("missing")
        );
        assert!(
            check_table(&areas.join("nope.csv"))
                .unwrap_err()
                .to_string()
                .contains("not found")
        );
        // no meta: a warning; a meta that is not text: an error, not "no meta"
        std::fs::remove_file(meta_path(&table)).unwrap();
        assert!(matches!(check_table(&table), Ok(Freshness::Unchecked(_))));
        std::fs::write(meta_path(&table), [0xff_u8, 0xfe, 0x00, 0x9c]).unwrap();
        let e = check_table(&table).unwrap_err().to_string();
        assert!(
            e.contains("rotary_valve.meta.json") && e.contains("bad metadata"),
            "{e}"
        );
    }
}

//! Atomic file writes: a temporary file in the target folder, then a rename, so a failed run
//! never leaves a partial output.

use std::io::Write;
use std::path::Path;

use crate::error::SimError;

/// Write `bytes` to `path` atomically (creating the folder).
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let err = |m: String| SimError::Output {
        path: path.to_path_buf(),
        message: m,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| err(e.to_string()))?;
    let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(|e| err(e.to_string()))?;
    tmp.write_all(bytes).map_err(|e| err(e.to_string()))?;
    tmp.persist(path).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Write text atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<(), SimError> {
    write_bytes_atomic(path, text.as_bytes())
}

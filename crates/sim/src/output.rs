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
    // tempfile creates owner-only (0600) files; an output is an ordinary file, readable like
    // the plots and geometry tables (crates plot and geometry set the same 0644)
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // best effort: a file system without modes still gets the content
        let _ = tmp
            .as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    tmp.write_all(bytes).map_err(|e| err(e.to_string()))?;
    tmp.persist(path).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Write text atomically.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<(), SimError> {
    write_bytes_atomic(path, text.as_bytes())
}

#[cfg(all(test, unix))]
mod tests {
    use std::os::unix::fs::PermissionsExt;

    use super::*;

    #[test]
    fn written_file_is_readable_by_group_and_others() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/out.csv");
        write_text_atomic(&path, "a,b\n").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "mode {mode:o}");
    }
}

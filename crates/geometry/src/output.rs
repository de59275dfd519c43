//! Writing outputs so that a reader never sees a partial file, and hashing inputs so that a
//! table can tell whether it is stale.
//!
//! Every table, mesh, picture and metadata file goes through [`write_atomic`]: the content is
//! written to a temporary file in the target folder and renamed over the target only once it
//! is complete, so an error or a kill half-way leaves the old file (or none), never a torn one.

use crate::error::{GeometryError, Result};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::Path;

/// Write a file atomically: `fill` writes the content into a buffered writer; only when it
/// returns `Ok` is the temporary file renamed to `path`.
pub fn write_atomic<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| GeometryError::io(dir, "creating the folder", e))?;
    let tmp = tempfile::Builder::new()
        .prefix(".hydrosteer-")
        .suffix(".tmp")
        .tempfile_in(dir)
        .map_err(|e| GeometryError::io(dir, "creating a temporary file", e))?;
    {
        let mut writer = std::io::BufWriter::new(tmp.as_file());
        fill(&mut writer).map_err(|e| GeometryError::io(path, "writing", e))?;
        writer
            .flush()
            .map_err(|e| GeometryError::io(path, "writing", e))?;
    }
    // Temporary files are created private (0600); an output is an ordinary file.
    set_readable(tmp.as_file());
    tmp.persist(path)
        .map_err(|e| GeometryError::io(path, "renaming into place", e.error))?;
    Ok(())
}

/// Give a finished output the permissions of an ordinary file (rw-r--r--).
pub fn set_readable(file: &std::fs::File) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // Best effort: a file system without permissions still gets its content.
        let _ = file.set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    #[cfg(not(unix))]
    let _ = file;
}

/// Write a byte buffer atomically.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| w.write_all(bytes))
}

/// SHA-256 of a byte buffer, as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut out = String::with_capacity(64);
    for b in digest.iter() {
        out.push_str(&format!("{b:02x}"));
    }
    out
}

/// SHA-256 of a file's content, as lower-case hex.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| GeometryError::io(path, "reading", e))?;
    Ok(sha256_hex(&bytes))
}

/// The path of `target` as seen from the folder `dir` (both made absolute first), so that a
/// metadata file can name its inputs relative to itself and stay valid wherever the checkout
/// lies. Falls back to the absolute path when the two share no root.
pub fn path_relative_to(dir: &Path, target: &Path) -> std::path::PathBuf {
    use std::path::Component;
    let absolute = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            std::env::current_dir()
                .map(|cwd| cwd.join(p))
                .unwrap_or_else(|_| p.to_path_buf())
        })
    };
    let (from_path, to_path) = (absolute(dir), absolute(target));
    let from: Vec<Component> = from_path.components().collect();
    let to: Vec<Component> = to_path.components().collect();
    if from.first() != to.first()
        || !matches!(
            from.first(),
            Some(Component::RootDir | Component::Prefix(_))
        )
    {
        return to_path;
    }
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    let mut rel = std::path::PathBuf::new();
    for _ in common..from.len() {
        rel.push("..");
    }
    for c in &to[common..] {
        rel.push(c);
    }
    rel
}

/// Days since 1970-01-01 to (year, month, day), proleptic Gregorian (H. Hinnant's algorithm).
fn civil(days: i64) -> (i64, u32, u32) {
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + (m <= 2) as i64, m, d)
}

/// The current UTC time as RFC 3339 (`2026-12-13T21:05:00Z`), for metadata files.
pub fn utc_now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (y, mo, d) = civil(secs.div_euclid(86_400));
    let r = secs.rem_euclid(86_400);
    format!(
        "{y:04}-{mo:02}-{d:02}T{:02}:{:02}:{:02}Z",
        r / 3600,
        r / 60 % 60,
        r % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_abc_is_the_published_vector() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("table.csv");
        let result = write_atomic(&target, |w| {
            w.write_all(b"angle_deg\n")?;
            Err(std::io::Error::other("simulated failure half-way"))
        });
        assert!(result.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn civil_dates_match_known_days() {
        assert_eq!(civil(0), (1970, 1, 1));
        assert_eq!(civil(20_435), (2025, 12, 13));
        assert_eq!(civil(-1), (1969, 12, 31));
        assert_eq!(civil(11_016), (2000, 2, 29));
    }

    #[test]
    fn relative_paths_walk_up_and_down() {
        let dir = tempfile::tempdir().unwrap();
        let areas = dir.path().join("areas");
        let meshes = dir.path().join("meshes");
        std::fs::create_dir_all(&areas).unwrap();
        std::fs::create_dir_all(&meshes).unwrap();
        std::fs::write(meshes.join("spool.stl"), b"x").unwrap();
        let rel = path_relative_to(&areas, &meshes.join("spool.stl"));
        assert_eq!(rel, Path::new("../meshes/spool.stl"));
        assert_eq!(std::fs::read(areas.join(&rel)).unwrap(), b"x");
        assert_eq!(
            path_relative_to(&meshes, &meshes.join("spool.stl")),
            Path::new("spool.stl")
        );
    }

    /// An output is readable by the group and others, not private (0600) like the temporary
    /// file it is renamed from.
    #[cfg(unix)]
    #[test]
    fn written_files_are_readable_by_others() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("table.csv");
        write_bytes_atomic(&target, b"angle_deg\n").unwrap();
        let mode = std::fs::metadata(&target).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode & 0o044, 0o044, "mode {mode:o}");
    }

    #[test]
    fn successful_write_replaces_content() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.txt");
        write_bytes_atomic(&target, b"one").unwrap();
        write_bytes_atomic(&target, b"two").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"two");
    }
}

//! The one error type of the geometry crate.
//!
//! Every case names the file (and, where there is one, the line, triangle or field) that is
//! wrong and says what to do about it, so that a binary can print it as one clear message.

use std::path::PathBuf;

/// What went wrong while reading meshes or manifests, or computing tables from them.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// The file could not be opened, read or written (missing, no permission, disk full).
    #[error("{path}: {action} failed: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What was being done: "reading", "writing", "renaming into place".
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file is not a mesh this tool reads (unknown extension, or content of another kind).
    #[error("{path}: not a mesh: {reason}. Export the part as STL (binary or ASCII) or OBJ.")]
    NotAMesh {
        /// The file concerned.
        path: PathBuf,
        /// Why it was not recognised.
        reason: String,
    },
    /// A binary STL file ends before the triangles its header announces.
    #[error(
        "{path}: truncated binary STL: the header announces {announced} triangles \
         ({expected_bytes} bytes) but the file has {actual_bytes} bytes. \
         The export or the copy was cut short: export the part again."
    )]
    TruncatedStl {
        /// The file concerned.
        path: PathBuf,
        /// Triangle count in the header.
        announced: u64,
        /// Size the file should have.
        expected_bytes: u64,
        /// Size the file has.
        actual_bytes: u64,
    },
    /// A syntax error in an ASCII STL or OBJ file.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file concerned.
        path: PathBuf,
        /// The 1-based line number.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A coordinate is NaN or infinite.
    #[error(
        "{path}: triangle {triangle} has a non-finite coordinate ({value}). \
         The exporting program wrote a broken vertex: repair or re-export the part."
    )]
    NonFinite {
        /// The file concerned.
        path: PathBuf,
        /// 0-based triangle index (line number for ASCII files is in the message of Syntax).
        triangle: usize,
        /// The offending value as text.
        value: String,
    },
    /// The file parsed but holds no triangles.
    #[error("{path}: the mesh has no triangles. Export the solid body, not an empty sketch.")]
    EmptyMesh {
        /// The file concerned.
        path: PathBuf,
    },
    /// A manifest or parameter file is wrong: unknown key, missing value, wrong unit.
    #[error("{path}: {field}: {message}")]
    Config {
        /// The file concerned.
        path: PathBuf,
        /// The key or field, dotted (`ports.P.z_min`).
        field: String,
        /// What is wrong and what to write instead.
        message: String,
    },
    /// The geometry cannot be used as it is (open mesh at the interface, a port without
    /// openings, parts that interpenetrate, a part not around the axis ...).
    #[error("{path}: {message}")]
    InvalidGeometry {
        /// The file concerned (the mesh, or the manifest when the problem is a declaration).
        path: PathBuf,
        /// What is wrong, where it is, and what to do.
        message: String,
    },
}

impl GeometryError {
    /// An I/O error on `path` while doing `action`.
    pub fn io(path: impl Into<PathBuf>, action: &'static str, source: std::io::Error) -> Self {
        GeometryError::Io {
            path: path.into(),
            action,
            source,
        }
    }
}

/// Result alias of the geometry crate.
pub type Result<T, E = GeometryError> = std::result::Result<T, E>;

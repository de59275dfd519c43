//! Shared fixtures. Physics checks run on two trees: analytic stand-in tables in a temp folder
//! (always), and the repository itself with the generated `areas/` tables (when they exist).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use hydrosteer_sim::rig::Rig;

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Temp tree: synthetic `areas/` + the shipped `sim/` files, unmodified.
pub fn fixture() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    hydrosteer_sim::synthetic::write_all(&dir.path().join("areas")).unwrap();
    for sub in ["sim/models", "sim/rig"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        for e in std::fs::read_dir(repo().join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.path().join(sub).join(e.file_name())).unwrap();
        }
    }
    dir
}

/// Whether the generated tables are present in the repository.
pub fn real_tables() -> bool {
    ["rotary_valve.csv", "orbit_60.csv", "orbit_185.csv"]
        .iter()
        .all(|f| repo().join("areas").join(f).is_file())
}

/// The rigs to check: (label, rig, temp dir to keep alive).
pub fn rigs() -> Vec<(&'static str, Rig, Option<tempfile::TempDir>)> {
    let dir = fixture();
    let synthetic = Rig::load(&dir.path().join("sim/rig/table1.toml")).unwrap();
    let mut out = vec![("synthetic tables", synthetic, Some(dir))];
    if real_tables() {
        let rig = Rig::load(&repo().join("sim/rig/table1.toml"))
            .unwrap_or_else(|e| panic!("shipped rig with areas/: {e}"));
        out.push(("areas/ tables", rig, None));
    }
    out
}

//! Shared fixtures of the tractor tests: the shipped tractor on the shipped steering unit.
//! The tractor's base model reads the generated `areas/` tables; without them the run is on
//! the analytic stand-in tables of a temp tree (same model, spring and tractor files).

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use hydrosteer_sim::model::Model;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{TractorRun, run_manoeuvre};

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A tree with `sim/` and `areas/`: the repository when its tables exist, else a temp copy
/// with the analytic tables (kept alive by the returned guard).
pub fn tree() -> (PathBuf, Option<tempfile::TempDir>) {
    let real = ["rotary_valve.csv", "orbit_60.csv", "orbit_185.csv"]
        .iter()
        .all(|f| repo().join("areas").join(f).is_file());
    if real {
        return (repo(), None);
    }
    let dir = tempfile::tempdir().unwrap();
    hydrosteer_sim::synthetic::write_all(&dir.path().join("areas")).unwrap();
    for sub in ["sim/models", "sim/manoeuvres"] {
        std::fs::create_dir_all(dir.path().join(sub)).unwrap();
        for e in std::fs::read_dir(repo().join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.path().join(sub).join(e.file_name())).unwrap();
        }
    }
    (dir.path().to_path_buf(), Some(dir))
}

/// The shipped tractor and its base model in `root`.
pub fn tractor(root: &Path) -> (Model, TractorConfig) {
    let tractor = TractorConfig::load(&root.join("sim/models/tractor.toml")).unwrap();
    let model = Model::load(&tractor.base).unwrap();
    (model, tractor)
}

/// Run the shipped manoeuvre `name` (file stem in sim/manoeuvres).
pub fn run(name: &str) -> TractorRun {
    let (root, _guard) = tree();
    let (model, tractor) = tractor(&root);
    let m = Manoeuvre::load(&root.join(format!("sim/manoeuvres/{name}.toml"))).unwrap();
    run_manoeuvre(&model, &tractor, &m).unwrap_or_else(|e| panic!("{name}: {e}"))
}

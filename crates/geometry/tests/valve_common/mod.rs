//! Shared by the valve integration tests: the reference valve generated into a temporary
//! folder, and its table.
#![allow(dead_code)]

use hydrosteer_geometry::valve::{self, FlowTable, SweepOptions, SynthOptions, ValveParams};
use std::path::{Path, PathBuf};

/// meshes/reference_valve.toml of the repository.
pub fn params_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../meshes/reference_valve.toml")
}

/// Generate the reference valve (STL + OBJ + manifest) into `dir`.
pub fn generate(dir: &Path) -> valve::synth::ReferenceValve {
    let p = ValveParams::read(&params_path()).unwrap();
    let opts = SynthOptions {
        write_obj: true,
        ..Default::default()
    };
    let v = valve::reference_valve(&p, &opts).unwrap();
    valve::write_reference_valve(&v, dir, &opts).unwrap();
    v
}

/// The table of a spool and sleeve file pair with a manifest.
pub fn table(spool: &Path, sleeve: &Path, manifest: &Path) -> FlowTable {
    valve::flow_table(spool, sleeve, manifest, &SweepOptions::default()).unwrap()
}

/// Areas (mm²) of one connection over all angles.
pub fn areas(t: &FlowTable, name: &str) -> Vec<f64> {
    let c = t
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}: {:?}", t.connections));
    t.rows.iter().map(|r| r[c].area * 1e6).collect()
}

//! `flowareas mesh SPOOL SLEEVE`: the rotary valve's flow-area table from two meshes and the
//! manifest beside them.

use hydrosteer_geometry::valve::{self, MANIFEST_FILE, SweepOptions};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `flowareas mesh`.
#[derive(clap::Args, Debug)]
pub struct MeshArgs {
    /// Spool mesh (STL binary or ASCII, or OBJ).
    pub spool: PathBuf,
    /// Sleeve mesh (STL binary or ASCII, or OBJ).
    pub sleeve: PathBuf,
    /// Valve manifest (default: valve.manifest.toml beside the spool mesh).
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Angle step, degrees.
    #[arg(long, default_value_t = 0.05)]
    pub step: f64,
    /// Half range, degrees: the table covers −range..=+range.
    #[arg(long, default_value_t = 15.0)]
    pub range: f64,
    /// Output folder for rotary_valve.csv and rotary_valve.meta.json.
    #[arg(long, default_value = "areas")]
    pub out: PathBuf,
}

/// Run `flowareas mesh`.
pub fn run(a: &MeshArgs) -> Result<(), String> {
    let t0 = Instant::now();
    // The sweep settings are checked before anything is read: a step that would give
    // millions of angles must fail at once, not after the meshes are in memory.
    let angle_count = valve::table::angles(a.step, a.range)?.len();
    if angle_count < valve::table::MIN_TABLE_ANGLES {
        return Err(format!(
            "--range {}: gives {angle_count} angle; `steer` needs a table of at least {} rows \
             to interpolate: give a range of at least one step (--step {})",
            a.range,
            valve::table::MIN_TABLE_ANGLES,
            a.step
        ));
    }
    let manifest = a.manifest.clone().unwrap_or_else(|| {
        a.spool
            .parent()
            .map(|d| d.join(MANIFEST_FILE))
            .unwrap_or_else(|| MANIFEST_FILE.into())
    });
    if !manifest.exists() {
        return Err(format!(
            "{}: no manifest: write one beside the meshes (see docs/flowareas.md) or pass --manifest FILE",
            manifest.display()
        ));
    }
    let opts = SweepOptions {
        step_deg: a.step,
        range_deg: a.range,
        ..Default::default()
    };
    let table =
        valve::flow_table(&a.spool, &a.sleeve, &manifest, &opts).map_err(|e| e.to_string())?;
    for w in &table.warnings {
        tell!("flowareas: warning: {w}");
    }
    let written = valve::write_table(
        &table,
        &a.out,
        [&a.spool, &a.sleeve, &manifest],
        &opts,
        env!("CARGO_PKG_VERSION"),
    )
    .map_err(|e| e.to_string())?;
    let s = &table.summary;
    say!(
        "openings: sleeve {:?}, spool {} grooves + {} to tank; {} angles × {} connections in {:.3} s",
        s.sleeve_per_port,
        s.spool_grooves,
        s.spool_tank_openings,
        table.angles_deg.len(),
        table.connections.len(),
        t0.elapsed().as_secs_f64()
    );
    for p in written {
        say!("wrote {}", p.display());
    }
    Ok(())
}

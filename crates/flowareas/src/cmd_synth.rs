//! `flowareas synth PARAMS --out DIR`: the reference valve's meshes and manifest (or, for a
//! parameter file with a `[gerotor]` table, the orbit motor's).

use hydrosteer_geometry::valve::{self, SynthOptions, ValveParams};
use std::path::PathBuf;

/// Arguments of `flowareas synth`.
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// Parameter file (TOML), e.g. meshes/reference_valve.toml.
    pub params: PathBuf,
    /// Folder to write the meshes and the manifest into.
    #[arg(long)]
    pub out: PathBuf,
    /// Largest distance between facets and the true surface, with unit (overrides the
    /// parameter file's [resolution] chord_error), e.g. "0.001 mm".
    #[arg(long)]
    pub chord_error: Option<String>,
    /// Refine until each part has at least this many triangles (benchmark meshes), 1 to
    /// 10 000 000.
    #[arg(long)]
    pub min_triangles: Option<usize>,
    /// Write binary STL only, no OBJ.
    #[arg(long)]
    pub no_obj: bool,
}

/// Largest `--min-triangles`: a part of 10 million triangles is 0.5 GB as binary STL (more as
/// OBJ, and again in memory); beyond that a typo (an extra zero) would fill the memory or the
/// disk before saying anything.
const MAX_MIN_TRIANGLES: usize = 10_000_000;

/// Run `flowareas synth`.
pub fn run(a: &SynthArgs) -> Result<(), String> {
    let text = std::fs::read_to_string(&a.params)
        .map_err(|e| format!("{}: reading failed: {e}", a.params.display()))?;
    let is_gerotor = toml::from_str::<toml::Table>(&text)
        .map(|t| t.get("gerotor").is_some_and(|v| v.is_table()))
        .unwrap_or(false);
    if is_gerotor {
        // The valve generator's resolution options mean nothing to the orbit motor's, whose
        // resolution is in its parameter file: refused, rather than silently ignored.
        for (given, option) in [
            (a.chord_error.is_some(), "--chord-error"),
            (a.min_triangles.is_some(), "--min-triangles"),
        ] {
            if given {
                return Err(format!(
                    "{}: {option} does not apply to an orbit-motor parameter file (a \
                     [gerotor] table): it sets the valve generator's resolution. Set the \
                     gerotor's in the file (rotor_segments_per_tooth, roller_segments, \
                     bore_segments, opening_segments, commutator_port_segments) and leave \
                     {option} out",
                    a.params.display()
                ));
            }
        }
        return crate::cmd_gerotor::synth(&a.params, &a.out);
    }
    if let Some(n) = a.min_triangles
        && !(1..=MAX_MIN_TRIANGLES).contains(&n)
    {
        return Err(format!(
            "--min-triangles {n}: outside 1 to {MAX_MIN_TRIANGLES} triangles per part (the \
             benchmark's largest pair is 1000000)"
        ));
    }
    let params = ValveParams::parse(&a.params, &text).map_err(|e| e.to_string())?;
    let chord_error = match &a.chord_error {
        Some(s) => {
            let c = valve::units::parse_length(s).map_err(|m| format!("--chord-error: {m}"))?;
            valve::params::check_chord_error(c, params.interface_radius)
                .map_err(|m| format!("--chord-error {s}: {m}"))?;
            Some(c)
        }
        None => None,
    };
    let opts = SynthOptions {
        chord_error,
        min_triangles: a.min_triangles,
        write_obj: !a.no_obj,
        rim_spacing: None,
    };
    let v = valve::reference_valve(&params, &opts)
        .map_err(|e| format!("{}: {e}", a.params.display()))?;
    let written = valve::write_reference_valve(&v, &a.out, &opts).map_err(|e| e.to_string())?;
    say!(
        "spool {} triangles, sleeve {} triangles",
        v.spool.triangle_count(),
        v.sleeve.triangle_count()
    );
    for p in written {
        say!("wrote {}", p.display());
    }
    Ok(())
}

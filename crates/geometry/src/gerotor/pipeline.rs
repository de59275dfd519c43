//! From files to table: read the meshes and the manifest, check that the rotor fits its
//! stator, sweep a revolution, write `<name>.csv` and `<name>.meta.json`.
//!
//! Nothing is written unless every input has been read and checked and the sweep is done;
//! each file is written atomically.

use super::chambers::GerotorSection;
use super::commutation::Commutation;
use super::manifest::GerotorManifest;
use super::table::{
    DIRECTION_CONVENTION, OrbitSummary, OrbitTable, displacement_at_true_extremes,
    steps_per_revolution, summarize, sweep, write_csv,
};
use crate::error::GeometryError;
use crate::mesh::{Mesh, read_mesh};
use crate::output::{sha256_file, write_atomic};
use std::path::{Path, PathBuf};

/// A gear set read from its files, ready to sweep.
#[derive(Debug, Clone)]
pub struct GerotorSet {
    /// The manifest.
    pub manifest: GerotorManifest,
    /// Rotor and stator sections.
    pub section: GerotorSection,
    /// Openings and ports.
    pub commutation: Commutation,
    /// Every input file (meshes, manifest).
    pub inputs: Vec<PathBuf>,
}

impl GerotorSet {
    /// Read rotor, stator, the manifest and the commutation meshes it names.
    pub fn load(rotor: &Path, stator: &Path, manifest: &Path) -> Result<Self, GeometryError> {
        let rotor_mesh = read_mesh(rotor)?;
        let stator_mesh = read_mesh(stator)?;
        if !manifest.exists() {
            return Err(GeometryError::Config {
                path: manifest.into(),
                field: "(file)".into(),
                message: "no manifest there: give --manifest FILE, or put X.manifest.toml beside \
                          X_rotor.stl (see docs/gerotor.md)"
                    .into(),
            });
        }
        let manifest = GerotorManifest::from_file(manifest)?;
        let section =
            GerotorSection::from_meshes(&rotor_mesh, rotor, &stator_mesh, stator, &manifest)?;
        let read = |p: &PathBuf| -> Result<Mesh, GeometryError> { read_mesh(p) };
        let (o, i, u) = (
            read(&manifest.plate_openings)?,
            read(&manifest.commutator_in)?,
            read(&manifest.commutator_out)?,
        );
        let commutation = Commutation::from_meshes(
            (&o, &manifest.plate_openings),
            (&i, &manifest.commutator_in),
            (&u, &manifest.commutator_out),
            &manifest,
        )?;
        let inputs = vec![
            rotor.to_path_buf(),
            stator.to_path_buf(),
            manifest.plate_openings.clone(),
            manifest.commutator_in.clone(),
            manifest.commutator_out.clone(),
            manifest.path.clone(),
        ];
        Ok(GerotorSet {
            manifest,
            section,
            commutation,
            inputs,
        })
    }

    /// Sweep a revolution and check that the rotor does not overlap the stator beyond the
    /// manifest's tolerance.
    pub fn table(&self, steps: usize) -> Result<(OrbitTable, OrbitSummary), GeometryError> {
        let t = sweep(&self.section, &self.commutation, steps);
        if -t.min_gap > self.manifest.contact_tolerance {
            return Err(GeometryError::InvalidGeometry {
                path: self.manifest.path.clone(),
                message: format!(
                    "the rotor overlaps the stator by {:.4} mm (tolerance {:.4} mm) as it turns: \
                     the rotor axis, eccentricity, lobe angle or tooth count in the manifest does not \
                     match the meshes, or the profiles are not conjugate",
                    -t.min_gap * 1e3,
                    self.manifest.contact_tolerance * 1e3
                ),
            });
        }
        self.check_in_and_out_apart(&t)?;
        self.check_flow_direction(&t)?;
        let s = summarize(&t, &self.section);
        Ok((t, s))
    }

    /// A chamber open to IN and OUT at the same angle short-circuits the motor: in a working
    /// commutation that never happens (the reference motor: 0 of 3600 angles), and a rounding
    /// at a port edge touches a few angles at most. Beyond [`MAX_IN_AND_OUT_FRACTION`] of the
    /// revolution it is a wrong input, almost always the commutator meshes: the same file
    /// named twice, or IN and OUT swapped with the port-plate openings' file.
    fn check_in_and_out_apart(&self, t: &OrbitTable) -> Result<(), GeometryError> {
        let k = t.angles.len();
        let per_chamber: Vec<usize> = (0..t.n)
            .map(|c| {
                t.opening[c]
                    .iter()
                    .filter(|o| o.in_area > 0.0 && o.out_area > 0.0)
                    .count()
            })
            .collect();
        // The first chamber with the most such angles (all of them, for a doubled mesh).
        let Some((worst, &count)) = per_chamber
            .iter()
            .enumerate()
            .rev()
            .max_by_key(|(_, n)| **n)
        else {
            return Ok(());
        };
        let allowed = (MAX_IN_AND_OUT_FRACTION * k as f64).floor() as usize;
        if count <= allowed {
            return Ok(());
        }
        let m = &self.manifest;
        let same = m.commutator_in == m.commutator_out
            || matches!(
                (sha256_file(&m.commutator_in), sha256_file(&m.commutator_out)),
                (Ok(a), Ok(b)) if a == b
            );
        let cause = if same {
            "commutator_in and commutator_out are the same mesh"
        } else {
            "the commutator meshes are probably the same part, swapped or the wrong files"
        };
        Err(GeometryError::InvalidGeometry {
            path: m.path.clone(),
            message: format!(
                "chamber {} is open to IN and OUT together at {count} of {k} angles (at most \
                 {allowed} allowed, {:.0} % of a revolution; a working commutation has none): \
                 {cause}. Check [commutation] commutator_in = {} and commutator_out = {}",
                worst + 1,
                MAX_IN_AND_OUT_FRACTION * 100.0,
                m.commutator_in.display(),
                m.commutator_out.display()
            ),
        })
    }
}

impl GerotorSet {
    /// A chamber fills through IN and empties through OUT (the table's convention). Volume
    /// swept through a connection against that, beyond [`MAX_AGAINST_FLOW_FRACTION`] of the
    /// volume swept with it, is a wrong input: IN and OUT swapped, or a first lobe angle that
    /// puts the chamber boundaries in the valleys (a wrong split and displacement).
    fn check_flow_direction(&self, t: &OrbitTable) -> Result<(), GeometryError> {
        let (mut with, mut against) = (0.0, 0.0);
        for c in 0..t.n {
            for (o, &d) in t.opening[c].iter().zip(&t.dvdtheta[c]) {
                let (fill, empty) = (d.max(0.0), (-d).max(0.0));
                if o.in_area > 0.0 {
                    with += fill;
                    against += empty;
                }
                if o.out_area > 0.0 {
                    with += empty;
                    against += fill;
                }
            }
        }
        if against <= MAX_AGAINST_FLOW_FRACTION * with {
            return Ok(());
        }
        let m = &self.manifest;
        Err(GeometryError::InvalidGeometry {
            path: m.path.clone(),
            message: format!(
                "the chambers fill through OUT or empty through IN: {:.0} % of the volume they \
                 sweep goes through a connection against the flow, {:.0} % with it (a working \
                 commutation: 0 %). Either commutator_in ({}) and commutator_out ({}) are \
                 swapped, or [kinematics] first_lobe_angle ({:.3} deg) is not the polar angle \
                 of a stator lobe (roller) in the mesh",
                100.0 * against / (with + against),
                100.0 * with / (with + against),
                m.commutator_in.display(),
                m.commutator_out.display(),
                m.first_lobe_angle.to_degrees()
            ),
        })
    }
}

/// Largest ratio of the volume a chamber sweeps through a connection against the flow to
/// the volume swept with it: a commutation δ of gear angle late gives (1 − cos 6δ)/(1 + cos 6δ)
/// on six teeth, 0.003 at 1°, 0.2 at 8°; the shipped motors give 0, swapped ports infinity, a
/// lobe angle 15° off 0.33.
pub const MAX_AGAINST_FLOW_FRACTION: f64 = 0.2;

/// Largest fraction of a revolution's angles at which one chamber may be open to IN and OUT
/// together before the commutation is taken for a wrong input (see
/// `GerotorSet::check_in_and_out_apart`).
pub const MAX_IN_AND_OUT_FRACTION: f64 = 0.02;

/// Fewest table rows over one chamber's fill-and-empty cycle: below it the central
/// differences make dV/dθ and the displacement short by more than 4.5 % (sin x / x at
/// x = 2π/12), and the commutation checks judge a handful of points a cycle.
pub const MIN_STEPS_PER_CHAMBER_CYCLE: f64 = 12.0;

/// Shortfall of the table's displacement from central differences above which [`run`] warns.
pub const STEP_SHORTFALL_WARNING: f64 = 0.005;

/// A chamber fills and empties once per 360°/z of gear angle (z rotor teeth: 60° on the
/// shipped motors). The table's dV/dθ comes from central differences over `step_deg`, which
/// shrink a swing of that period by sin x / x, x = 2π·step/period (57.6 for 60 cm³ at 5°).
/// A step with fewer than [`MIN_STEPS_PER_CHAMBER_CYCLE`] rows a cycle is refused (30° gave
/// a misleading "commutation swapped" error, 15° a displacement of 38.7 cm³ for 60); one
/// whose shortfall exceeds [`STEP_SHORTFALL_WARNING`] gives a warning naming it.
pub fn check_step_against_chamber_cycle(
    step_deg: f64,
    steps_per_revolution: usize,
    teeth_internal: usize,
) -> Result<Option<String>, String> {
    let teeth = teeth_internal.max(1);
    let period_deg = 360.0 / teeth as f64;
    // in whole rows, so that a step of exactly a twelfth of the cycle is not refused by rounding
    let min_rows = MIN_STEPS_PER_CHAMBER_CYCLE as usize * teeth;
    let rows_per_cycle = steps_per_revolution as f64 / teeth as f64;
    if steps_per_revolution < min_rows {
        return Err(format!(
            "--step {step_deg}: a chamber fills and empties once every {period_deg:.1} deg of \
             gear angle ({teeth_internal} rotor teeth), and this step samples that cycle \
             {rows_per_cycle:.1} times: too coarse for the volumes, dV/dθ and the commutation \
             checks. Give --step {} or less (the default 0.1 is what the simulator's tables \
             use)",
            largest_round_step(period_deg / MIN_STEPS_PER_CHAMBER_CYCLE)
        ));
    }
    let x = std::f64::consts::TAU / rows_per_cycle;
    let shortfall = 1.0 - x.sin() / x;
    if shortfall > STEP_SHORTFALL_WARNING {
        // x²/6 ≈ shortfall: the step that keeps it below the warning level.
        let fine = period_deg * (6.0 * STEP_SHORTFALL_WARNING).sqrt() / std::f64::consts::TAU;
        return Ok(Some(format!(
            "--step {step_deg}: the table's dV/dθ and displacement are about {:.1} % short \
             (central differences over a {period_deg:.1} deg chamber cycle); --step {} keeps \
             it under {:.1} %",
            100.0 * shortfall,
            largest_round_step(fine),
            100.0 * STEP_SHORTFALL_WARNING
        )));
    }
    Ok(None)
}

/// The largest of the round steps that divide 360° (30, 20, 15, … 0.1, 0.05, …) not above
/// `limit_deg`, to suggest a step the command accepts.
fn largest_round_step(limit_deg: f64) -> f64 {
    const ROUND: [f64; 21] = [
        30.0, 20.0, 15.0, 12.0, 10.0, 9.0, 8.0, 6.0, 5.0, 4.0, 3.0, 2.5, 2.0, 1.5, 1.0, 0.5, 0.25,
        0.2, 0.1, 0.05, 0.01,
    ];
    ROUND
        .into_iter()
        .find(|s| *s <= limit_deg + 1e-9)
        .unwrap_or(0.01)
}

/// What [`run`] wrote.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The CSV table.
    pub csv: PathBuf,
    /// Its metadata.
    pub meta: PathBuf,
    /// The figures.
    pub summary: OrbitSummary,
    /// Rows written.
    pub rows: usize,
    /// Things the user should look at that do not stop the run.
    pub warnings: Vec<String>,
}

/// The whole `flowareas gerotor` job: `name` overrides the manifest's name as file stem.
pub fn run(
    rotor: &Path,
    stator: &Path,
    manifest: &Path,
    step_deg: f64,
    out_dir: &Path,
    name: Option<&str>,
    tool_version: &str,
) -> Result<RunReport, GeometryError> {
    let steps = steps_per_revolution(step_deg).map_err(|message| GeometryError::Config {
        path: manifest.into(),
        field: "--step".into(),
        message,
    })?;
    let set = GerotorSet::load(rotor, stator, manifest)?;
    let mut warnings = Vec::new();
    if let Some(w) = check_step_against_chamber_cycle(step_deg, steps, set.manifest.teeth_internal)
        .map_err(|message| GeometryError::Config {
            path: manifest.into(),
            field: "--step".into(),
            message,
        })?
    {
        warnings.push(w);
    }
    let stem = name.unwrap_or(&set.manifest.name).to_string();
    if stem.is_empty()
        || !stem
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(GeometryError::Config {
            path: manifest.into(),
            field: "--name".into(),
            message: format!("'{stem}' must be letters, digits, '_' or '-'"),
        });
    }
    let (table, summary) = set.table(steps)?;
    if let Some(toml::Value::String(text)) = set.manifest.nominal.get("displacement")
        && let Ok(v) = super::units::parse_quantity(
            text,
            super::units::Dimension::Volume,
            manifest,
            "nominal.displacement",
        )
    {
        // Not the table's figure: that one falls short on a coarse --step (57.6 for 60 cm³ at
        // 5°), and a right manifest must not be doubted for it.
        let computed = displacement_at_true_extremes(&table, &set.section);
        if ((computed - v) / v).abs() > 0.01 {
            warnings.push(format!(
                "{}: the meshes displace {:.3} cm³/rev (the chambers' volume swings) but the \
                 manifest's nominal displacement is {text}: is this the manifest of these \
                 meshes?",
                manifest.display(),
                computed * 1e6
            ));
        }
    }
    // Inputs are named relative to the meta file's folder, so the table can be checked for
    // staleness wherever the checkout lies.
    std::fs::create_dir_all(out_dir)
        .map_err(|e| crate::GeometryError::io(out_dir, "creating the folder", e))?;
    let mut inputs = Vec::new();
    for p in &set.inputs {
        let rel = crate::output::path_relative_to(out_dir, p);
        inputs.push(
            serde_json::json!({"path": rel.display().to_string(), "sha256": sha256_file(p)?}),
        );
    }
    let nominal: serde_json::Value =
        serde_json::to_value(&set.manifest.nominal).unwrap_or_default();
    let meta = serde_json::json!({
        "table": format!("{stem}.csv"),
        "inputs": inputs,
        "manifest": set.manifest.text,
        "step_deg": step_deg,
        "range_deg": [0.0, 360.0 - step_deg],
        "rows": steps,
        "tool": "flowareas gerotor",
        // What the simulator prints when the table is stale.
        "command": format!(
            "flowareas gerotor {} {} --manifest {} --step {step_deg} --out {}{}",
            rotor.display(),
            stator.display(),
            manifest.display(),
            out_dir.display(),
            name.map(|n| format!(" --name {n}")).unwrap_or_default()
        ),
        "tool_version": tool_version,
        "created": crate::output::utc_now_rfc3339(),
        "teeth_internal": set.manifest.teeth_internal,
        "teeth_external": set.manifest.teeth_external,
        "displacement_cm3_per_rev": summary.displacement_cm3_per_rev,
        "direction_convention": DIRECTION_CONVENTION,
        "dvdtheta_method": "periodic central differences on the table grid",
        "summary": summary,
        "nominal": nominal,
        "warnings": warnings,
    });
    let csv = out_dir.join(format!("{stem}.csv"));
    let meta_path = out_dir.join(format!("{stem}.meta.json"));
    write_csv(&csv, &table)?;
    let text = serde_json::to_string_pretty(&meta).unwrap_or_default();
    write_atomic(&meta_path, |w| w.write_all(text.as_bytes()))?;
    Ok(RunReport {
        csv,
        meta: meta_path,
        summary,
        rows: steps,
        warnings,
    })
}

/// Default location of the manifest (re-exported for the command line).
pub fn default_manifest(rotor: &Path) -> PathBuf {
    GerotorManifest::default_path(rotor)
}

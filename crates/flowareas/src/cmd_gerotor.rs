//! `flowareas gerotor ROTOR STATOR`: chamber volumes, dV/dθ and IN/OUT commutation areas of an
//! orbit motor over a whole revolution, from its meshes and manifest; plus the gerotor parts of
//! `flowareas synth` (reference meshes from a `[gerotor]` parameter file) and `flowareas plot`
//! (a picture of an orbit table).
//!
//! One invocation per motor: the table is named after the manifest's `name`
//! (`orbit_60` → `areas/orbit_60.csv` and `areas/orbit_60.meta.json`), or `--name`.

use hydrosteer_geometry::gerotor::pipeline;
use std::path::{Path, PathBuf};

/// Arguments of `flowareas gerotor`.
#[derive(clap::Args, Debug)]
pub struct GerotorArgs {
    /// Rotor (internal gear) mesh, STL or OBJ, as assembled at gear angle 0.
    pub rotor: PathBuf,
    /// Stator (external gear / roller ring) mesh, STL or OBJ.
    pub stator: PathBuf,
    /// Manifest; default: beside the rotor, `X_rotor.stl` → `X.manifest.toml`
    /// (otherwise `manifest.toml` in the rotor's folder).
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// Gear-angle step in degrees; must divide 360.
    #[arg(long, value_name = "DEG", default_value_t = 0.1)]
    pub step: f64,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "areas")]
    pub out: PathBuf,
    /// Stem of the files written (default: the manifest's `name`, e.g. orbit_60).
    #[arg(long, value_name = "NAME")]
    pub name: Option<String>,
}

/// Run `flowareas gerotor`.
pub fn run(args: &GerotorArgs) -> Result<(), String> {
    let manifest = args
        .manifest
        .clone()
        .unwrap_or_else(|| pipeline::default_manifest(&args.rotor));
    let started = std::time::Instant::now();
    let report = pipeline::run(
        &args.rotor,
        &args.stator,
        &manifest,
        args.step,
        &args.out,
        args.name.as_deref(),
        env!("CARGO_PKG_VERSION"),
    )
    .map_err(|e| e.to_string())?;
    let s = &report.summary;
    say!(
        "{}: {} rows in {:.2} s; displacement {:.3} cm³/rev, filling ripple {:.2} %, \
         conservation error {:.2e}, {} angles open to IN and OUT together",
        report.csv.display(),
        report.rows,
        started.elapsed().as_secs_f64(),
        s.displacement_cm3_per_rev,
        s.filling_ripple_percent,
        s.conservation_error_max,
        s.angles_open_in_and_out
    );
    say!("{}", report.meta.display());
    for w in &report.warnings {
        tell!("flowareas: warning: {w}");
    }
    Ok(())
}

/// `flowareas synth PARAMS --out DIR` for a parameter file with a `[gerotor]` table.
pub fn synth(params: &Path, out_dir: &Path) -> Result<(), String> {
    let r = hydrosteer_geometry::gerotor::synth::write_reference(params, out_dir)
        .map_err(|e| e.to_string())?;
    say!(
        "face width {:.4} mm, closed-form displacement {:.4} cm³/rev (chamber area {:.3} … {:.3} mm²)",
        r.width * 1e3,
        r.closed_form_displacement * 1e6,
        r.chamber_area_extremes.0 * 1e6,
        r.chamber_area_extremes.1 * 1e6
    );
    for f in &r.files {
        say!("{}", f.display());
    }
    Ok(())
}

/// Columns of an orbit table, read back from its CSV.
struct Columns {
    names: Vec<String>,
    data: Vec<Vec<f64>>,
}

impl Columns {
    fn read(csv_path: &Path) -> Result<Self, String> {
        let mut rdr = csv::Reader::from_path(csv_path)
            .map_err(|e| format!("{}: cannot read: {e}", csv_path.display()))?;
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| format!("{}: no header row: {e}", csv_path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut data = vec![Vec::new(); names.len()];
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| format!("{}: row {}: {e}", csv_path.display(), i + 2))?;
            for (j, field) in rec.iter().enumerate() {
                let v: f64 = field.trim().parse().map_err(|_| {
                    format!(
                        "{}: row {}, column {}: '{field}' is not a number",
                        csv_path.display(),
                        i + 2,
                        names.get(j).map(String::as_str).unwrap_or("?")
                    )
                })?;
                data[j].push(v);
            }
        }
        Ok(Columns { names, data })
    }

    fn get(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.data[j].as_slice())
    }
}

/// `flowareas plot CSV --out DIR` for an orbit-motor table (a CSV with
/// `chamber1_volume_mm3`): chamber volumes, dV/dθ, the commutation areas and the total
/// filling rate against gear angle, as `<stem>.svg` and `<stem>.png`.
pub fn plot(csv_path: &Path, out_dir: &Path) -> Result<(), String> {
    let cols = Columns::read(csv_path)?;
    let angle = cols
        .get("angle_deg")
        .ok_or_else(|| format!("{}: no angle_deg column", csv_path.display()))?;
    let mut n = 0;
    while cols.get(&format!("chamber{}_volume_mm3", n + 1)).is_some() {
        n += 1;
    }
    if n == 0 {
        return Err(format!(
            "{}: no chamber1_volume_mm3 column: not an orbit table",
            csv_path.display()
        ));
    }
    // Two chamber cycles (360°/(N−1) each) show the shape; the whole revolution is in the CSV.
    let window = 2.0 * 360.0 / (n.max(2) - 1) as f64;
    // The axis says "first {window}°" and the title gives the ripple over it: a table that
    // does not hold that (a truncated file) would be drawn and labelled as if it did.
    let (first, last) = (angle.first().copied(), angle.last().copied());
    let step = match angle {
        [a, b, ..] => b - a,
        _ => 0.0,
    };
    let covers = match (first, last) {
        (Some(a), Some(b)) => {
            a.abs() < 1e-6 && step > 0.0 && (b >= window - 1e-6 || b + step >= 360.0 - 1e-6)
        }
        _ => false,
    };
    if !covers {
        return Err(format!(
            "{}: the table holds gear angles {} in {} row(s); the plot shows the first \
             {window:.0}° (two chamber cycles) of a whole revolution from 0°, as `flowareas \
             gerotor` writes it. Is the file truncated? Regenerate it with flowareas gerotor",
            csv_path.display(),
            match (first, last) {
                (Some(a), Some(b)) => format!("{a}° .. {b}°"),
                _ => "none".to_string(),
            },
            angle.len()
        ));
    }
    let series = |name: &str| -> Result<Vec<(f64, f64)>, String> {
        let y = cols
            .get(name)
            .ok_or_else(|| format!("{}: column {name} missing", csv_path.display()))?;
        Ok(angle
            .iter()
            .copied()
            .zip(y.iter().copied())
            .filter(|&(a, _)| a <= window)
            .collect())
    };
    let stem = csv_path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("orbit");
    let x_label = format!("gear angle (deg, + counter-clockwise seen from +z), first {window:.0}°");
    let mut volumes =
        hydrosteer_plot::Chart::new(format!("{stem}: chamber volumes"), &x_label, "volume (mm³)");
    let mut rates = hydrosteer_plot::Chart::new("dV/dθ per chamber", &x_label, "dV/dθ (mm³/rad)");
    let mut areas = hydrosteer_plot::Chart::new(
        "commutation areas, chambers 1-2 (IN solid, OUT dashed)",
        &x_label,
        "area (mm²)",
    );
    for c in 1..=n {
        volumes = volumes.line(
            format!("chamber {c}"),
            series(&format!("chamber{c}_volume_mm3"))?,
        );
        rates = rates.line(
            format!("chamber {c}"),
            series(&format!("chamber{c}_dvdtheta_mm3_per_rad"))?,
        );
    }
    for c in 1..=n.min(2) {
        areas = areas
            .line(
                format!("chamber {c} IN"),
                series(&format!("chamber{c}_in_area_mm2"))?,
            )
            .dashed_line(
                format!("chamber {c} OUT"),
                series(&format!("chamber{c}_out_area_mm2"))?,
            );
    }
    let mut fill = vec![0.0; angle.len()];
    let mut empty = vec![0.0; angle.len()];
    for c in 1..=n {
        let d = cols
            .get(&format!("chamber{c}_dvdtheta_mm3_per_rad"))
            .ok_or_else(|| format!("{}: dV/dθ of chamber {c} missing", csv_path.display()))?;
        for (i, &x) in d.iter().enumerate() {
            fill[i] += x.max(0.0);
            empty[i] += (-x).max(0.0);
        }
    }
    let keep = |v: Vec<f64>| -> Vec<(f64, f64)> {
        angle
            .iter()
            .copied()
            .zip(v)
            .filter(|&(a, _)| a <= window)
            .collect()
    };
    // The ripple is the point of this panel, but so is its size against the mean: the axis
    // starts at zero and the title gives the ripple as a share of the mean.
    let fill = keep(fill);
    let (lo, hi, sum) = fill
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY, 0.0), |(l, h, s), p| {
            (l.min(p.1), h.max(p.1), s + p.1)
        });
    let mean = sum / fill.len().max(1) as f64;
    let title = if mean > 0.0 {
        format!(
            "displacement rate: filling and emptying chambers (filling ripple {:.2} % of its mean)",
            100.0 * (hi - lo) / mean
        )
    } else {
        "displacement rate: filling and emptying chambers".to_string()
    };
    let total = hydrosteer_plot::Chart::new(title, &x_label, "Σ dV/dθ (mm³/rad)")
        .y_from_zero()
        .line("filling", fill)
        .dashed_line("emptying", keep(empty));
    let charts = [volumes, rates, areas, total];
    for ext in ["svg", "png"] {
        let path = out_dir.join(format!("{stem}.{ext}"));
        hydrosteer_plot::write_panels(&path, &charts, 2).map_err(|e| e.to_string())?;
        say!("{}", path.display());
    }
    Ok(())
}

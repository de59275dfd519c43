//! `flowareas plot CSV --out DIR`: every connection's flow area against angle (like the
//! paper's Figure 4), as SVG and PNG; orbit-motor tables go to the gerotor plot.

use std::path::{Path, PathBuf};

/// Arguments of `flowareas plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Table written by `flowareas mesh` or `flowareas gerotor`.
    pub csv: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "areas")]
    pub out: PathBuf,
}

/// Run `flowareas plot`.
pub fn run(a: &PlotArgs) -> Result<(), String> {
    let text = std::fs::read_to_string(&a.csv)
        .map_err(|e| format!("{}: reading failed: {e}", a.csv.display()))?;
    let header = text.lines().next().unwrap_or("");
    if header.split(',').any(|c| c.trim() == "chamber1_volume_mm3") {
        return crate::cmd_gerotor::plot(&a.csv, &a.out);
    }
    plot_valve(&a.csv, &text, &a.out)
}

fn plot_valve(path: &Path, text: &str, out: &Path) -> Result<(), String> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .clone();
    if headers.get(0) != Some("angle_deg") {
        return Err(format!(
            "{}: the first column must be angle_deg: this is not a flow-area table",
            path.display()
        ));
    }
    let area_cols: Vec<(usize, String)> = headers
        .iter()
        .enumerate()
        .filter_map(|(i, h)| h.strip_suffix("_area_mm2").map(|n| (i, n.to_string())))
        .collect();
    if area_cols.is_empty() {
        return Err(format!("{}: no *_area_mm2 column", path.display()));
    }
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); area_cols.len()];
    let mut dh: Vec<Vec<(f64, f64)>> = vec![Vec::new(); area_cols.len()];
    for (line, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let num = |i: usize| -> Result<f64, String> {
            rec.get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    format!(
                        "{}:{}: column {} is not a number",
                        path.display(),
                        line + 2,
                        i + 1
                    )
                })
        };
        let x = num(0)?;
        for (k, (i, _)) in area_cols.iter().enumerate() {
            series[k].push((x, num(*i)?));
            dh[k].push((x, num(*i + 2)?));
        }
    }
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("rotary_valve");
    let mut chart = hydrosteer_plot::Chart::new(
        "Rotary valve flow areas",
        "relative angle spool − sleeve (deg)",
        "flow area (mm²)",
    );
    let mut dchart = hydrosteer_plot::Chart::new(
        "Hydraulic diameters",
        "relative angle spool − sleeve (deg)",
        "hydraulic diameter (mm)",
    );
    for (k, (_, name)) in area_cols.iter().enumerate() {
        if series[k].iter().any(|p| p.1 > 0.0) {
            chart = chart.line(name.clone(), series[k].clone());
            dchart = dchart.line(name.clone(), dh[k].clone());
        }
    }
    let mut written = Vec::new();
    for ext in ["svg", "png"] {
        let p: PathBuf = out.join(format!("{stem}.{ext}"));
        hydrosteer_plot::write_chart(&p, &chart).map_err(|e| e.to_string())?;
        written.push(p);
    }
    let p = out.join(format!("{stem}_panels.svg"));
    hydrosteer_plot::write_panels(&p, &[chart, dchart], 1).map_err(|e| e.to_string())?;
    written.push(p);
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}

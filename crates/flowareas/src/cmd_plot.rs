//! `flowareas plot CSV --out DIR`: every connection's flow area against angle (like the
//! paper's Figure 4), as SVG and PNG; orbit-motor tables go to the gerotor plot.

use std::path::{Path, PathBuf};

use hydrosteer_geometry::csv_lines::LineIndex;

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
    // The whole table is checked before anything is drawn, so a bad table names its line
    // and leaves no folder or picture behind.
    check_table(&a.csv, &text)?;
    let header = text.lines().next().unwrap_or("");
    if header.split(',').any(|c| c.trim() == "chamber1_volume_mm3") {
        return crate::cmd_gerotor::plot(&a.csv, &a.out);
    }
    plot_valve(&a.csv, &text, &a.out)
}

/// A table `plot` can draw: a header whose first column is `angle_deg`, at least two data
/// rows of as many fields, every field a finite number, and the angles strictly increasing
/// (a line drawn through unsorted angles zigzags and looks like a real curve).
fn check_table(path: &Path, text: &str) -> Result<(), String> {
    let index = LineIndex::new(text.as_bytes(), None);
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| format!("{}:1: header row unreadable: {e}", path.display()))?
        .clone();
    if headers.get(0).map(str::trim) != Some("angle_deg") {
        return Err(format!(
            "{}:1: the first column must be angle_deg: this is not a table written by \
             `flowareas mesh` or `flowareas gerotor`",
            path.display()
        ));
    }
    let mut rows = 0usize;
    let mut previous_angle: Option<(f64, u64)> = None;
    for rec in reader.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let line = index.line(rec.position());
        if rec.len() != headers.len() {
            return Err(format!(
                "{}:{line}: {} fields, the header has {}: the table is cut short or edited; \
                 write it again with flowareas",
                path.display(),
                rec.len(),
                headers.len()
            ));
        }
        for (i, field) in rec.iter().enumerate() {
            let name = headers.get(i).unwrap_or("?");
            match field.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => {}
                _ => {
                    return Err(format!(
                        "{}:{line}: column {name}: '{field}' is not a finite number",
                        path.display()
                    ));
                }
            }
        }
        let angle: f64 = rec[0].trim().parse().unwrap_or(f64::NAN);
        if let Some((before, before_line)) = previous_angle
            && angle <= before
        {
            return Err(format!(
                "{}:{line}: angle_deg {angle} does not increase (line {before_line} has \
                 {before}): the rows must be sorted by angle, each angle once",
                path.display()
            ));
        }
        previous_angle = Some((angle, line));
        rows += 1;
    }
    if rows < 2 {
        return Err(format!(
            "{}: {rows} data row(s) below the header; a table needs at least two to draw a \
             line: write it again with flowareas",
            path.display()
        ));
    }
    Ok(())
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
    // each connection's area column and its hydraulic-diameter column, found by name: a
    // table edited by hand may not keep flowareas' area, perimeter, diameter order
    let mut area_cols: Vec<(usize, usize, String)> = Vec::new();
    for (i, h) in headers.iter().enumerate() {
        let Some(name) = h.trim().strip_suffix("_area_mm2") else {
            continue;
        };
        let wanted = format!("{name}_dh_mm");
        let Some(d) = headers.iter().position(|c| c.trim() == wanted) else {
            return Err(format!(
                "{}:1: column {} has no {wanted} beside it: write the table again with \
                 flowareas (it writes area, perimeter and hydraulic diameter per connection)",
                path.display(),
                h.trim()
            ));
        };
        area_cols.push((i, d, name.to_string()));
    }
    if area_cols.is_empty() {
        return Err(format!("{}: no *_area_mm2 column", path.display()));
    }
    // check_table has read every field as a finite number: a failure here is a bug
    let index = LineIndex::new(text.as_bytes(), None);
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); area_cols.len()];
    let mut dh: Vec<Vec<(f64, f64)>> = vec![Vec::new(); area_cols.len()];
    for rec in reader.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let num = |i: usize| -> Result<f64, String> {
            rec.get(i)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .ok_or_else(|| {
                    format!(
                        "{}:{}: column {} is not a number",
                        path.display(),
                        index.line(rec.position()),
                        i + 1
                    )
                })
        };
        let x = num(0)?;
        for (k, (i, d, _)) in area_cols.iter().enumerate() {
            series[k].push((x, num(*i)?));
            dh[k].push((x, num(*d)?));
        }
    }
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("rotary_valve");
    let mut chart = hydrosteer_plot::Chart::new(
        "Rotary valve flow areas",
        "relative angle spool − sleeve (deg, + right-hand about the valve axis)",
        "flow area (mm²)",
    );
    let mut dchart = hydrosteer_plot::Chart::new(
        "Hydraulic diameters",
        "relative angle spool − sleeve (deg, + right-hand about the valve axis)",
        "hydraulic diameter (mm)",
    );
    let mut drawn = 0;
    for (k, (_, _, name)) in area_cols.iter().enumerate() {
        if series[k].iter().any(|p| p.1 > 0.0) {
            chart = chart.line(name.clone(), series[k].clone());
            dchart = dchart.line(name.clone(), dh[k].clone());
            drawn += 1;
        }
    }
    if drawn == 0 {
        return Err(format!(
            "{}: every flow area is 0 at every angle: nothing to draw (the valve never opens \
             over this range; check the manifest's ports and the meshes)",
            path.display()
        ));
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
        say!("wrote {}", p.display());
    }
    Ok(())
}

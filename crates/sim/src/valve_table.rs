//! Reader of `areas/rotary_valve.csv`: flow area, perimeter and hydraulic diameter of every
//! spool–sleeve passage against the relative angle (spool minus sleeve, degrees).

use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::table::Table1;
use hydrosteer_geometry::csv_lines::LineIndex;

/// One passage of the valve: an orifice between two named nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct Passage {
    /// Connection name as in the table, e.g. `P-LG`.
    pub name: String,
    /// Upstream node name (first part of the name).
    pub from: String,
    /// Downstream node name (second part).
    pub to: String,
    /// Table column of the area (m²).
    pub area_col: usize,
    /// Table column of the hydraulic diameter (m).
    pub dh_col: usize,
}

/// The valve table in SI units: abscissa in radians, areas in m², diameters in m.
#[derive(Debug, Clone)]
pub struct ValveTable {
    /// File it came from.
    pub path: PathBuf,
    /// Interpolation table.
    pub table: Table1,
    /// Passages in column order.
    pub passages: Vec<Passage>,
}

fn table_err(path: &Path, message: impl Into<String>) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A CSV of numbers with a header, and the file's line of each row.
pub(crate) struct NumericCsv {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// 1-based line in the file of each row (blank and `#` lines counted), for messages.
    pub lines: Vec<u64>,
}

/// The first column (an angle in degrees) strictly increasing, checked in the file's own terms
/// (its unit, its line numbers) before a table sees radians and row indices.
pub(crate) fn first_column_increasing(
    path: &Path,
    header: &[String],
    rows: &[Vec<f64>],
    lines: &[u64],
) -> Result<(), SimError> {
    let name = header.first().map_or("angle_deg", String::as_str);
    for (k, w) in rows.windows(2).enumerate() {
        if w[1][0].partial_cmp(&w[0][0]) != Some(std::cmp::Ordering::Greater) {
            return Err(table_err(
                path,
                format!(
                    "line {}: {name} {} is not above {} on line {}: the angles must be strictly increasing",
                    lines[k + 1],
                    w[1][0],
                    w[0][0],
                    lines[k]
                ),
            ));
        }
    }
    Ok(())
}

/// Read every row of a CSV with a header into numbers; messages give the line.
pub(crate) fn read_numeric_csv(path: &Path) -> Result<NumericCsv, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| table_err(path, format!("bad header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let index = LineIndex::new(text.as_bytes(), Some(b'#'));
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    for rec in reader.records() {
        let rec =
            rec.map_err(|e| table_err(path, format!("line {}: {e}", index.line(e.position()))))?;
        let line = index.line(rec.position());
        let mut row = Vec::with_capacity(rec.len());
        for (j, field) in rec.iter().enumerate() {
            let v: f64 = field.parse().map_err(|_| {
                table_err(
                    path,
                    format!(
                        "line {line}: column `{}`: `{field}` is not a number",
                        header[j]
                    ),
                )
            })?;
            if !v.is_finite() {
                return Err(table_err(
                    path,
                    format!("line {line}: column `{}` is not finite", header[j]),
                ));
            }
            row.push(v);
        }
        rows.push(row);
        lines.push(line);
    }
    if rows.len() < 2 {
        return Err(table_err(path, "needs at least two data rows"));
    }
    Ok(NumericCsv {
        header,
        rows,
        lines,
    })
}

/// Passages every steering unit of this model's topology needs: metering in (P-LG, P-RG),
/// out to the cylinder lines (LG-L, RG-R) and the return of the other line (L-T, R-T). Without
/// any one of them the unit cannot steer one way; the load-sensing ones are optional.
pub const REQUIRED_PASSAGES: [&str; 6] = ["P-LG", "P-RG", "LG-L", "RG-R", "L-T", "R-T"];

/// Column suffixes of a valve table, with their units.
const SUFFIXES: [&str; 3] = ["_area_mm2", "_perimeter_mm", "_dh_mm"];

/// Every header is `angle_deg` (first) or `<A-B>` with one of [`SUFFIXES`], and none twice: a
/// column in another unit (`_area_in2`) or a misspelt one would otherwise be left out without
/// a word, and the passage with it.
fn check_header(path: &Path, header: &[String]) -> Result<(), SimError> {
    if header.first().map(String::as_str) != Some("angle_deg") {
        return Err(table_err(path, "first column must be `angle_deg`"));
    }
    for (j, h) in header.iter().enumerate() {
        if let Some(k) = header[..j].iter().position(|g| g == h) {
            return Err(table_err(
                path,
                format!(
                    "column `{h}` appears twice (columns {} and {})",
                    k + 1,
                    j + 1
                ),
            ));
        }
        if j == 0 {
            continue;
        }
        let Some(name) = SUFFIXES.iter().find_map(|x| h.strip_suffix(x)) else {
            return Err(table_err(
                path,
                format!(
                    "column `{h}` is not a valve-table column: after `angle_deg` every column is `<A-B>_area_mm2`, `<A-B>_perimeter_mm` or `<A-B>_dh_mm` (areas in mm², lengths in mm), as `flowareas mesh` writes them"
                ),
            ));
        };
        if !header.iter().any(|g| *g == format!("{name}_area_mm2")) {
            return Err(table_err(
                path,
                format!("column `{h}` has no `{name}_area_mm2` beside it"),
            ));
        }
    }
    Ok(())
}

impl ValveTable {
    /// Read a valve table; every `C_area_mm2` column needs its `C_dh_mm` (or `C_perimeter_mm`),
    /// the angles must increase, and [`REQUIRED_PASSAGES`] must be there.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let NumericCsv {
            header,
            rows,
            lines,
        } = read_numeric_csv(path)?;
        check_header(path, &header)?;
        first_column_increasing(path, &header, &rows, &lines)?;
        let col = |name: &str| header.iter().position(|h| h == name);
        let column = |j: usize| rows.iter().map(|r| r[j]).collect::<Vec<f64>>();
        let mut columns = Vec::new();
        let mut passages = Vec::new();
        for h in &header {
            let Some(name) = h.strip_suffix("_area_mm2") else {
                continue;
            };
            let Some((from, to)) = name.split_once('-') else {
                return Err(table_err(
                    path,
                    format!("column `{h}`: connection name must be `A-B`"),
                ));
            };
            let area: Vec<f64> = column(col(h).unwrap()).iter().map(|a| a * 1e-6).collect();
            if let Some((k, a)) = area.iter().enumerate().find(|(_, a)| **a < 0.0) {
                return Err(table_err(
                    path,
                    format!("line {}: `{h}` is negative ({} mm²)", lines[k], a * 1e6),
                ));
            }
            let dh: Vec<f64> = if let Some(j) = col(&format!("{name}_dh_mm")) {
                column(j).iter().map(|d| d * 1e-3).collect()
            } else if let Some(j) = col(&format!("{name}_perimeter_mm")) {
                let per = column(j);
                area.iter()
                    .zip(&per)
                    .map(|(a, p)| if *p > 0.0 { 4.0 * a / (p * 1e-3) } else { 0.0 })
                    .collect()
            } else {
                return Err(table_err(
                    path,
                    format!(
                        "connection `{name}` has an area but neither `{name}_dh_mm` nor `{name}_perimeter_mm`"
                    ),
                ));
            };
            if let Some((k, _)) = area
                .iter()
                .zip(&dh)
                .enumerate()
                .find(|(_, (a, d))| **a > 0.0 && **d <= 0.0)
            {
                return Err(table_err(
                    path,
                    format!(
                        "line {}: `{name}` has an area but no hydraulic diameter",
                        lines[k]
                    ),
                ));
            }
            passages.push(Passage {
                name: name.to_string(),
                from: from.to_string(),
                to: to.to_string(),
                area_col: columns.len(),
                dh_col: columns.len() + 1,
            });
            columns.push(area);
            columns.push(dh);
        }
        if passages.is_empty() {
            return Err(table_err(path, "no `<A-B>_area_mm2` columns"));
        }
        let missing: Vec<&str> = REQUIRED_PASSAGES
            .iter()
            .copied()
            .filter(|r| !passages.iter().any(|p| p.name == *r))
            .collect();
        if !missing.is_empty() {
            return Err(table_err(
                path,
                format!(
                    "no area for {}: a steering unit needs {} (LS-T, LS-L, LS-R are optional); regenerate the table with `flowareas mesh` or add the columns",
                    missing.join(", "),
                    REQUIRED_PASSAGES.join(", ")
                ),
            ));
        }
        let x = column(0).iter().map(|d| d.to_radians()).collect();
        let table = Table1::new(x, columns, None).map_err(|m| table_err(path, m))?;
        Ok(Self {
            path: path.to_path_buf(),
            table,
            passages,
        })
    }

    /// Angles the table covers (rad): first and last row.
    pub fn range(&self) -> (f64, f64) {
        let x = self.table.x();
        (x[0], x[x.len() - 1])
    }

    /// Area (m²) of the passage named `name` at relative angle `angle` (rad), if it exists.
    pub fn area_at(&self, name: &str, angle: f64) -> Option<f64> {
        let p = self.passages.iter().find(|p| p.name == name)?;
        Some(self.table.at(p.area_col, &self.table.locate(angle)))
    }
}

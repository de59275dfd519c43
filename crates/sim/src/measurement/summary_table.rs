//! Summary tables: one row per rig condition with the average steering torque each way, like
//! paper Table 2. Columns (all required, units in the names): `speed_rpm`, `relief_bar`,
//! `torque_cw_Nm`, `torque_ccw_Nm` (magnitudes: the mean torque to steer). Checked like the
//! time series: unknown or wrongly-united columns, non-numbers, repeated conditions are
//! errors with line and column; a missing torque is an error unless the campaign masks it.

use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::measurement::time_series::Missing;
use hydrosteer_geometry::csv_lines::{LineIndex, blank_empty_rows};

/// One condition.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Line of the file.
    pub line: u64,
    /// Wheel speed (rad/s).
    pub speed: f64,
    /// Relief cracking pressure (Pa).
    pub relief: f64,
    /// Mean clockwise torque magnitude (N·m), NaN if masked.
    pub torque_cw: f64,
    /// Mean anticlockwise torque magnitude (N·m), NaN if masked.
    pub torque_ccw: f64,
}

/// A checked summary table.
#[derive(Debug, Clone)]
pub struct SummaryTable {
    /// The file.
    pub path: PathBuf,
    /// Rows in file order.
    pub rows: Vec<SummaryRow>,
    /// Masked cells as (line, column name).
    pub masked: Vec<(u64, String)>,
}

const COLUMNS: [&str; 4] = ["speed_rpm", "relief_bar", "torque_cw_Nm", "torque_ccw_Nm"];

fn err(path: &Path, message: String) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message,
    }
}

/// Read and check a summary table.
pub fn read(path: &Path, missing: Missing) -> Result<SummaryTable, SimError> {
    let bytes = std::fs::read(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    // rows without values (`,,,`, blanks) are skipped as blank lines, line numbers kept
    let bytes = blank_empty_rows(&bytes);
    let index = LineIndex::new(&bytes, Some(b'#'));
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes.as_slice());
    let header = rdr
        .headers()
        .map_err(|e| {
            let line = index.line(e.position()).max(1);
            err(path, format!("line {line}: cannot read the header: {e}"))
        })?
        .clone();
    // `#` lines may come before the header
    let hl = index.line(header.position()).max(1);
    let mut at = [usize::MAX; 4];
    for (k, name) in header.iter().enumerate() {
        let here = format!("line {hl}, column {} (`{name}`)", k + 1);
        match COLUMNS.iter().position(|c| *c == name) {
            Some(j) if at[j] != usize::MAX => {
                return Err(err(path, format!("{here}: column appears twice")));
            }
            Some(j) => at[j] = k,
            None => {
                let hint = COLUMNS
                    .iter()
                    .find(|c| {
                        let q = c.rsplit_once('_').unwrap().0;
                        name == q || name.starts_with(&format!("{q}_"))
                    })
                    .map(|c| format!("this quantity is written as `{c}`: rename and convert"))
                    .unwrap_or_else(|| format!("unknown column; expected {}", COLUMNS.join(", ")));
                return Err(err(path, format!("{here}: {hint}")));
            }
        }
    }
    if let Some(j) = at.iter().position(|k| *k == usize::MAX) {
        return Err(err(path, format!("line {hl}: no `{}` column", COLUMNS[j])));
    }
    let mut rows: Vec<SummaryRow> = Vec::new();
    let mut masked = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = index.line(e.position());
            err(path, format!("line {line}: {e}"))
        })?;
        let line = index.line(rec.position());
        let mut v = [0.0; 4];
        for j in 0..4 {
            let k = at[j];
            let s = rec.get(k).unwrap_or("");
            let here = format!("line {line}, column {} (`{}`)", k + 1, COLUMNS[j]);
            if s.is_empty() || s.eq_ignore_ascii_case("nan") || s.eq_ignore_ascii_case("na") {
                if j >= 2 && missing == Missing::Mask {
                    masked.push((line, COLUMNS[j].to_string()));
                    v[j] = f64::NAN;
                    continue;
                }
                return Err(err(
                    path,
                    format!(
                        "{here}: missing value{}",
                        if j >= 2 {
                            "; set `missing = \"mask\"` to leave it out"
                        } else {
                            ": the condition must be known"
                        }
                    ),
                ));
            }
            let x: f64 = s
                .parse()
                .map_err(|_| err(path, format!("{here}: `{s}` is not a number")))?;
            let ok = x.is_finite() && if j < 2 { x > 0.0 } else { x >= 0.0 };
            if !ok {
                return Err(err(
                    path,
                    format!("{here}: {s} must be a finite, positive number"),
                ));
            }
            v[j] = x;
        }
        let row = SummaryRow {
            line,
            speed: v[0] * std::f64::consts::TAU / 60.0,
            relief: v[1] * 1e5,
            torque_cw: v[2],
            torque_ccw: v[3],
        };
        if let Some(prev) = rows
            .iter()
            .find(|r| r.speed == row.speed && r.relief == row.relief)
        {
            return Err(err(
                path,
                format!(
                    "line {line}: the condition {} rpm, {} bar repeats line {}",
                    v[0], v[1], prev.line
                ),
            ));
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(err(path, "no data rows".to_string()));
    }
    if rows
        .iter()
        .all(|r| r.torque_cw.is_nan() && r.torque_ccw.is_nan())
    {
        return Err(err(
            path,
            "every torque (`torque_cw_Nm`, `torque_ccw_Nm`) is missing, so no torque is left to compare; give at least one or drop the table from the campaign".to_string(),
        ));
    }
    Ok(SummaryTable {
        path: path.to_path_buf(),
        rows,
        masked,
    })
}

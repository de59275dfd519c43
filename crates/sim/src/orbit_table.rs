//! Reader of `areas/orbit_*.csv`: per-chamber volume, dV/dθ and commutation areas against the
//! internal-gear angle over one revolution.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::table::Table1;
use crate::valve_table::{NumericCsv, first_column_increasing, read_numeric_csv};

/// Columns for chamber `i` in [`OrbitTable::table`]: base index `6 i`, then these offsets.
pub mod col {
    /// Volume (m³).
    pub const VOLUME: usize = 0;
    /// dV/dθ (m³/rad).
    pub const DVDTHETA: usize = 1;
    /// IN-port area (m²).
    pub const IN_AREA: usize = 2;
    /// IN-port hydraulic diameter (m).
    pub const IN_DH: usize = 3;
    /// OUT-port area (m²).
    pub const OUT_AREA: usize = 4;
    /// OUT-port hydraulic diameter (m).
    pub const OUT_DH: usize = 5;
}

/// An orbit-motor table in SI units, periodic in the gear angle (rad).
#[derive(Debug, Clone)]
pub struct OrbitTable {
    /// File it came from.
    pub path: PathBuf,
    /// Number of chambers N.
    pub chambers: usize,
    /// Interpolation table, 6 columns per chamber (see [`col`]).
    pub table: Table1,
}

fn table_err(path: &Path, message: impl Into<String>) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

impl OrbitTable {
    /// Read a table with `chamber{i}_*` columns for i = 1..N (N found from the header).
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let NumericCsv {
            header,
            mut rows,
            lines,
        } = read_numeric_csv(path)?;
        if header.first().map(String::as_str) != Some("angle_deg") {
            return Err(table_err(path, "first column must be `angle_deg`"));
        }
        first_column_increasing(path, &header, &rows, &lines)?;
        let chambers = (1..)
            .take_while(|i| {
                header
                    .iter()
                    .any(|h| h == &format!("chamber{i}_volume_mm3"))
            })
            .count();
        if chambers < 3 {
            return Err(table_err(
                path,
                format!(
                    "found {chambers} chambers (`chamber<i>_volume_mm3`); a gerotor has at least 3"
                ),
            ));
        }
        let x0 = rows[0][0];
        let span = rows[rows.len() - 1][0] - x0;
        if span > 360.0 + 1e-6 {
            return Err(table_err(
                path,
                format!("angle_deg spans {span}°, more than one revolution"),
            ));
        }
        // closing the period bridges only the last step; a wider gap (angles in radians, a
        // table cut short) would be bridged by one interpolated interval without a word
        let step = rows
            .windows(2)
            .map(|w| w[1][0] - w[0][0])
            .fold(0.0, f64::max);
        let increasing = rows.windows(2).all(|w| w[1][0] > w[0][0]);
        if increasing && 360.0 - span > step + 1e-6 {
            return Err(table_err(
                path,
                format!(
                    "angle_deg covers {x0}…{}°, not one revolution: {:.6}° are missing before \
                     {}°, more than its largest step ({step}°). Are the angles in radians, or \
                     is the table cut short? Regenerate it with `flowareas gerotor`",
                    rows[rows.len() - 1][0],
                    360.0 - span,
                    x0 + 360.0
                ),
            ));
        }
        if span < 360.0 - 1e-6 {
            // close the period with the first row
            let mut first = rows[0].clone();
            first[0] += 360.0;
            rows.push(first);
        }
        let mut columns = Vec::with_capacity(6 * chambers);
        for i in 1..=chambers {
            let get = |suffix: &str| -> Result<Vec<f64>, SimError> {
                let name = format!("chamber{i}_{suffix}");
                let j = header
                    .iter()
                    .position(|h| *h == name)
                    .ok_or_else(|| table_err(path, format!("missing column `{name}`")))?;
                Ok(rows.iter().map(|r| r[j]).collect())
            };
            let volume: Vec<f64> = get("volume_mm3")?.iter().map(|v| v * 1e-9).collect();
            if let Some((k, v)) = volume.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                return Err(table_err(
                    path,
                    format!(
                        "line {}: chamber{i}_volume_mm3 = {} is not positive (a chamber needs a dead volume)",
                        lines[k],
                        v * 1e9
                    ),
                ));
            }
            let dv: Vec<f64> = get("dvdtheta_mm3_per_rad")?
                .iter()
                .map(|v| v * 1e-9)
                .collect();
            columns.push(volume);
            columns.push(dv);
            for port in ["in", "out"] {
                let area: Vec<f64> = get(&format!("{port}_area_mm2"))?
                    .iter()
                    .map(|a| a * 1e-6)
                    .collect();
                let per: Vec<f64> = get(&format!("{port}_perimeter_mm"))?
                    .iter()
                    .map(|p| p * 1e-3)
                    .collect();
                if let Some((k, a)) = area.iter().enumerate().find(|(_, a)| **a < 0.0) {
                    return Err(table_err(
                        path,
                        format!(
                            "line {}: chamber{i}_{port}_area_mm2 is negative ({})",
                            lines[k],
                            a * 1e6
                        ),
                    ));
                }
                let dh = area
                    .iter()
                    .zip(&per)
                    .map(|(a, p)| if *p > 0.0 { 4.0 * a / p } else { 0.0 })
                    .collect();
                columns.push(area);
                columns.push(dh);
            }
        }
        let x = rows.iter().map(|r| r[0].to_radians()).collect();
        let table = Table1::new(x, columns, Some(TAU)).map_err(|m| table_err(path, m))?;
        Ok(Self {
            path: path.to_path_buf(),
            chambers,
            table,
        })
    }

    /// Displacement per revolution (m³): Σ over chambers of the positive part of dV/dθ,
    /// integrated over one revolution (trapezoid rule on the table rows).
    pub fn displacement(&self) -> f64 {
        let x = self.table.x();
        let mut total = 0.0;
        for i in 0..self.chambers {
            let dv = self.table.column(6 * i + col::DVDTHETA);
            for k in 0..x.len() - 1 {
                total += 0.5 * (dv[k].max(0.0) + dv[k + 1].max(0.0)) * (x[k + 1] - x[k]);
            }
        }
        total
    }
}

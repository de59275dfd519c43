//! The valve table (`areas/rotary_valve.csv`) as plain columns in memory, and the flow-area
//! transforms a sweep applies to one connection's curve:
//!
//! * `shift` by Δθ: A'(φ) = A(φ − Δθ), the curve moved towards positive angles by Δθ (and the
//!   perimeter and hydraulic diameter with it), linear between rows, held at the table ends;
//! * `scale` by k: A' = k A and P' = k P, so D_h = 4A/P is kept (k alike openings in parallel);
//! * `stretch` by k about neutral: A'(φ) = A(φ / k), an opening interval [−a, a] becomes
//!   [−k a, k a] (the LS-T drain of paper Fig. 18B).

use std::path::Path;

use crate::error::SimError;
use crate::valve_table::{NumericCsv, read_numeric_csv};

/// Columns of a valve table.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveCsv {
    /// Header (`angle_deg`, then `C_area_mm2`, `C_perimeter_mm`, `C_dh_mm` per connection).
    pub header: Vec<String>,
    /// Columns, in header order; column 0 is the angle (deg).
    pub columns: Vec<Vec<f64>>,
}

/// How one connection's curve is changed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transform {
    /// Move by this many degrees.
    Shift(f64),
    /// Multiply area and perimeter.
    Scale(f64),
    /// Stretch the angle axis about 0 by this ratio.
    Stretch(f64),
}

/// Linear interpolation of (x, y) at `t`, held at the ends; `x` increasing.
pub fn interpolate(x: &[f64], y: &[f64], t: f64) -> f64 {
    if t <= x[0] {
        return y[0];
    }
    let n = x.len();
    if t >= x[n - 1] {
        return y[n - 1];
    }
    let i = x.partition_point(|v| *v <= t).max(1) - 1;
    let s = (t - x[i]) / (x[i + 1] - x[i]);
    y[i] + s * (y[i + 1] - y[i])
}

impl ValveCsv {
    /// Read a valve table file.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let NumericCsv { header, rows, .. } = read_numeric_csv(path)?;
        if header.first().map(String::as_str) != Some("angle_deg") {
            return Err(SimError::Table {
                path: path.to_path_buf(),
                message: "first column must be `angle_deg`".into(),
            });
        }
        let columns = (0..header.len())
            .map(|j| rows.iter().map(|r| r[j]).collect())
            .collect();
        Ok(ValveCsv { header, columns })
    }

    /// Connection names, in column order.
    pub fn connections(&self) -> Vec<String> {
        self.header
            .iter()
            .filter_map(|h| h.strip_suffix("_area_mm2").map(str::to_string))
            .collect()
    }

    /// Angles (deg).
    pub fn angles(&self) -> &[f64] {
        &self.columns[0]
    }

    /// The area column (mm²) of a connection.
    pub fn area(&self, connection: &str) -> Option<&[f64]> {
        let name = format!("{connection}_area_mm2");
        let j = self.header.iter().position(|h| *h == name)?;
        Some(&self.columns[j])
    }

    /// Column indices of a connection's area, perimeter and hydraulic diameter (those present).
    fn connection_columns(&self, connection: &str) -> Vec<usize> {
        ["area_mm2", "perimeter_mm", "dh_mm"]
            .iter()
            .filter_map(|s| {
                let name = format!("{connection}_{s}");
                self.header.iter().position(|h| *h == name)
            })
            .collect()
    }

    /// Apply `t` to `connection`; an unknown connection is an error listing the known ones.
    pub fn transform(&mut self, connection: &str, t: Transform) -> Result<(), String> {
        let cols = self.connection_columns(connection);
        if cols.is_empty() {
            return Err(format!(
                "the valve table has no connection `{connection}`; it has {}",
                self.connections().join(", ")
            ));
        }
        let x = self.columns[0].clone();
        for j in cols {
            let y = self.columns[j].clone();
            let is_dh = self.header[j].ends_with("_dh_mm");
            self.columns[j] = match t {
                Transform::Shift(d) => x.iter().map(|a| interpolate(&x, &y, a - d)).collect(),
                Transform::Stretch(k) => {
                    if k <= 0.0 {
                        return Err(format!("stretch ratio {k} must be positive"));
                    }
                    x.iter().map(|a| interpolate(&x, &y, a / k)).collect()
                }
                Transform::Scale(k) => {
                    if k < 0.0 {
                        return Err(format!("scale factor {k} must not be negative"));
                    }
                    if is_dh {
                        y
                    } else {
                        y.iter().map(|v| v * k).collect()
                    }
                }
            };
        }
        Ok(())
    }

    /// The CSV text, in the format `flowareas mesh` writes.
    pub fn csv_text(&self) -> String {
        let mut s = self.header.join(",");
        s.push('\n');
        for i in 0..self.columns[0].len() {
            for (j, c) in self.columns.iter().enumerate() {
                if j > 0 {
                    s.push(',');
                }
                s.push_str(&format!("{}", c[i]));
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> ValveCsv {
        let x: Vec<f64> = (0..=40).map(|i| -2.0 + 0.1 * i as f64).collect();
        // A ramp opening at 0.5° to 1 mm² at 1.5°.
        let a: Vec<f64> = x.iter().map(|v| (v - 0.5).clamp(0.0, 1.0)).collect();
        let p: Vec<f64> = a.iter().map(|v| 4.0 * v).collect();
        let d: Vec<f64> = a.iter().map(|v| if *v > 0.0 { 1.0 } else { 0.0 }).collect();
        ValveCsv {
            header: vec![
                "angle_deg".into(),
                "LS-T_area_mm2".into(),
                "LS-T_perimeter_mm".into(),
                "LS-T_dh_mm".into(),
            ],
            columns: vec![x, a, p, d],
        }
    }

    #[test]
    fn shift_scale_stretch_by_hand() {
        let mut t = table();
        t.transform("LS-T", Transform::Shift(0.5)).unwrap();
        // Opens at 1.0° now: A(1.5°) = 0.5 mm², A(1.0°) = 0.
        let a = t.area("LS-T").unwrap();
        assert!((a[35] - 0.5).abs() < 1e-12 && a[30].abs() < 1e-12, "{a:?}");
        let mut s = table();
        s.transform("LS-T", Transform::Scale(2.0)).unwrap();
        assert!((s.area("LS-T").unwrap()[35] - 2.0).abs() < 1e-12);
        assert_eq!(s.columns[3], table().columns[3]);
        let mut k = table();
        k.transform("LS-T", Transform::Stretch(2.0)).unwrap();
        // A'(φ) = A(φ/2): opens at 1.0°, A'(2.0°) = A(1.0°) = 0.5.
        assert!((k.area("LS-T").unwrap()[40] - 0.5).abs() < 1e-12);
        let e = k.transform("P-LG", Transform::Shift(1.0)).unwrap_err();
        assert!(e.contains("LS-T"), "{e}");
        // Text round trip.
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("v.csv");
        std::fs::write(&p, t.csv_text()).unwrap();
        assert_eq!(ValveCsv::read(&p).unwrap(), t);
    }
}

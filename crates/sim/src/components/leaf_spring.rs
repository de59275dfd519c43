//! Leaf-spring pack between spool and sleeve, given as a characteristic table.
//!
//! ```text
//! T_spring = f(Δθ),   Δθ = θ_spool − θ_sleeve
//! ```
//! piecewise-linearly interpolated in a table `angle_deg, torque_Nm` (any shape: preload, non-linear,
//! non-symmetric); held constant beyond its ends (the pin stop takes over there).
//! Ports: spool flange (receives −T_spring), sleeve flange (receives +T_spring).
//! Parameters: the table file (`angle_deg` strictly increasing, must span at least ±1°;
//! torque must rise with angle so the spring centres the valve).

use std::path::Path;

use crate::error::SimError;
use crate::real::Real;
use crate::table::Table1;
use crate::valve_table::{NumericCsv, first_column_increasing, read_numeric_csv};

/// Tabulated spring characteristic (angle in rad, torque in N·m).
#[derive(Debug, Clone)]
pub struct LeafSpring {
    table: Table1,
}

impl LeafSpring {
    /// From points (rad, N·m).
    pub fn from_points(angle: Vec<f64>, torque: Vec<f64>) -> Result<Self, String> {
        if torque.windows(2).any(|w| w[1] < w[0]) {
            return Err(
                "torque must not decrease with angle (the spring must centre the valve)".into(),
            );
        }
        Ok(Self {
            // the characteristic's corners (preload) are meant: interpolate linearly
            table: Table1::new(angle, vec![torque], None)?.piecewise_linear(),
        })
    }

    /// Read `angle_deg, torque_Nm`.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let NumericCsv {
            header,
            rows,
            lines,
        } = read_numeric_csv(path)?;
        if header != ["angle_deg", "torque_Nm"] {
            return Err(SimError::Table {
                path: path.to_path_buf(),
                message: format!("columns must be `angle_deg, torque_Nm`, found {header:?}"),
            });
        }
        first_column_increasing(path, &header, &rows, &lines)?;
        let angle: Vec<f64> = rows.iter().map(|r| r[0].to_radians()).collect();
        let torque = rows.iter().map(|r| r[1]).collect();
        if angle[0] > -1f64.to_radians() || angle[angle.len() - 1] < 1f64.to_radians() {
            return Err(SimError::Table {
                path: path.to_path_buf(),
                message: "angle_deg must span at least -1..1 degrees".into(),
            });
        }
        Self::from_points(angle, torque).map_err(|m| SimError::Table {
            path: path.to_path_buf(),
            message: m,
        })
    }

    /// Spring torque (N·m) at relative angle `delta` (rad).
    #[inline]
    pub fn torque<T: Real>(&self, delta: T) -> T {
        self.table.at(0, &self.table.locate(delta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_a_non_symmetric_table_by_hand() {
        let d = |x: f64| x.to_radians();
        let s = LeafSpring::from_points(
            vec![d(-15.0), d(-0.1), d(0.1), d(15.0)],
            vec![-3.5, -0.6, 0.7, 3.9],
        )
        .unwrap();
        // at +5°: 0.7 + (3.9 − 0.7)·(5 − 0.1)/(15 − 0.1) = 1.752349 N·m
        assert!((s.torque(d(5.0)) - 1.752349f64).abs() < 1e-6);
        // at −5°: −0.6 + (−3.5 + 0.6)·(4.9/14.9) = −1.553691 N·m
        assert!((s.torque(d(-5.0)) + 1.553691f64).abs() < 1e-6);
        assert!(LeafSpring::from_points(vec![0.0, 1.0], vec![1.0, 0.0]).is_err());
    }
}

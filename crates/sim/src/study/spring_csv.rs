//! The leaf-spring characteristic (`angle_deg, torque_Nm`) in memory, and the changes a sweep
//! makes to it (paper Figs. 13-14):
//!
//! * `spring.scale` k: T'(φ) = k T(φ), the whole characteristic (preload and slope) softer or
//!   stiffer with the same shape;
//! * `spring.stiffness` k: T'(φ) = T(0±) + k (T(φ) − T(0±)) on each side, the slope scaled with
//!   the preload kept (T(0±) is the torque just beside neutral, the preload step);
//! * `spring.neutral_width` w: inside |φ| < w the characteristic is replaced by the straight
//!   line from T(−w) to T(w): the preload step is spread over ±w, a softer slope around
//!   neutral.

use std::path::Path;

use super::valve_csv::interpolate;
use crate::error::SimError;
use crate::valve_table::{NumericCsv, read_numeric_csv};

/// Points of a spring characteristic (deg, N·m), angle increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringCsv {
    /// Angles (deg).
    pub angle_deg: Vec<f64>,
    /// Torques (N·m).
    pub torque_nm: Vec<f64>,
}

impl SpringCsv {
    /// Read `angle_deg, torque_Nm`.
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let NumericCsv { header, rows, .. } = read_numeric_csv(path)?;
        if header != ["angle_deg", "torque_Nm"] {
            return Err(SimError::Table {
                path: path.to_path_buf(),
                message: format!("columns must be `angle_deg, torque_Nm`, found {header:?}"),
            });
        }
        Ok(SpringCsv {
            angle_deg: rows.iter().map(|r| r[0]).collect(),
            torque_nm: rows.iter().map(|r| r[1]).collect(),
        })
    }

    /// Torque at `deg`, linear between points.
    pub fn at(&self, deg: f64) -> f64 {
        interpolate(&self.angle_deg, &self.torque_nm, deg)
    }

    /// T' = k T.
    pub fn scale(&mut self, k: f64) -> Result<(), String> {
        if k <= 0.0 {
            return Err(format!("spring.scale {k} must be positive"));
        }
        self.torque_nm.iter_mut().for_each(|t| *t *= k);
        Ok(())
    }

    /// Slope scaled by k, preload kept (see the module doc).
    pub fn stiffness(&mut self, k: f64) -> Result<(), String> {
        if k <= 0.0 {
            return Err(format!("spring.stiffness {k} must be positive"));
        }
        // The preload on each side: the torque at the first point beyond neutral.
        let plus = self
            .angle_deg
            .iter()
            .position(|a| *a > 0.0)
            .map(|i| self.torque_nm[i])
            .unwrap_or(0.0);
        let minus = self
            .angle_deg
            .iter()
            .rposition(|a| *a < 0.0)
            .map(|i| self.torque_nm[i])
            .unwrap_or(0.0);
        for (a, t) in self.angle_deg.iter().zip(self.torque_nm.iter_mut()) {
            if *a > 0.0 {
                *t = plus + k * (*t - plus);
            } else if *a < 0.0 {
                *t = minus + k * (*t - minus);
            }
        }
        Ok(())
    }

    /// Spread the neutral step over ±w degrees (see the module doc).
    pub fn neutral_width(&mut self, w: f64) -> Result<(), String> {
        let (lo, hi) = (self.angle_deg[0], self.angle_deg[self.angle_deg.len() - 1]);
        if !(w > 0.0 && -w > lo && w < hi) {
            return Err(format!(
                "spring.neutral_width {w}° must be positive and inside the table ({lo}..{hi}°)"
            ));
        }
        let (tm, tp) = (self.at(-w), self.at(w));
        let mut a = Vec::new();
        let mut t = Vec::new();
        for (x, y) in self.angle_deg.iter().zip(&self.torque_nm) {
            if *x < -w {
                a.push(*x);
                t.push(*y);
            }
        }
        a.extend([-w, w]);
        t.extend([tm, tp]);
        for (x, y) in self.angle_deg.iter().zip(&self.torque_nm) {
            if *x > w {
                a.push(*x);
                t.push(*y);
            }
        }
        self.angle_deg = a;
        self.torque_nm = t;
        Ok(())
    }

    /// The CSV text.
    pub fn csv_text(&self) -> String {
        let mut s = String::from("angle_deg,torque_Nm\n");
        for (a, t) in self.angle_deg.iter().zip(&self.torque_nm) {
            s.push_str(&format!("{a},{t}\n"));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn baseline() -> SpringCsv {
        // preload 0.5 N·m reached at ±0.1°, 0.15 N·m/deg beyond.
        SpringCsv {
            angle_deg: vec![-15.0, -0.1, 0.0, 0.1, 15.0],
            torque_nm: vec![-0.5 - 0.15 * 14.9, -0.5, 0.0, 0.5, 0.5 + 0.15 * 14.9],
        }
    }

    #[test]
    fn scale_stiffness_and_neutral_width_by_hand() {
        let mut s = baseline();
        s.scale(0.5).unwrap();
        assert!((s.at(10.0) - 0.5 * (0.5 + 0.15 * 9.9)).abs() < 1e-12);
        let mut k = baseline();
        k.stiffness(2.0).unwrap();
        assert!((k.at(10.0) - (0.5 + 0.3 * 9.9)).abs() < 1e-12);
        assert!((k.at(-10.0) + (0.5 + 0.3 * 9.9)).abs() < 1e-12);
        assert!((k.at(0.1) - 0.5).abs() < 1e-12);
        let mut w = baseline();
        w.neutral_width(1.0).unwrap();
        let t1 = 0.5 + 0.15 * 0.9;
        assert!((w.at(1.0) - t1).abs() < 1e-12);
        assert!((w.at(0.5) - 0.5 * t1).abs() < 1e-12, "{}", w.at(0.5));
        assert!((w.at(5.0) - baseline().at(5.0)).abs() < 1e-12);
        assert!(w.neutral_width(20.0).is_err());
        assert!(s.scale(-1.0).is_err());
    }
}

//! One-dimensional tables with monotone cubic (PCHIP, Fritsch–Carlson) interpolation,
//! evaluated in any [`Real`] scalar.
//!
//! The abscissa must be strictly increasing; columns share it. Outside the range the end
//! values are held (valve tables) or the abscissa wraps (periodic orbit tables). PCHIP passes
//! through every sample, never overshoots between them (an area stays ≥ 0, a monotone curve
//! stays monotone) and is C¹: a linear interpolant's slope jumps at every row, and each jump
//! costs the stiff solver a step rejection (measured: about 2× the steps on a rig run).

use crate::real::Real;

/// Columns of samples over one strictly increasing abscissa.
#[derive(Debug, Clone)]
pub struct Table1 {
    x: Vec<f64>,
    columns: Vec<Vec<f64>>,
    /// Cubic coefficients `[y0, m0, c2, c3]` of every column on every interval, interval-major
    /// (`coef[(i · ncols + k) · 4 ..]`), so one evaluation of all columns at one location
    /// reads one contiguous block instead of four scattered vectors per column (the orbit
    /// tables have 84 columns of 3601 rows: the scattered layout missed the cache on every
    /// right-hand side).
    coef: Vec<f64>,
    /// `Some(step)` when the abscissa is uniform to 1e-9 relative: O(1) lookup.
    uniform_step: Option<f64>,
    /// `Some(period)` when the abscissa wraps.
    period: Option<f64>,
    /// Piecewise-linear instead of PCHIP (for characteristics a person wrote as corners).
    linear: bool,
}

/// Where a point falls in a table: interval index and weight of its upper end.
#[derive(Debug, Clone, Copy)]
pub struct Location<T> {
    i: usize,
    w: T,
}

impl Table1 {
    /// Build from an abscissa and columns; checks lengths and monotonicity.
    pub fn new(x: Vec<f64>, columns: Vec<Vec<f64>>, period: Option<f64>) -> Result<Self, String> {
        if x.len() < 2 {
            return Err("a table needs at least two rows".into());
        }
        for (k, w) in x.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(format!(
                    "abscissa not strictly increasing at data row {} ({} then {})",
                    k + 2,
                    w[0],
                    w[1]
                ));
            }
        }
        for col in &columns {
            if col.len() != x.len() {
                return Err("column length differs from the abscissa".into());
            }
        }
        let h = (x[x.len() - 1] - x[0]) / (x.len() - 1) as f64;
        let uniform = x
            .iter()
            .enumerate()
            .all(|(k, &xi)| (xi - (x[0] + h * k as f64)).abs() <= 1e-9 * h.abs().max(1.0));
        let slopes: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| pchip_slopes(&x, c, period))
            .collect();
        let mut table = Self {
            x,
            columns,
            coef: Vec::new(),
            uniform_step: uniform.then_some(h),
            period,
            linear: false,
        };
        table.coef = table.coefficients(&slopes);
        Ok(table)
    }

    /// Coefficients on every interval: Hermite from node slopes, or linear (slopes unused).
    fn coefficients(&self, slopes: &[Vec<f64>]) -> Vec<f64> {
        let (n, ncols) = (self.x.len(), self.columns.len());
        let mut coef = Vec::with_capacity((n - 1) * ncols * 4);
        for i in 0..n - 1 {
            let h = self.x[i + 1] - self.x[i];
            for (k, col) in self.columns.iter().enumerate() {
                let (y0, y1) = (col[i], col[i + 1]);
                if self.linear {
                    coef.extend_from_slice(&[y0, y1 - y0, 0.0, 0.0]);
                } else {
                    // Hermite form: y0 + w (m0 + w (c2 + w c3)) with m = slope · h
                    let (m0, m1) = (slopes[k][i] * h, slopes[k][i + 1] * h);
                    let c2 = 3.0 * (y1 - y0) - 2.0 * m0 - m1;
                    let c3 = 2.0 * (y0 - y1) + m0 + m1;
                    coef.extend_from_slice(&[y0, m0, c2, c3]);
                }
            }
        }
        coef
    }

    /// The same table interpolated piecewise-linearly.
    pub fn piecewise_linear(mut self) -> Self {
        self.linear = true;
        self.coef = self.coefficients(&[]);
        self
    }

    /// Abscissa.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// One column.
    pub fn column(&self, k: usize) -> &[f64] {
        &self.columns[k]
    }

    /// Locate `x` (held at the ends, or wrapped if periodic).
    #[inline]
    pub fn locate<T: Real>(&self, x: T) -> Location<T> {
        let n = self.x.len();
        let (x0, xn) = (self.x[0], self.x[n - 1]);
        let mut x = x;
        if let Some(period) = self.period {
            let shift = ((x.re() - x0) / period).floor() * period;
            x -= shift;
        }
        let xr = x.re();
        if xr <= x0 {
            return Location {
                i: 0,
                w: T::from(0.0),
            };
        }
        if xr >= xn {
            return Location {
                i: n - 2,
                w: T::from(1.0),
            };
        }
        let i = match self.uniform_step {
            Some(h) => (((xr - x0) / h) as usize).min(n - 2),
            None => self
                .x
                .partition_point(|&xi| xi <= xr)
                .saturating_sub(1)
                .min(n - 2),
        };
        let w = (x - self.x[i]) / (self.x[i + 1] - self.x[i]);
        Location { i, w }
    }

    /// Column `k` at a location (cubic Hermite on the PCHIP slopes).
    #[inline]
    pub fn at<T: Real>(&self, k: usize, loc: &Location<T>) -> T {
        let base = (loc.i * self.columns.len() + k) * 4;
        let [y0, m0, c2, c3]: [f64; 4] = self.coef[base..base + 4].try_into().unwrap();
        let w = loc.w;
        if self.linear {
            return w * m0 + y0;
        }
        ((w * c3 + c2) * w + m0) * w + y0
    }
}

/// Fritsch–Carlson slopes: zero at local extrema, weighted harmonic mean elsewhere, so the
/// interpolant is monotone wherever the data are.
fn pchip_slopes(x: &[f64], y: &[f64], period: Option<f64>) -> Vec<f64> {
    let n = x.len();
    let delta: Vec<f64> = (0..n - 1)
        .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
        .collect();
    let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
    let inner = |d0: f64, d1: f64, h0: f64, h1: f64| {
        if d0 * d1 <= 0.0 {
            0.0
        } else {
            let w1 = 2.0 * h1 + h0;
            let w2 = h1 + 2.0 * h0;
            (w1 + w2) / (w1 / d0 + w2 / d1)
        }
    };
    let mut m = vec![0.0; n];
    for i in 1..n - 1 {
        m[i] = inner(delta[i - 1], delta[i], h[i - 1], h[i]);
    }
    if period.is_some() {
        // the last row repeats the first: both ends see the same neighbours
        let e = inner(delta[n - 2], delta[0], h[n - 2], h[0]);
        m[0] = e;
        m[n - 1] = e;
    } else {
        // one-sided ends held flat beyond: use the secant, halved if it would overshoot
        m[0] = if n > 2 && delta[0] * delta[1] <= 0.0 {
            0.0
        } else {
            delta[0]
        };
        m[n - 1] = if n > 2 && delta[n - 2] * delta[n - 3] <= 0.0 {
            0.0
        } else {
            delta[n - 2]
        };
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn interpolates_holds_and_wraps() {
        // straight data are reproduced exactly, with their slope
        let t = Table1::new(
            vec![0.0, 1.0, 3.0, 4.0],
            vec![vec![0.0, 2.0, 6.0, 8.0]],
            None,
        )
        .unwrap();
        assert!((t.at(0, &t.locate(0.5)) - 1.0f64).abs() < 1e-12);
        assert!((t.at(0, &t.locate(2.0)) - 4.0f64).abs() < 1e-12);
        let d = t.at(0, &t.locate(Dual64::new(2.5, 1.0)));
        assert!((d.eps - 2.0).abs() < 1e-12);
        assert_eq!(t.at(0, &t.locate(-5.0)), 0.0);
        // a peak: passes through the samples, slope 0 at the extremum, no overshoot
        let t = Table1::new(vec![0.0, 1.0, 3.0], vec![vec![0.0, 2.0, 0.0]], None).unwrap();
        assert_eq!(t.at(0, &t.locate(1.0)), 2.0);
        assert!(t.at(0, &t.locate(Dual64::new(1.0, 1.0))).eps.abs() < 1e-12);
        for k in 0..=30 {
            let v: f64 = t.at(0, &t.locate(k as f64 * 0.1));
            assert!((0.0..=2.0).contains(&v));
        }
        // hand value on [0, 1]: m0 = 0 (the data turn in the next interval), m1 = 0 (peak):
        // y(w) = 2 (3w² − 2w³), y(0.5) = 1.0; y(0.25) = 2 (0.1875 − 0.03125) = 0.3125
        assert!((t.at(0, &t.locate(0.5)) - 1.0f64).abs() < 1e-12);
        assert!((t.at(0, &t.locate(0.25)) - 0.3125f64).abs() < 1e-12);
        let p = Table1::new(
            vec![0.0, 90.0, 180.0, 270.0, 360.0],
            vec![vec![0.0, 1.0, 0.0, -1.0, 0.0]],
            Some(360.0),
        )
        .unwrap();
        assert!((p.at(0, &p.locate(450.0)) - 1.0f64).abs() < 1e-12);
        let a: f64 = p.at(0, &p.locate(-45.0));
        let b: f64 = p.at(0, &p.locate(315.0));
        assert!((a - b).abs() < 1e-12 && a < 0.0 && a > -1.0);
        assert!(Table1::new(vec![0.0, 0.0], vec![], None).is_err());
    }
}

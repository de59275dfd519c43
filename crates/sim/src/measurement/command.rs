//! The rig's wheel command rebuilt from a measured steering-wheel angle.
//!
//! The measured angle is noisy and the actuator PID differentiates its command, so it is
//! smoothed first: at each knot a least-squares quadratic over the samples within ±`half_width`
//! seconds gives the angle and the speed there. The knots (the sample times, thinned to at
//! least `min_spacing` apart) become a C¹ command of constant-acceleration halves
//! ([`Profile::through_knots`]). Times are shifted so the first sample is t = 0.

use crate::profile::Profile;

/// Smoothing settings.
#[derive(Debug, Clone, Copy)]
pub struct Smoothing {
    /// Half width of the local quadratic fit (s).
    pub half_width: f64,
    /// Least spacing of command knots (s).
    pub min_spacing: f64,
}

impl Default for Smoothing {
    fn default() -> Self {
        Self {
            half_width: 0.010,
            min_spacing: 0.002,
        }
    }
}

/// Smoothed (angle rad, speed rad/s) at each sample, from times (s) and angles (deg).
pub fn smooth(time: &[f64], angle_deg: &[f64], s: Smoothing) -> Vec<(f64, f64)> {
    let n = time.len();
    let mut out = Vec::with_capacity(n);
    let (mut lo, mut hi) = (0usize, 0usize);
    for k in 0..n {
        let tk = time[k];
        while time[lo] < tk - s.half_width {
            lo += 1;
        }
        while hi + 1 < n && time[hi + 1] <= tk + s.half_width {
            hi += 1;
        }
        // at least two neighbours each side where they exist, so the fit is determined
        let a = lo.min(k.saturating_sub(2));
        let b = hi.max((k + 2).min(n - 1));
        out.push(local_quadratic(&time[a..=b], &angle_deg[a..=b], tk));
    }
    out
}

/// Value and slope at `t0` of the least-squares quadratic through (t, deg), in rad and rad/s.
fn local_quadratic(t: &[f64], y: &[f64], t0: f64) -> (f64, f64) {
    let scale = t
        .iter()
        .map(|ti| (ti - t0).abs())
        .fold(0.0, f64::max)
        .max(1e-9);
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (ti, yi) in t.iter().zip(y) {
        let u = (ti - t0) / scale;
        let basis = [1.0, u, u * u];
        for (i, bi) in basis.iter().enumerate() {
            r[i] += bi * yi;
            for (mij, bj) in m[i].iter_mut().zip(&basis) {
                *mij += bi * bj;
            }
        }
    }
    let c = solve3(m, r).unwrap_or_else(|| {
        // fewer than three distinct times: a line
        let n = t.len() as f64;
        let mean = y.iter().sum::<f64>() / n;
        [mean, 0.0, 0.0]
    });
    (c[0].to_radians(), (c[1] / scale).to_radians())
}

fn solve3(mut m: [[f64; 3]; 3], mut r: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let piv = (col..3).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, piv);
        r.swap(col, piv);
        for row in 0..3 {
            if row != col {
                let f = m[row][col] / m[col][col];
                let pivot_row = m[col];
                for (x, p) in m[row].iter_mut().zip(pivot_row) {
                    *x -= f * p;
                }
                r[row] -= f * r[col];
            }
        }
    }
    Some([r[0] / m[0][0], r[1] / m[1][1], r[2] / m[2][2]])
}

/// The command for a measured angle, and the smoothed (angle, speed) at every sample.
pub fn command(time: &[f64], angle_deg: &[f64], s: Smoothing) -> (Profile, Vec<(f64, f64)>) {
    let smoothed = smooth(time, angle_deg, s);
    let t0 = time[0];
    let mut knots = vec![(0.0, smoothed[0].0, smoothed[0].1)];
    for (k, (t, (a, w))) in time.iter().zip(&smoothed).enumerate().skip(1) {
        let last = k + 1 == time.len();
        if last || t - t0 - knots.last().unwrap().0 >= s.min_spacing {
            knots.push((t - t0, *a, *w));
        }
    }
    (Profile::through_knots(&knots), smoothed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quadratic_is_reproduced_exactly() {
        let time: Vec<f64> = (0..200).map(|k| k as f64 * 0.005).collect();
        let deg: Vec<f64> = time.iter().map(|t| 3.0 + 40.0 * t - 25.0 * t * t).collect();
        let (p, _) = command(&time, &deg, Smoothing::default());
        for &t in &[0.0, 0.0123, 0.5, 0.77, 0.995] {
            let (a, w) = p.command(t);
            let exact = 3.0 + 40.0 * t - 25.0 * t * t;
            assert!((a.to_degrees() - exact).abs() < 1e-9, "{t}");
            assert!((w.to_degrees() - (40.0 - 50.0 * t)).abs() < 1e-7, "{t}");
        }
    }
}

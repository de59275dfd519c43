//! Measurement noise of a channel estimated from the data: the median absolute deviation of
//! second differences, which removes the signal's slope and most of its curvature when the
//! sampling is fast against the signal. For white noise of σ, a second difference has
//! standard deviation σ·√6 and MAD = 0.6745 · that.

/// Estimated 1 σ noise of `values` (NaN samples skipped); `None` with fewer than three runs
/// of three consecutive finite samples (second differences).
pub fn estimate(values: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = values
        .windows(3)
        .filter(|w| w.iter().all(|v| v.is_finite()))
        .map(|w| w[0] - 2.0 * w[1] + w[2])
        .collect();
    if d.len() < 3 {
        return None;
    }
    let med = median(&mut d);
    let mut dev: Vec<f64> = d.iter().map(|x| (x - med).abs()).collect();
    Some(median(&mut dev) / 0.6745 / 6f64.sqrt())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn recovers_the_noise_on_a_smooth_signal() {
        let mut state = 12345u64;
        let mut gauss = || {
            // Box–Muller on a 64-bit LCG, enough for a check
            let mut u = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
            };
            let (a, b) = (u(), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let v: Vec<f64> = (0..4000)
            .map(|k| (k as f64 * 0.01).sin() + 0.02 * gauss())
            .collect();
        let s = super::estimate(&v).unwrap();
        assert!((s / 0.02 - 1.0).abs() < 0.08, "{s}");
    }
}

//! The column motion rebuilt from a measured steering-wheel angle, which then drives the model
//! kinematically ([`crate::system::ColumnDrive::Prescribed`]).
//!
//! The model's torque is the torque that moves the column as measured (J·α, spring, friction
//! and the rest), so it needs the angle, the speed and the acceleration of the measured motion. Raw
//! samples cannot give them: differencing an encoder's noise twice at 500 Hz turns 0.001° into
//! ≈10 rad/s², i.e. 0.3 N·m of inertia torque on a 0.03 kg·m² column, thirty times the torque
//! sensor's noise. So the angle is smoothed once, globally, by a penalised least-squares fit
//! (Whittaker–Eilers):
//!
//! ```text
//! min_z  Σ_i (y_i − z_i)²  +  λ Σ_i (z'''_i)²,    z'''_i = 6 · z[t_i, …, t_{i+3}]  (third divided difference)
//! λ = (2π f_c)⁻⁶
//! ```
//!
//! On uniform samples this is the zero-phase filter 1 / (1 + (f/f_c)⁶): a third-order
//! low-pass with no ripple, so its derivatives are smooth too. The speed at each sample is the
//! derivative of the parabola through the neighbouring smoothed samples, and the command is
//! the C¹ curve of constant-acceleration halves through every (sample time, smoothed angle,
//! speed) ([`Profile::through_knots`]): its acceleration is the smoothed curve's, because the
//! knots lie on one smooth curve. Times are shifted so the first sample is t = 0.
//!
//! Choice of f_c (default 35 Hz): with 0.001° white noise at 500 Hz the acceleration's noise
//! is σ (2π)² (f_c⁵ (π/18) / 250 Hz)^½ = 0.13 rad/s² (0.004 N·m of inertia torque on
//! 0.03 kg·m²) at 35 Hz, 0.04 rad/s² at 20 Hz; but the smoother also rounds the motion's
//! corners (a rig motor's position loop of ≈ 10 Hz starts a stroke within ≈ 12 ms). Measured
//! on the true model's own synthetic campaign (10 rpm, 50 and 150 bar, torque noise
//! 0.01 N·m), torque RMS over the noise: 4.2× at 15 Hz, 2.2× at 25 Hz, 1.73× at 35 Hz,
//! 1.75× at 50 Hz, 2.9× at 80 Hz. Data sampled slower than 4 f_c are barely smoothed.

use crate::profile::Profile;

/// Smoothing settings.
#[derive(Debug, Clone, Copy)]
pub struct Smoothing {
    /// Cut-off frequency f_c of the smoother (Hz).
    pub cutoff: f64,
}

impl Smoothing {
    /// No smoothing: the samples as given, for a noiseless signal such as a rig motor's logged
    /// set point.
    pub const NONE: Smoothing = Smoothing {
        cutoff: f64::INFINITY,
    };
}

impl Default for Smoothing {
    fn default() -> Self {
        Self { cutoff: 35.0 }
    }
}

/// Smoothed (angle rad, speed rad/s) at each sample, from times (s, increasing) and angles (deg).
pub fn smooth(time: &[f64], angle_deg: &[f64], s: Smoothing) -> Vec<(f64, f64)> {
    let n = time.len();
    let y: Vec<f64> = angle_deg.iter().map(|a| a.to_radians()).collect();
    let z = if n >= 4 && s.cutoff.is_finite() {
        whittaker(time, &y, (std::f64::consts::TAU * s.cutoff).powi(-6))
    } else {
        y.clone()
    };
    (0..n)
        .map(|k| {
            let w = if n < 2 {
                0.0
            } else if k == 0 {
                (z[1] - z[0]) / (time[1] - time[0])
            } else if k + 1 == n {
                (z[k] - z[k - 1]) / (time[k] - time[k - 1])
            } else {
                // derivative at t_k of the parabola through k−1, k, k+1 (non-uniform spacing)
                let (h0, h1) = (time[k] - time[k - 1], time[k + 1] - time[k]);
                let d0 = (z[k] - z[k - 1]) / h0;
                let d1 = (z[k + 1] - z[k]) / h1;
                (d0 * h1 + d1 * h0) / (h0 + h1)
            };
            (z[k], w)
        })
        .collect()
}

/// `values` at `time` low-passed by the smoother (same units).
pub fn low_pass(time: &[f64], values: &[f64], s: Smoothing) -> Vec<f64> {
    if values.len() < 4 {
        return values.to_vec();
    }
    whittaker(time, values, (std::f64::consts::TAU * s.cutoff).powi(-6))
}

/// Coefficients c of the third divided difference times 6 (≈ z''') over t[i..i+4]:
/// Σ_j c_j z_{i+j}.
fn third_difference(t: &[f64]) -> [f64; 4] {
    let mut c = [0.0; 4];
    for (j, cj) in c.iter_mut().enumerate() {
        let mut den = 1.0;
        for (m, tm) in t.iter().enumerate() {
            if m != j {
                den *= t[j] - tm;
            }
        }
        *cj = 6.0 / den;
    }
    c
}

/// Solve (I + λ DᵀD) z = y, D the rows of [`third_difference`]: a symmetric positive-definite
/// band matrix of half-bandwidth 3, by a banded Cholesky factorisation (O(n)).
fn whittaker(t: &[f64], y: &[f64], lambda: f64) -> Vec<f64> {
    const B: usize = 3;
    let n = y.len();
    // band storage: a[i][d] = A[i][i + d], d = 0..=B
    let mut a = vec![[0.0; B + 1]; n];
    for row in a.iter_mut() {
        row[0] = 1.0;
    }
    for i in 0..n - B {
        let c = third_difference(&t[i..i + B + 1]);
        for p in 0..=B {
            for q in p..=B {
                a[i + p][q - p] += lambda * c[p] * c[q];
            }
        }
    }
    // Cholesky: A = L Lᵀ, L stored in place as l[i][d] = L[i + d][i]
    for j in 0..n {
        let mut d = a[j][0];
        for k in j.saturating_sub(B)..j {
            let l = a[k][j - k];
            d -= l * l;
        }
        let d = d.sqrt();
        a[j][0] = d;
        for i in j + 1..(j + B + 1).min(n) {
            let mut s = a[j][i - j];
            for k in i.saturating_sub(B)..j {
                s -= a[k][i - k] * a[k][j - k];
            }
            a[j][i - j] = s / d;
        }
    }
    // forward and back substitution
    let mut z = y.to_vec();
    for i in 0..n {
        let mut s = z[i];
        for k in i.saturating_sub(B)..i {
            s -= a[k][i - k] * z[k];
        }
        z[i] = s / a[i][0];
    }
    for i in (0..n).rev() {
        let mut s = z[i];
        for k in i + 1..(i + B + 1).min(n) {
            s -= a[i][k - i] * z[k];
        }
        z[i] = s / a[i][0];
    }
    z
}

/// The command for a measured angle, and the smoothed (angle, speed) at every sample.
///
/// The knots are the mid-points between samples, at the chord's mean angle with the chord's
/// slope as the speed (plus the first and last samples). On uniform samples the two
/// constant-acceleration halves around each sample then have one acceleration, the smoothed
/// curve's second difference D₂ₖ there: the command is the quadratic spline through the
/// chords, and the acceleration at a sample is centred on it. (Knots at the samples themselves
/// would give halves that extrapolate, (3 D₂ₖ − D₂ₖ₋₁)/2, 1.5× noisier; correcting the mid-point
/// angles for curvature would stagger the halves by the jerk × h.) The price is that the
/// command passes h²·D₂ₖ/8 beside the smoothed angle at a sample: 0.003° at the rig's largest
/// acceleration (50 rpm reached in 50 ms) at 500 Hz, 0.0004 N·m of spring torque.
pub fn command(time: &[f64], angle_deg: &[f64], s: Smoothing) -> (Profile, Vec<(f64, f64)>) {
    let smoothed = smooth(time, angle_deg, s);
    let t0 = time[0];
    let n = time.len();
    if n < 2 {
        let knots: Vec<(f64, f64, f64)> = time
            .iter()
            .zip(&smoothed)
            .map(|(t, (a, w))| (t - t0, *a, *w))
            .collect();
        return (Profile::through_knots(&knots), smoothed);
    }
    let z: Vec<f64> = smoothed.iter().map(|p| p.0).collect();
    let chord = |k: usize| (z[k + 1] - z[k]) / (time[k + 1] - time[k]);
    let mut knots = Vec::with_capacity(n + 1);
    knots.push((0.0, z[0], chord(0)));
    for k in 0..n - 1 {
        let mid = 0.5 * (time[k] + time[k + 1]);
        knots.push((mid - t0, 0.5 * (z[k] + z[k + 1]), chord(k)));
    }
    knots.push((time[n - 1] - t0, z[n - 1], chord(n - 2)));
    (Profile::through_knots(&knots), smoothed)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quadratic has no third derivative: the smoother leaves it exactly, and the command
    /// has its speed and acceleration at every sample and its angle plus h²q''/8.
    #[test]
    fn a_quadratic_is_reproduced_exactly() {
        let h = 0.0025;
        let time: Vec<f64> = (0..400).map(|k| 0.1 + k as f64 * h).collect();
        let q = |t: f64| 3.0 + 40.0 * t - 25.0 * t * t;
        let deg: Vec<f64> = time.iter().map(|&t| q(t)).collect();
        let (p, sm) = command(&time, &deg, Smoothing::default());
        for k in [1, 57, 200, 398] {
            let t = time[k];
            assert!((sm[k].0.to_degrees() - q(t)).abs() < 1e-8, "{t}");
            let (a, w) = p.command(t - time[0]);
            assert!(
                (a.to_degrees() - (q(t) - h * h * 50.0 / 8.0)).abs() < 1e-8,
                "{t}"
            );
            assert!((w.to_degrees() - (40.0 - 50.0 * t)).abs() < 1e-6, "{t}");
            let dt = 1e-6;
            let acc = (w - p.command(t - time[0] - dt).1) / dt;
            assert!(
                (acc.to_degrees() + 50.0).abs() < 1e-3,
                "{t}: {}",
                acc.to_degrees()
            );
        }
    }

    /// Without smoothing (a logged set point) the samples are kept to the bit, noise and all,
    /// and the command passes through the mid-points of successive samples.
    #[test]
    fn no_smoothing_keeps_every_sample() {
        use crate::measurement::synthetic_campaign::Rng;
        let mut rng = Rng::new(5);
        let time: Vec<f64> = (0..200).map(|k| k as f64 * 0.002).collect();
        let deg: Vec<f64> = time.iter().map(|t| 30.0 * t + 0.01 * rng.gauss()).collect();
        let (p, sm) = command(&time, &deg, Smoothing::NONE);
        for k in 0..time.len() {
            assert_eq!(sm[k].0, deg[k].to_radians(), "{k}");
        }
        let mid = 0.5 * (time[50] + time[51]);
        let expected = 0.5 * (deg[50] + deg[51]).to_radians();
        assert!((p.command(mid).0 - expected).abs() < 1e-12);
    }

    /// Non-uniform sample times: a quadratic still passes the smoother unchanged.
    #[test]
    fn uneven_sampling_keeps_a_quadratic() {
        let time: Vec<f64> = (0..400)
            .map(|k| k as f64 * 0.0025 + 0.0004 * (k as f64 * 0.7).sin())
            .collect();
        let q = |t: f64| 3.0 + 40.0 * t - 25.0 * t * t;
        let deg: Vec<f64> = time.iter().map(|&t| q(t)).collect();
        let sm = smooth(&time, &deg, Smoothing::default());
        for k in [0, 13, 200, 399] {
            assert!((sm[k].0.to_degrees() - q(time[k])).abs() < 1e-8, "{k}");
        }
        assert!((sm[200].1.to_degrees() - (40.0 - 50.0 * time[200])).abs() < 1e-6);
    }

    /// White angle noise: the acceleration's noise is what the filter 1/(1 + (f/f_c)⁶) gives,
    /// σ (2π)² (f_c⁵ I / (f_s/2))^½ with I = ∫₀^∞ u⁴/(1 + u⁶)² du = π/18 (within 20 %), and a
    /// slow sine passes unchanged.
    #[test]
    fn noise_is_filtered_and_slow_motion_kept() {
        use crate::measurement::synthetic_campaign::Rng;
        let fs = 500.0;
        let sigma = 0.001f64; // deg
        let mut rng = Rng::new(3);
        let time: Vec<f64> = (0..5000).map(|k| k as f64 / fs).collect();
        let clean = |t: f64| 20.0 * (std::f64::consts::TAU * 1.0 * t).sin();
        let deg: Vec<f64> = time
            .iter()
            .map(|&t| clean(t) + sigma * rng.gauss())
            .collect();
        let s = Smoothing::default();
        let (p, sm) = command(&time, &deg, s);
        let mut err_a = Vec::new();
        let mut err_acc = Vec::new();
        for k in 500..4500 {
            let t = time[k];
            err_a.push(sm[k].0.to_degrees() - clean(t));
            let w = std::f64::consts::TAU;
            let acc_exact = -20.0 * w * w * (w * t).sin();
            let h = 1e-6;
            let acc = ((p.command(t).1 - p.command(t - h).1) / h).to_degrees();
            err_acc.push(acc - acc_exact);
        }
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let expected = sigma
            * std::f64::consts::TAU.powi(2)
            * (s.cutoff.powi(5) * std::f64::consts::PI / 18.0 / (fs / 2.0)).sqrt();
        let got = rms(&err_acc);

        println!(
            "angle error {:.2e} deg, acceleration noise {got:.4} deg/s² (expected {expected:.4})",
            rms(&err_a)
        );
        assert!(rms(&err_a) < sigma, "angle error {}", rms(&err_a));
        assert!(
            (got / expected - 1.0).abs() < 0.2,
            "acceleration noise {got} deg/s², expected {expected}"
        );
    }
}

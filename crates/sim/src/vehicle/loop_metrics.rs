//! Metrics of a steering-wheel torque–angle loop from sampled time series (t, θ, T).
//!
//! Definitions (θ steering-wheel angle, T driver torque, positive anticlockwise):
//! - reversals: the extremes of θ, found with a hysteresis of `hysteresis` (fraction of the
//!   peak-to-peak angle) so that noise does not make false ones;
//! - peak torque: max T and min T over the series;
//! - loop area per cycle: ∮ T dθ = ∫ T θ̇ dt between every other reversal (J per cycle; the
//!   driver's work that the system dissipates), trapezoidal in θ;
//! - torque step at a reversal: T at the first sample where θ has come back by `window`
//!   (fraction of peak-to-peak) after the extreme, minus T at the last sample that far before
//!   it: the jump the driver feels when reversing;
//! - sign-change angle: after each reversal, the angle θ (interpolated) where T first takes
//!   the sign opposite to the one it had just before the reversal (at the `before` sample of
//!   the step); also the travel |θ − θ_rev| there;
//! - fall from peak: on each branch (reversal to reversal), the largest T·sign(motion) up to
//!   the `before` sample minus T·sign(motion) there: how much the torque has fallen on the
//!   way to the extreme, not counting the reversal step itself;
//! - point-symmetry error: the last complete rising branch T_r(θ) against the last complete
//!   falling branch T_f(θ): RMS over a grid of T_r(θ) + T_f(−θ), over the peak |T|, on the
//!   middle 80 % of the angle range the two branches share. The steps within a few degrees
//!   after each reversal, where a shift of a fraction of a degree between the branches is a
//!   torque difference of the step's size, are left out, and the RMS does not take the
//!   orbit's commutation ripple, in its own phase on each branch, for an asymmetry: the
//!   maximum with a margin of 1 % of the peak-to-peak angle scored the shipped, symmetric
//!   sine 0.51 of its peak, and 0.15 on the middle 80 %;
//! - normalised torque: T / T_peak,baseline (paper Figs. 12–18).

/// Share of the common angle range left out at each end by the point-symmetry error.
const SYMMETRY_MARGIN: f64 = 0.1;

/// One reversal of the steering wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reversal {
    /// Sample index of the extreme.
    pub index: usize,
    /// Time (s).
    pub time: f64,
    /// Angle at the extreme (rad).
    pub angle: f64,
    /// T after minus T before (N·m), see the module doc.
    pub torque_step: f64,
    /// Angle where T changes sign after the reversal (rad), if it does before the next one.
    pub sign_change_angle: Option<f64>,
    /// |θ_sign change − θ_rev| (rad).
    pub sign_change_travel: Option<f64>,
    /// Fall of |T| from its peak on the branch ending here to its value here (N·m).
    pub fall_from_peak: f64,
}

/// Metrics of a whole series.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopMetrics {
    /// Largest torque (N·m).
    pub peak_positive: f64,
    /// Smallest (most negative) torque (N·m).
    pub peak_negative: f64,
    /// ∮ T dθ of each complete cycle (J).
    pub cycle_areas: Vec<f64>,
    /// Mean of `cycle_areas` (J per cycle), 0 without a complete cycle.
    pub area_per_cycle: f64,
    /// Reversals in time order.
    pub reversals: Vec<Reversal>,
    /// Point-symmetry error (RMS, fraction of the peak |T|), if a rising and a falling branch
    /// exist.
    pub symmetry_error: Option<f64>,
}

/// T normalised by a baseline peak.
pub fn normalised(torque: &[f64], baseline_peak: f64) -> Vec<f64> {
    torque.iter().map(|t| t / baseline_peak).collect()
}

/// Indices of the angle extremes with hysteresis `h` (rad).
fn extremes(angle: &[f64], h: f64) -> Vec<usize> {
    let mut out = Vec::new();
    let mut dir = 0.0; // +1 rising, −1 falling, 0 not known yet
    let mut ext = 0;
    for i in 1..angle.len() {
        if dir == 0.0 {
            if (angle[i] - angle[0]).abs() > h {
                dir = (angle[i] - angle[0]).signum();
                ext = i;
            }
            continue;
        }
        if (angle[i] - angle[ext]) * dir > 0.0 {
            ext = i;
        } else if (angle[ext] - angle[i]) * dir > h {
            out.push(ext);
            dir = -dir;
            ext = i;
        }
    }
    out
}

/// ∫ T dθ from sample a to b (trapezoid).
fn work(angle: &[f64], torque: &[f64], a: usize, b: usize) -> f64 {
    (a..b)
        .map(|i| 0.5 * (torque[i] + torque[i + 1]) * (angle[i + 1] - angle[i]))
        .sum()
}

/// T on a monotone branch at angle θ, linear between samples.
fn on_branch(angle: &[f64], torque: &[f64], a: usize, b: usize, theta: f64) -> Option<f64> {
    for i in a..b {
        let (x0, x1) = (angle[i], angle[i + 1]);
        if (theta - x0) * (theta - x1) <= 0.0 && x0 != x1 {
            let s = (theta - x0) / (x1 - x0);
            return Some(torque[i] + s * (torque[i + 1] - torque[i]));
        }
    }
    None
}

/// Loop metrics of the series; `hysteresis` and `window` are fractions of the peak-to-peak
/// angle (e.g. 0.02 and 0.01).
pub fn loop_metrics(
    time: &[f64],
    angle: &[f64],
    torque: &[f64],
    hysteresis: f64,
    window: f64,
) -> LoopMetrics {
    let n = angle.len().min(torque.len()).min(time.len());
    let (angle, torque, time) = (&angle[..n], &torque[..n], &time[..n]);
    let lo = angle.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = angle.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let span = (hi - lo).max(0.0);
    let ext = extremes(angle, hysteresis * span);
    let w = window * span;
    let peak_positive = torque.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let peak_negative = torque.iter().cloned().fold(f64::INFINITY, f64::min);
    let mut reversals = Vec::new();
    for (k, &i) in ext.iter().enumerate() {
        let th = angle[i];
        let before = (0..i)
            .rev()
            .find(|&j| (angle[j] - th).abs() >= w)
            .unwrap_or(0);
        let after = (i..n)
            .find(|&j| (angle[j] - th).abs() >= w)
            .unwrap_or(n - 1);
        let torque_step = torque[after] - torque[before];
        // Sign change: first sample after the extreme whose sign is opposite to T at it.
        let s0 = torque[before].signum();
        let next = ext.get(k + 1).copied().unwrap_or(n - 1);
        let mut sign_change_angle = None;
        for j in i..next {
            if torque[j] * s0 > 0.0 && torque[j + 1] * s0 <= 0.0 {
                let s = torque[j] / (torque[j] - torque[j + 1]);
                sign_change_angle = Some(angle[j] + s * (angle[j + 1] - angle[j]));
                break;
            }
        }
        // Fall from the peak on the branch that ends here, in the direction of its motion.
        let start = if k == 0 { 0 } else { ext[k - 1] };
        let motion = (th - angle[start]).signum();
        let peak = (start..=before.max(start))
            .map(|j| torque[j] * motion)
            .fold(f64::NEG_INFINITY, f64::max);
        reversals.push(Reversal {
            index: i,
            time: time[i],
            angle: th,
            torque_step,
            sign_change_angle,
            sign_change_travel: sign_change_angle.map(|a| (a - th).abs()),
            fall_from_peak: peak - torque[before] * motion,
        });
    }
    let cycle_areas: Vec<f64> = (0..ext.len().saturating_sub(2))
        .map(|k| work(angle, torque, ext[k], ext[k + 2]))
        .collect();
    let area_per_cycle = if cycle_areas.is_empty() {
        0.0
    } else {
        cycle_areas.iter().sum::<f64>() / cycle_areas.len() as f64
    };
    // Last complete rising and falling branches.
    let mut rising = None;
    let mut falling = None;
    for k in 1..ext.len() {
        let (a, b) = (ext[k - 1], ext[k]);
        if angle[b] > angle[a] {
            rising = Some((a, b));
        } else {
            falling = Some((a, b));
        }
    }
    let symmetry_error = match (rising, falling) {
        (Some((ra, rb)), Some((fa, fb))) => {
            let t_peak = peak_positive.abs().max(peak_negative.abs());
            let r_lo = angle[ra].max(-angle[fa]);
            let r_hi = angle[rb].min(-angle[fb]);
            // clear of the extremes, where the steps are (module doc)
            let margin = (SYMMETRY_MARGIN * (r_hi - r_lo)).max(w);
            let (mut squares, mut count) = (0.0f64, 0usize);
            let m = 200;
            for g in 0..=m {
                let th = r_lo + margin + (r_hi - r_lo - 2.0 * margin) * g as f64 / m as f64;
                if let (Some(tr), Some(tf)) = (
                    on_branch(angle, torque, ra, rb, th),
                    on_branch(angle, torque, fa, fb, -th),
                ) {
                    squares += (tr + tf).powi(2);
                    count += 1;
                }
            }
            (count > 0).then(|| (squares / count as f64).sqrt() / t_peak)
        }
        _ => None,
    };
    LoopMetrics {
        peak_positive,
        peak_negative,
        cycle_areas,
        area_per_cycle,
        reversals,
        symmetry_error,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sample(
        n: usize,
        t_end: f64,
        f: impl Fn(f64) -> (f64, f64),
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=n).map(|i| t_end * i as f64 / n as f64).collect();
        let (a, b): (Vec<f64>, Vec<f64>) = t.iter().map(|&t| f(t)).unzip();
        (t, a, b)
    }

    #[test]
    fn phase_shifted_sine_loop_by_hand() {
        // θ = A sin ωt, T = a sin ωt + b cos ωt: ∮ T dθ = π A b per cycle; T = R sin(ωt + φ),
        // φ = atan2(b, a): after the crest at ωt = π/2 it changes sign at ωt = π − φ, where
        // θ = A sin φ = A b / R; its peak R on the rising branch falls to a at the crest.
        let (amp, a, b) = (75f64.to_radians(), 2.0, 0.8);
        let om = 2.0 * PI * 0.2;
        let (t, th, tq) = sample(200_000, 10.0, |t| {
            (
                (om * t).sin() * amp,
                a * (om * t).sin() + b * (om * t).cos(),
            )
        });
        let m = loop_metrics(&t, &th, &tq, 0.02, 0.01);
        let r = (a * a + b * b).sqrt();
        assert_eq!(m.reversals.len(), 4);
        assert_eq!(m.cycle_areas.len(), 2);
        for area in &m.cycle_areas {
            assert!((area / (PI * amp * b) - 1.0).abs() < 1e-6, "{area}");
        }
        assert!((m.peak_positive - r).abs() < 1e-6 && (m.peak_negative + r).abs() < 1e-6);
        let rev = m.reversals[0];
        assert!((rev.time - 1.25).abs() < 1e-4 && (rev.angle - amp).abs() < 1e-9);
        let sc = rev.sign_change_angle.unwrap();
        assert!((sc - amp * b / r).abs() < 1e-6, "{} {}", sc, amp * b / r);
        // Window w = 1 % of the span: the "before" and "after" samples are at θ = A − w, i.e.
        // ωt = π/2 ∓ u with cos u... sin(π/2 − u) = 1 − w/A.
        let w = 0.01 * 2.0 * amp;
        let u = (1.0 - w / amp).acos();
        let tq_at = |x: f64| a * x.sin() + b * x.cos();
        // Peak R (at ωt = π/2 − φ, before the window) falls to T(π/2 − u).
        let fall = r - tq_at(PI / 2.0 - u);
        assert!(
            (rev.fall_from_peak - fall).abs() < 1e-4,
            "{} {fall}",
            rev.fall_from_peak
        );
        assert!((m.reversals[1].fall_from_peak - fall).abs() < 1e-4);
        assert!(m.symmetry_error.unwrap() < 1e-6, "{:?}", m.symmetry_error);
        // The step: T(π/2 + u) − T(π/2 − u) = −2 b sin u.
        let expected = -2.0 * b * u.sin();
        assert!(
            (rev.torque_step - expected).abs() < 1e-4,
            "{} {expected}",
            rev.torque_step
        );
        // Noise of 0.05 % of the amplitude on the angle makes no false reversals.
        let noisy: Vec<f64> = th
            .iter()
            .enumerate()
            .map(|(i, x)| x + 5e-4 * amp * ((i as f64 * 12.9898).sin() * 43758.5453).fract())
            .collect();
        assert_eq!(loop_metrics(&t, &noisy, &tq, 0.02, 0.01).reversals.len(), 4);
        // Normalisation by a baseline peak.
        assert_eq!(normalised(&[1.0, -2.0], 4.0), vec![0.25, -0.5]);
    }

    #[test]
    fn coulomb_rectangle_step_area_and_offset_asymmetry() {
        // T = T0 sign(θ̇) + k θ (a spring with Coulomb friction) on a triangle wave θ of
        // amplitude A: area 4 T0 A per cycle, step −2 T0 at the crest, no sign change before
        // θ has come down to T0/k, and point-symmetric.
        let (amp, t0, k) = (1.0, 0.5, 2.0);
        let tri = |t: f64| {
            let p = (t / 4.0).fract() * 4.0; // period 4 s, crest at 1, trough at 3
            if p < 1.0 {
                p
            } else if p < 3.0 {
                2.0 - p
            } else {
                p - 4.0
            }
        };
        let (t, th, tq) = sample(425_000, 8.5, |t| {
            let v = if (t / 4.0).fract() * 4.0 < 1.0 || (t / 4.0).fract() * 4.0 >= 3.0 {
                1.0
            } else {
                -1.0
            };
            (amp * tri(t), t0 * v + k * amp * tri(t))
        });
        let m = loop_metrics(&t, &th, &tq, 0.02, 0.01);
        assert_eq!(m.reversals.len(), 4);
        for area in &m.cycle_areas {
            assert!((area - 4.0 * t0 * amp).abs() < 1e-3, "{area}");
        }
        let rev = m.reversals[0];
        // Before: T0 + k(A − w); after: −T0 + k(A − w): the step is −2 T0 exactly.
        assert!(
            (rev.torque_step + 2.0 * t0).abs() < 1e-3,
            "{}",
            rev.torque_step
        );
        let sc = rev.sign_change_angle.unwrap();
        assert!((sc - t0 / k).abs() < 1e-3, "{sc}");
        assert!(rev.fall_from_peak.abs() < 1e-3, "{}", rev.fall_from_peak);
        assert!(m.symmetry_error.unwrap() < 1e-3);
        // A constant offset c breaks point symmetry by 2c / peak.
        let c = 0.1;
        let shifted: Vec<f64> = tq.iter().map(|x| x + c).collect();
        let m = loop_metrics(&t, &th, &shifted, 0.02, 0.01);
        let peak = t0 + k * amp + c;
        assert!(
            (m.symmetry_error.unwrap() - 2.0 * c / peak).abs() < 1e-3,
            "{:?}",
            m.symmetry_error
        );
    }
}

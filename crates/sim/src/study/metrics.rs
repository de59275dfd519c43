//! The loop metrics a study compares, from the steering-wheel series (time, angle, torque):
//! those of [`crate::vehicle::loop_metrics`] (peaks, area per cycle, step at reversal, sign
//! change, fall from peak, point symmetry), averaged over the reversals, plus two that the
//! paper's statements need:
//!
//! * peaks: over the samples from the first reversal on, so that the start from rest (where
//!   the driver model's first correction gives a kick) does not count as the loop's peak;
//! * `sign_change_slope_Nm_per_deg`: |ΔT/Δθ| over the samples within ±1° of the sign change
//!   after each reversal, the local steepness at the zero crossing (a local measure: where
//!   the crossing falls on the loop moves with the variant, see `sign_change_width_deg`);
//! * `sign_change_width_deg`: the steering-wheel travel over which the torque passes from
//!   +b to −b (b = [`SIGN_CHANGE_BAND`] × the run's peak |T|, the band |T / T_peak| < 0.1 of the
//!   paper's normalised plots) around the sign change after each reversal: how gradual "the
//!   transition between a positive and a negative value" (paper 5.1, Fig. 14) is, wider = more
//!   gradual. It measures the whole passage through the band, not one point on it;
//! * `return_drive_torque_Nm`: mean of −T · sign(θ_rev) from each reversal until the wheel is
//!   back at centre (returns that reach it within the run), the torque the driver spends
//!   turning the wheel back (positive: turning it back; the less the aligning moment helps,
//!   the larger).

// field names are the JSON keys and CSV columns, with their units as people write them (`_Nm`, `_J`)
#![allow(non_snake_case)]

use serde::{Deserialize, Serialize};

use crate::vehicle::loop_metrics::loop_metrics;

/// Hysteresis and window (fractions of the peak-to-peak angle) of the reversal detection.
pub const HYSTERESIS: f64 = 0.02;
/// See [`HYSTERESIS`].
pub const WINDOW: f64 = 0.01;
/// Half-width of the torque band of `sign_change_width_deg`, as a fraction of the peak |T|.
pub const SIGN_CHANGE_BAND: f64 = 0.1;

/// Sample index of the first reversal (0 without one): where the steady loop starts.
pub fn first_reversal(angle_deg: &[f64]) -> usize {
    let n = angle_deg.len();
    if n < 3 {
        return 0;
    }
    let lo = angle_deg.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = angle_deg.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let h = HYSTERESIS * (hi - lo);
    let dir = match angle_deg.iter().find(|a| (*a - angle_deg[0]).abs() > h) {
        Some(a) => (a - angle_deg[0]).signum(),
        None => return 0,
    };
    let mut ext = 0;
    for i in 1..n {
        if (angle_deg[i] - angle_deg[ext]) * dir > 0.0 {
            ext = i;
        } else if (angle_deg[ext] - angle_deg[i]) * dir > h {
            return ext;
        }
    }
    0
}

/// Metrics of one run; names carry their units. `NaN` where a metric does not exist (e.g. no
/// complete cycle, no sign change).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StudyMetrics {
    /// max |T| from the first reversal on (N·m).
    #[serde(with = "nan_null")]
    pub peak_torque_Nm: f64,
    /// max T (N·m).
    #[serde(with = "nan_null")]
    pub peak_positive_Nm: f64,
    /// min T (N·m).
    #[serde(with = "nan_null")]
    pub peak_negative_Nm: f64,
    /// ∮ T dθ per complete cycle (J).
    #[serde(with = "nan_null")]
    pub loop_area_J_per_cycle: f64,
    /// Mean |T after − T before| at the reversals (N·m).
    #[serde(with = "nan_null")]
    pub reversal_step_Nm: f64,
    /// Mean |θ| where T changes sign after a reversal (deg).
    #[serde(with = "nan_null")]
    pub sign_change_angle_deg: f64,
    /// Mean travel from the reversal to the sign change (deg).
    #[serde(with = "nan_null")]
    pub sign_change_travel_deg: f64,
    /// Mean |dT/dθ| across the sign change (N·m/deg).
    #[serde(with = "nan_null")]
    pub sign_change_slope_Nm_per_deg: f64,
    /// Mean travel over which T passes from +b to −b around the sign change (deg).
    #[serde(with = "nan_null", default = "nan")]
    pub sign_change_width_deg: f64,
    /// Mean fall of |T| from its peak to the reversal on each branch (N·m).
    #[serde(with = "nan_null")]
    pub fall_from_peak_Nm: f64,
    /// Mean −T · sign(θ_rev) on the return to centre (N·m).
    #[serde(with = "nan_null")]
    pub return_drive_torque_Nm: f64,
    /// Point-symmetry error (fraction of the peak).
    #[serde(with = "nan_null")]
    pub symmetry_error: f64,
    /// Number of reversals found.
    #[serde(with = "nan_null")]
    pub reversals: f64,
}

/// `NaN` written as JSON `null` and read back (serde_json has no NaN).
mod nan_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

fn nan() -> f64 {
    f64::NAN
}

/// Travel (deg) over which `torque` passes from +b to −b (signs relative to `s0`, the sign it
/// had before the reversal at sample `from`) around its first sign change after `from`,
/// before sample `end`:
/// from the last downward crossing of +b at or before the sign change (the reversal itself if
/// T is already inside the band there) to the first crossing of −b after it, both
/// interpolated. `None` without a sign change or without reaching −b.
fn band_crossing_width(
    angle_deg: &[f64],
    torque: &[f64],
    from: usize,
    end: usize,
    s0: f64,
    b: f64,
) -> Option<f64> {
    let x = |j: usize| s0 * torque[j];
    let sc = (from..end.saturating_sub(1)).find(|&j| x(j) > 0.0 && x(j + 1) <= 0.0)?;
    let at = |j: usize, lev: f64| {
        let f = (x(j) - lev) / (x(j) - x(j + 1));
        angle_deg[j] + f * (angle_deg[j + 1] - angle_deg[j])
    };
    let j1 = (sc..end.saturating_sub(1)).find(|&j| x(j) > -b && x(j + 1) <= -b)?;
    let a0 = (from..=sc)
        .rev()
        .find(|&j| x(j) >= b && x(j + 1) < b)
        .map_or(angle_deg[from], |j| at(j, b));
    Some((at(j1, -b) - a0).abs())
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// The run summary's field (`RunSummary::loop_metrics_from_s`) the metrics start at; the test
/// `summary_names_where_its_metrics_start` keeps the two spellings together.
pub const LOOP_METRICS_FROM_KEY: &str = "loop_metrics_from_s";

impl StudyMetrics {
    /// Of a study run: its series from the time its summary's loop metrics start at
    /// (`loop_metrics_from_s`: a start-up transient left out, as `steer run` leaves it out).
    /// An error naming the key when the summary lacks it (an older build's, or a renamed
    /// field): a silent 0 would let the start-up spike back into the metrics.
    pub fn of_run(
        series: &super::record::LoopSeries,
        summary: &serde_json::Value,
    ) -> Result<Self, String> {
        let from_s = summary[LOOP_METRICS_FROM_KEY].as_f64().ok_or_else(|| {
            format!("the run summary has no number `{LOOP_METRICS_FROM_KEY}` (s)")
        })?;
        Ok(Self::from_series(
            &series.time_s,
            &series.sw_angle_deg,
            &series.sw_torque_nm,
            from_s,
        ))
    }

    /// From time (s), wheel angle (deg) and wheel torque (N·m), the samples before `from_s`
    /// (s) left out. Without that, a start-up spike would enter the first branch: its "fall
    /// from the peak" and the peak the symmetry error is a fraction of.
    pub fn from_series(time: &[f64], angle_deg: &[f64], torque: &[f64], from_s: f64) -> Self {
        let skip = time.partition_point(|t| *t < from_s);
        let (time, angle_deg, torque) = (
            &time[skip..],
            &angle_deg[skip.min(angle_deg.len())..],
            &torque[skip.min(torque.len())..],
        );
        let rad: Vec<f64> = angle_deg.iter().map(|a| a.to_radians()).collect();
        let m = loop_metrics(time, &rad, torque, HYSTERESIS, WINDOW);
        let n = rad.len().min(torque.len());
        let revs = &m.reversals;
        let slope = mean(revs.iter().enumerate().filter_map(|(k, r)| {
            let a = r.sign_change_angle?.to_degrees();
            let end = revs.get(k + 1).map_or(n, |x| x.index + 1).min(n);
            let near: Vec<usize> = (r.index..end)
                .filter(|&j| (angle_deg[j] - a).abs() <= 1.0)
                .collect();
            let (&i0, &i1) = (near.first()?, near.last()?);
            let dth = angle_deg[i1] - angle_deg[i0];
            (dth.abs() > 1e-9).then(|| ((torque[i1] - torque[i0]) / dth).abs())
        }));
        let ret = mean(revs.iter().filter_map(|r| {
            let s = angle_deg[r.index].signum();
            let end = (r.index..n).find(|&j| angle_deg[j] * s <= 0.0)?;
            let seg = &torque[r.index..end];
            (!seg.is_empty()).then(|| -s * seg.iter().sum::<f64>() / seg.len() as f64)
        }));
        let from = revs.first().map_or(0, |r| r.index);
        let steady = &torque[from.min(n)..n];
        let peak_positive = steady.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let peak_negative = steady.iter().cloned().fold(f64::INFINITY, f64::min);
        let peak = peak_positive.abs().max(peak_negative.abs());
        // The sign T had before each reversal, from the sample loop_metrics uses for it (a
        // window before the extreme).
        let (lo, hi) = angle_deg[..n]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), a| {
                (l.min(*a), h.max(*a))
            });
        let w = WINDOW * (hi - lo);
        let width = mean(revs.iter().enumerate().filter_map(|(k, r)| {
            let i = r.index;
            let before = (0..i)
                .rev()
                .find(|&j| (angle_deg[j] - angle_deg[i]).abs() >= w)
                .unwrap_or(0);
            let end = revs.get(k + 1).map_or(n, |x| x.index + 1).min(n);
            band_crossing_width(
                angle_deg,
                torque,
                i,
                end,
                torque[before].signum(),
                SIGN_CHANGE_BAND * peak,
            )
        }));
        StudyMetrics {
            peak_torque_Nm: peak,
            peak_positive_Nm: peak_positive,
            peak_negative_Nm: peak_negative,
            loop_area_J_per_cycle: if m.cycle_areas.is_empty() {
                f64::NAN
            } else {
                m.area_per_cycle
            },
            reversal_step_Nm: mean(revs.iter().map(|r| r.torque_step.abs())),
            sign_change_angle_deg: mean(
                revs.iter()
                    .filter_map(|r| r.sign_change_angle.map(|a| a.to_degrees().abs())),
            ),
            sign_change_travel_deg: mean(
                revs.iter()
                    .filter_map(|r| r.sign_change_travel.map(f64::to_degrees)),
            ),
            sign_change_slope_Nm_per_deg: slope,
            sign_change_width_deg: width,
            fall_from_peak_Nm: mean(revs.iter().map(|r| r.fall_from_peak)),
            return_drive_torque_Nm: ret,
            symmetry_error: m.symmetry_error.unwrap_or(f64::NAN),
            reversals: revs.len() as f64,
        }
    }

    /// (column name, value) in a fixed order, for CSV and summaries.
    pub fn columns(&self) -> Vec<(&'static str, f64)> {
        vec![
            ("peak_torque_Nm", self.peak_torque_Nm),
            ("peak_positive_Nm", self.peak_positive_Nm),
            ("peak_negative_Nm", self.peak_negative_Nm),
            ("loop_area_J_per_cycle", self.loop_area_J_per_cycle),
            ("reversal_step_Nm", self.reversal_step_Nm),
            ("sign_change_angle_deg", self.sign_change_angle_deg),
            ("sign_change_travel_deg", self.sign_change_travel_deg),
            (
                "sign_change_slope_Nm_per_deg",
                self.sign_change_slope_Nm_per_deg,
            ),
            ("sign_change_width_deg", self.sign_change_width_deg),
            ("fall_from_peak_Nm", self.fall_from_peak_Nm),
            ("return_drive_torque_Nm", self.return_drive_torque_Nm),
            ("symmetry_error", self.symmetry_error),
            ("reversals", self.reversals),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn phase_shifted_sine_by_hand() {
        // θ = A sin ωt (deg), T = a sin ωt + b cos ωt: area π A b (A in rad), peak √(a²+b²),
        // sign change at θ = A b / R; near it T is linear in θ along the return branch with
        // slope dT/dθ = (a cos ωt − b sin ωt)/(A cos ωt), at T = 0: tan ωt = −b/a (second
        // quadrant): slope = (a² + b²)/(a A) · ... evaluated numerically below.
        let (amp, a, b) = (75.0f64, 2.0, 0.8);
        let om = 2.0 * PI * 0.2;
        let n = 100_000;
        let t: Vec<f64> = (0..=n).map(|i| 10.0 * i as f64 / n as f64).collect();
        let th: Vec<f64> = t.iter().map(|t| amp * (om * t).sin()).collect();
        let tq: Vec<f64> = t
            .iter()
            .map(|t| a * (om * t).sin() + b * (om * t).cos())
            .collect();
        let m = StudyMetrics::from_series(&t, &th, &tq, 0.0);
        let r = (a * a + b * b).sqrt();
        assert!((m.peak_torque_Nm - r).abs() < 1e-6);
        assert!((m.loop_area_J_per_cycle - PI * amp.to_radians() * b).abs() < 1e-5);
        assert!((m.sign_change_angle_deg - amp * b / r).abs() < 1e-4);
        assert!((m.sign_change_travel_deg - (amp - amp * b / r)).abs() < 1e-4);
        // At the sign change ωt = π − φ (φ = atan2(b, a)): dT/dθ = (a cos − b sin)/(A cos).
        let x = PI - b.atan2(a);
        let slope = ((a * x.cos() - b * x.sin()) / (amp * x.cos())).abs();
        assert!(
            (m.sign_change_slope_Nm_per_deg - slope).abs() < 1e-3 * slope,
            "{} {slope}",
            m.sign_change_slope_Nm_per_deg
        );
        // Return to centre: ωt from π/2 to π; mean of −T·sign(θ_rev) over that (alike on the
        // negative reversals, by symmetry).
        let (x0, x1) = (PI / 2.0, PI);
        let exact = -(a * (x0.cos() - x1.cos()) + b * (x1.sin() - x0.sin())) / (x1 - x0);
        assert!(
            (m.return_drive_torque_Nm - exact).abs() < 1e-3,
            "{} {exact}",
            m.return_drive_torque_Nm
        );
        assert_eq!(m.reversals, 4.0);
        assert!(m.symmetry_error < 1e-6);
        // The band crossing: T = R sin(ωt + φ) passes +b and −b at ωt = π − φ ∓ asin(b/R).
        let u = SIGN_CHANGE_BAND.asin(); // b = 0.1 R (the peak is R)
        let x0 = PI - b.atan2(a);
        let width = (amp * (x0 - u).sin() - amp * (x0 + u).sin()).abs();
        assert!(
            (m.sign_change_width_deg - width).abs() < 1e-3 * width,
            "{} {width}",
            m.sign_change_width_deg
        );
        assert_eq!(m.columns().len(), 13);
        // A start-up spike of 5 N·m within the first 0.05 s (the PID catching a sine that
        // starts at full speed): counted from 0 it enters the first branch's fall from the
        // peak and the peak the symmetry error is a fraction of; from 0.1 s it is left out
        // and every metric is the clean loop's again.
        let mut kicked = tq.clone();
        for (k, t) in t.iter().enumerate().take_while(|(_, t)| **t < 0.05) {
            kicked[k] += 5.0 * (1.0 - t / 0.05);
        }
        let polluted = StudyMetrics::from_series(&t, &th, &kicked, 0.0);
        assert!(
            polluted.fall_from_peak_Nm > m.fall_from_peak_Nm + 0.5,
            "{polluted:?}"
        );
        let clean = StudyMetrics::from_series(&t, &th, &kicked, 0.1);
        for ((name, a), (_, b)) in clean.columns().iter().zip(m.columns()) {
            assert!(
                (a - b).abs() <= 1e-3 * b.abs().max(1e-3),
                "{name}: {a} against {b}"
            );
        }
    }
}

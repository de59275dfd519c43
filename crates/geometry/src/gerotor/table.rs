//! The orbit-motor table: for every gear angle of a whole revolution, each chamber's volume,
//! dV/dθ and IN/OUT commutation areas and wetted perimeters; the figures that check it
//! (displacement, ripple, conservation, sealing); CSV and metadata writers.
//!
//! dV/dθ is the periodic central difference (V(θ+h) − V(θ−h)) / 2h on the table's own grid:
//! second-order accurate, relative error ≈ ((N−1)h)²/6 for a chamber cycling N−1 times a
//! revolution (2·10⁻⁵ at h = 0.1°, 6/7 teeth); the tests check it against a grid of half the
//! step.

use super::chambers::GerotorSection;
use super::commutation::{Commutation, Opening};
use crate::error::GeometryError;
use crate::output::write_atomic;
use rayon::prelude::*;
use std::f64::consts::TAU;
use std::path::Path;

/// Direction convention written into the metadata and the docs.
pub const DIRECTION_CONVENTION: &str = "angle_deg is the internal gear's rotation about its own axis (the angle the cardan \
carries to the sleeve), positive counter-clockwise seen from +z (from the gerotor towards the \
commutator side is -z); its axis orbits the stator axis at orbit angle -(N-1)*angle. For positive \
rotation a chamber fills (dV/dtheta > 0) through its IN connection (LG side, the inlet) and empties \
through its OUT connection (RG side). For negative rotation the same connections carry the flow \
the other way: IN becomes the outlet.";

/// The table over one revolution, SI units.
#[derive(Debug, Clone)]
pub struct OrbitTable {
    /// Chambers.
    pub n: usize,
    /// Step (rad).
    pub step: f64,
    /// Gear angles (rad), 0 … 2π − step.
    pub angles: Vec<f64>,
    /// `volume[c][i]`, m³.
    pub volume: Vec<Vec<f64>>,
    /// `dvdtheta[c][i]`, m³/rad.
    pub dvdtheta: Vec<Vec<f64>>,
    /// `opening[c][i]`, m² and m.
    pub opening: Vec<Vec<Opening>>,
    /// Smallest rotor/stator gap over the revolution (m, negative = overlap).
    pub min_gap: f64,
    /// Largest sealing-point gap over the revolution (m).
    pub max_contact_gap: f64,
    /// Face width (m).
    pub width: f64,
}

/// Number of steps of a revolution at `step_deg`, or an error if it does not divide 360°.
pub fn steps_per_revolution(step_deg: f64) -> Result<usize, String> {
    if !(step_deg.is_finite() && step_deg > 0.0 && step_deg <= 30.0) {
        return Err(format!(
            "--step {step_deg}: give a step in degrees, 0 < step ≤ 30"
        ));
    }
    let k = (360.0 / step_deg).round();
    if ((360.0 / step_deg) - k).abs() > 1e-6 {
        return Err(format!(
            "--step {step_deg}: the step must divide 360 deg (e.g. 0.1, 0.05, 0.25) so that the table is periodic"
        ));
    }
    Ok(k as usize)
}

/// Sweep a whole revolution in `steps` equal steps (parallel over angles).
pub fn sweep(section: &GerotorSection, commutation: &Commutation, steps: usize) -> OrbitTable {
    let n = section.n;
    let step = TAU / steps as f64;
    let rows: Vec<_> = (0..steps)
        .into_par_iter()
        .map(|i| {
            let theta = i as f64 * step;
            (section.state_at(theta), commutation.at(theta))
        })
        .collect();
    let mut volume = vec![vec![0.0; steps]; n];
    let mut opening = vec![vec![Opening::default(); steps]; n];
    let mut min_gap = f64::INFINITY;
    let mut max_contact_gap = f64::NEG_INFINITY;
    for (i, (state, open)) in rows.iter().enumerate() {
        for c in 0..n {
            volume[c][i] = state.areas[c] * section.width;
            opening[c][i] = open[c];
        }
        min_gap = min_gap.min(state.min_gap);
        max_contact_gap = max_contact_gap.max(state.max_contact_gap);
    }
    let dvdtheta = volume
        .iter()
        .map(|v| periodic_derivative(v, step))
        .collect();
    OrbitTable {
        n,
        step,
        angles: (0..steps).map(|i| i as f64 * step).collect(),
        volume,
        dvdtheta,
        opening,
        min_gap,
        max_contact_gap,
        width: section.width,
    }
}

/// Central differences on a periodic grid.
pub fn periodic_derivative(v: &[f64], h: f64) -> Vec<f64> {
    let k = v.len();
    (0..k)
        .map(|i| (v[(i + 1) % k] - v[(i + k - 1) % k]) / (2.0 * h))
        .collect()
}

/// Figures of merit of a table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OrbitSummary {
    /// Displacement: oil taken in by the filling chambers over a revolution,
    /// ∮ Σ_c max(dV_c/dθ, 0) dθ, cm³/rev.
    pub displacement_cm3_per_rev: f64,
    /// The same from the volume swings, (N−1) Σ_c (V_max,c − V_min,c), cm³/rev.
    pub displacement_from_swings_cm3_per_rev: f64,
    /// Kinematic flow ripple, (max − min)/mean of Σ_c max(dV_c/dθ, 0), percent.
    pub filling_ripple_percent: f64,
    /// The same for the emptying chambers, Σ_c max(−dV_c/dθ, 0), percent.
    pub emptying_ripple_percent: f64,
    /// Largest |Σ_c dV_c/dθ| relative to the mean filling rate (0 when the cavity is rigid).
    pub net_rate_relative: f64,
    /// Ripple of the flow through open IN connections, Σ_c dV_c/dθ·[IN open], percent.
    pub commutated_inlet_ripple_percent: f64,
    /// Largest relative conservation error over the angles:
    /// |Σ V_c + V_rotor(mesh) − V_cavity(stator mesh)| / V_cavity.
    pub conservation_error_max: f64,
    /// Angles (count) at which some chamber is open to IN and OUT together.
    pub angles_open_in_and_out: usize,
    /// Angles (count) at which a chamber is open to IN while emptying or to OUT while filling,
    /// beyond 0.5 % of the largest |dV/dθ|.
    pub angles_open_against_flow: usize,
    /// Smallest rotor/stator gap (mm; negative = overlap).
    pub min_gap_mm: f64,
    /// Largest gap at a sealing point (mm).
    pub max_contact_gap_mm: f64,
    /// Face width from the rotor mesh (mm).
    pub face_width_mm: f64,
}

/// Compute the summary of `t` (the section gives the gear bodies' mesh volumes).
pub fn summarize(t: &OrbitTable, section: &GerotorSection) -> OrbitSummary {
    let k = t.angles.len();
    let fill: Vec<f64> = (0..k)
        .map(|i| (0..t.n).map(|c| t.dvdtheta[c][i].max(0.0)).sum())
        .collect();
    let empty: Vec<f64> = (0..k)
        .map(|i| (0..t.n).map(|c| (-t.dvdtheta[c][i]).max(0.0)).sum())
        .collect();
    let net = (0..k)
        .map(|i| (0..t.n).map(|c| t.dvdtheta[c][i]).sum::<f64>().abs())
        .fold(0.0, f64::max);
    let inlet: Vec<f64> = (0..k)
        .map(|i| {
            (0..t.n)
                .filter(|&c| t.opening[c][i].in_area > 0.0)
                .map(|c| t.dvdtheta[c][i])
                .sum()
        })
        .collect();
    let ripple = |v: &[f64]| {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        100.0 * (hi - lo) / mean
    };
    let mean_fill = fill.iter().sum::<f64>() / k as f64;
    let displacement = fill.iter().sum::<f64>() * t.step;
    let swings: f64 = t
        .volume
        .iter()
        .map(|v| {
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            hi - lo
        })
        .sum::<f64>()
        * (t.n - 1) as f64;
    let cavity = section.housing_cavity_volume();
    let conservation = (0..k)
        .map(|i| {
            let s: f64 = (0..t.n).map(|c| t.volume[c][i]).sum();
            ((s + section.rotor_volume - cavity) / cavity).abs()
        })
        .fold(0.0, f64::max);
    let max_rate = t
        .dvdtheta
        .iter()
        .flatten()
        .fold(0.0f64, |a, &x| a.max(x.abs()));
    let both = (0..k)
        .filter(|&i| {
            (0..t.n).any(|c| t.opening[c][i].in_area > 0.0 && t.opening[c][i].out_area > 0.0)
        })
        .count();
    let against = (0..k)
        .filter(|&i| {
            (0..t.n).any(|c| {
                let d = t.dvdtheta[c][i];
                let o = t.opening[c][i];
                (o.in_area > 0.0 && d < -0.005 * max_rate)
                    || (o.out_area > 0.0 && d > 0.005 * max_rate)
            })
        })
        .count();
    OrbitSummary {
        displacement_cm3_per_rev: displacement * 1e6,
        displacement_from_swings_cm3_per_rev: swings * 1e6,
        filling_ripple_percent: ripple(&fill),
        emptying_ripple_percent: ripple(&empty),
        net_rate_relative: net / mean_fill,
        commutated_inlet_ripple_percent: ripple(&inlet),
        conservation_error_max: conservation,
        angles_open_in_and_out: both,
        angles_open_against_flow: against,
        min_gap_mm: t.min_gap * 1e3,
        max_contact_gap_mm: t.max_contact_gap * 1e3,
        face_width_mm: t.width * 1e3,
    }
}

/// Displacement (m³/rev) from the volume swings, (N−1) Σ_c (V_max,c − V_min,c), with each
/// chamber's extremes found on the section itself (golden-section search within a step of the
/// table's extreme), not on the table's grid: both table estimates fall short on a coarse grid
/// (the central difference by sin(x)/x, x = (N−1)h, 4.1 % at 5°; the sampled swings by
/// missing the peaks, 1 % at 5°), while this one does not depend on the step, so it can be
/// held against the manifest's nominal displacement at any `--step`.
pub fn displacement_at_true_extremes(t: &OrbitTable, section: &GerotorSection) -> f64 {
    let volume = |c: usize, theta: f64| section.state_at(theta).areas[c] * section.width;
    // The extreme of V (sign +1: largest, −1: smallest) on [a, b].
    let refine = |c: usize, sign: f64, a: f64, b: f64| {
        let g = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (a, b);
        let (mut x1, mut x2) = (b - g * (b - a), a + g * (b - a));
        let (mut f1, mut f2) = (sign * volume(c, x1), sign * volume(c, x2));
        // 40 reductions shrink the bracket by 0.618⁴⁰ ≈ 4·10⁻⁹.
        for _ in 0..40 {
            if f1 > f2 {
                b = x2;
                (x2, f2) = (x1, f1);
                x1 = b - g * (b - a);
                f1 = sign * volume(c, x1);
            } else {
                a = x1;
                (x1, f1) = (x2, f2);
                x2 = a + g * (b - a);
                f2 = sign * volume(c, x2);
            }
        }
        sign * f1.max(f2)
    };
    let swings: f64 = (0..t.n)
        .into_par_iter()
        .map(|c| {
            let v = &t.volume[c];
            let arg = |sign: f64| {
                (0..v.len())
                    .max_by(|&i, &j| (sign * v[i]).total_cmp(&(sign * v[j])))
                    .unwrap_or(0)
            };
            let (i_hi, i_lo) = (arg(1.0), arg(-1.0));
            let around = |i: usize| (t.angles[i] - t.step, t.angles[i] + t.step);
            let (a, b) = around(i_hi);
            let hi = refine(c, 1.0, a, b).max(v[i_hi]);
            let (a, b) = around(i_lo);
            let lo = refine(c, -1.0, a, b).min(v[i_lo]);
            hi - lo
        })
        .sum();
    swings * (t.n - 1) as f64
}

/// Column names of the CSV, in order.
pub fn csv_header(n: usize) -> Vec<String> {
    let mut h = vec!["angle_deg".to_string()];
    for c in 1..=n {
        for s in [
            "volume_mm3",
            "dvdtheta_mm3_per_rad",
            "in_area_mm2",
            "in_perimeter_mm",
            "out_area_mm2",
            "out_perimeter_mm",
        ] {
            h.push(format!("chamber{c}_{s}"));
        }
    }
    h
}

/// Write the table as CSV (atomically), mm-based units in the column names.
pub fn write_csv(path: &Path, t: &OrbitTable) -> Result<(), GeometryError> {
    let header = csv_header(t.n).join(",");
    write_atomic(path, |w| {
        writeln!(w, "{header}")?;
        // Rounded to the 6 decimals written, so that a tiny negative prints as 0, not -0.
        let r = |x: f64| (x * 1e6).round() / 1e6 + 0.0;
        for i in 0..t.angles.len() {
            write!(w, "{:.6}", r(t.angles[i].to_degrees()))?;
            for c in 0..t.n {
                let o = t.opening[c][i];
                write!(
                    w,
                    ",{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                    r(t.volume[c][i] * 1e9),
                    r(t.dvdtheta[c][i] * 1e9),
                    r(o.in_area * 1e6),
                    r(o.in_perimeter * 1e3),
                    r(o.out_area * 1e6),
                    r(o.out_perimeter * 1e3)
                )?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

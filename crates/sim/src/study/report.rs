//! The outputs of a sweep: `metrics.csv` (one row per variant: the varied values, the study
//! metrics, and every number of the run's own summary under `run.<key>`), `summary.txt`
//! (what changed and by how much against the baseline) and `loops.svg` / `loops.png` (every
//! variant's torque–angle loop, torque over the baseline's peak, as in paper Figs. 13-18;
//! the baseline dashed).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::quantity_text::QuantityText;
use super::record::RunRecord;
use crate::error::SimError;
use crate::output::write_text_atomic;

/// A variant that failed: id, name, message.
pub type Failure = (String, String, String);

/// Keys of the run summary that measure the computer, not the design: left out of
/// `metrics.csv` so that a result does not depend on where or when it ran.
pub const TIMING_KEYS: [&str; 2] = ["wall_time_s", "real_time_factor"];

/// Numeric leaves of a JSON value as (dotted key, value), in document order.
pub fn flatten_numbers(v: &serde_json::Value) -> Vec<(String, f64)> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Number(n) => {
                if let Some(x) = n.as_f64() {
                    out.push((prefix.to_string(), x));
                }
            }
            serde_json::Value::Bool(b) => out.push((prefix.to_string(), f64::from(u8::from(*b)))),
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    if prefix.is_empty() && TIMING_KEYS.contains(&k.as_str()) {
                        continue;
                    }
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(&key, x, out);
                }
            }
            // Arrays (per-reversal lists, series) are summarised by the study metrics.
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk("", v, &mut out);
    out
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// A number for people to read: whole numbers as such, others to four decimals (the CSV
/// keeps every digit).
fn readable(x: f64) -> String {
    if !x.is_finite() {
        "n/a".into()
    } else if x == x.round() && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:.4}")
    }
}

/// The text of `metrics.csv`.
pub fn metrics_csv(records: &[RunRecord], failures: &[Failure]) -> String {
    let mut params: Vec<String> = Vec::new();
    let mut run_keys: Vec<String> = Vec::new();
    for r in records {
        for (p, _) in &r.labels {
            if !params.contains(p) {
                params.push(p.clone());
            }
        }
        for (k, _) in flatten_numbers(&r.summary) {
            if !run_keys.contains(&k) {
                run_keys.push(k);
            }
        }
    }
    let metric_names: Vec<&str> = records
        .first()
        .map(|r| r.metrics.columns().iter().map(|(n, _)| *n).collect())
        .unwrap_or_default();
    // A parameter whose every value is a number with one unit ("0.5 deg", "-0.5 deg") gets
    // the unit in its column name and bare numbers in its cells, as every other column.
    let units: Vec<Option<String>> = params
        .iter()
        .map(|p| {
            let mut unit: Option<String> = None;
            for r in records {
                let Some((_, v)) = r.labels.iter().find(|(n, _)| n == p) else {
                    continue;
                };
                let q = QuantityText::parse(v).filter(|q| crate::units::is_known_unit(&q.unit))?;
                match &unit {
                    Some(u) if *u != q.unit => return None,
                    _ => unit = Some(q.unit),
                }
            }
            unit
        })
        .collect();
    let mut header = vec!["variant".to_string(), "name".into(), "status".into()];
    header.extend(params.iter().zip(&units).map(|(p, u)| match u {
        Some(u) => format!("{p} ({u})"),
        None => p.clone(),
    }));
    header.extend(metric_names.iter().map(|s| s.to_string()));
    header.extend(run_keys.iter().map(|k| format!("run.{k}")));
    let mut s = header
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",")
        + "\n";
    // rows in variant order, failed ones in their place: ids are zero-padded (v000, v001, …)
    let mut rows: Vec<(&str, String)> = Vec::new();
    for r in records {
        let mut row = vec![csv_field(&r.id), csv_field(&r.name), "ok".to_string()];
        for (p, unit) in params.iter().zip(&units) {
            let label = r
                .labels
                .iter()
                .find(|(n, _)| n == p)
                .map_or("", |(_, v)| v.as_str());
            let number = unit
                .as_ref()
                .and_then(|_| QuantityText::parse(label))
                .map(|q| q.number.to_string());
            row.push(csv_field(number.as_deref().unwrap_or(label)));
        }
        row.extend(r.metrics.columns().iter().map(|(_, v)| num(*v)));
        let flat = flatten_numbers(&r.summary);
        for k in &run_keys {
            row.push(
                flat.iter()
                    .find(|(n, _)| n == k)
                    .map_or(String::new(), |(_, v)| num(*v)),
            );
        }
        rows.push((&r.id, row.join(",")));
    }
    for (id, name, e) in failures {
        let mut row = vec![
            csv_field(id),
            csv_field(name),
            csv_field(&format!("error: {e}")),
        ];
        row.resize(header.len(), String::new());
        rows.push((id, row.join(",")));
    }
    rows.sort_by(|a, b| a.0.cmp(b.0));
    for (_, row) in rows {
        s.push_str(&row);
        s.push('\n');
    }
    s
}

fn percent(x: f64, base: f64) -> String {
    if !(x.is_finite() && base.is_finite()) {
        return "n/a".into();
    }
    if base.abs() < 1e-12 {
        return format!("{:+.4}", x - base);
    }
    format!("{:+.1} %", 100.0 * (x - base) / base.abs())
}

/// The text of `summary.txt`.
pub fn summary_text(title: &str, records: &[RunRecord], failures: &[Failure]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    let _ = writeln!(
        s,
        "{} variant{} run, {} failed\n",
        records.len(),
        if records.len() == 1 { "" } else { "s" },
        failures.len()
    );
    let Some(base) = records.iter().find(|r| r.id == "v000") else {
        let _ = writeln!(s, "no baseline result: no comparison");
        return s;
    };
    let _ = writeln!(s, "baseline (v000):");
    for (n, v) in base.metrics.columns() {
        let _ = writeln!(s, "  {n:<30} {}", readable(v));
    }
    let _ = writeln!(s, "\nchange against the baseline:");
    let shown = [
        "peak_torque_Nm",
        "loop_area_J_per_cycle",
        "reversal_step_Nm",
        "sign_change_travel_deg",
        "sign_change_slope_Nm_per_deg",
        "sign_change_width_deg",
        "fall_from_peak_Nm",
        "return_drive_torque_Nm",
    ];
    let bm = base.metrics.columns();
    for r in records.iter().filter(|r| r.id != "v000") {
        let _ = writeln!(s, "  {} {}:", r.id, r.name);
        for (n, v) in r.metrics.columns() {
            if !shown.contains(&n) {
                continue;
            }
            let b = bm.iter().find(|(m, _)| *m == n).map_or(f64::NAN, |x| x.1);
            let _ = writeln!(s, "    {n:<30} {:>12} ({})", readable(v), percent(v, b));
        }
    }
    for (id, name, e) in failures {
        let _ = writeln!(s, "  {id} {name}: FAILED: {e}");
    }
    s
}

/// Points (angle deg, T / peak) of a record from its first reversal on (the start from rest
/// left out, as for the peak), at most about `max` of them.
pub fn normalised_loop(r: &RunRecord, peak: f64, max: usize) -> Vec<(f64, f64)> {
    let s = &r.series;
    let from = super::metrics::first_reversal(&s.sw_angle_deg);
    let stride = ((s.time_s.len() - from) / max.max(1)).max(1);
    (from..s.time_s.len())
        .step_by(stride)
        .map(|i| (s.sw_angle_deg[i], s.sw_torque_nm[i] / peak))
        .collect()
}

/// The baseline's peak torque to divide by and the axis unit that says so; without a baseline
/// or a usable peak, 1 and N·m.
fn scale(base: Option<&RunRecord>) -> (f64, &'static str) {
    match base.map(|r| r.metrics.peak_torque_Nm) {
        Some(p) if p.is_finite() && p > 0.0 => (p, "/ baseline peak (-)"),
        _ => (1.0, "(N·m; no baseline peak)"),
    }
}

/// The overlay chart of all loops, torque over the baseline's peak.
pub fn loops_chart(title: &str, records: &[RunRecord]) -> hydrosteer_plot::Chart {
    let base = records.iter().find(|r| r.id == "v000");
    let (peak, unit) = scale(base);
    let mut chart = hydrosteer_plot::Chart::new(
        title,
        "steering-wheel angle (deg)",
        format!("torque {unit}"),
    );
    for r in records {
        let pts = normalised_loop(r, peak, 3000);
        chart = if r.id == "v000" {
            chart.dashed_line("baseline", pts)
        } else {
            chart.line(r.name.clone(), pts)
        };
    }
    chart
}

/// Each variant's torque minus the baseline's at the same time, over the baseline's peak,
/// against time from the baseline's first reversal: loops that lie on one another in the
/// overlay (an LS-T interval, a relief setting) still show how and where they differ. `None`
/// without a baseline or without another record.
pub fn differences_chart(records: &[RunRecord]) -> Option<hydrosteer_plot::Chart> {
    let base = records.iter().find(|r| r.id == "v000")?;
    let others: Vec<&RunRecord> = records.iter().filter(|r| r.id != "v000").collect();
    if others.is_empty() || base.series.time_s.len() < 2 {
        return None;
    }
    let (peak, unit) = scale(Some(base));
    let (tb, qb) = (&base.series.time_s, &base.series.sw_torque_nm);
    let t0 = tb[super::metrics::first_reversal(&base.series.sw_angle_deg).min(tb.len() - 1)];
    // the baseline's zero line first, so that every variant keeps its colour of the overlay
    let t_end = *tb.last().expect("two samples or more");
    let mut chart = hydrosteer_plot::Chart::new(
        "difference from the baseline",
        "time (s)",
        format!("(torque − baseline torque) {unit}"),
    )
    .dashed_line("baseline", vec![(t0, 0.0), (t_end, 0.0)]);
    for r in others {
        let s = &r.series;
        let stride = (s.time_s.len() / 3000).max(1);
        let pts: Vec<(f64, f64)> = (0..s.time_s.len())
            .step_by(stride)
            .filter(|&i| (t0..=t_end).contains(&s.time_s[i]))
            .map(|i| {
                let b = super::valve_csv::interpolate(tb, qb, s.time_s[i]);
                (s.time_s[i], (s.sw_torque_nm[i] - b) / peak)
            })
            .collect();
        chart = chart.line(r.name.clone(), pts);
    }
    Some(chart)
}

/// The files [`write_report`] writes: a shard's folder must not keep them from an earlier
/// whole run ([`crate::study::shard::write_shard`]).
pub const REPORT_FILES: [&str; 4] = ["metrics.csv", "summary.txt", "loops.svg", "loops.png"];

/// Write `metrics.csv`, `summary.txt`, `loops.svg`, `loops.png` into `out`; with no record
/// there is no picture, and one left from an earlier run is removed.
pub fn write_report(
    out: &Path,
    title: &str,
    records: &[RunRecord],
    failures: &[Failure],
) -> Result<Vec<PathBuf>, SimError> {
    let mut written = Vec::new();
    let p = out.join("metrics.csv");
    write_text_atomic(&p, &metrics_csv(records, failures))?;
    written.push(p);
    let p = out.join("summary.txt");
    write_text_atomic(&p, &summary_text(title, records, failures))?;
    written.push(p);
    if !records.is_empty() {
        // a picture of the baseline alone must not pass for the whole sweep
        let title = if failures.is_empty() {
            title.to_string()
        } else {
            format!(
                "{title} ({} of {} variants failed: see summary.txt)",
                failures.len(),
                records.len() + failures.len()
            )
        };
        let mut charts = vec![loops_chart(&title, records)];
        charts.extend(differences_chart(records));
        for ext in ["svg", "png"] {
            let p = out.join(format!("loops.{ext}"));
            hydrosteer_plot::write_panels(&p, &charts, 1).map_err(|e| SimError::Output {
                path: p.clone(),
                message: e.to_string(),
            })?;
            written.push(p);
        }
    } else {
        for ext in ["svg", "png"] {
            remove_if_there(&out.join(format!("loops.{ext}")))?;
        }
    }
    Ok(written)
}

/// Remove the file `p` if it exists (an output of an earlier run that this one replaces by
/// nothing).
pub fn remove_if_there(p: &Path) -> Result<(), SimError> {
    match std::fs::remove_file(p) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(SimError::Output {
            path: p.to_path_buf(),
            message: format!("cannot remove the earlier run's file: {e}"),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::metrics::StudyMetrics;
    use crate::study::record::LoopSeries;

    fn record(id: &str, shift_nm: f64, dt: f64) -> RunRecord {
        let time_s: Vec<f64> = (0..=400).map(|i| i as f64 * dt).collect();
        let sw_angle_deg: Vec<f64> = time_s.iter().map(|t| 60.0 * (1.5 * t).sin()).collect();
        let sw_torque_nm: Vec<f64> = time_s
            .iter()
            .map(|t| 2.0 * (1.5 * t).cos().signum() + shift_nm)
            .collect();
        let metrics = StudyMetrics::from_series(&time_s, &sw_angle_deg, &sw_torque_nm, 0.0);
        RunRecord {
            id: id.into(),
            name: format!("{id} name"),
            labels: Vec::new(),
            key: String::new(),
            metrics,
            summary: serde_json::Value::Null,
            series: LoopSeries {
                time_s,
                sw_angle_deg,
                sw_torque_nm,
            },
        }
    }

    #[test]
    fn differences_by_hand() {
        // a variant 0.1 N·m above the baseline, sampled twice as often: 0.1 / peak everywhere,
        // from the baseline's first reversal (π/3 s) to the baseline's last sample
        let base = record("v000", 0.0, 0.01);
        let peak = base.metrics.peak_torque_Nm;
        let v = record("v001", 0.1, 0.005);
        let chart = differences_chart(&[base.clone(), v]).unwrap();
        assert_eq!(chart.series[0].label, "baseline");
        let pts = &chart.series[1].points;
        assert!(!pts.is_empty());
        let first = pts.first().unwrap().0;
        assert!(
            (first - std::f64::consts::FRAC_PI_3).abs() < 0.02,
            "{first}"
        );
        assert!(pts.last().unwrap().0 <= 4.0 + 1e-12);
        // away from the baseline's switching instants, where interpolation cuts a corner
        let steady = pts
            .iter()
            .filter(|(t, _)| ((1.5 * t).cos()).abs() > 0.05)
            .map(|p| p.1)
            .collect::<Vec<_>>();
        assert!(steady.len() > 100);
        for d in steady {
            assert!((d - 0.1 / peak).abs() < 1e-12, "{d}");
        }
        assert!(differences_chart(std::slice::from_ref(&base)).is_none());
    }
}

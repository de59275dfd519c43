//! Two designs side by side (`steer compare-designs`): flow-area tables compared connection
//! by connection, metric deltas per manoeuvre, overlay pictures.
//!
//! The table difference is B − A on A's angles (B interpolated linearly). For each connection
//! common to both, the report also gives the translation s that best maps A onto B (least
//! squares of B(φ) − A(φ − s) over a ±3° search in 0.01° steps): a moved slot shows as a
//! clean shift with a small residual, a reshaped one as a large residual.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::record::RunRecord;
use super::valve_csv::{ValveCsv, interpolate};
use crate::error::SimError;
use crate::output::write_text_atomic;

/// How one connection differs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConnectionDiff {
    /// Connection, e.g. `L-T`.
    pub connection: String,
    /// max |B − A| (mm²).
    pub max_abs_diff_mm2: f64,
    /// ∫ |B − A| dφ (mm²·deg).
    pub integral_abs_diff_mm2_deg: f64,
    /// Best translation of A onto B (deg).
    pub best_shift_deg: f64,
    /// max |B(φ) − A(φ − s)| at the best shift (mm²).
    pub residual_after_shift_mm2: f64,
}

impl ConnectionDiff {
    /// B equals A at every angle of A's grid.
    pub fn identical(&self) -> bool {
        self.max_abs_diff_mm2 == 0.0
    }

    /// `L-T: identical`, or `L-T: max |B − A| 0.512 mm², best shift +0.50°`.
    pub fn title(&self) -> String {
        if self.identical() {
            format!("{}: identical", self.connection)
        } else {
            format!(
                "{}: max |B − A| {:.3} mm², best shift {:+.2}°",
                self.connection, self.max_abs_diff_mm2, self.best_shift_deg
            )
        }
    }
}

/// `n connection(s)` with the plural right.
fn connections(n: usize) -> String {
    format!("{n} connection{}", if n == 1 { "" } else { "s" })
}

impl TableDiff {
    /// One line on how alike the two tables are: `identical (14 connections)`, `all 13
    /// common connections identical, 1 connection in one table only`, `12 of 14 connections
    /// identical`, `no connection in common`.
    pub fn identical_summary(&self) -> String {
        let n = self.connections.len();
        let same = self.connections.iter().filter(|c| c.identical()).count();
        let alone = self.only_in_a.len() + self.only_in_b.len();
        let only = if alone > 0 {
            format!(", {} in one table only", connections(alone))
        } else {
            String::new()
        };
        match (n, same) {
            (0, _) => format!("no connection in common{only}"),
            (n, s) if s == n && alone == 0 => format!("identical ({})", connections(n)),
            (n, s) if s == n => format!("all {} in common identical{only}", connections(n)),
            (n, s) => format!("{s} of {} identical{only}", connections(n)),
        }
    }
}

/// Two valve tables compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableDiff {
    /// Per common connection.
    pub connections: Vec<ConnectionDiff>,
    /// Connections only in A.
    pub only_in_a: Vec<String>,
    /// Connections only in B.
    pub only_in_b: Vec<String>,
}

/// A(φ − s) on the angles of A.
fn shifted(x: &[f64], a: &[f64], s: f64) -> Vec<f64> {
    x.iter().map(|p| interpolate(x, a, p - s)).collect()
}

/// B's area column resampled on A's angles.
fn on_a(a: &ValveCsv, b: &ValveCsv, conn: &str) -> Option<Vec<f64>> {
    let yb = b.area(conn)?;
    Some(
        a.angles()
            .iter()
            .map(|p| interpolate(b.angles(), yb, *p))
            .collect(),
    )
}

/// Compare two tables (see the module doc).
pub fn table_diff(a: &ValveCsv, b: &ValveCsv) -> TableDiff {
    let (ca, cb) = (a.connections(), b.connections());
    let x = a.angles();
    let mut connections = Vec::new();
    for c in ca.iter().filter(|c| cb.contains(c)) {
        let ya = a.area(c).expect("listed");
        let yb = on_a(a, b, c).expect("listed");
        let max_abs = |u: &[f64]| {
            u.iter()
                .zip(&yb)
                .map(|(p, q)| (p - q).abs())
                .fold(0.0f64, f64::max)
        };
        let integral: f64 = (1..x.len())
            .map(|i| {
                0.5 * ((ya[i] - yb[i]).abs() + (ya[i - 1] - yb[i - 1]).abs()) * (x[i] - x[i - 1])
            })
            .sum();
        let mut best = (0.0, f64::INFINITY);
        for k in -300..=300 {
            let s = k as f64 * 0.01;
            let sh = shifted(x, ya, s);
            let e: f64 = sh.iter().zip(&yb).map(|(p, q)| (p - q).powi(2)).sum();
            if e < best.1 {
                best = (s, e);
            }
        }
        connections.push(ConnectionDiff {
            connection: c.clone(),
            max_abs_diff_mm2: max_abs(ya),
            integral_abs_diff_mm2_deg: integral,
            best_shift_deg: best.0,
            residual_after_shift_mm2: max_abs(&shifted(x, ya, best.0)),
        });
    }
    TableDiff {
        connections,
        only_in_a: ca.iter().filter(|c| !cb.contains(c)).cloned().collect(),
        only_in_b: cb.iter().filter(|c| !ca.contains(c)).cloned().collect(),
    }
}

/// Write `table_diff.csv`, `table_diff.json` and `table_diff.svg` (one panel per connection).
pub fn write_table_diff(
    out: &Path,
    a: &ValveCsv,
    b: &ValveCsv,
    diff: &TableDiff,
) -> Result<Vec<PathBuf>, SimError> {
    let conns: Vec<&str> = diff
        .connections
        .iter()
        .map(|c| c.connection.as_str())
        .collect();
    let cols: Vec<(Vec<f64>, Vec<f64>)> = conns
        .iter()
        .map(|c| {
            (
                a.area(c).expect("common").to_vec(),
                on_a(a, b, c).expect("common"),
            )
        })
        .collect();
    let mut s = String::from("angle_deg");
    for c in &conns {
        s.push_str(&format!(",{c}_A_area_mm2,{c}_B_area_mm2,{c}_diff_area_mm2"));
    }
    s.push('\n');
    for (i, x) in a.angles().iter().enumerate() {
        s.push_str(&format!("{x}"));
        for (ya, yb) in &cols {
            s.push_str(&format!(",{},{},{}", ya[i], yb[i], yb[i] - ya[i]));
        }
        s.push('\n');
    }
    let mut written = Vec::new();
    let p = out.join("table_diff.csv");
    write_text_atomic(&p, &s)?;
    written.push(p);
    let p = out.join("table_diff.json");
    write_text_atomic(
        &p,
        &(serde_json::to_string_pretty(diff).expect("json") + "\n"),
    )?;
    written.push(p);
    // A row per connection: A and B, titled with whether they differ and by how much, and
    // beside it B − A on its own axis, because a shift of a few hundredths of a degree is a
    // fraction of a millimetre squared, invisible on the axis of two 20 mm² curves.
    let charts: Vec<hydrosteer_plot::Chart> = diff
        .connections
        .iter()
        .zip(&cols)
        .flat_map(|(d, (ya, yb))| {
            let pts = |y: &[f64]| a.angles().iter().copied().zip(y.iter().copied()).collect();
            let dy: Vec<f64> = yb.iter().zip(ya).map(|(q, p)| q - p).collect();
            [
                hydrosteer_plot::Chart::new(d.title(), "relative angle (deg)", "area (mm²)")
                    .line("A", pts(ya))
                    .dashed_line("B", pts(yb)),
                hydrosteer_plot::Chart::new(
                    format!("{}: B − A", d.connection),
                    "relative angle (deg)",
                    "area difference B − A (mm²)",
                )
                .line("B − A", pts(&dy)),
            ]
        })
        .collect();
    if !charts.is_empty() {
        let p = out.join("table_diff.svg");
        hydrosteer_plot::write_panels(&p, &charts, 2).map_err(|e| SimError::Output {
            path: p.clone(),
            message: e.to_string(),
        })?;
        written.push(p);
    }
    Ok(written)
}

/// One metric of one manoeuvre, A against B.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricDelta {
    /// Manoeuvre (file stem).
    pub manoeuvre: String,
    /// Metric name (with unit).
    pub metric: String,
    /// Value for A.
    pub a: f64,
    /// Value for B.
    pub b: f64,
    /// B − A.
    pub delta: f64,
    /// 100 (B − A)/|A| (NaN when A is 0).
    pub change_percent: f64,
}

/// The output name of each manoeuvre of a comparison written to `out`: its file stem (as
/// `steer compare-designs` names them), which names `A/<name>/`, `B/<name>/`,
/// `loops_<name>.svg/png` and the `manoeuvre` column of `metric_deltas.csv`. An error naming
/// both files when two give the same name (e.g. `a/short_sine.toml` and `b/short_sine.toml`):
/// the second's outputs would overwrite the first's. Renaming is the engineer's choice;
/// numbering them here would give names that say nothing about the manoeuvre.
pub fn manoeuvre_names(out: &Path, paths: &[PathBuf]) -> Result<Vec<String>, SimError> {
    let mut names: Vec<String> = Vec::new();
    for p in paths {
        let name = p
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "manoeuvre".into());
        if let Some(k) = names.iter().position(|n| *n == name) {
            return Err(SimError::Output {
                path: out.join("A").join(&name),
                message: format!(
                    "the manoeuvres {} and {} have the same name `{name}`, so their outputs (A/{name}/, B/{name}/, loops_{name}.svg, rows of metric_deltas.csv) would overwrite each other: copy one to a file with another name",
                    paths[k].display(),
                    p.display()
                ),
            });
        }
        names.push(name);
    }
    Ok(names)
}

/// Deltas of every study metric for one manoeuvre.
pub fn metric_deltas(manoeuvre: &str, a: &RunRecord, b: &RunRecord) -> Vec<MetricDelta> {
    a.metrics
        .columns()
        .iter()
        .zip(b.metrics.columns())
        .map(|((n, va), (_, vb))| MetricDelta {
            manoeuvre: manoeuvre.to_string(),
            metric: n.to_string(),
            a: *va,
            b: vb,
            delta: vb - va,
            change_percent: if va.abs() > 0.0 {
                100.0 * (vb - va) / va.abs()
            } else {
                f64::NAN
            },
        })
        .collect()
}

/// Write `metric_deltas.csv` and `metric_deltas.json`; an error, writing nothing, when a
/// (manoeuvre, metric) pair comes twice: two manoeuvres of the same name, whose rows could
/// not be told apart (see [`manoeuvre_names`]).
pub fn write_deltas(out: &Path, deltas: &[MetricDelta]) -> Result<Vec<PathBuf>, SimError> {
    for (i, d) in deltas.iter().enumerate() {
        if deltas[..i]
            .iter()
            .any(|e| e.manoeuvre == d.manoeuvre && e.metric == d.metric)
        {
            return Err(SimError::Output {
                path: out.join("metric_deltas.csv"),
                message: format!(
                    "two manoeuvres are named `{}` (the same file name in different folders?), so their rows could not be told apart: give each manoeuvre file its own name",
                    d.manoeuvre
                ),
            });
        }
    }
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x}")
        } else {
            String::new()
        }
    };
    let mut s = String::from("manoeuvre,metric,A,B,delta,change_percent\n");
    for d in deltas {
        s.push_str(&format!(
            "{},{},{},{},{},{}\n",
            d.manoeuvre,
            d.metric,
            f(d.a),
            f(d.b),
            f(d.delta),
            f(d.change_percent)
        ));
    }
    let json: Vec<serde_json::Value> = deltas
        .iter()
        .map(|d| {
            let n = |x: f64| if x.is_finite() { serde_json::json!(x) } else { serde_json::Value::Null };
            serde_json::json!({"manoeuvre": d.manoeuvre, "metric": d.metric, "A": n(d.a), "B": n(d.b),
                "delta": n(d.delta), "change_percent": n(d.change_percent)})
        })
        .collect();
    let (pc, pj) = (
        out.join("metric_deltas.csv"),
        out.join("metric_deltas.json"),
    );
    write_text_atomic(&pc, &s)?;
    write_text_atomic(
        &pj,
        &(serde_json::to_string_pretty(&json).expect("json") + "\n"),
    )?;
    Ok(vec![pc, pj])
}

/// The loops of A (solid) and B (dashed), torque over A's peak.
pub fn overlay_chart(title: &str, a: &RunRecord, b: &RunRecord) -> hydrosteer_plot::Chart {
    let peak = Some(a.metrics.peak_torque_Nm)
        .filter(|p| p.is_finite() && *p > 0.0)
        .unwrap_or(1.0);
    hydrosteer_plot::Chart::new(
        title,
        "steering-wheel angle (deg)",
        "torque / peak of A (-)",
    )
    .line("A", super::report::normalised_loop(a, peak, 3000))
    .dashed_line("B", super::report::normalised_loop(b, peak, 3000))
}

#[cfg(test)]
mod tests {
    use super::super::valve_csv::Transform;
    use super::*;

    #[test]
    fn a_shifted_curve_is_found_as_a_shift() {
        let x: Vec<f64> = (0..=400).map(|i| -5.0 + 0.025 * i as f64).collect();
        let a: Vec<f64> = x.iter().map(|v| (1.0 - v * v / 4.0).max(0.0)).collect();
        let p: Vec<f64> = a.iter().map(|v| 4.0 * v).collect();
        let d: Vec<f64> = a.iter().map(|v| if *v > 0.0 { 1.0 } else { 0.0 }).collect();
        let ta = ValveCsv {
            header: vec![
                "angle_deg".into(),
                "L-T_area_mm2".into(),
                "L-T_perimeter_mm".into(),
                "L-T_dh_mm".into(),
            ],
            columns: vec![x, a, p, d],
        };
        let mut tb = ta.clone();
        tb.transform("L-T", Transform::Shift(0.5)).unwrap();
        let diff = table_diff(&ta, &tb);
        let c = &diff.connections[0];
        assert!((c.best_shift_deg - 0.5).abs() < 1e-9, "{c:?}");
        assert!(
            c.residual_after_shift_mm2 < 1e-9 && c.max_abs_diff_mm2 > 0.2,
            "{c:?}"
        );
        assert!(diff.only_in_a.is_empty() && diff.only_in_b.is_empty());
        assert!(
            !c.identical() && c.title().contains("best shift +0.50°"),
            "{}",
            c.title()
        );
        let same = table_diff(&ta, &ta);
        assert!(same.connections[0].identical());
        assert_eq!(same.connections[0].title(), "L-T: identical");
        assert_eq!(same.identical_summary(), "identical (1 connection)");
        assert_eq!(diff.identical_summary(), "0 of 1 connection identical");
        let mut alone = same.clone();
        alone.only_in_b = vec!["LS-T".into()];
        assert_eq!(
            alone.identical_summary(),
            "all 1 connection in common identical, 1 connection in one table only"
        );
        alone.connections.clear();
        assert_eq!(
            alone.identical_summary(),
            "no connection in common, 1 connection in one table only"
        );
        // the picture: one panel per connection with A, B and B − A
        let dir = tempfile::tempdir().unwrap();
        let written = write_table_diff(dir.path(), &ta, &tb, &diff).unwrap();
        let svg = std::fs::read_to_string(dir.path().join("table_diff.svg")).unwrap();
        assert_eq!(written.len(), 3);
        assert!(
            svg.contains("L-T: B − A")
                && svg.contains("area difference")
                && svg.contains("best shift"),
            "{svg}"
        );
    }

    #[test]
    fn two_manoeuvres_of_one_name_are_refused() {
        let out = Path::new("o");
        let names = manoeuvre_names(
            out,
            &[
                PathBuf::from("a/short_sine.toml"),
                PathBuf::from("b/ramp.toml"),
            ],
        )
        .unwrap();
        assert_eq!(names, ["short_sine", "ramp"]);
        let e = manoeuvre_names(
            out,
            &[
                PathBuf::from("a/short_sine.toml"),
                PathBuf::from("b/short_sine.toml"),
            ],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("a/short_sine.toml")
                && e.contains("b/short_sine.toml")
                && e.contains("`short_sine`"),
            "{e}"
        );
        // The writer refuses rows it could not tell apart, and writes nothing.
        let dir = tempfile::tempdir().unwrap();
        let delta = |m: &str| MetricDelta {
            manoeuvre: m.into(),
            metric: "peak_torque_Nm".into(),
            a: 1.0,
            b: 2.0,
            delta: 1.0,
            change_percent: 100.0,
        };
        let e = write_deltas(dir.path(), &[delta("short_sine"), delta("short_sine")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`short_sine`"), "{e}");
        assert!(!dir.path().join("metric_deltas.csv").exists());
        write_deltas(dir.path(), &[delta("short_sine"), delta("ramp")]).unwrap();
        assert!(dir.path().join("metric_deltas.csv").is_file());
    }
}

//! What one run of one variant leaves behind, in its cache folder and in a shard's output:
//! `record.json` (identity, cache key, metrics, the run's summary) and `loop.csv` (time,
//! wheel angle and torque). Numbers are written in Rust's shortest round-trip form, so a record
//! read back is bit-for-bit the one written (sharded + merged = unsharded).
//!
//! A record checks itself: `record.json` holds `loop.csv`'s row count and SHA-256 (key
//! `loop_csv`), and reading fails when the CSV on disk does not match, so a series cut short
//! (a full disk, a killed job, a hand edit) is never taken for a result.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::metrics::StudyMetrics;
use crate::error::SimError;
use crate::output::write_text_atomic;

/// Lower-case hex SHA-256 of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The steering-wheel series of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoopSeries {
    /// Time (s).
    pub time_s: Vec<f64>,
    /// Steering-wheel angle (deg).
    pub sw_angle_deg: Vec<f64>,
    /// Driver torque (N·m).
    pub sw_torque_nm: Vec<f64>,
}

/// One variant's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// `v000`, ...
    pub id: String,
    /// Readable name.
    pub name: String,
    /// (parameter, value) pairs.
    pub labels: Vec<(String, String)>,
    /// Cache key (SHA-256 of every input).
    pub key: String,
    /// Metrics of the loop.
    pub metrics: StudyMetrics,
    /// The run's own summary (as `steer run` writes it), kept as JSON.
    pub summary: serde_json::Value,
    /// The series (in `loop.csv`, not in the JSON).
    #[serde(skip)]
    pub series: LoopSeries,
}

fn err(path: &Path, m: impl std::fmt::Display) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message: m.to_string(),
    }
}

impl LoopSeries {
    /// CSV text `time_s,sw_angle_deg,sw_torque_Nm`.
    pub fn csv_text(&self) -> String {
        let mut s = String::from("time_s,sw_angle_deg,sw_torque_Nm\n");
        for i in 0..self.time_s.len() {
            s.push_str(&format!(
                "{},{},{}\n",
                self.time_s[i], self.sw_angle_deg[i], self.sw_torque_nm[i]
            ));
        }
        s
    }

    /// Read the CSV written by [`LoopSeries::csv_text`].
    pub fn read(path: &Path) -> Result<Self, SimError> {
        let crate::valve_table::NumericCsv { header, rows, .. } =
            crate::valve_table::read_numeric_csv(path)?;
        if header != ["time_s", "sw_angle_deg", "sw_torque_Nm"] {
            return Err(err(path, format!("unexpected columns {header:?}")));
        }
        Ok(LoopSeries {
            time_s: rows.iter().map(|r| r[0]).collect(),
            sw_angle_deg: rows.iter().map(|r| r[1]).collect(),
            sw_torque_nm: rows.iter().map(|r| r[2]).collect(),
        })
    }
}

/// Key of `record.json` that holds the [`LoopCheck`] of `loop.csv`.
const LOOP_CHECK_KEY: &str = "loop_csv";

/// What `record.json` says `loop.csv` must be.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct LoopCheck {
    /// Data rows (header excluded).
    rows: usize,
    /// SHA-256 of the file's bytes.
    sha256: String,
}

impl RunRecord {
    /// Write `record.json` and `loop.csv` into `dir` (atomically, the CSV first so a folder
    /// with a record always has its series).
    pub fn write(&self, dir: &Path) -> Result<(), SimError> {
        let csv = self.series.csv_text();
        write_text_atomic(&dir.join("loop.csv"), &csv)?;
        let check = LoopCheck {
            rows: self.series.time_s.len(),
            sha256: sha256_hex(csv.as_bytes()),
        };
        let mut json = serde_json::to_value(self).map_err(|e| err(dir, e))?;
        json.as_object_mut()
            .expect("a record serialises to an object")
            .insert(
                LOOP_CHECK_KEY.into(),
                serde_json::to_value(check).map_err(|e| err(dir, e))?,
            );
        let text = serde_json::to_string_pretty(&json).map_err(|e| err(dir, e))? + "\n";
        write_text_atomic(&dir.join("record.json"), &text)
    }

    /// Read a record written by [`RunRecord::write`]; an error when `loop.csv` is not the
    /// file the record was written with (row count or SHA-256 differ) or the record has no
    /// such check (written by an older build).
    pub fn read(dir: &Path) -> Result<Self, SimError> {
        let p = dir.join("record.json");
        let text = std::fs::read_to_string(&p).map_err(|e| SimError::Io {
            path: p.clone(),
            source: e,
        })?;
        let mut json: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| err(&p, format!("bad record: {e}")))?;
        let check = json
            .as_object_mut()
            .and_then(|o| o.remove(LOOP_CHECK_KEY))
            .ok_or_else(|| {
                err(
                    &p,
                    format!("no `{LOOP_CHECK_KEY}` check of loop.csv (written by an older build)"),
                )
            })?;
        let check: LoopCheck = serde_json::from_value(check)
            .map_err(|e| err(&p, format!("bad `{LOOP_CHECK_KEY}`: {e}")))?;
        let mut r: RunRecord =
            serde_json::from_value(json).map_err(|e| err(&p, format!("bad record: {e}")))?;
        let csv_path = dir.join("loop.csv");
        let bytes = std::fs::read(&csv_path).map_err(|e| SimError::Io {
            path: csv_path.clone(),
            source: e,
        })?;
        let sha = sha256_hex(&bytes);
        r.series = LoopSeries::read(&csv_path)?;
        let rows = r.series.time_s.len();
        if rows != check.rows || sha != check.sha256 {
            return Err(err(
                &csv_path,
                format!(
                    "is not the series its record.json was written with ({rows} rows, SHA-256 {sha}; the record says {} rows, {}): the file was cut short or changed",
                    check.rows, check.sha256
                ),
            ));
        }
        // The metrics follow from the series: recomputed, so a record read back has exactly
        // the metrics of a fresh run whatever the JSON float formatting.
        r.metrics = StudyMetrics::of_run(&r.series, &r.summary).map_err(|e| err(&p, e))?;
        Ok(r)
    }
}

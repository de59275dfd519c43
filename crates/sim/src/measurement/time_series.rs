//! Measured time series: a CSV with `time_s` and channels whose names carry their units
//! (see [`crate::measurement::channel`]). Everything is checked on reading; a problem is an
//! error naming the file, the line and the column, except missing values of output channels,
//! which the campaign may ask to mask: each masked cell is then listed in the result so
//! reports can state it.
//!
//! Rules: a header line; `time_s` and `sw_angle_deg` present; no repeated, unknown or
//! wrongly-united column; every cell a finite number or (masking only) empty / `NaN` / `NA`;
//! times strictly increasing; at least three rows.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::measurement::channel::{Channel, NameError, known_columns};

/// What to do with an empty or `NaN` cell of an output channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Missing {
    /// Reject the file (default).
    #[default]
    Error,
    /// Leave the sample out of every comparison and report it.
    Mask,
}

/// One masked cell.
#[derive(Debug, Clone, PartialEq)]
pub struct MaskedCell {
    /// Channel.
    pub channel: Channel,
    /// Line of the file (1 = header).
    pub line: u64,
    /// Time of the row (s).
    pub time: f64,
}

/// A checked time series.
#[derive(Debug, Clone)]
pub struct TimeSeries {
    /// The file.
    pub path: PathBuf,
    /// Sample times (s), strictly increasing.
    pub time: Vec<f64>,
    /// Each channel's values in its column unit (NaN where masked); `sw_angle_deg` always.
    pub channels: BTreeMap<Channel, Vec<f64>>,
    /// Cells left out, in file order.
    pub masked: Vec<MaskedCell>,
}

impl TimeSeries {
    /// Values of a channel.
    pub fn get(&self, c: Channel) -> Option<&[f64]> {
        self.channels.get(&c).map(Vec::as_slice)
    }

    /// Output channels present (everything but the driving angle).
    pub fn outputs(&self) -> Vec<Channel> {
        self.channels
            .keys()
            .copied()
            .filter(|c| *c != Channel::SwAngle)
            .collect()
    }
}

fn table_err(path: &Path, message: String) -> SimError {
    SimError::Table {
        path: path.to_path_buf(),
        message,
    }
}

/// Read and check a time-series CSV.
pub fn read(path: &Path, missing: Missing) -> Result<TimeSeries, SimError> {
    let file = std::fs::File::open(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    read_from(file, path, missing)
}

/// [`read`] from any reader; `path` names the source in errors.
pub fn read_from<R: std::io::Read>(
    reader: R,
    path: &Path,
    missing: Missing,
) -> Result<TimeSeries, SimError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(reader);
    let header = rdr
        .headers()
        .map_err(|e| table_err(path, format!("line 1: cannot read the header: {e}")))?
        .clone();
    let mut time_col = None;
    let mut cols: Vec<(usize, Channel)> = Vec::new();
    for (k, name) in header.iter().enumerate() {
        let here = format!("line 1, column {} (`{name}`)", k + 1);
        if name == "time_s" {
            if time_col.replace(k).is_some() {
                return Err(table_err(path, format!("{here}: `time_s` appears twice")));
            }
            continue;
        }
        match Channel::parse(name) {
            Ok(c) => {
                if cols.iter().any(|(_, d)| *d == c) {
                    return Err(table_err(path, format!("{here}: column appears twice")));
                }
                cols.push((k, c));
            }
            Err(NameError::WrongUnit {
                quantity,
                found,
                expected,
            }) => {
                let found = if found.is_empty() {
                    "no unit".to_string()
                } else {
                    format!("unit `{found}`")
                };
                return Err(table_err(
                    path,
                    format!(
                        "{here}: {quantity} with {found}; this channel is written in one unit only: rename the column `{expected}` and convert the values"
                    ),
                ));
            }
            Err(NameError::Unknown) => {
                if name.starts_with("time") {
                    return Err(table_err(
                        path,
                        format!("{here}: time must be the column `time_s` (seconds)"),
                    ));
                }
                return Err(table_err(
                    path,
                    format!(
                        "{here}: unknown channel; known: time_s, {} (drop the column or rename it)",
                        known_columns().join(", ")
                    ),
                ));
            }
        }
    }
    let time_col =
        time_col.ok_or_else(|| table_err(path, "line 1: no `time_s` column".to_string()))?;
    if !cols.iter().any(|(_, c)| *c == Channel::SwAngle) {
        return Err(table_err(
            path,
            "line 1: no `sw_angle_deg` column: the measured steering-wheel angle drives the model"
                .to_string(),
        ));
    }
    let mut time = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    let mut masked = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            table_err(path, format!("line {line}: {e}"))
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let cell = |k: usize| -> Result<Option<f64>, SimError> {
            let s = rec.get(k).unwrap_or("");
            let here = format!("line {line}, column {} (`{}`)", k + 1, &header[k]);
            if s.is_empty() || s.eq_ignore_ascii_case("nan") || s.eq_ignore_ascii_case("na") {
                return Ok(None);
            }
            let v: f64 = s
                .parse()
                .map_err(|_| table_err(path, format!("{here}: `{s}` is not a number")))?;
            if !v.is_finite() {
                return Err(table_err(path, format!("{here}: `{s}` is not finite")));
            }
            Ok(Some(v))
        };
        let t = cell(time_col)?.ok_or_else(|| {
            table_err(
                path,
                format!(
                    "line {line}, column {} (`time_s`): missing time; a row without a time cannot be placed",
                    time_col + 1
                ),
            )
        })?;
        if let Some(&prev) = time.last()
            && t <= prev
        {
            let what = if t == prev { "repeated" } else { "unsorted" };
            return Err(table_err(
                path,
                format!(
                    "line {line}, column {} (`time_s`): {what} time {t} s after {prev} s; times must be strictly increasing (sort the file and drop duplicate rows)",
                    time_col + 1
                ),
            ));
        }
        time.push(t);
        for (slot, &(k, ch)) in values.iter_mut().zip(&cols) {
            match cell(k)? {
                Some(v) => slot.push(v),
                None if ch != Channel::SwAngle && missing == Missing::Mask => {
                    masked.push(MaskedCell {
                        channel: ch,
                        line,
                        time: t,
                    });
                    slot.push(f64::NAN);
                }
                None => {
                    let why = if ch == Channel::SwAngle {
                        "the steering-wheel angle drives the model and cannot be masked"
                    } else {
                        "set `missing = \"mask\"` on the run to leave such samples out"
                    };
                    return Err(table_err(
                        path,
                        format!(
                            "line {line}, column {} (`{}`): missing value; {why}",
                            k + 1,
                            &header[k]
                        ),
                    ));
                }
            }
        }
    }
    if time.len() < 3 {
        return Err(table_err(
            path,
            format!("{} data rows; a time series needs at least 3", time.len()),
        ));
    }
    Ok(TimeSeries {
        path: path.to_path_buf(),
        time,
        channels: cols.iter().map(|(_, c)| *c).zip(values).collect(),
        masked,
    })
}

/// Write a time series as CSV text (channels in [`Channel`] order, masked cells empty).
pub fn to_csv(ts: &TimeSeries) -> String {
    let mut s = String::from("time_s");
    for c in ts.channels.keys() {
        s.push(',');
        s.push_str(&c.column());
    }
    s.push('\n');
    for (k, t) in ts.time.iter().enumerate() {
        s.push_str(&format!("{t:.6}"));
        for v in ts.channels.values() {
            if v[k].is_nan() {
                s.push(',');
            } else {
                s.push_str(&format!(",{:.6}", v[k]));
            }
        }
        s.push('\n');
    }
    s
}

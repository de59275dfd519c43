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
use hydrosteer_geometry::csv_lines::{LineIndex, blank_empty_rows};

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

    /// The channel that drives the model: the rig motor's set point if the run logged it,
    /// otherwise the measured angle.
    pub fn drive(&self) -> Channel {
        drive_among(self.channels.keys().copied())
    }

    /// Output channels present (everything but the driving one).
    pub fn outputs(&self) -> Vec<Channel> {
        let drive = self.drive();
        self.channels
            .keys()
            .copied()
            .filter(|c| *c != drive)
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
    mut reader: R,
    path: &Path,
    missing: Missing,
) -> Result<TimeSeries, SimError> {
    let mut bytes = Vec::new();
    reader.read_to_end(&mut bytes).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    // rows without values (`,,,`, blanks) are skipped as blank lines, line numbers kept
    let bytes = blank_empty_rows(&bytes);
    let index = LineIndex::new(&bytes, Some(b'#'));
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes.as_slice());
    let header = rdr
        .headers()
        .map_err(|e| {
            let line = index.line(e.position()).max(1);
            table_err(path, format!("line {line}: cannot read the header: {e}"))
        })?
        .clone();
    // `#` lines may come before the header
    let hl = index.line(header.position()).max(1);
    if let Some(sep) = [(";", "a semicolon"), ("\t", "a tab")]
        .iter()
        .find(|(c, _)| header.iter().any(|name| name.contains(*c)))
        .map(|(_, what)| what)
    {
        return Err(table_err(
            path,
            format!(
                "line {hl}: the header is separated by {sep}; the separator must be a comma (export the file as comma-separated, with `.` as the decimal point)"
            ),
        ));
    }
    let mut time_col = None;
    let mut cols: Vec<(usize, Channel)> = Vec::new();
    // an empty last header cell whose cells are all empty: a trailing comma on every line,
    // as spreadsheet exports write
    let mut trailing_col = None;
    for (k, name) in header.iter().enumerate() {
        let here = format!("line {hl}, column {} (`{name}`)", k + 1);
        if name.is_empty() {
            if k + 1 == header.len() && k > 0 {
                trailing_col = Some(k);
                continue;
            }
            return Err(table_err(
                path,
                format!(
                    "line {hl}, column {}: the column has no name; name it (known: time_s, {}) or drop it",
                    k + 1,
                    known_columns().join(", ")
                ),
            ));
        }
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
        time_col.ok_or_else(|| table_err(path, format!("line {hl}: no `time_s` column")))?;
    if !cols.iter().any(|(_, c)| *c == Channel::SwAngle) {
        return Err(table_err(
            path,
            format!(
                "line {hl}: no `sw_angle_deg` column: the measured steering-wheel angle drives the model (or, with `sw_setpoint_deg`, is compared with the model's)"
            ),
        ));
    }
    let mut time = Vec::new();
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
    let mut masked = Vec::new();
    // the file line of each data row, for messages about a sample found after reading
    let mut index_lines: Vec<u64> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = index.line(e.position());
            table_err(path, format!("line {line}: {e}"))
        })?;
        let line = index.line(rec.position());
        if let Some(k) = trailing_col
            && let Some(v) = rec.get(k).filter(|v| !v.is_empty())
        {
            return Err(table_err(
                path,
                format!(
                    "line {line}, column {}: value `{v}` under an empty header cell; name the column (or, for a trailing comma on every line, leave its cells empty)",
                    k + 1
                ),
            ));
        }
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
        index_lines.push(line);
        for (slot, &(k, ch)) in values.iter_mut().zip(&cols) {
            match cell(k)? {
                Some(v) => slot.push(v),
                None if ch != Channel::SwAngle
                    && ch != Channel::SwSetpoint
                    && missing == Missing::Mask =>
                {
                    masked.push(MaskedCell {
                        channel: ch,
                        line,
                        time: t,
                    });
                    slot.push(f64::NAN);
                }
                None => {
                    let why = if ch == Channel::SwAngle {
                        "the steering-wheel angle cannot be masked: it drives the model, or with a set point the run's start and its plots against angle"
                    } else if ch == Channel::SwSetpoint {
                        "the rig motor's set point drives the model and cannot be masked"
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
    // with the rig motor's set point driving the model, the measured angle is an output
    let drive = drive_among(cols.iter().map(|(_, c)| *c));
    let outputs: Vec<(usize, Channel)> = cols
        .iter()
        .enumerate()
        .filter(|(_, (_, c))| *c != drive)
        .map(|(slot, (_, c))| (slot, *c))
        .collect();
    if outputs.is_empty() {
        return Err(table_err(
            path,
            format!(
                "line {hl}: no measured channel besides `time_s` and `sw_angle_deg`: nothing to compare the model with; add one of {}",
                known_columns()
                    .into_iter()
                    .filter(|c| c != "sw_angle_deg" && c != "sw_setpoint_deg")
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    for (slot, c) in &outputs {
        if values[*slot].iter().all(|v| v.is_nan()) {
            return Err(table_err(
                path,
                format!(
                    "column `{}`: every value is missing, so nothing of it can be compared; drop the column",
                    c.column()
                ),
            ));
        }
    }
    let angle = &values[slot_of(&cols, Channel::SwAngle)];
    check_angle_speed(path, &time, angle, "sw_angle_deg")?;
    if drive == Channel::SwSetpoint {
        let setpoint = &values[slot_of(&cols, Channel::SwSetpoint)];
        check_angle_speed(path, &time, setpoint, "sw_setpoint_deg")?;
        check_setpoint_follows(path, &index_lines, &time, angle, setpoint)?;
    }
    Ok(TimeSeries {
        path: path.to_path_buf(),
        time,
        channels: cols.iter().map(|(_, c)| *c).zip(values).collect(),
        masked,
    })
}

/// The channel that drives the model among `channels`: the set point if present, otherwise
/// the measured angle.
fn drive_among(mut channels: impl Iterator<Item = Channel>) -> Channel {
    if channels.any(|c| c == Channel::SwSetpoint) {
        Channel::SwSetpoint
    } else {
        Channel::SwAngle
    }
}

/// Position of channel `c` among the columns read (present: checked on the header).
fn slot_of(cols: &[(usize, Channel)], c: Channel) -> usize {
    cols.iter()
        .position(|(_, x)| *x == c)
        .expect("checked on the header")
}

/// Widest gap allowed between the set point and the measured angle (deg): `SETPOINT_GAP_DEG`
/// plus [`SETPOINT_GAP_SHARE`] of the angle's range. A rig motor's position loop lags its set
/// point by about speed / bandwidth (≈ 5° at 50 rpm and 10 Hz); a set point logged in radians,
/// with the other sign, an offset or a time shift is far outside.
const SETPOINT_GAP_DEG: f64 = 2.0;
/// See [`SETPOINT_GAP_DEG`].
const SETPOINT_GAP_SHARE: f64 = 0.25;

/// The set point and the measured angle describe one motion: the widest gap between them must
/// stay within [`SETPOINT_GAP_DEG`] + [`SETPOINT_GAP_SHARE`] × the angle's range.
fn check_setpoint_follows(
    path: &Path,
    lines: &[u64],
    time: &[f64],
    angle: &[f64],
    setpoint: &[f64],
) -> Result<(), SimError> {
    let (lo, hi) = angle
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), a| {
            (l.min(*a), h.max(*a))
        });
    let allowed = SETPOINT_GAP_DEG + SETPOINT_GAP_SHARE * (hi - lo);
    let worst = (0..time.len())
        .max_by(|&i, &j| {
            (setpoint[i] - angle[i])
                .abs()
                .total_cmp(&(setpoint[j] - angle[j]).abs())
        })
        .unwrap_or(0);
    let gap = (setpoint[worst] - angle[worst]).abs();
    if gap > allowed {
        return Err(table_err(
            path,
            format!(
                "line {} (t = {} s): `sw_setpoint_deg` {} is {gap:.3}° from `sw_angle_deg` {}, more than the {allowed:.1}° a rig motor's loop lags its set point on this run ({SETPOINT_GAP_DEG}° + {:.0} % of the angle's {:.1}° range): is the set point in degrees, of the angle's sign and zero, and on the same time base?",
                lines[worst],
                time[worst],
                setpoint[worst],
                angle[worst],
                100.0 * SETPOINT_GAP_SHARE,
                hi - lo
            ),
        ));
    }
    Ok(())
}

/// Fastest wheel speed a rig turns (rad/s), as the bound on `speeds` in a rig file.
const MAX_SPEED: f64 = crate::rig::SPEED_MAX;
/// Window over which the angle's speed is measured (s): long enough that the encoder's noise
/// (0.001° over 2 ms is 0.5 °/s) is nothing against [`MAX_SPEED`].
const SPEED_WINDOW: f64 = 0.005;

/// The measured angle moves no faster than a steering wheel on a rig can turn: a file whose
/// times are in milliseconds but labelled `time_s`, divided by 1000, or an angle in other
/// units, fails here with the lines, not later in the solver or a plot. The speed is bounded
/// from below by the angle's range over each window of [`SPEED_WINDOW`] divided by the window
/// (sliding maximum and minimum, so linear in the samples), which also catches a whole stroke
/// shorter than the window.
fn check_angle_speed(
    path: &Path,
    time: &[f64],
    angle_deg: &[f64],
    column: &str,
) -> Result<(), SimError> {
    use std::collections::VecDeque;
    let (mut hi, mut lo): (VecDeque<usize>, VecDeque<usize>) = (VecDeque::new(), VecDeque::new());
    let mut r = 0;
    for k in 0..time.len() {
        while r < time.len() && time[r] - time[k] <= SPEED_WINDOW {
            while hi.back().is_some_and(|&b| angle_deg[b] <= angle_deg[r]) {
                hi.pop_back();
            }
            hi.push_back(r);
            while lo.back().is_some_and(|&b| angle_deg[b] >= angle_deg[r]) {
                lo.pop_back();
            }
            lo.push_back(r);
            r += 1;
        }
        while hi.front().is_some_and(|&f| f < k) {
            hi.pop_front();
        }
        while lo.front().is_some_and(|&f| f < k) {
            lo.pop_front();
        }
        let (Some(&a), Some(&b)) = (hi.front(), lo.front()) else {
            continue;
        };
        let speed = (angle_deg[a] - angle_deg[b]).to_radians() / SPEED_WINDOW;
        if speed > MAX_SPEED {
            let (first, last) = (a.min(b), a.max(b));
            return Err(table_err(
                path,
                format!(
                    "data rows {}–{} (t = {} … {} s): `{column}` moves {:.3}° within {} s, at least {:.0} rpm, beyond the {:.0} rpm a rig turns: are the times in seconds and the angle in degrees?",
                    first + 1,
                    last + 1,
                    time[first],
                    time[last],
                    (angle_deg[a] - angle_deg[b]).abs(),
                    SPEED_WINDOW,
                    speed * 60.0 / std::f64::consts::TAU,
                    MAX_SPEED * 60.0 / std::f64::consts::TAU
                ),
            ));
        }
    }
    Ok(())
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

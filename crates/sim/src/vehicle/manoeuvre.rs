//! Manoeuvre files (`sim/manoeuvres/*.toml`): the steering-wheel angle as a function of time,
//! the forward speed, the engine speed, the duration, and whether the supply is off
//! (emergency steering). Every value carries its unit.
//!
//! ```toml
//! description = "paper Fig. 12"
//! speed = "30 km/h"
//! duration = "10 s"
//! engine_speed = "2000 rpm"      # optional, default 2000 rpm
//! supply_off = false             # optional: true = emergency steering (pump stopped)
//! [wheel]
//! type = "sine"                  # or "ramps", "steps", "csv"
//! amplitude = "75 deg"
//! frequency = "0.2 Hz"
//! ```
//! Wheel commands (positive angle = anticlockwise = steer left):
//! - `sine`: `offset + amplitude·sin(2π f t + phase)`, optional `phase`, `offset`, `fade_in`
//!   (time over which the amplitude grows by the C¹ smoothstep 3s² − 2s³, default 0 = the
//!   paper's pure sine, whose rate at t = 0 is the PID's initial error rate).
//! - `ramps`: `start` angle, `blend` time, then `segments = [{ to = "-540 deg", rate =
//!   "90 deg/s" }, { hold = "1 s" }, ...]`: constant-wheel-speed segments joined by
//!   constant-acceleration blends of `blend` s centred on each corner (the first corner at
//!   t = blend/2, so the wheel starts at rest). A segment that would start at or after the
//!   duration is an error; the last one may be cut by the end.
//! - `steps`: `start` angle, `[[wheel.steps]] at = "1 s", to = "60 deg", rise = "0.2 s"`:
//!   each a C¹ smoothstep over its rise time; steps may not overlap, nor start at or after
//!   the duration.
//! - `csv`: `file` relative to the manoeuvre, columns `time_s, sw_angle_deg`, sorted, finite,
//!   no repeated times, first time 0, angles within ±3600° (the bound of every other angle
//!   here, e.g. the sine's amplitude); a monotone cubic (PCHIP, Fritsch–Butland slopes)
//!   through the points, with zero rate at both ends so the command starts and ends at rest.
//!
//! All commands except `sine` are stored as cubic Hermite pieces (t, angle, rate at each
//! knot), C¹ by construction; [`Manoeuvre::command`] returns (angle rad, rate rad/s) like
//! [`crate::profile::Profile::command`], and [`Manoeuvre::breakpoints`] the knot times.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::SimError;
use crate::model::read_toml;
use crate::profile::Profile;
use crate::units::{Kind, Quantity, si_in};

/// Largest |steering-wheel angle| a manoeuvre may command (rad): ten turns, far beyond any
/// lock-to-lock; the bound of the sine's amplitude and offset, ramp targets and CSV samples.
const MAX_WHEEL_ANGLE: f64 = 10.0 * TAU;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManoeuvre {
    description: Option<String>,
    speed: Quantity,
    duration: Quantity,
    engine_speed: Option<Quantity>,
    supply_off: Option<bool>,
    tractor: Option<String>,
    wheel: RawWheel,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum RawWheel {
    Sine {
        amplitude: Quantity,
        frequency: Quantity,
        phase: Option<Quantity>,
        offset: Option<Quantity>,
        fade_in: Option<Quantity>,
    },
    Ramps {
        start: Option<Quantity>,
        blend: Quantity,
        segments: Vec<RawSegment>,
    },
    Steps {
        start: Option<Quantity>,
        steps: Vec<RawStep>,
    },
    Csv {
        file: String,
    },
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    to: Option<Quantity>,
    rate: Option<Quantity>,
    hold: Option<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    at: Quantity,
    to: Quantity,
    rise: Quantity,
}

/// Engine speed of a manoeuvre (or vehicle run) that states none: 2000 rpm (rad/s).
pub const DEFAULT_ENGINE_SPEED: f64 = 2000.0 * TAU / 60.0;

/// A knot of a cubic Hermite command: time (s), angle (rad), rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knot {
    /// Time (s).
    pub t: f64,
    /// Angle (rad).
    pub angle: f64,
    /// Rate (rad/s).
    pub rate: f64,
}

/// The steering-wheel command.
#[derive(Debug, Clone, PartialEq)]
pub enum WheelCommand {
    /// offset + A sin(ω t + φ), amplitude faded in over `fade_in` s.
    Sine {
        /// Amplitude (rad).
        amplitude: f64,
        /// Angular frequency ω (rad/s).
        omega: f64,
        /// Phase φ (rad).
        phase: f64,
        /// Offset (rad).
        offset: f64,
        /// Fade-in time (s, 0 = none).
        fade_in: f64,
    },
    /// Cubic Hermite pieces; held at the last angle after the last knot (whose rate is 0).
    Hermite(Vec<Knot>),
    /// A measured angle's command ([`crate::measurement::command`]): a vehicle run of a
    /// campaign, whose measured steering-wheel angle drives the model.
    Measured(Profile),
}

/// A loaded manoeuvre in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Manoeuvre {
    /// The file.
    pub path: PathBuf,
    /// Free text.
    pub description: String,
    /// Forward speed (m/s).
    pub speed: f64,
    /// Duration (s).
    pub duration: f64,
    /// Engine speed (rad/s).
    pub engine_speed: f64,
    /// Emergency steering: pump stopped.
    pub supply_off: bool,
    /// The tractor file the manoeuvre names (`tractor = "../models/tractor.toml"`, resolved
    /// against the manoeuvre's folder), if it names one.
    pub tractor: Option<PathBuf>,
    /// Wheel command.
    pub wheel: WheelCommand,
}

/// C¹ smoothstep s² (3 − 2s) and its derivative, s clamped to [0, 1].
fn smoothstep(s: f64) -> (f64, f64) {
    if s <= 0.0 {
        (0.0, 0.0)
    } else if s >= 1.0 {
        (1.0, 0.0)
    } else {
        (s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s))
    }
}

fn hermite(a: &Knot, b: &Knot, t: f64) -> (f64, f64) {
    let h = b.t - a.t;
    let s = (t - a.t) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let angle = h00 * a.angle + h10 * h * a.rate + h01 * b.angle + h11 * h * b.rate;
    let d00 = (6.0 * s2 - 6.0 * s) / h;
    let d10 = 3.0 * s2 - 4.0 * s + 1.0;
    let d01 = (-6.0 * s2 + 6.0 * s) / h;
    let d11 = 3.0 * s2 - 2.0 * s;
    let rate = d00 * a.angle + d10 * a.rate + d01 * b.angle + d11 * b.rate;
    (angle, rate)
}

impl WheelCommand {
    /// (angle rad, rate rad/s) at time t.
    pub fn command(&self, t: f64) -> (f64, f64) {
        match self {
            WheelCommand::Sine {
                amplitude,
                omega,
                phase,
                offset,
                fade_in,
            } => {
                let (e, de) = if *fade_in > 0.0 {
                    let (e, d) = smoothstep(t / fade_in);
                    (e, d / fade_in)
                } else {
                    (1.0, 0.0)
                };
                let (s, co) = (omega * t + phase).sin_cos();
                (
                    offset + amplitude * e * s,
                    amplitude * (de * s + e * omega * co),
                )
            }
            WheelCommand::Hermite(k) => {
                if t <= k[0].t {
                    return (k[0].angle, 0.0);
                }
                let last = k.last().unwrap();
                if t >= last.t {
                    return (last.angle, 0.0);
                }
                let i = k.partition_point(|p| p.t <= t) - 1;
                hermite(&k[i], &k[i + 1], t)
            }
            WheelCommand::Measured(p) => p.command(t),
        }
    }
}

impl Manoeuvre {
    /// Load and check a manoeuvre file.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawManoeuvre = read_toml(path)?;
        let f = path;
        let speed = si_in(&raw.speed, Kind::Speed, f, "speed", 0.5, 20.0)?;
        let duration = si_in(&raw.duration, Kind::Time, f, "duration", 1e-3, 3600.0)?;
        let engine_speed = match &raw.engine_speed {
            Some(q) => si_in(
                q,
                Kind::AngularSpeed,
                f,
                "engine_speed",
                0.0,
                4000.0 * TAU / 60.0,
            )?,
            None => DEFAULT_ENGINE_SPEED,
        };
        let angle = |q: &Option<Quantity>, key: &str| -> Result<f64, SimError> {
            match q {
                Some(q) => si_in(q, Kind::Angle, f, key, -MAX_WHEEL_ANGLE, MAX_WHEEL_ANGLE),
                None => Ok(0.0),
            }
        };
        let wheel = match &raw.wheel {
            RawWheel::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                fade_in,
            } => WheelCommand::Sine {
                amplitude: si_in(
                    amplitude,
                    Kind::Angle,
                    f,
                    "wheel.amplitude",
                    0.0,
                    MAX_WHEEL_ANGLE,
                )?,
                omega: TAU * si_in(frequency, Kind::Frequency, f, "wheel.frequency", 1e-4, 50.0)?,
                phase: angle(phase, "wheel.phase")?,
                offset: angle(offset, "wheel.offset")?,
                fade_in: match fade_in {
                    Some(q) => si_in(q, Kind::Time, f, "wheel.fade_in", 0.0, duration)?,
                    None => 0.0,
                },
            },
            RawWheel::Ramps {
                start,
                blend,
                segments,
            } => {
                let blend = si_in(blend, Kind::Time, f, "wheel.blend", 1e-3, 10.0)?;
                WheelCommand::Hermite(ramps(
                    f,
                    angle(start, "wheel.start")?,
                    blend,
                    segments,
                    duration,
                )?)
            }
            RawWheel::Steps { start, steps } => WheelCommand::Hermite(step_knots(
                f,
                angle(start, "wheel.start")?,
                steps,
                duration,
            )?),
            RawWheel::Csv { file } => {
                let p = path.parent().unwrap_or(Path::new(".")).join(file);
                WheelCommand::Hermite(csv_knots(&p)?)
            }
        };
        if let WheelCommand::Sine {
            amplitude, offset, ..
        } = &wheel
        {
            let (amplitude, offset) = (*amplitude, *offset);
            // each is within ten turns; together they must be too, like every other command
            if offset.abs() + amplitude > MAX_WHEEL_ANGLE {
                return Err(SimError::value(
                    f,
                    "wheel.offset",
                    format!(
                        "offset {:.1}° plus amplitude {:.1}° reaches {:.1}°, beyond the ±{:.0}° \
                         (ten turns) a manoeuvre may command; lower one of them",
                        offset.to_degrees(),
                        amplitude.to_degrees(),
                        offset.abs().to_degrees() + amplitude.to_degrees(),
                        MAX_WHEEL_ANGLE.to_degrees()
                    ),
                ));
            }
        }
        Ok(Manoeuvre {
            path: path.to_path_buf(),
            description: raw.description.unwrap_or_default(),
            speed,
            duration,
            engine_speed: if raw.supply_off == Some(true) {
                0.0
            } else {
                engine_speed
            },
            supply_off: raw.supply_off.unwrap_or(false),
            tractor: raw
                .tractor
                .map(|t| path.parent().unwrap_or(Path::new(".")).join(t)),
            wheel,
        })
    }

    /// Commanded (angle rad, rate rad/s) at time t.
    pub fn command(&self, t: f64) -> (f64, f64) {
        self.wheel.command(t)
    }

    /// Times where the command's pieces join (s), inside (0, duration], ending at the
    /// duration: the solver stops there.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = match &self.wheel {
            WheelCommand::Sine { fade_in, .. } if *fade_in > 0.0 => vec![*fade_in],
            WheelCommand::Sine { .. } => vec![],
            WheelCommand::Hermite(k) => k.iter().map(|k| k.t).collect(),
            // a knot every half sample: C¹ with piecewise-constant acceleration, which the
            // solver steps through as the rig's measured runs do
            WheelCommand::Measured(_) => vec![],
        };
        b.retain(|&t| t > 0.0 && t < self.duration);
        b.push(self.duration);
        b
    }
}

fn ramps(
    f: &Path,
    start: f64,
    blend: f64,
    segments: &[RawSegment],
    duration: f64,
) -> Result<Vec<Knot>, SimError> {
    if segments.is_empty() {
        return Err(SimError::value(
            f,
            "wheel.segments",
            "at least one segment is needed",
        ));
    }
    // Corner points of the piecewise-linear command, the first after a half-blend hold.
    let mut corners = vec![(0.0, start), (0.5 * blend, start)];
    let mut angle = start;
    for (i, s) in segments.iter().enumerate() {
        let key = format!("wheel.segments[{i}]");
        let (t, to) = match (&s.to, &s.rate, &s.hold) {
            (Some(to), Some(rate), None) => {
                let to = si_in(
                    to,
                    Kind::Angle,
                    f,
                    &format!("{key}.to"),
                    -MAX_WHEEL_ANGLE,
                    MAX_WHEEL_ANGLE,
                )?;
                let rate = si_in(
                    rate,
                    Kind::AngularSpeed,
                    f,
                    &format!("{key}.rate"),
                    1e-3,
                    100.0,
                )?;
                ((to - angle).abs() / rate, to)
            }
            (None, None, Some(hold)) => (
                si_in(hold, Kind::Time, f, &format!("{key}.hold"), 0.0, 3600.0)?,
                angle,
            ),
            _ => {
                return Err(SimError::value(
                    f,
                    &key,
                    "a segment is either { to = \"<angle>\", rate = \"<speed>\" } or { hold = \"<time>\" }",
                ));
            }
        };
        if t < blend {
            return Err(SimError::value(
                f,
                &key,
                format!(
                    "lasts {t:.4} s, shorter than the blend ({blend} s): blends would overlap; lengthen it or shorten wheel.blend"
                ),
            ));
        }
        let t0 = corners.last().unwrap().0;
        // as for steps: a segment the run never reaches is a mistake in the file, not a
        // choice (one that starts before the end and is cut by it is run as far as it goes)
        if t0 >= duration {
            return Err(SimError::value(
                f,
                &key,
                format!(
                    "starts at {t0:.3} s, not before the end of the run (duration = {duration} s): \
                     the wheel would never get there; remove the segment or lengthen the duration"
                ),
            ));
        }
        corners.push((t0 + t, to));
        angle = to;
    }
    let t_end = corners.last().unwrap().0 + 0.5 * blend;
    corners.push((t_end, angle));
    // Knots: each inner corner is replaced by a constant-acceleration blend, i.e. a Hermite
    // piece from (t_c − b/2) to (t_c + b/2) with the slopes of the two lines.
    let slope = |a: (f64, f64), b: (f64, f64)| (b.1 - a.1) / (b.0 - a.0);
    let mut knots = vec![Knot {
        t: 0.0,
        angle: start,
        rate: 0.0,
    }];
    for c in 1..corners.len() - 1 {
        let s_in = slope(corners[c - 1], corners[c]);
        let s_out = slope(corners[c], corners[c + 1]);
        let (tc, ac) = corners[c];
        let h = 0.5 * blend;
        knots.push(Knot {
            t: tc - h,
            angle: ac - s_in * h,
            rate: s_in,
        });
        knots.push(Knot {
            t: tc + h,
            angle: ac + s_out * h,
            rate: s_out,
        });
    }
    // The first corner's blend starts at t = 0, at rest: drop the duplicate knot there.
    knots.dedup_by(|b, a| (b.t - a.t).abs() < 1e-12);
    Ok(knots)
}

fn step_knots(
    f: &Path,
    start: f64,
    steps: &[RawStep],
    duration: f64,
) -> Result<Vec<Knot>, SimError> {
    if steps.is_empty() {
        return Err(SimError::value(
            f,
            "wheel.steps",
            "at least one step is needed",
        ));
    }
    let mut knots = vec![Knot {
        t: 0.0,
        angle: start,
        rate: 0.0,
    }];
    let mut angle = start;
    for (i, s) in steps.iter().enumerate() {
        let key = format!("wheel.steps[{i}]");
        let at = si_in(&s.at, Kind::Time, f, &format!("{key}.at"), 0.0, 3600.0)?;
        let rise = si_in(&s.rise, Kind::Time, f, &format!("{key}.rise"), 1e-3, 100.0)?;
        let to = si_in(
            &s.to,
            Kind::Angle,
            f,
            &format!("{key}.to"),
            -MAX_WHEEL_ANGLE,
            MAX_WHEEL_ANGLE,
        )?;
        // a step at or after the end would never be applied: the run would be of the angle
        // before it, under the step's name
        if at >= duration {
            return Err(SimError::value(
                f,
                &format!("{key}.at"),
                format!(
                    "starts at {at} s, not before the end of the run (duration = {duration} s): \
                     the wheel would never get there; move the step or lengthen the duration"
                ),
            ));
        }
        let last = knots.last().unwrap().t;
        if at < last {
            return Err(SimError::value(
                f,
                &format!("{key}.at"),
                format!(
                    "starts at {at} s, before the previous step has risen ({last} s): steps must be in order and not overlap"
                ),
            ));
        }
        // A Hermite piece with zero end rates is exactly the smoothstep 3s² − 2s³.
        for (t, a) in [(at, angle), (at + rise, to)] {
            knots.push(Knot {
                t,
                angle: a,
                rate: 0.0,
            });
        }
        angle = to;
    }
    knots.dedup_by(|b, a| (b.t - a.t).abs() < 1e-12 && b.angle == a.angle);
    Ok(knots)
}

/// Read `time_s, sw_angle_deg` and build a monotone C¹ cubic through the points.
pub fn csv_knots(path: &Path) -> Result<Vec<Knot>, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    let err = |line: usize, m: String| SimError::Table {
        path: path.to_path_buf(),
        message: format!("line {line}: {m}"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (hl, header) = lines.next().ok_or_else(|| {
        err(
            1,
            "empty file; expected the header `time_s, sw_angle_deg`".into(),
        )
    })?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols != ["time_s", "sw_angle_deg"] {
        return Err(err(
            hl + 1,
            format!("header is `{header}`; expected `time_s, sw_angle_deg` (seconds, degrees)"),
        ));
    }
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for (i, l) in lines {
        let n = i + 1;
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(err(
                n,
                format!("{} fields; expected 2 (time_s, sw_angle_deg)", fields.len()),
            ));
        }
        let mut v = [0.0; 2];
        for (k, s) in fields.iter().enumerate() {
            v[k] = s
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| err(n, format!("`{s}` is not a finite number")))?;
        }
        if let Some(&(tp, _)) = pts.last() {
            if v[0] == tp {
                return Err(err(n, format!("time {} s repeats the previous row", v[0])));
            }
            if v[0] < tp {
                return Err(err(
                    n,
                    format!(
                        "time {} s is before the previous row's {tp} s: rows must be sorted by time",
                        v[0]
                    ),
                ));
            }
        } else if v[0] != 0.0 {
            return Err(err(
                n,
                format!(
                    "the first time is {} s; the command must start at 0 s",
                    v[0]
                ),
            ));
        }
        let angle = v[1].to_radians();
        if angle.abs() > MAX_WHEEL_ANGLE {
            return Err(err(
                n,
                format!(
                    "sw_angle_deg {} is outside ±{}° (ten turns), the bound of every manoeuvre angle: is the column in degrees?",
                    v[1],
                    MAX_WHEEL_ANGLE.to_degrees()
                ),
            ));
        }
        pts.push((v[0], angle));
    }
    if pts.len() < 2 {
        return Err(err(hl + 1, "at least two rows are needed".into()));
    }
    // Fritsch–Butland slopes (as in PCHIP): weighted harmonic mean of the neighbouring secants where they agree in
    // sign, zero at extrema and at both ends.
    let n = pts.len();
    let sec: Vec<f64> = (0..n - 1)
        .map(|i| (pts[i + 1].1 - pts[i].1) / (pts[i + 1].0 - pts[i].0))
        .collect();
    let mut knots: Vec<Knot> = pts
        .iter()
        .map(|&(t, angle)| Knot {
            t,
            angle,
            rate: 0.0,
        })
        .collect();
    for i in 1..n - 1 {
        let (a, b) = (sec[i - 1], sec[i]);
        if a * b > 0.0 {
            let (h0, h1) = (pts[i].0 - pts[i - 1].0, pts[i + 1].0 - pts[i].0);
            let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
            knots[i].rate = (w1 + w2) / (w1 / a + w2 / b);
        }
    }
    Ok(knots)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// Max |rate − d(angle)/dt| by central differences, and max jump of angle and rate across
    /// each breakpoint: C¹ means both are at rounding level.
    fn c1_check(m: &Manoeuvre) -> (f64, f64) {
        let (mut fd_err, mut jump) = (0.0f64, 0.0f64);
        let h = 1e-6;
        let n = 4000;
        for i in 1..n {
            let t = m.duration * i as f64 / n as f64;
            let fd = (m.command(t + h).0 - m.command(t - h).0) / (2.0 * h);
            fd_err = fd_err.max((fd - m.command(t).1).abs());
        }
        for t in m.breakpoints() {
            let (a, b) = (m.command(t - 1e-9), m.command(t + 1e-9));
            jump = jump.max((a.0 - b.0).abs()).max((a.1 - b.1).abs());
        }
        (fd_err, jump)
    }

    #[test]
    fn shipped_manoeuvres_load_and_are_c1() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sim/manoeuvres");
        for name in [
            "sine_75deg_0p2hz.toml",
            "lock_to_lock.toml",
            "steady_circle.toml",
            "step.toml",
            "emergency.toml",
        ] {
            let m = Manoeuvre::load(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
            let (fd, jump) = c1_check(&m);
            assert!(fd < 1e-4 && jump < 1e-6, "{name}: {fd} {jump}");
            assert_eq!(m.command(0.0).0, m.command(0.0).0);
        }
        let m = Manoeuvre::load(&dir.join("sine_75deg_0p2hz.toml")).unwrap();
        // 75° sin(2π 0.2 t) at t = 1.25 s is the crest; at 30 km/h for 10 s.
        assert!((m.command(1.25).0 - 75f64.to_radians()).abs() < 1e-12);
        assert!((m.command(2.5).1 + 75f64.to_radians() * TAU * 0.2).abs() < 1e-12);
        assert!((m.speed - 30.0 / 3.6).abs() < 1e-12 && m.duration == 10.0 && !m.supply_off);
        let e = Manoeuvre::load(&dir.join("emergency.toml")).unwrap();
        assert!(e.supply_off && e.engine_speed == 0.0);
    }

    #[test]
    fn ramps_steps_and_csv_by_hand() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "r.toml",
            r#"speed = "5 km/h"
duration = "10 s"
[wheel]
type = "ramps"
blend = "0.2 s"
segments = [{ to = "-90 deg", rate = "90 deg/s" }, { hold = "1 s" }, { to = "0 deg", rate = "45 deg/s" }]
"#,
        );
        let m = Manoeuvre::load(&p).unwrap();
        // Corners at 0.1 (start), 1.1, 2.1, 4.1 s; mid-ramp the rate is −90°/s, then held.
        let (a, r) = m.command(0.6);
        assert!((a + 45f64.to_radians()).abs() < 1e-12, "{}", a.to_degrees());
        assert!((r + 90f64.to_radians()).abs() < 1e-12);
        assert!((m.command(1.6).0 + 90f64.to_radians()).abs() < 1e-12);
        assert!((m.command(3.1).1 - 45f64.to_radians()).abs() < 1e-12);
        assert_eq!(m.command(5.0), (0.0, 0.0));
        // Inside a blend: constant acceleration (90°/s)/0.2 s from rest at 0: at 0.1 s,
        // ½·450·0.01 = 2.25°.
        assert!((m.command(0.1).0 + 2.25f64.to_radians()).abs() < 1e-12);
        let (fd, jump) = c1_check(&m);
        assert!(fd < 1e-4 && jump < 1e-6, "{fd} {jump}");

        let p = write(
            dir.path(),
            "s.toml",
            r#"speed = "30 km/h"
duration = "3 s"
[wheel]
type = "steps"
steps = [{ at = "1 s", to = "60 deg", rise = "0.2 s" }]
"#,
        );
        let m = Manoeuvre::load(&p).unwrap();
        // Half-way through the rise: 30°, at the peak rate 1.5·60°/0.2 s = 450°/s.
        let (a, r) = m.command(1.1);
        assert!((a - 30f64.to_radians()).abs() < 1e-12 && (r - 450f64.to_radians()).abs() < 1e-9);
        assert_eq!(m.command(0.5).0, 0.0);
        assert!((m.command(2.0).0 - 60f64.to_radians()).abs() < 1e-12);

        write(
            dir.path(),
            "w.csv",
            "time_s, sw_angle_deg\n0, 0\n1, 10\n2, 30\n3, 30\n4, 0\n",
        );
        let p = write(
            dir.path(),
            "c.toml",
            "speed = \"10 km/h\"\nduration = \"5 s\"\n[wheel]\ntype = \"csv\"\nfile = \"w.csv\"\n",
        );
        let m = Manoeuvre::load(&p).unwrap();
        // Passes through the points, monotone between them (flat at the 30° plateau).
        for (t, deg) in [(1.0, 10.0), (2.0, 30.0), (3.0, 30.0), (4.0, 0.0)] {
            assert!((m.command(t).0.to_degrees() - deg).abs() < 1e-12, "{t}");
        }
        assert!((m.command(2.5).0.to_degrees() - 30.0).abs() < 1e-12);
        // Fritsch–Butland slope at t = 1: secants 10 and 20°/s, h = 1 → 3/(1/10 + 2/20)... with
        // equal steps the weighted harmonic mean is 2ab/(a + b) = 13.333°/s.
        assert!((m.command(1.0).1.to_degrees() - 40.0 / 3.0).abs() < 1e-9);
        let (fd, jump) = c1_check(&m);
        assert!(fd < 1e-4 && jump < 1e-6, "{fd} {jump}");
    }

    #[test]
    fn bad_files_name_the_line_or_key() {
        let dir = tempfile::tempdir().unwrap();
        let toml =
            "speed = \"10 km/h\"\nduration = \"5 s\"\n[wheel]\ntype = \"csv\"\nfile = \"w.csv\"\n";
        let p = write(dir.path(), "c.toml", toml);
        for (csv, expect) in [
            (
                "time_s, sw_angle_deg\n0, 0\n1, 10\n1, 12\n",
                "line 4: time 1 s repeats",
            ),
            (
                "time_s, sw_angle_deg\n0, 0\n2, 10\n1, 12\n",
                "line 4: time 1 s is before",
            ),
            (
                "time_s, sw_angle_deg\n0, 0\n1, NaN\n",
                "line 3: `NaN` is not a finite",
            ),
            ("time_s, sw_angle_deg\n0, 0\n1, inf\n", "line 3: `inf`"),
            ("time, angle\n0, 0\n", "line 1: header"),
            (
                "time_s, sw_angle_deg\n0.5, 0\n1, 2\n",
                "line 2: the first time",
            ),
            ("time_s, sw_angle_deg\n0, 0, 1\n", "line 2: 3 fields"),
            (
                "time_s, sw_angle_deg\n0, 0\n0.01, 188372\n",
                "line 3: sw_angle_deg 188372 is outside ±3600°",
            ),
            (
                "time_s, sw_angle_deg\n0, 0\n1, 10\n2, -3600.5\n",
                "line 4: sw_angle_deg -3600.5 is outside",
            ),
        ] {
            write(dir.path(), "w.csv", csv);
            let e = Manoeuvre::load(&p).unwrap_err().to_string();
            assert!(e.contains("w.csv") && e.contains(expect), "{e}");
        }
        for (text, expect) in [
            (
                "speed = \"30 bar\"\nduration = \"1 s\"\n[wheel]\ntype = \"sine\"\namplitude = \"1 deg\"\nfrequency = \"1 Hz\"\n",
                "key `speed`",
            ),
            (
                "speed = \"30 km/h\"\nduration = \"1 s\"\n[wheel]\ntype = \"sine\"\namplitude = \"1 deg\"\nfrequency = \"1 Hz\"\nfrequncy = 2\n",
                "unknown field",
            ),
            (
                "speed = \"30 km/h\"\nduration = \"1 s\"\n[wheel]\ntype = \"sine\"\namplitude = \"2000 deg\"\noffset = \"-2000 deg\"\nfrequency = \"1 Hz\"\n",
                "wheel.offset",
            ),
            (
                "speed = \"30 km/h\"\nduration = \"1 s\"\n[wheel]\ntype = \"spiral\"\n",
                "spiral",
            ),
            (
                "speed = \"30 km/h\"\nduration = \"5 s\"\n[wheel]\ntype = \"ramps\"\nblend = \"0.5 s\"\nsegments = [{ to = \"10 deg\", rate = \"100 deg/s\" }]\n",
                "wheel.segments[0]",
            ),
            (
                "speed = \"30 km/h\"\nduration = \"5 s\"\n[wheel]\ntype = \"steps\"\nsteps = [{ at = \"1 s\", to = \"10 deg\", rise = \"1 s\" }, { at = \"1.5 s\", to = \"0 deg\", rise = \"1 s\" }]\n",
                "wheel.steps[1].at",
            ),
            (
                // at the end of a 2 s run: the run was of the straight wheel, no message
                "speed = \"30 km/h\"\nduration = \"2 s\"\n[wheel]\ntype = \"steps\"\nsteps = [{ at = \"2 s\", to = \"60 deg\", rise = \"0.2 s\" }]\n",
                "wheel.steps[0].at",
            ),
            (
                // the second segment would start at 0.25 + 4 = 4.25 s, the run ends at 3 s:
                // it was cut without a word
                "speed = \"30 km/h\"\nduration = \"3 s\"\n[wheel]\ntype = \"ramps\"\nblend = \"0.5 s\"\nsegments = [{ to = \"400 deg\", rate = \"100 deg/s\" }, { hold = \"1 s\" }]\n",
                "wheel.segments[1]",
            ),
        ] {
            let p = write(dir.path(), "bad.toml", text);
            let e = Manoeuvre::load(&p).unwrap_err().to_string();
            assert!(e.contains("bad.toml") && e.contains(expect), "{e}");
        }
    }
}

//! Campaign files (`sim/campaigns/*.toml`): the measured runs and summary tables of one test
//! campaign, with the setup the model needs for each. Paths are relative to the campaign file.
//!
//! ```toml
//! description = "rig, 2026-12-01"
//! rig = "../rig/table1.toml"     # rig settings: relief-valve law, stroke for summary rows, solver
//! tractor = "../models/tractor.toml"  # the vehicle of `setup = "vehicle"` runs (if any)
//! missing = "error"              # or "mask" (default for every run; a run may override)
//! [noise]                        # optional stated noise (1 σ); otherwise estimated from the data
//! sw_torque_Nm = "0.02 N·m"
//! [[run]]                        # a time series
//! name = "100bar_10rpm"
//! csv = "runs/100bar_10rpm.csv"
//! setup = "rig"                  # "rig" (default) or "vehicle"
//! relief = "100 bar"             # rig: relief cracking pressure on L and R
//! supply_flow = "20 L/min"       # optional: pump flow (default: the model's)
//! oil_temperature = "45 °C"      # optional: recorded and reported
//! held_out = false               # optional: kept out of fits, used to check them
//! [[run]]                        # a road run: the campaign's tractor with the model as its unit
//! name = "sine_30kmh"
//! csv = "runs/sine_30kmh.csv"    # may carry wheel_angle_deg besides the unit's channels
//! setup = "vehicle"
//! vehicle_speed = "30 km/h"      # forward speed
//! engine_speed = "2000 rpm"      # optional (default 2000 rpm): drives the LS pump
//! [[summary]]                    # a summary table (paper Table 2 style)
//! table = "table2.csv"
//! torque_uncertainty = "0.01 N·m"  # 1 σ of each mean torque, or a share of each: "1 %"
//! criterion = "sum of squares"   # optional: how `fit` weighs the rows, or "worst row"
//! ```
//!
//! A campaign of vehicle runs only may leave out `rig`: its default model is then the
//! tractor's `base`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::SimError;
use crate::measurement::channel::Channel;
use crate::measurement::summary_table::{self, SummaryTable};
use crate::measurement::time_series::{self, Missing, TimeSeries};
use crate::model::{Model, read_toml};
use crate::rig::Rig;
use crate::units::{Kind, Quantity, si_in};
use crate::vehicle::config::TractorConfig;
use crate::vehicle::run::RunOptions;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCampaign {
    description: Option<String>,
    rig: Option<String>,
    tractor: Option<String>,
    missing: Option<String>,
    noise: Option<BTreeMap<String, Quantity>>,
    #[serde(default)]
    run: Vec<RawRun>,
    #[serde(default)]
    summary: Vec<RawSummary>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    name: String,
    csv: String,
    setup: Option<String>,
    relief: Option<Quantity>,
    supply_flow: Option<Quantity>,
    oil_temperature: Option<Quantity>,
    vehicle_speed: Option<Quantity>,
    engine_speed: Option<Quantity>,
    missing: Option<String>,
    held_out: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSummary {
    table: String,
    name: Option<String>,
    torque_uncertainty: Option<Quantity>,
    criterion: Option<String>,
    supply_flow: Option<Quantity>,
    missing: Option<String>,
    held_out: Option<bool>,
}

/// Where a time series was measured.
#[derive(Debug, Clone)]
pub enum Setup {
    /// On the test rig.
    Rig {
        /// Relief cracking pressure on L and R (Pa).
        relief: f64,
    },
    /// On the road, with the campaign's tractor around the unit.
    Vehicle {
        /// Forward speed (m/s).
        speed: f64,
        /// Engine speed (rad/s), which drives the LS pump.
        engine_speed: f64,
        /// The tractor (the campaign's `tractor`).
        tractor: Box<TractorConfig>,
    },
}

/// One measured time series with its setup.
#[derive(Debug, Clone)]
pub struct Run {
    /// Name (unique in the campaign).
    pub name: String,
    /// The data.
    pub data: TimeSeries,
    /// Rig or road, with what each needs.
    pub setup: Setup,
    /// Pump flow (m³/s), if stated.
    pub supply_flow: Option<f64>,
    /// Oil temperature (°C), if stated (recorded only: the model's viscosity is fixed).
    pub oil_temperature: Option<f64>,
    /// Kept out of fits.
    pub held_out: bool,
}

impl Run {
    /// The rig's relief cracking pressure (Pa), for a rig run.
    pub fn relief(&self) -> Option<f64> {
        match self.setup {
            Setup::Rig { relief } => Some(relief),
            Setup::Vehicle { .. } => None,
        }
    }

    /// Forward speed (m/s), for a vehicle run.
    pub fn vehicle_speed(&self) -> Option<f64> {
        match self.setup {
            Setup::Vehicle { speed, .. } => Some(speed),
            Setup::Rig { .. } => None,
        }
    }
}

/// The stated 1 σ of a summary table's mean torques: the same for every row, or a share of
/// each row's torque (a transducer's "% of reading"; it weights the rows as a relative
/// criterion judges them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorqueUncertainty {
    /// The same for every mean (N·m).
    Absolute(f64),
    /// A share of each mean's magnitude (–).
    Relative(f64),
}

impl TorqueUncertainty {
    /// 1 σ of a mean torque `measured` (N·m).
    pub fn sigma(self, measured: f64) -> f64 {
        match self {
            TorqueUncertainty::Absolute(s) => s,
            TorqueUncertainty::Relative(r) => r * measured.abs(),
        }
    }

    /// Read from the campaign's `key`: a torque, or a percentage of each mean.
    fn read(q: &Quantity, file: &Path, key: &str) -> Result<Self, SimError> {
        match q {
            Quantity::Text(t) if t.trim_end().ends_with('%') => Ok(TorqueUncertainty::Relative(
                si_in(q, Kind::Ratio, file, key, 1e-4, 0.5)?,
            )),
            _ => Ok(TorqueUncertainty::Absolute(si_in(
                q,
                Kind::Torque,
                file,
                key,
                1e-6,
                10.0,
            )?)),
        }
    }
}

/// What `fit` makes small over a summary table's rows (diagnose ranks by χ² whatever this is).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowCriterion {
    /// The sum of the squared weighted errors (least squares: errors drawn from a normal
    /// distribution of the stated σ).
    SumOfSquares,
    /// The largest weighted error of an entry (a row's clockwise or anticlockwise mean): a
    /// Chebyshev fit, approximated by the norm 16 (errors bounded, every entry judged against
    /// the same tolerance, as a relative criterion judges a table).
    WorstRow,
}

impl RowCriterion {
    fn read(text: &Option<String>, file: &Path, key: &str) -> Result<Self, SimError> {
        match text.as_deref().map(str::trim) {
            None | Some("sum of squares") => Ok(RowCriterion::SumOfSquares),
            Some("worst row") => Ok(RowCriterion::WorstRow),
            Some(other) => Err(SimError::value(
                file,
                key,
                format!(
                    "`{other}` is not a criterion: write \"sum of squares\" (least squares, the \
                     default) or \"worst row\" (the largest error of a row made small)"
                ),
            )),
        }
    }
}

/// One summary table with its setup.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Name (unique in the campaign).
    pub name: String,
    /// The rows.
    pub table: SummaryTable,
    /// 1 σ of each mean torque.
    pub torque_uncertainty: TorqueUncertainty,
    /// What `fit` makes small over the rows.
    pub criterion: RowCriterion,
    /// Pump flow (m³/s), if stated.
    pub supply_flow: Option<f64>,
    /// Kept out of fits.
    pub held_out: bool,
}

/// A loaded, checked campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The file.
    pub path: PathBuf,
    /// Free text.
    pub description: String,
    /// Rig settings (its model is replaced by the one being compared). A campaign of vehicle
    /// runs only that names no rig gets one with no matrix, the tractor's `base` as its model
    /// and the tractor runs' solver settings.
    pub rig: Rig,
    /// The tractor of the vehicle runs, if the campaign names one.
    pub tractor: Option<TractorConfig>,
    /// Time-series runs.
    pub runs: Vec<Run>,
    /// Summary tables.
    pub summaries: Vec<Summary>,
    /// Stated noise per channel (column unit).
    pub noise: BTreeMap<Channel, f64>,
    /// What the campaign's data leave the model to assume, for the reports
    /// ([`start_warnings`]).
    pub warnings: Vec<String>,
}

fn missing_policy(s: &Option<String>, f: &Path, key: &str) -> Result<Option<Missing>, SimError> {
    match s.as_deref() {
        None => Ok(None),
        Some("error") => Ok(Some(Missing::Error)),
        Some("mask") => Ok(Some(Missing::Mask)),
        Some(o) => Err(SimError::value(
            f,
            key,
            format!("`{o}` is not a policy; use \"error\" or \"mask\""),
        )),
    }
}

/// Oil temperature as `"45 °C"` / `"45 degC"` / `"318 K"`, returned in °C.
fn temperature(q: &Quantity, f: &Path, key: &str) -> Result<f64, SimError> {
    let text = match q {
        Quantity::Text(t) => t.trim().to_string(),
        Quantity::Number(x) => {
            return Err(SimError::value(
                f,
                key,
                format!("missing unit: write \"{x} °C\""),
            ));
        }
    };
    let split = text
        .find(|ch: char| !(ch.is_ascii_digit() || ".-+eE".contains(ch)))
        .unwrap_or(text.len());
    let (num, unit) = text.split_at(split);
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| SimError::value(f, key, format!("\"{text}\" is not \"<number> °C\"")))?;
    let c = match unit.trim() {
        "°C" | "degC" | "C" => v,
        "K" => v - 273.15,
        u => {
            return Err(SimError::value(
                f,
                key,
                format!("unit `{u}` is not a temperature; use °C, degC or K"),
            ));
        }
    };
    if !(-40.0..=150.0).contains(&c) {
        return Err(SimError::value(
            f,
            key,
            format!("{} °C is outside [-40, 150] °C", crate::units::readable(c)),
        ));
    }
    Ok(c)
}

/// Every summary row is a condition the rig can run: the relief pressures and speeds a rig
/// file accepts, and a stroke longer than the rig's blend (else the run's profile does not
/// exist and its mean torque comes out NaN).
fn check_rows_on_rig(table: &SummaryTable, rig: &Rig) -> Result<(), SimError> {
    let err = |line: u64, message: String| SimError::Table {
        path: table.path.clone(),
        message: format!("line {line}: {message}"),
    };
    for r in &table.rows {
        let rpm = crate::units::rpm(r.speed);
        if !(RELIEF_RANGE.0..=RELIEF_RANGE.1).contains(&r.relief) {
            return Err(err(
                r.line,
                format!(
                    "relief_bar {} is outside the rig's {}–{} bar",
                    crate::units::readable(r.relief / 1e5),
                    RELIEF_RANGE.0 / 1e5,
                    RELIEF_RANGE.1 / 1e5
                ),
            ));
        }
        if !(SPEED_RANGE.0..=SPEED_RANGE.1).contains(&r.speed) {
            return Err(err(
                r.line,
                format!(
                    "speed_rpm {rpm} is outside the rig's {:.3}–{:.0} rpm",
                    SPEED_RANGE.0 * 60.0 / std::f64::consts::TAU,
                    SPEED_RANGE.1 * 60.0 / std::f64::consts::TAU
                ),
            ));
        }
        let stroke = rig.travel / r.speed;
        if stroke <= rig.blend {
            return Err(err(
                r.line,
                format!(
                    "speed_rpm {rpm}: a {:.0}° stroke of the rig takes {stroke:.3} s, no longer than its blend of {} s: lower the speed or the rig file's blend",
                    rig.travel.to_degrees(),
                    rig.blend
                ),
            ));
        }
    }
    Ok(())
}

/// A run or summary name becomes part of output file names (`runs/NAME.csv`, plots): it must
/// stay inside the output folder and be a visible file name.
fn check_file_name(name: &str) -> Result<(), String> {
    let why = if name.trim().is_empty() {
        "is empty"
    } else if name.contains(['/', '\\']) {
        "contains a path separator"
    } else if name.contains("..") {
        "contains `..`"
    } else if name.starts_with('.') {
        "starts with a dot"
    } else if name.chars().any(|c| c.is_control()) {
        "contains a control character"
    } else {
        return Ok(());
    };
    Err(format!(
        "name `{name}` {why}: it names the run's output files, so use letters, digits, `_`, `-` (e.g. \"r100bar_10rpm\")"
    ))
}

/// Relief pressures a rig accepts (Pa), as `relief_pressures` in a rig file.
const RELIEF_RANGE: (f64, f64) = (crate::rig::RELIEF_MIN_PA, crate::rig::RELIEF_MAX_PA);
/// Wheel speeds a rig accepts (rad/s), as `speeds` in a rig file.
const SPEED_RANGE: (f64, f64) = (crate::rig::SPEED_MIN, crate::rig::SPEED_MAX);

impl Campaign {
    /// Whether `model` can run every condition of the campaign: the supply caps P at its
    /// max_pressure, so L and R never reach a rig relief at or above it, and the run would be
    /// of the supply's pressure under the relief's name (as a rig file's relief_pressures).
    pub fn check_model(&self, model: &Model) -> Result<(), SimError> {
        let check = |relief: f64, what: String| {
            model.check_rig_relief(relief).map_err(|m| {
                SimError::value(
                    &self.path,
                    &what,
                    format!("relief {m}; compare with a model whose supply reaches it"),
                )
            })
        };
        for r in &self.runs {
            if let Some(relief) = r.relief() {
                check(relief, format!("run {:?}", r.name))?;
            }
        }
        for sm in &self.summaries {
            for (k, row) in sm.table.rows.iter().enumerate() {
                check(row.relief, format!("summary {:?} row {}", sm.name, k + 1))?;
            }
        }
        Ok(())
    }

    /// Load a campaign and every file it names.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawCampaign = read_toml(path)?;
        let f = path;
        let dir = path.parent().unwrap_or(Path::new("."));
        let tractor = raw
            .tractor
            .as_ref()
            .map(|t| TractorConfig::load(&dir.join(t)))
            .transpose()?;
        let rig = match (&raw.rig, &tractor) {
            (Some(r), _) => Rig::load(&dir.join(r))?,
            (None, Some(t)) => vehicle_only_rig(t)?,
            (None, None) => {
                return Err(SimError::value(
                    f,
                    "rig",
                    "missing: name the rig file of the rig runs (rig = \"../rig/table1.toml\"), or for a campaign of vehicle runs only the tractor (tractor = \"../models/tractor.toml\")",
                ));
            }
        };
        let default_missing = missing_policy(&raw.missing, f, "missing")?.unwrap_or_default();
        let mut noise = BTreeMap::new();
        for (name, q) in raw.noise.iter().flatten() {
            let key = format!("noise.{name}");
            let ch = Channel::parse(name).map_err(|_| {
                SimError::value(
                    f,
                    &key,
                    format!(
                        "`{name}` is not a channel name; the channels are {}",
                        crate::measurement::channel::known_columns().join(", ")
                    ),
                )
            })?;
            let v = match ch {
                Channel::SwTorque => si_in(q, Kind::Torque, f, &key, 0.0, 100.0)?,
                Channel::Pressure(_) => si_in(q, Kind::Pressure, f, &key, 0.0, 1e7)? / 1e5,
                Channel::SwAngle | Channel::ValveAngle | Channel::WheelAngle => {
                    si_in(q, Kind::Angle, f, &key, 0.0, 1.0)?.to_degrees()
                }
                Channel::SupplyFlow => si_in(q, Kind::Flow, f, &key, 0.0, 1e-2)? * 60_000.0,
                Channel::SwSetpoint => {
                    return Err(SimError::value(
                        f,
                        &key,
                        "sw_setpoint_deg is the rig motor's set point, an input the model is driven by and not compared: it has no noise to state; drop the key",
                    ));
                }
            };
            if v <= 0.0 {
                return Err(SimError::value(
                    f,
                    &key,
                    "must be above zero: every residual of the channel is divided by it; state the sensor's 1 σ (e.g. \"0.01 N·m\"), or leave the key out to have it estimated from the data",
                ));
            }
            noise.insert(ch, v);
        }
        let flow = |q: &Option<Quantity>, key: String| -> Result<Option<f64>, SimError> {
            q.as_ref()
                .map(|q| si_in(q, Kind::Flow, f, &key, 1e-7, 1e-2))
                .transpose()
        };
        let mut names: Vec<String> = Vec::new();
        let mut unique = |name: &str, key: &str| -> Result<(), SimError> {
            check_file_name(name).map_err(|why| SimError::value(f, key, why))?;
            if names.iter().any(|n| n == name) {
                return Err(SimError::value(
                    f,
                    key,
                    format!("name `{name}` is used twice"),
                ));
            }
            names.push(name.to_string());
            Ok(())
        };
        let mut runs = Vec::new();
        for (k, r) in raw.run.iter().enumerate() {
            let key = |s: &str| format!("run[{k}].{s}");
            unique(&r.name, &key("name"))?;
            let setup = match r.setup.as_deref().unwrap_or("rig") {
                "rig" if raw.rig.is_none() => {
                    return Err(no_rig(f, &key("setup"), r.vehicle_speed.is_some()));
                }
                "rig" => rig_setup(r, f, &key)?,
                "vehicle" => vehicle_setup(r, f, &key, tractor.as_ref())?,
                o => {
                    return Err(SimError::value(
                        f,
                        &key("setup"),
                        format!("`{o}` is not a setup; use \"rig\" or \"vehicle\""),
                    ));
                }
            };
            let missing =
                missing_policy(&r.missing, f, &key("missing"))?.unwrap_or(default_missing);
            let data = time_series::read(&dir.join(&r.csv), missing)?;
            if let Setup::Rig { .. } = setup
                && let Some(c) = data.channels.keys().find(|c| c.vehicle_only())
            {
                return Err(SimError::Table {
                    path: data.path.clone(),
                    message: format!(
                        "column {c}: run {:?} is a rig run, and the rig has no road wheels; drop the column, or make the run setup = \"vehicle\"",
                        r.name
                    ),
                });
            }
            if let Setup::Vehicle { .. } = setup
                && let Some(c) = data.channels.keys().find(|c| c.rig_only())
            {
                return Err(SimError::Table {
                    path: data.path.clone(),
                    message: format!(
                        "column {c}: run {:?} is a vehicle run, and a driver has no logged set point (the measured angle drives a road run); drop the column, or if it is a rig run, drop setup = \"vehicle\" and give its relief",
                        r.name
                    ),
                });
            }
            runs.push(Run {
                name: r.name.clone(),
                data,
                setup,
                supply_flow: flow(&r.supply_flow, key("supply_flow"))?,
                oil_temperature: r
                    .oil_temperature
                    .as_ref()
                    .map(|q| temperature(q, f, &key("oil_temperature")))
                    .transpose()?,
                held_out: r.held_out.unwrap_or(false),
            });
        }
        let mut summaries = Vec::new();
        for (k, s) in raw.summary.iter().enumerate() {
            let key = |x: &str| format!("summary[{k}].{x}");
            if raw.rig.is_none() {
                return Err(no_rig(f, &key("table"), false));
            }
            let name = s.name.clone().unwrap_or_else(|| {
                Path::new(&s.table)
                    .file_stem()
                    .map_or("summary".into(), |n| n.to_string_lossy().into_owned())
            });
            unique(&name, &key("name"))?;
            let missing =
                missing_policy(&s.missing, f, &key("missing"))?.unwrap_or(default_missing);
            let table = summary_table::read(&dir.join(&s.table), missing)?;
            check_rows_on_rig(&table, &rig)?;
            let torque_uncertainty = match &s.torque_uncertainty {
                Some(q) => TorqueUncertainty::read(q, f, &key("torque_uncertainty"))?,
                None => {
                    return Err(SimError::value(
                        f,
                        &key("torque_uncertainty"),
                        "missing: state the 1 σ uncertainty of each mean torque, e.g. \"0.01 N·m\", or a share of each, e.g. \"1 %\" (it weights the rows and sets the noise level)",
                    ));
                }
            };
            if let TorqueUncertainty::Relative(r) = torque_uncertainty {
                // a share of a zero mean is no uncertainty: its row would weigh infinitely
                if let Some(row) = table
                    .rows
                    .iter()
                    .find(|row| row.torque_cw == 0.0 || row.torque_ccw == 0.0)
                {
                    return Err(SimError::value(
                        f,
                        &key("torque_uncertainty"),
                        format!(
                            "{:.2} % of each mean, but {} line {} has a mean torque of 0 N·m, \
                             whose uncertainty would be 0; state it in N·m instead",
                            100.0 * r,
                            table.path.display(),
                            row.line
                        ),
                    ));
                }
            }
            summaries.push(Summary {
                name,
                table,
                torque_uncertainty,
                criterion: RowCriterion::read(&s.criterion, f, &key("criterion"))?,
                supply_flow: flow(&s.supply_flow, key("supply_flow"))?,
                held_out: s.held_out.unwrap_or(false),
            });
        }
        // σ of every compared channel: stated, or estimated from at least one run (a channel
        // logged at a low rate, or a very short run, may give none)
        let mut channels: Vec<Channel> = runs.iter().flat_map(|r| r.data.outputs()).collect();
        channels.sort();
        channels.dedup();
        for c in channels {
            let estimated = runs.iter().any(|r| {
                r.data
                    .get(c)
                    .is_some_and(|v| crate::measurement::noise::estimate(v).is_some())
            });
            if !estimated && !noise.contains_key(&c) {
                return Err(SimError::value(
                    f,
                    "noise",
                    format!(
                        "no run has enough consecutive measured samples of {c} to estimate its noise (at least three runs of three samples in a row, none masked): state it, e.g. [noise] {c} = \"0.1 {}\"",
                        c.unit()
                    ),
                ));
            }
        }
        if runs.is_empty() && summaries.is_empty() {
            return Err(SimError::value(
                f,
                "run",
                "the campaign lists no [[run]] and no [[summary]]",
            ));
        }
        let warnings = start_warnings(&runs);
        Ok(Self {
            path: path.to_path_buf(),
            description: raw.description.unwrap_or_default(),
            rig,
            tractor,
            runs,
            summaries,
            noise,
            warnings,
        })
    }
}

/// Warnings for road runs without `wheel_angle_deg`, whose wheels the model starts straight
/// ahead: right only for a record that starts going straight (cut 2 s into the shipped road
/// run, 1.7° into the turn, p_L's RMS error went from 0.50 to 1.56 bar without the channel).
/// Nothing else in the data tells: the steering wheel has no fixed angle for straight ahead
/// (the orbit's leakage moves it), and in a self-aligning return the cylinders' pressures are
/// as low as going straight (0.3 bar apart at that cut, with the wheels at 1.7°).
///
/// And one warning for the runs driven by their rig motor's set point: the model's `[driver]`
/// gains then stand for the rig motor's position loop, and nothing fits or checks them, while
/// the measured angle, weighed by its 0.001° noise, tells any difference in that loop.
fn start_warnings(runs: &[Run]) -> Vec<String> {
    let mut out: Vec<String> = runs
        .iter()
        .filter(|r| {
            matches!(r.setup, Setup::Vehicle { .. }) && r.data.get(Channel::WheelAngle).is_none()
        })
        .map(|r| {
            format!(
                "run {:?} ({}) has no wheel_angle_deg: the model starts its wheels straight ahead, which is right only if the record starts while going straight; add the road-wheel angle to start a record taken in a turn",
                r.name,
                r.data.path.display()
            )
        })
        .collect();
    let driven: Vec<&str> = runs
        .iter()
        .filter(|r| r.data.drive() == Channel::SwSetpoint)
        .map(|r| r.name.as_str())
        .collect();
    if !driven.is_empty() {
        out.push(format!(
            "run(s) {} are driven by their logged sw_setpoint_deg through the model's [driver] gains, which then stand for the rig motor's position loop and are not fitted: set them to the rig's, or a difference in that loop will be read as a missing effect",
            driven.join(", ")
        ));
    }
    out
}

/// A rig run or summary table in a campaign that names no rig file (`road`: the run states a
/// vehicle speed, so it is likely a road run whose `setup` was left out).
fn no_rig(f: &Path, key: &str, road: bool) -> SimError {
    let hint = if road {
        ", or if it is a road run, set setup = \"vehicle\""
    } else {
        ""
    };
    SimError::value(
        f,
        key,
        format!(
            "a rig run or summary table needs the campaign's rig file: add rig = \"../rig/table1.toml\" at the top of the campaign{hint}"
        ),
    )
}

/// A rig run's setup: its relief, and none of a vehicle run's keys.
fn rig_setup(r: &RawRun, f: &Path, key: &dyn Fn(&str) -> String) -> Result<Setup, SimError> {
    for (k, v) in [
        ("vehicle_speed", &r.vehicle_speed),
        ("engine_speed", &r.engine_speed),
    ] {
        if v.is_some() {
            return Err(SimError::value(
                f,
                &key(k),
                "a rig run has no vehicle: leave the key out, or make the run setup = \"vehicle\"",
            ));
        }
    }
    let relief = r.relief.as_ref().ok_or_else(|| {
        SimError::value(
            f,
            &key("relief"),
            "missing: the rig's relief cracking pressure, e.g. \"100 bar\"",
        )
    })?;
    Ok(Setup::Rig {
        relief: si_in(
            relief,
            Kind::Pressure,
            f,
            &key("relief"),
            RELIEF_RANGE.0,
            RELIEF_RANGE.1,
        )?,
    })
}

/// A vehicle run's setup: its speeds and the campaign's tractor, and no rig relief.
fn vehicle_setup(
    r: &RawRun,
    f: &Path,
    key: &dyn Fn(&str) -> String,
    tractor: Option<&TractorConfig>,
) -> Result<Setup, SimError> {
    let tractor = tractor.ok_or_else(|| {
        SimError::value(
            f,
            &key("setup"),
            "a vehicle run needs the campaign's tractor: add tractor = \"../models/tractor.toml\" at the top of the campaign",
        )
    })?;
    if r.relief.is_some() {
        return Err(SimError::value(
            f,
            &key("relief"),
            "a vehicle run has no rig relief (its line reliefs are the tractor file's): leave the key out",
        ));
    }
    if r.supply_flow.is_some() {
        return Err(SimError::value(
            f,
            &key("supply_flow"),
            "a vehicle run is supplied by the tractor's LS pump (the tractor file's [pump]), not by a rig flow: leave the key out, or set engine_speed",
        ));
    }
    let speed = r.vehicle_speed.as_ref().ok_or_else(|| {
        SimError::value(
            f,
            &key("vehicle_speed"),
            "missing: the forward speed of the run, e.g. \"30 km/h\"",
        )
    })?;
    let engine_speed = match &r.engine_speed {
        Some(q) => si_in(
            q,
            Kind::AngularSpeed,
            f,
            &key("engine_speed"),
            0.0,
            4000.0 * std::f64::consts::TAU / 60.0,
        )?,
        None => crate::vehicle::manoeuvre::DEFAULT_ENGINE_SPEED,
    };
    Ok(Setup::Vehicle {
        // the manoeuvre files' range
        speed: si_in(speed, Kind::Speed, f, &key("vehicle_speed"), 0.5, 20.0)?,
        engine_speed,
        tractor: Box::new(tractor.clone()),
    })
}

/// The rig settings of a campaign of vehicle runs only: no matrix and no reliefs, the
/// tractor's steering unit as the default model and the tractor runs' solver settings.
fn vehicle_only_rig(tractor: &TractorConfig) -> Result<Rig, SimError> {
    Ok(Rig {
        path: tractor.path.clone(),
        description: format!("no rig: the vehicle runs of {}", tractor.path.display()),
        model: Model::load(&tractor.base)?,
        relief_pressures: Vec::new(),
        speeds: Vec::new(),
        travel: std::f64::consts::TAU,
        hold: 0.0,
        blend: 0.05,
        relief_gain: 0.0,
        relief_width: 0.0,
        solver: RunOptions::default().solver,
        interval: 0.5f64.to_radians(),
    })
}

//! Campaign files (`sim/campaigns/*.toml`): the measured runs and summary tables of one test
//! campaign, with the setup the model needs for each. Paths are relative to the campaign file.
//!
//! ```toml
//! description = "rig, 2026-12-01"
//! rig = "../rig/table1.toml"     # rig settings: relief-valve law, stroke for summary rows, solver
//! missing = "error"              # or "mask" (default for every run; a run may override)
//! [noise]                        # optional stated noise (1 σ); otherwise estimated from the data
//! sw_torque_Nm = "0.02 N·m"
//! [[run]]                        # a time series
//! name = "100bar_10rpm"
//! csv = "runs/100bar_10rpm.csv"
//! setup = "rig"                  # only the test rig is supported
//! relief = "100 bar"             # relief cracking pressure on L and R
//! supply_flow = "20 L/min"       # optional: pump flow (default: the model's)
//! oil_temperature = "45 °C"      # optional: recorded and reported
//! held_out = false               # optional: kept out of fits, used to check them
//! [[summary]]                    # a summary table (paper Table 2 style)
//! table = "table2.csv"
//! torque_uncertainty = "0.01 N·m"  # 1 σ of each mean torque, or a share of each: "1 %"
//! ```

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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCampaign {
    description: Option<String>,
    rig: String,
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
    missing: Option<String>,
    held_out: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSummary {
    table: String,
    name: Option<String>,
    torque_uncertainty: Option<Quantity>,
    supply_flow: Option<Quantity>,
    missing: Option<String>,
    held_out: Option<bool>,
}

/// One measured time series with its setup.
#[derive(Debug, Clone)]
pub struct Run {
    /// Name (unique in the campaign).
    pub name: String,
    /// The data.
    pub data: TimeSeries,
    /// Relief cracking pressure (Pa).
    pub relief: f64,
    /// Pump flow (m³/s), if stated.
    pub supply_flow: Option<f64>,
    /// Oil temperature (°C), if stated (recorded only: the model's viscosity is fixed).
    pub oil_temperature: Option<f64>,
    /// Kept out of fits.
    pub held_out: bool,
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

/// One summary table with its setup.
#[derive(Debug, Clone)]
pub struct Summary {
    /// Name (unique in the campaign).
    pub name: String,
    /// The rows.
    pub table: SummaryTable,
    /// 1 σ of each mean torque.
    pub torque_uncertainty: TorqueUncertainty,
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
    /// Rig settings (its model is replaced by the one being compared).
    pub rig: Rig,
    /// Time-series runs.
    pub runs: Vec<Run>,
    /// Summary tables.
    pub summaries: Vec<Summary>,
    /// Stated noise per channel (column unit).
    pub noise: BTreeMap<Channel, f64>,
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
            format!("{c} °C is outside [-40, 150] °C"),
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
        let rpm = r.speed * 60.0 / std::f64::consts::TAU;
        if !(RELIEF_RANGE.0..=RELIEF_RANGE.1).contains(&r.relief) {
            return Err(err(
                r.line,
                format!(
                    "relief_bar {} is outside the rig's {}–{} bar",
                    r.relief / 1e5,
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
            check(r.relief, format!("run {:?}", r.name))?;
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
        let rig = Rig::load(&dir.join(&raw.rig))?;
        let default_missing = missing_policy(&raw.missing, f, "missing")?.unwrap_or_default();
        let mut noise = BTreeMap::new();
        for (name, q) in raw.noise.iter().flatten() {
            let key = format!("noise.{name}");
            let ch = Channel::parse(name).map_err(|_| {
                SimError::value(f, &key, "not a channel name (e.g. sw_torque_Nm, p_L_bar)")
            })?;
            let v = match ch {
                Channel::SwTorque => si_in(q, Kind::Torque, f, &key, 0.0, 100.0)?,
                Channel::Pressure(_) => si_in(q, Kind::Pressure, f, &key, 0.0, 1e7)? / 1e5,
                Channel::SwAngle | Channel::ValveAngle => {
                    si_in(q, Kind::Angle, f, &key, 0.0, 1.0)?.to_degrees()
                }
                Channel::SupplyFlow => si_in(q, Kind::Flow, f, &key, 0.0, 1e-2)? * 60_000.0,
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
            match r.setup.as_deref().unwrap_or("rig") {
                "rig" => {}
                "vehicle" => {
                    return Err(SimError::value(
                        f,
                        &key("setup"),
                        "vehicle runs are not supported yet: only test-rig campaigns (setup = \"rig\") can be compared",
                    ));
                }
                o => {
                    return Err(SimError::value(
                        f,
                        &key("setup"),
                        format!("`{o}` is not a setup; use \"rig\""),
                    ));
                }
            }
            if r.vehicle_speed.is_some() {
                return Err(SimError::value(
                    f,
                    &key("vehicle_speed"),
                    "a rig run has no vehicle speed",
                ));
            }
            let relief = r.relief.as_ref().ok_or_else(|| {
                SimError::value(
                    f,
                    &key("relief"),
                    "missing: the rig's relief cracking pressure, e.g. \"100 bar\"",
                )
            })?;
            let missing =
                missing_policy(&r.missing, f, &key("missing"))?.unwrap_or(default_missing);
            runs.push(Run {
                name: r.name.clone(),
                data: time_series::read(&dir.join(&r.csv), missing)?,
                relief: si_in(
                    relief,
                    Kind::Pressure,
                    f,
                    &key("relief"),
                    RELIEF_RANGE.0,
                    RELIEF_RANGE.1,
                )?,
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
                supply_flow: flow(&s.supply_flow, key("supply_flow"))?,
                held_out: s.held_out.unwrap_or(false),
            });
        }
        if runs.is_empty() && summaries.is_empty() {
            return Err(SimError::value(
                f,
                "run",
                "the campaign lists no [[run]] and no [[summary]]",
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            description: raw.description.unwrap_or_default(),
            rig,
            runs,
            summaries,
            noise,
        })
    }
}

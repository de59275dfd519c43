//! The test rig of paper Fig. 9 and its run file (`sim/rig/*.toml`): L and R each through a
//! relief valve to tank, the wheel turned one revolution clockwise and back at constant speed,
//! for every (relief pressure × speed) of the matrix (paper Table 1).

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::components::pressure_valve::PressureValve;
use crate::error::SimError;
use crate::model::{Model, read_toml};
use crate::profile::{Phase, Profile};
use crate::solver::{SolverSettings, SolverStats, integrate};
use crate::system::{RigLoad, System, idx};
use crate::units::{Kind, Quantity, si_in};

/// Lowest relief cracking pressure of a rig run (Pa): below it the rig has no load to speak
/// of, and at 0 the relief valves never close.
pub const RELIEF_MIN_PA: f64 = 1e5;
/// Highest relief cracking pressure of a rig run (Pa).
pub const RELIEF_MAX_PA: f64 = 400e5;
/// Slowest wheel speed of a rig run (rad/s, 0.0095 rpm).
pub const SPEED_MIN: f64 = 1e-3;
/// Fastest wheel speed of a rig run (rad/s, 477 rpm).
pub const SPEED_MAX: f64 = 50.0;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRig {
    description: Option<String>,
    model: String,
    relief_pressures: Vec<Quantity>,
    speeds: Vec<Quantity>,
    travel: Quantity,
    hold: Quantity,
    blend: Quantity,
    relief: RawRelief,
    solver: RawSolver,
    output: RawOutput,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRelief {
    gain: Quantity,
    width: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    rtol: f64,
    atol_factor: f64,
    max_steps: usize,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    interval: Quantity,
}

/// A loaded rig run file.
#[derive(Debug, Clone)]
pub struct Rig {
    /// Run file.
    pub path: PathBuf,
    /// Free text.
    pub description: String,
    /// The model.
    pub model: Model,
    /// Relief cracking pressures (Pa).
    pub relief_pressures: Vec<f64>,
    /// Wheel speeds (rad/s).
    pub speeds: Vec<f64>,
    /// Wheel travel each way (rad).
    pub travel: f64,
    /// Still time before, between and after the strokes (s).
    pub hold: f64,
    /// Acceleration blend at each end of a stroke (s).
    pub blend: f64,
    /// Relief flow gain (m³/(s·Pa)).
    pub relief_gain: f64,
    /// Relief smoothing width (Pa).
    pub relief_width: f64,
    /// Solver settings.
    pub solver: SolverSettings,
    /// Output sampling interval in wheel angle (rad).
    pub interval: f64,
}

/// One condition of the matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Case {
    /// Relief cracking pressure (Pa).
    pub relief: f64,
    /// Wheel speed (rad/s).
    pub speed: f64,
}

/// Result of one rig run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The condition.
    pub case: Case,
    /// Mean driver torque while turning clockwise, as a magnitude (N·m).
    pub torque_cw: f64,
    /// Mean driver torque while turning anticlockwise (N·m).
    pub torque_ccw: f64,
    /// Mean supply flow into P during the strokes (m³/s).
    pub mean_supply_flow: f64,
    /// Peak pressures (Pa) of P, LS, L, R.
    pub peak: [f64; 4],
    /// Volume through the orbit sets per wheel revolution while turning clockwise at constant
    /// speed (m³).
    pub displacement_per_rev: f64,
    /// Volume balance residual over the run / supplied volume.
    pub balance_error: f64,
    /// The same residual over the volume through the orbit sets in both strokes.
    pub balance_error_throughput: f64,
    /// Solver work.
    pub stats: SolverStats,
    /// Sampled times (s).
    pub times: Vec<f64>,
    /// State at each sample.
    pub states: Vec<Vec<f64>>,
    /// The system (for diagnostics of the samples).
    pub system: System,
}

impl Rig {
    /// Load a run file and its model.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawRig = read_toml(path)?;
        let f = path;
        let model_path = path.parent().unwrap_or(Path::new(".")).join(&raw.model);
        let model = Model::load(&model_path)?;
        let relief_pressures = raw
            .relief_pressures
            .iter()
            .enumerate()
            .map(|(k, q)| {
                si_in(
                    q,
                    Kind::Pressure,
                    f,
                    &format!("relief_pressures[{k}]"),
                    RELIEF_MIN_PA,
                    RELIEF_MAX_PA,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (k, &p) in relief_pressures.iter().enumerate() {
            model.check_rig_relief(p).map_err(|m| {
                SimError::value(
                    f,
                    &format!("relief_pressures[{k}]"),
                    format!("{m}; lower it or raise supply.max_pressure"),
                )
            })?;
        }
        let speeds = raw
            .speeds
            .iter()
            .enumerate()
            .map(|(k, q)| {
                si_in(
                    q,
                    Kind::AngularSpeed,
                    f,
                    &format!("speeds[{k}]"),
                    SPEED_MIN,
                    SPEED_MAX,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        for (key, values) in [("relief_pressures", &relief_pressures), ("speeds", &speeds)] {
            if values.is_empty() {
                return Err(SimError::value(
                    f,
                    key,
                    "the matrix needs at least one pressure and one speed",
                ));
            }
            // a repeated condition would run twice and write its time series twice
            if let Some((k, j)) = first_repeat(values) {
                return Err(SimError::value(
                    f,
                    &format!("{key}[{k}]"),
                    format!("repeats {key}[{j}]; give each condition once"),
                ));
            }
        }
        if !(raw.solver.rtol > 0.0 && raw.solver.rtol < 0.1) {
            return Err(SimError::value(f, "solver.rtol", "must be in (0, 0.1)"));
        }
        if raw.solver.atol_factor.is_nan() || raw.solver.atol_factor <= 0.0 {
            return Err(SimError::value(f, "solver.atol_factor", "must be positive"));
        }
        if raw.solver.max_steps == 0 {
            return Err(SimError::value(f, "solver.max_steps", "must be positive"));
        }
        let blend = si_in(&raw.blend, Kind::Time, f, "blend", 1e-4, 10.0)?;
        let travel = si_in(&raw.travel, Kind::Angle, f, "travel", 1e-2, 10.0 * TAU)?;
        if let Some(s) = speeds.iter().find(|s| travel / **s <= blend) {
            return Err(SimError::value(
                f,
                "blend",
                format!("longer than a stroke at {:.3} rpm", s * 60.0 / TAU),
            ));
        }
        Ok(Self {
            path: path.to_path_buf(),
            description: raw.description.unwrap_or_default(),
            model,
            relief_pressures,
            speeds,
            travel,
            hold: si_in(&raw.hold, Kind::Time, f, "hold", 0.0, 100.0)?,
            blend,
            relief_gain: si_in(
                &raw.relief.gain,
                Kind::FlowGain,
                f,
                "relief.gain",
                1e-12,
                1e-6,
            )?,
            relief_width: si_in(
                &raw.relief.width,
                Kind::Pressure,
                f,
                "relief.width",
                10.0,
                5e5,
            )?,
            solver: SolverSettings {
                rtol: raw.solver.rtol,
                atol_factor: raw.solver.atol_factor,
                max_steps: raw.solver.max_steps,
                ..Default::default()
            },
            interval: si_in(
                &raw.output.interval,
                Kind::Angle,
                f,
                "output.interval",
                1e-5,
                0.5,
            )?,
        })
    }

    /// Every (relief, speed) of the matrix, relief-major.
    pub fn cases(&self) -> Vec<Case> {
        self.relief_pressures
            .iter()
            .flat_map(|&relief| self.speeds.iter().map(move |&speed| Case { relief, speed }))
            .collect()
    }

    /// The assembled system for one case, with `model` (the rig's, or a modified copy).
    pub fn system(&self, model: &Model, case: Case) -> Result<System, SimError> {
        let valve = |cracking| PressureValve {
            cracking,
            gain: self.relief_gain,
            width: self.relief_width,
        };
        let load = RigLoad {
            relief_l: valve(case.relief),
            relief_r: valve(case.relief),
        };
        let profile = Profile::rig(case.speed, self.travel, self.hold, self.blend);
        System::new(model.clone(), load, profile)
    }

    /// Run one case with the rig's model.
    pub fn run(&self, case: Case) -> Result<RunResult, SimError> {
        self.run_with(&self.model, case, &self.solver)
    }

    /// Run one case with a given model and solver settings.
    pub fn run_with(
        &self,
        model: &Model,
        case: Case,
        settings: &SolverSettings,
    ) -> Result<RunResult, SimError> {
        let system = self.system(model, case)?;
        run_system(system, self.interval, settings)
    }
}

/// The first `(k, j)`, `j < k`, with `values[k]` equal to `values[j]` to a relative 1e-9 (the
/// same quantity written in two units, e.g. "50 bar" and "5 MPa").
fn first_repeat(values: &[f64]) -> Option<(usize, usize)> {
    values.iter().enumerate().find_map(|(k, v)| {
        values[..k]
            .iter()
            .position(|w| (v - w).abs() <= 1e-9 * v.abs().max(w.abs()))
            .map(|j| (k, j))
    })
}

/// Integrate a rig system and evaluate the run.
pub fn run_system(
    system: System,
    interval: f64,
    settings: &SolverSettings,
) -> Result<RunResult, SimError> {
    let profile = &system.profile;
    let t_end = profile.duration();
    let dt = interval / profile.speed;
    let n = (t_end / dt).ceil() as usize;
    let mut times: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    times.push(t_end);
    let x0 = system.initial_state();
    let (states, stats) = integrate(&system, &x0, &profile.breakpoints(), &times, settings)?;

    let mut sums = [(0.0, 0usize); 2];
    let mut q_sum = (0.0, 0usize);
    let mut peak = [f64::NEG_INFINITY; 4];
    for (t, x) in times.iter().zip(&states) {
        let d = system.diagnostics(x, *t);
        for (k, win) in [profile.averaging_window(0), profile.averaging_window(1)]
            .iter()
            .enumerate()
        {
            if *t >= win.0 && *t <= win.1 {
                sums[k].0 += d.driver_torque;
                sums[k].1 += 1;
            }
        }
        if matches!(profile.phase(*t), Phase::Clockwise | Phase::Anticlockwise) {
            q_sum.0 += d.q_supply;
            q_sum.1 += 1;
        }
        for (k, node) in [0usize, 1, 4, 5].iter().enumerate() {
            peak[k] = peak[k].max(x[idx::PRESSURES + node]);
        }
    }
    let mean = |(s, c): (f64, usize)| if c > 0 { s / c as f64 } else { f64::NAN };
    // displacement: orbit OUT-port volume per wheel revolution while turning at constant
    // speed (the averaging window of the clockwise stroke), free of the valve's dead band at
    // the start and end of a stroke
    let win = profile.averaging_window(0);
    let k0 = times.iter().position(|t| *t >= win.0).unwrap_or(0);
    let k1 = times
        .iter()
        .rposition(|t| *t <= win.1)
        .unwrap_or(times.len() - 1);
    let turned = (states[k1][idx::COLUMN_ANGLE] - states[k0][idx::COLUMN_ANGLE]).abs();
    let displaced = states[k1][system.q_orbit_out] - states[k0][system.q_orbit_out];
    let displacement_per_rev = if turned > 0.0 {
        displaced.abs() / turned * TAU
    } else {
        f64::NAN
    };
    // volume balance over the whole run
    let x1 = states.last().unwrap();
    let supplied = system.model.supply.flow * t_end;
    let stored_nodes = system.node_storage(&x0[idx::PRESSURES..], &x1[idx::PRESSURES..]);
    let out = x1[system.q_tank]
        + x1[system.q_chamber_compression]
        + x1[system.q_chamber_volume]
        + stored_nodes;
    let residual = supplied - out;
    // volume through the unit over both strokes
    let throughput = 2.0 * displacement_per_rev * profile.travel / TAU;
    Ok(RunResult {
        case: Case {
            relief: match &system.load {
                crate::system::Load::Rig(rig) => rig.relief_l.cracking,
                crate::system::Load::Tractor(_) => f64::NAN,
            },
            speed: profile.speed,
        },
        torque_cw: -mean(sums[0]),
        torque_ccw: mean(sums[1]),
        mean_supply_flow: mean(q_sum),
        peak,
        displacement_per_rev,
        balance_error: residual / supplied,
        balance_error_throughput: residual / throughput,
        stats,
        times,
        states,
        system,
    })
}

impl crate::solver::OdeProblem for System {
    fn len(&self) -> usize {
        self.n
    }
    fn rhs(&self, x: &[f64], t: f64, dx: &mut [f64]) {
        self.rhs_f64(x, t, dx)
    }
    fn jac_mul(&self, x: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        System::jac_mul(self, x, t, v, jv)
    }
    fn jacobian(&self, x: &[f64], t: f64, jac: &mut [f64]) -> bool {
        System::jacobian(self, x, t, jac);
        true
    }
    fn nominal(&self) -> Vec<f64> {
        let mut s = vec![1e6; self.n];
        s[idx::COLUMN_ANGLE] = 1.0;
        s[idx::COLUMN_SPEED] = 1.0;
        s[idx::PID_INTEGRAL] = 1e-2;
        s[idx::SLEEVE_ANGLE] = 1.0;
        s[idx::SLEEVE_SPEED] = 1.0;
        for q in [
            self.q_tank,
            self.q_chamber_compression,
            self.q_orbit_out,
            self.q_chamber_volume,
        ] {
            s[q] = 1e-4;
        }
        s
    }
    fn to_solver(&self, t: f64, x: &[f64], y: &mut [f64]) {
        System::to_solver(self, t, x, y)
    }
    fn to_physical(&self, t: f64, y: &[f64], x: &mut [f64]) {
        System::to_physical(self, t, y, x)
    }
    fn solver_rhs(&self, y: &[f64], t: f64, dy: &mut [f64]) {
        System::solver_rhs(self, y, t, dy)
    }
    fn solver_jacobian(&self, y: &[f64], t: f64, jac: &mut [f64]) -> bool {
        System::solver_jacobian(self, y, t, jac);
        true
    }
    fn solver_jac_mul(&self, y: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        System::solver_jac_mul(self, y, t, v, jv)
    }
    fn solver_nominal(&self) -> Vec<f64> {
        System::solver_nominal(self)
    }
    fn describe(&self, x: &[f64]) -> String {
        self.state_names()
            .iter()
            .zip(x)
            .map(|(n, v)| format!("{n}={v:.6e}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

//! One manoeuvre on the tractor, end to end: the system of [`System::tractor`] integrated over
//! the manoeuvre, sampled into named columns (units in the names), the loop metrics of driver
//! torque against steering-wheel angle, the volume and energy balances, and the outputs
//! (`timeseries.csv`, `summary.json`, plots) written so that a failure leaves nothing behind.
//!
//! Balances (over the whole run, from the quadratures of [`crate::system::tq`] and the states):
//! - volume: pump delivery = net flow into tank, plus orbit chamber compression and volume
//!   change, plus oil taken by the cylinders, plus storage in L and R (integrated: their
//!   volume moves), plus storage in the fixed nodes and the pump line (from the end pressures,
//!   Simpson); relative to the larger of the pump delivery and the oil moved through the
//!   cylinders;
//! - energy: pump and driver work = orifice losses, orbit losses, friction, elastic work
//!   (spring, pin, end stops), work on the tyres, compression, energy into tank and ΔKE
//!   (column, sleeve, linkage, from the end states); relative to pump and driver work.

// the summary's field names are its JSON keys and carry their units as people write them
// (`torque_Nm`, `pump_J`)
#![allow(non_snake_case)]

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::components::hydraulic_volume::HydraulicVolume;
use crate::error::SimError;
use crate::model::{Model, NODES, TANK};
use crate::solver::{SolverSettings, SolverStats, integrate};
use crate::system::{System, idx, tq};
use crate::vehicle::config::TractorConfig;
use crate::vehicle::load::lidx;
use crate::vehicle::loop_metrics::{LoopMetrics, loop_metrics, normalised};
use crate::vehicle::manoeuvre::Manoeuvre;

/// Hysteresis of the reversal detection, fraction of the peak-to-peak angle.
const HYSTERESIS: f64 = 0.02;
/// Window of the torque step at a reversal, fraction of the peak-to-peak angle.
const STEP_WINDOW: f64 = 0.01;
/// Start-up left out of the loop metrics when the command moves at t = 0 (s): the driver's PID
/// catches a wheel that must start at full speed (the paper's pure sine), a torque spike of
/// ≈4 N·m that has decayed within 0.05 s with the shipped model.
const START_TRANSIENT: f64 = 0.1;

/// How a manoeuvre is integrated and sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Solver settings.
    pub solver: SolverSettings,
    /// Output sampling interval (s).
    pub sample_interval: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        // rtol 3e-4: on the sine manoeuvre the torque is within 0.03 % and the loop area within
        // 0.01 % of rtol 1e-5, and the symmetry error within 1e-4 of it (rtol 1e-3 moved it
        // from 2.5 % to 4.6 % of the peak); docs/vehicle.md "Solver settings"
        Self {
            solver: SolverSettings {
                rtol: 3e-4,
                atol_factor: 1.0,
                max_steps: 400_000,
                first_step: 1e-6,
            },
            sample_interval: 5e-3,
        }
    }
}

/// One reversal in the summary (degrees and N·m).
#[derive(Debug, Clone, Serialize)]
pub struct ReversalSummary {
    /// Time of the extreme (s).
    pub time_s: f64,
    /// Steering-wheel angle at the extreme (deg).
    pub angle_deg: f64,
    /// Torque after minus before the reversal (N·m).
    pub torque_step_Nm: f64,
    /// Angle where the torque changes sign after the reversal (deg), if it does.
    pub sign_change_angle_deg: Option<f64>,
    /// Travel from the extreme to the sign change (deg).
    pub sign_change_travel_deg: Option<f64>,
    /// Fall of the torque from its peak on the branch to the extreme (N·m).
    pub fall_from_peak_Nm: f64,
}

/// Volume balance over the run (m³).
#[derive(Debug, Clone, Serialize)]
pub struct VolumeBalance {
    /// Pump delivery.
    pub pump_m3: f64,
    /// Net flow into tank (negative: the check valves drew from tank).
    pub tank_m3: f64,
    /// Oil taken by the cylinder chambers.
    pub cylinders_m3: f64,
    /// Orbit chambers: compression and volume change.
    pub orbit_chambers_m3: f64,
    /// Stored by compression in the nodes and the pump line.
    pub compression_m3: f64,
    /// Oil moved through the cylinders, ∫ (|dV_L/dt| + |dV_R/dt|)/2.
    pub cylinder_throughput_m3: f64,
    /// pump − (tank + cylinders + orbit chambers + compression).
    pub residual_m3: f64,
    /// residual / max(pump, cylinder throughput).
    pub relative_error: f64,
}

/// Energy balance over the run (J).
#[derive(Debug, Clone, Serialize)]
pub struct EnergyBalance {
    /// Hydraulic energy delivered by the pump.
    pub pump_J: f64,
    /// Work of the driver on the steering wheel.
    pub driver_J: f64,
    /// Orifice losses outside the orbit sets.
    pub orifice_loss_J: f64,
    /// Orbit commutation losses and chamber compression.
    pub orbit_loss_J: f64,
    /// Friction: column, sleeve, spool–sleeve, king pins.
    pub friction_loss_J: f64,
    /// Into the leaf spring, the pin stop and the end stops.
    pub elastic_J: f64,
    /// Work on the tyres (against the aligning moments).
    pub tyre_J: f64,
    /// Compression energy of the nodes and the pump line.
    pub compression_J: f64,
    /// Carried into tank at the tank pressure.
    pub tank_J: f64,
    /// Change of kinetic energy of column, sleeve and linkage.
    pub kinetic_change_J: f64,
    /// (pump + driver) − everything else.
    pub residual_J: f64,
    /// residual / (pump + driver).
    pub relative_error: f64,
}

/// Emergency steering: the torque against the pressure, over the second half of the first
/// stroke at constant wheel speed (the first half builds the pressure).
#[derive(Debug, Clone, Serialize)]
pub struct EmergencySummary {
    /// Displacement of the set not behind the shift valve (cm³/rev).
    pub displacement_cm3_per_rev: f64,
    /// Mean |p_L − p_R| (bar).
    pub cylinder_dp_bar: f64,
    /// Mean |p_LG − p_RG| across the orbit sets (bar): the cylinder Δp plus the suction
    /// through the check valve and the valve passages.
    pub orbit_dp_bar: f64,
    /// Mean |driver torque| (N·m).
    pub torque_Nm: f64,
    /// Δp_cylinder · V / (2π) (N·m).
    pub ideal_torque_cylinder_Nm: f64,
    /// Δp_orbit · V / (2π) (N·m).
    pub ideal_torque_orbit_Nm: f64,
    /// torque / (Δp_orbit · V / (2π)) − 1: friction of column, sleeve and orbit.
    pub relative_difference: f64,
    /// Largest shift-valve connected fraction over the window (0 = large set isolated).
    pub max_shift_connected: f64,
    /// Largest |valve angle| over the window (deg): at the pin stop the spool drives the
    /// sleeve.
    pub valve_angle_deg: f64,
}

/// Solver work and speed.
#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand sides.
    pub rhs_evaluations: usize,
    /// Jacobians.
    pub jacobian_evaluations: usize,
    /// LU factorisations.
    pub factorisations: usize,
    /// Rejected steps.
    pub error_test_failures: usize,
    /// Relative tolerance.
    pub rtol: f64,
    /// Number of states.
    pub states: usize,
}

/// How far from the end stops (wheel angle, deg) a sample must be to count as clear of the
/// locks in `loop.svg`'s second panel: the stops' smooth onset is 0.1° wide (end_stop.rs).
const LOCK_CLEARANCE_DEG: f64 = 0.5;

/// Summary of one manoeuvre (serialised to `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Manoeuvre file.
    pub manoeuvre: PathBuf,
    /// Tractor file.
    pub tractor: PathBuf,
    /// Steering-unit model file.
    pub model: PathBuf,
    /// Manoeuvre description.
    pub description: String,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Forward speed (km/h).
    pub speed_km_h: f64,
    /// Supply off (emergency).
    pub supply_off: bool,
    /// Largest driver torque (N·m).
    pub peak_torque_positive_Nm: f64,
    /// Most negative driver torque (N·m).
    pub peak_torque_negative_Nm: f64,
    /// Loop area, mean over complete cycles (J per cycle).
    pub loop_area_J_per_cycle: f64,
    /// Loop area of each complete cycle (J).
    pub cycle_areas_J: Vec<f64>,
    /// Reversals of the steering wheel.
    pub reversals: Vec<ReversalSummary>,
    /// Point-symmetry error of the last rising and falling branches (fraction of peak |T|).
    pub symmetry_error: Option<f64>,
    /// Start of the window the loop metrics above are taken over (s): the start-up transient
    /// of a command that moves at t = 0 is left out (0 otherwise).
    pub loop_metrics_from_s: f64,
    /// How each orbit set was modelled (set name, "chambers" or "mean-value").
    pub orbit_models: Vec<(String, String)>,
    /// Peak |torque| / baseline peak, if a baseline was given to [`write_outputs`].
    pub normalised_peak: Option<f64>,
    /// Largest |wheel angle| of the left and right wheels (deg).
    pub max_wheel_angle_deg: [f64; 2],
    /// Wheel angle of the end stops (deg).
    pub lock_angle_deg: f64,
    /// Largest |lateral acceleration| (m/s²).
    pub max_lateral_accel_m_s2: f64,
    /// Largest pump-line pressure (bar).
    pub max_pump_pressure_bar: f64,
    /// Volume balance.
    pub volume_balance: VolumeBalance,
    /// Energy balance.
    pub energy_balance: EnergyBalance,
    /// Emergency steering figures (supply off).
    pub emergency: Option<EmergencySummary>,
    /// Solver work.
    pub solver: SolverSummary,
    /// Wall time of the integration (s).
    pub wall_time_s: f64,
    /// Simulated time / wall time.
    pub real_time_factor: f64,
}

/// The result of one manoeuvre.
#[derive(Debug, Clone)]
pub struct TractorRun {
    /// Column names with units ("time_s", "sw_angle_deg", "sw_torque_Nm", …).
    pub columns: Vec<String>,
    /// Column-major samples, in the order of `columns`.
    pub series: Vec<Vec<f64>>,
    /// Loop metrics of driver torque against steering-wheel angle (SI: rad, N·m), leaving out
    /// the first 0.1 s when the command already moves at t = 0 (the driver's start-up spike).
    pub metrics: LoopMetrics,
    /// Summary.
    pub summary: RunSummary,
}

impl TractorRun {
    /// The column called `name`, if any.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|k| self.series[k].as_slice())
    }
}

/// Run `manoeuvre` with the steering unit `model` on the tractor `tractor` (its load, with the
/// orifice law and oil of `model`), with the default [`RunOptions`].
pub fn run_manoeuvre(
    model: &Model,
    tractor: &TractorConfig,
    manoeuvre: &Manoeuvre,
) -> Result<TractorRun, SimError> {
    run_manoeuvre_with(model, tractor, manoeuvre, &RunOptions::default())
}

/// [`run_manoeuvre`] with chosen solver settings and sampling.
pub fn run_manoeuvre_with(
    model: &Model,
    tractor: &TractorConfig,
    manoeuvre: &Manoeuvre,
    options: &RunOptions,
) -> Result<TractorRun, SimError> {
    let system = System::tractor(
        model.clone(),
        tractor.tractor_load(model),
        manoeuvre.clone(),
    )?;
    let t_end = system.duration();
    let dt = options.sample_interval.min(t_end / 10.0);
    let n = (t_end / dt).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| (k as f64 * dt).min(t_end)).collect();
    let x0 = system.initial_state();
    let t0 = Instant::now();
    let (states, stats) = integrate(&system, &x0, &system.breakpoints(), &times, &options.solver)?;
    let wall = t0.elapsed().as_secs_f64();
    let (columns, series) = sample_columns(&system, &times, &states);
    let col = |name: &str| {
        let k = columns.iter().position(|c| c == name).expect("column");
        &series[k]
    };
    let angle: Vec<f64> = col("sw_angle_deg").iter().map(|d| d.to_radians()).collect();
    let torque = col("sw_torque_Nm").clone();
    let skip = if system.command(0.0).1 != 0.0 {
        times.partition_point(|t| *t < START_TRANSIENT.min(0.5 * t_end))
    } else {
        0
    };
    let mut metrics = loop_metrics(
        &times[skip..],
        &angle[skip..],
        &torque[skip..],
        HYSTERESIS,
        STEP_WINDOW,
    );
    for r in &mut metrics.reversals {
        r.index += skip;
    }
    let max_abs = |name: &str| col(name).iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let emergency = manoeuvre
        .supply_off
        .then(|| emergency_summary(&system, &columns, &series));
    let summary = RunSummary {
        manoeuvre: manoeuvre.path.clone(),
        tractor: tractor.path.clone(),
        model: model.path.clone(),
        description: manoeuvre.description.clone(),
        duration_s: t_end,
        speed_km_h: crate::units::km_h(manoeuvre.speed),
        supply_off: manoeuvre.supply_off,
        peak_torque_positive_Nm: metrics.peak_positive,
        peak_torque_negative_Nm: metrics.peak_negative,
        loop_area_J_per_cycle: metrics.area_per_cycle,
        cycle_areas_J: metrics.cycle_areas.clone(),
        reversals: metrics
            .reversals
            .iter()
            .map(|r| ReversalSummary {
                time_s: r.time,
                angle_deg: r.angle.to_degrees(),
                torque_step_Nm: r.torque_step,
                sign_change_angle_deg: r.sign_change_angle.map(f64::to_degrees),
                sign_change_travel_deg: r.sign_change_travel.map(f64::to_degrees),
                fall_from_peak_Nm: r.fall_from_peak,
            })
            .collect(),
        symmetry_error: metrics.symmetry_error,
        loop_metrics_from_s: times[skip],
        orbit_models: model
            .orbits
            .iter()
            .map(|o| (o.name.clone(), o.model.name().to_string()))
            .collect(),
        normalised_peak: None,
        max_wheel_angle_deg: [max_abs("wheel_left_deg"), max_abs("wheel_right_deg")],
        lock_angle_deg: tractor.load.end_stop.max_angle.to_degrees(),
        max_lateral_accel_m_s2: max_abs("lateral_accel_m_s2"),
        max_pump_pressure_bar: col("p_pump_bar").iter().cloned().fold(f64::MIN, f64::max),
        volume_balance: volume_balance(&system, &x0, states.last().unwrap()),
        energy_balance: energy_balance(&system, &x0, states.last().unwrap()),
        emergency,
        solver: solver_summary(&stats, options, system.n),
        wall_time_s: wall,
        real_time_factor: t_end / wall.max(1e-12),
    };
    Ok(TractorRun {
        columns,
        series,
        metrics,
        summary,
    })
}

fn solver_summary(stats: &SolverStats, options: &RunOptions, n: usize) -> SolverSummary {
    SolverSummary {
        steps: stats.steps,
        rhs_evaluations: stats.rhs_evaluations,
        jacobian_evaluations: stats.jacobian_evaluations,
        factorisations: stats.factorisations,
        error_test_failures: stats.error_test_failures,
        rtol: options.solver.rtol,
        states: n,
    }
}

/// The named columns at every sample.
fn sample_columns(
    system: &System,
    times: &[f64],
    states: &[Vec<f64>],
) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut names: Vec<String> = [
        "time_s",
        "sw_angle_deg",
        "sw_command_deg",
        "sw_torque_Nm",
        "valve_angle_deg",
        "sleeve_angle_deg",
        "cyl1_x_mm",
        "cyl2_x_mm",
        "wheel_left_deg",
        "wheel_right_deg",
        "wheel_mean_deg",
        "wheel_left_rate_deg_s",
        "yaw_rate_deg_s",
        "lateral_accel_m_s2",
        "side_slip_deg",
        "aligning_moment_left_Nm",
        "aligning_moment_right_Nm",
        "aligning_moment_Nm",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.extend(NODES.iter().map(|n| format!("p_{n}_bar")));
    names.extend(
        [
            "p_pump_bar",
            "cyl_dp_bar",
            "q_pump_l_min",
            "q_cf_l_min",
            "q_into_P_l_min",
            "pump_fraction",
            "priority_spool",
            "shift_connected",
            "V_L_cm3",
            "V_R_cm3",
            "V_orbit_out_cm3",
            "V_pump_cm3",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    let ls = system.load_start;
    let l_min = 6e4;
    let mut series = vec![Vec::with_capacity(times.len()); names.len()];
    for (t, x) in times.iter().zip(states) {
        let d = system.diagnostics(x, *t);
        let fl = system.tractor_flows(x).expect("tractor system");
        let p = &x[idx::PRESSURES..idx::PRESSURES + TANK];
        let mut row = vec![
            *t,
            x[idx::COLUMN_ANGLE].to_degrees(),
            system.command(*t).0.to_degrees(),
            d.driver_torque,
            d.valve_angle.to_degrees(),
            x[idx::SLEEVE_ANGLE].to_degrees(),
            fl.cylinder_position[0] * 1e3,
            fl.cylinder_position[1] * 1e3,
            x[ls + lidx::WHEEL_ANGLE].to_degrees(),
            fl.delta_right.to_degrees(),
            fl.delta_mean.to_degrees(),
            x[ls + lidx::WHEEL_RATE].to_degrees(),
            x[ls + lidx::YAW_RATE].to_degrees(),
            fl.lateral_accel,
            x[ls + lidx::SIDE_SLIP].to_degrees(),
            fl.aligning_moment[0],
            fl.aligning_moment[1],
            fl.aligning_moment[0] + fl.aligning_moment[1],
        ];
        row.extend(p.iter().map(|v| v / 1e5));
        row.extend([
            x[ls + lidx::PUMP_LINE_PRESSURE] / 1e5,
            (p[4] - p[5]) / 1e5,
            fl.q_pump * l_min,
            fl.q_cf * l_min,
            fl.q_into_p * l_min,
            x[ls + lidx::PUMP_FRACTION],
            x[ls + lidx::PRIORITY_SPOOL],
            d.shift,
            fl.l_volume * 1e6,
            fl.r_volume * 1e6,
            x[system.q_orbit_out] * 1e6,
            x[system.tractor_quadratures + tq::PUMP_VOLUME] * 1e6,
        ]);
        for (s, v) in series.iter_mut().zip(row) {
            s.push(v);
        }
    }
    (names, series)
}

/// ∫ C(p) dp from `a` to `b` by Simpson's rule (200 panels).
fn stored(
    fluid: &crate::components::hydraulic_volume::Fluid,
    v: &HydraulicVolume,
    a: f64,
    b: f64,
) -> f64 {
    let n = 200;
    let h = (b - a) / n as f64;
    let f = |p: f64| v.capacitance(fluid, p);
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

fn volume_balance(system: &System, x0: &[f64], x1: &[f64]) -> VolumeBalance {
    let m = &system.model;
    let tr = system.tractor_setup().expect("tractor system");
    let e = system.tractor_quadratures;
    let mut compression = x1[e + tq::LR_STORAGE];
    for k in [0usize, 1, 2, 3, 6, 7] {
        let mut v = m.volumes[k];
        if k == 1 {
            v.volume += tr.load.lines.ls_line_volume;
        }
        let (a, b) = (x0[idx::PRESSURES + k], x1[idx::PRESSURES + k]);
        compression += stored(&m.fluid, &v, a, b);
    }
    let pl = system.load_start + lidx::PUMP_LINE_PRESSURE;
    compression += stored(&m.fluid, &tr.load.lines.pump_line, x0[pl], x1[pl]);
    let pump = x1[e + tq::PUMP_VOLUME];
    let tank = x1[system.q_tank];
    let cylinders = x1[e + tq::CYLINDER_VOLUME];
    let orbit = x1[system.q_chamber_compression] + x1[system.q_chamber_volume];
    let throughput = x1[e + tq::CYLINDER_THROUGHPUT];
    let residual = pump - (tank + cylinders + orbit + compression);
    VolumeBalance {
        pump_m3: pump,
        tank_m3: tank,
        cylinders_m3: cylinders,
        orbit_chambers_m3: orbit,
        compression_m3: compression,
        cylinder_throughput_m3: throughput,
        residual_m3: residual,
        relative_error: residual / pump.max(throughput).max(1e-12),
    }
}

/// Energy balance of a tractor run from its first to its last state: supply and driver work
/// against losses, stored energy and work on the tyres (the quadratures of [`tq`]).
pub fn energy_balance(system: &System, x0: &[f64], x1: &[f64]) -> EnergyBalance {
    let e = system.tractor_quadratures;
    let g = |k: usize| x1[e + k];
    let kinetic = system.kinetic_energy(x1) - system.kinetic_energy(x0);
    let input = g(tq::PUMP_ENERGY) + g(tq::DRIVER_ENERGY);
    let out = g(tq::ORIFICE_LOSS)
        + g(tq::ORBIT_LOSS)
        + g(tq::FRICTION_LOSS)
        + g(tq::ELASTIC_WORK)
        + g(tq::TYRE_WORK)
        + g(tq::COMPRESSION_ENERGY)
        + g(tq::TANK_ENERGY)
        + kinetic;
    let residual = input - out;
    EnergyBalance {
        pump_J: g(tq::PUMP_ENERGY),
        driver_J: g(tq::DRIVER_ENERGY),
        orifice_loss_J: g(tq::ORIFICE_LOSS),
        orbit_loss_J: g(tq::ORBIT_LOSS),
        friction_loss_J: g(tq::FRICTION_LOSS),
        elastic_J: g(tq::ELASTIC_WORK),
        tyre_J: g(tq::TYRE_WORK),
        compression_J: g(tq::COMPRESSION_ENERGY),
        tank_J: g(tq::TANK_ENERGY),
        kinetic_change_J: kinetic,
        residual_J: residual,
        relative_error: residual / input.abs().max(1e-12),
    }
}

/// Emergency figures over the samples where the wheel turns at constant speed in its first
/// stroke (command rate within 1 % of its largest magnitude), second half.
fn emergency_summary(system: &System, columns: &[String], series: &[Vec<f64>]) -> EmergencySummary {
    let col = |name: &str| &series[columns.iter().position(|c| c == name).unwrap()];
    let t = col("time_s");
    let rates: Vec<f64> = t.iter().map(|t| system.command(*t).1).collect();
    let peak = rates.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let first = rates
        .iter()
        .position(|r| r.abs() >= 0.99 * peak)
        .unwrap_or(0);
    let sign = rates[first].signum();
    let last = (first..rates.len())
        .find(|&k| rates[k] * sign < 0.99 * peak)
        .unwrap_or(rates.len());
    let window: Vec<usize> = ((first + last) / 2..last).collect();
    let displacement: f64 = system
        .model
        .orbits
        .iter()
        .filter(|o| !o.behind_shift_valve)
        .map(|o| o.motor.table.displacement())
        .sum();
    let nw = window.len().max(1) as f64;
    let mean = |f: &dyn Fn(usize) -> f64| window.iter().map(|&k| f(k)).sum::<f64>() / nw;
    let (torque, dp, lg, rg) = (
        col("sw_torque_Nm"),
        col("cyl_dp_bar"),
        col("p_LG_bar"),
        col("p_RG_bar"),
    );
    let cylinder_dp = mean(&|k| dp[k].abs());
    let orbit_dp = mean(&|k| (lg[k] - rg[k]).abs());
    let torque_mean = mean(&|k| torque[k].abs());
    let per_bar = 1e5 * displacement / TAU;
    let max_over = |c: &[f64]| window.iter().map(|&k| c[k].abs()).fold(0.0, f64::max);
    EmergencySummary {
        displacement_cm3_per_rev: displacement * 1e6,
        cylinder_dp_bar: cylinder_dp,
        orbit_dp_bar: orbit_dp,
        torque_Nm: torque_mean,
        ideal_torque_cylinder_Nm: cylinder_dp * per_bar,
        ideal_torque_orbit_Nm: orbit_dp * per_bar,
        relative_difference: torque_mean / (orbit_dp * per_bar) - 1.0,
        max_shift_connected: max_over(col("shift_connected")),
        valve_angle_deg: max_over(col("valve_angle_deg")),
    }
}

/// Write `timeseries.csv`, `summary.json` and the plots into `out`. Everything is made in a
/// temporary folder beside `out` and moved in only when all of it succeeded. With
/// `baseline_peak` (N·m) the loop is also drawn normalised by it (paper Fig. 12).
pub fn write_outputs(
    run: &TractorRun,
    out: &Path,
    baseline_peak: Option<f64>,
) -> Result<(), SimError> {
    let err = |path: &Path, m: String| SimError::Output {
        path: path.to_path_buf(),
        message: m,
    };
    if let Some(b) = baseline_peak
        && !(b.is_finite() && b > 0.0)
    {
        return Err(err(
            out,
            format!("baseline peak must be a positive torque, got {b} N·m"),
        ));
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| err(parent, e.to_string()))?;
    let tmp = tempfile::tempdir_in(parent).map_err(|e| err(parent, e.to_string()))?;

    // CSV
    let mut csv = run.columns.join(",");
    csv.push('\n');
    let rows = run.series.first().map_or(0, |s| s.len());
    for i in 0..rows {
        let row: Vec<String> = run.series.iter().map(|s| format!("{:.6e}", s[i])).collect();
        csv.push_str(&row.join(","));
        csv.push('\n');
    }
    std::fs::write(tmp.path().join("timeseries.csv"), csv)
        .map_err(|e| err(&tmp.path().join("timeseries.csv"), e.to_string()))?;

    // summary
    let mut summary = run.summary.clone();
    if let Some(b) = baseline_peak {
        summary.normalised_peak = Some(
            summary
                .peak_torque_positive_Nm
                .abs()
                .max(summary.peak_torque_negative_Nm.abs())
                / b,
        );
    }
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| err(&tmp.path().join("summary.json"), e.to_string()))?;
    std::fs::write(tmp.path().join("summary.json"), json + "\n")
        .map_err(|e| err(&tmp.path().join("summary.json"), e.to_string()))?;

    // plots
    let col = |n: &str| run.column(n).unwrap_or(&[]);
    let xy = |a: &[f64], b: &[f64]| -> Vec<(f64, f64)> {
        a.iter().cloned().zip(b.iter().cloned()).collect()
    };
    let (t, th, tq_, cmd) = (
        col("time_s"),
        col("sw_angle_deg"),
        col("sw_torque_Nm"),
        col("sw_command_deg"),
    );
    let plot_err = |p: &Path, e: hydrosteer_plot::PlotError| err(p, e.to_string());
    let time_panels = [
        hydrosteer_plot::Chart::new("Steering-wheel torque", "time (s)", "torque (N·m)")
            .line("driver torque", xy(t, tq_)),
        hydrosteer_plot::Chart::new("Steering-wheel angle", "time (s)", "angle (deg)")
            .line("angle", xy(t, th))
            .dashed_line("command", xy(t, cmd)),
        hydrosteer_plot::Chart::new("Wheel angles", "time (s)", "angle (deg)")
            .line("left", xy(t, col("wheel_left_deg")))
            .line("right", xy(t, col("wheel_right_deg"))),
        hydrosteer_plot::Chart::new("Pressures", "time (s)", "pressure (bar)")
            .line("P", xy(t, col("p_P_bar")))
            .line("LS", xy(t, col("p_LS_bar")))
            .line("L", xy(t, col("p_L_bar")))
            .line("R", xy(t, col("p_R_bar")))
            .line("pump", xy(t, col("p_pump_bar"))),
    ];
    let p = tmp.path().join("time.svg");
    hydrosteer_plot::write_panels(&p, &time_panels, 2).map_err(|e| plot_err(&p, e))?;
    // The loops from where the loop metrics start: a start-up kick (≈4 N·m when the command
    // moves at t = 0) would take most of the torque axis and is no part of the loop; the time
    // plots keep it.
    let from_s = run.summary.loop_metrics_from_s;
    let skip = t.partition_point(|x| *x < from_s);
    let (th_loop, tq_loop) = (&th[skip.min(th.len())..], &tq_[skip.min(tq_.len())..]);
    let after = if skip > 0 {
        format!(" (from {from_s} s: the start-up left out)")
    } else {
        String::new()
    };
    let p = tmp.path().join("loop.svg");
    let whole = hydrosteer_plot::Chart::new(
        format!("Torque–angle loop{after}"),
        "steering-wheel angle (deg, + anticlockwise)",
        "torque (N·m, + anticlockwise)",
    )
    .line("driver torque", xy(th_loop, tq_loop));
    // A run into the locks: the torque against the end stops (≈ 160 N·m) flattens the steering
    // itself (≈ 1 N·m) onto the axis, so a second panel shows the samples with both wheels
    // clear of the stops, broken where the wheels are at them.
    let clear_below = run.summary.lock_angle_deg - LOCK_CLEARANCE_DEG;
    let reached = run
        .summary
        .max_wheel_angle_deg
        .iter()
        .any(|a| *a > clear_below);
    if reached {
        let from = |c: &'static str| col(c).get(skip..).unwrap_or(&[]);
        let clear: Vec<(f64, f64)> = th_loop
            .iter()
            .zip(tq_loop)
            .zip(from("wheel_left_deg").iter().zip(from("wheel_right_deg")))
            .map(|((th, tq), (wl, wr))| {
                if wl.abs() < clear_below && wr.abs() < clear_below {
                    (*th, *tq)
                } else {
                    (f64::NAN, f64::NAN)
                }
            })
            .collect();
        let finite = clear.iter().filter(|p| p.0.is_finite()).count();
        let travel = hydrosteer_plot::Chart::new(
            format!(
                "Steering clear of the locks (both wheels within ±{clear_below:.1}°, stops at {:.1}°)",
                run.summary.lock_angle_deg
            ),
            "steering-wheel angle (deg, + anticlockwise)",
            "torque (N·m, + anticlockwise)",
        )
        .line("driver torque", clear);
        // a run that never leaves the stops has nothing to show there
        let panels = if finite >= 2 {
            vec![whole, travel]
        } else {
            vec![whole]
        };
        hydrosteer_plot::write_panels(&p, &panels, 1).map_err(|e| plot_err(&p, e))?;
    } else {
        hydrosteer_plot::write_chart(&p, &whole).map_err(|e| plot_err(&p, e))?;
    }
    if let Some(b) = baseline_peak {
        let p = tmp.path().join("loop_normalised.svg");
        hydrosteer_plot::write_chart(
            &p,
            &hydrosteer_plot::Chart::new(
                format!("Torque–angle loop normalised by the baseline peak {b:.3} N·m{after}"),
                "steering-wheel angle (deg, + anticlockwise)",
                "torque / baseline peak",
            )
            .line("normalised torque", xy(th_loop, &normalised(tq_loop, b))),
        )
        .map_err(|e| plot_err(&p, e))?;
    }
    if run.summary.supply_off {
        let p = tmp.path().join("emergency_torque_vs_dp.svg");
        let mut chart = hydrosteer_plot::Chart::new(
            "Emergency steering: torque against cylinder pressure",
            "|p_L − p_R| (bar)",
            "|driver torque| (N·m)",
        );
        let dp = col("cyl_dp_bar");
        chart = chart.line(
            "simulated",
            dp.iter()
                .zip(tq_)
                .map(|(d, t)| (d.abs(), t.abs()))
                .collect(),
        );
        if let Some(em) = &run.summary.emergency {
            let v = em.displacement_cm3_per_rev * 1e-6;
            let hi = dp.iter().fold(0.0f64, |m, d| m.max(d.abs()));
            chart = chart.dashed_line(
                format!("Δp·V/(2π), V = {:.1} cm³/rev", em.displacement_cm3_per_rev),
                vec![(0.0, 0.0), (hi, hi * 1e5 * v / TAU)],
            );
        }
        hydrosteer_plot::write_chart(&p, &chart).map_err(|e| plot_err(&p, e))?;
    }

    // move in: every file was made, so a failure from here on is the file system's
    std::fs::create_dir_all(out).map_err(|e| err(out, e.to_string()))?;
    let entries = std::fs::read_dir(tmp.path()).map_err(|e| err(tmp.path(), e.to_string()))?;
    for entry in entries {
        let entry = entry.map_err(|e| err(tmp.path(), e.to_string()))?;
        let dest = out.join(entry.file_name());
        std::fs::rename(entry.path(), &dest).map_err(|e| err(&dest, e.to_string()))?;
    }
    Ok(())
}

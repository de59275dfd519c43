//! Running the model for what was measured: each time series on the rig driven by its own
//! measured wheel angle, each summary row as the rig manoeuvre of the rig file.

use std::collections::BTreeMap;

use crate::error::SimError;
use crate::measurement::campaign::{Run, Summary};
use crate::measurement::channel::Channel;
use crate::measurement::command::{Smoothing, command, low_pass};
use crate::model::Model;
use crate::rig::{Case, Rig};
use crate::solver::{SolverStats, integrate};
use crate::system::{ColumnDrive, RigLoad, System, idx};

/// The model's values for a time series.
#[derive(Debug, Clone)]
pub struct SimulatedRun {
    /// Indices of the measured samples simulated.
    pub samples: Vec<usize>,
    /// Each output channel of the run (column unit) at those samples.
    pub channels: BTreeMap<Channel, Vec<f64>>,
    /// Smoothed command (angle rad, speed rad/s) at every measured sample.
    pub command: Vec<(f64, f64)>,
    /// Solver work.
    pub stats: SolverStats,
}

/// The model's values for a summary row: mean torque magnitude clockwise and anticlockwise.
#[derive(Debug, Clone, Copy)]
pub struct SimulatedRow {
    /// Clockwise (N·m).
    pub torque_cw: f64,
    /// Anticlockwise (N·m).
    pub torque_ccw: f64,
}

fn with_supply(model: &Model, flow: Option<f64>) -> Model {
    let mut m = model.clone();
    if let Some(q) = flow {
        m.supply.flow = q;
    }
    m
}

/// The rig system a time series drives, with its smoothed command.
pub fn run_system(
    rig: &Rig,
    model: &Model,
    run: &Run,
) -> Result<(System, Vec<(f64, f64)>), SimError> {
    let angle = run.data.get(Channel::SwAngle).expect("checked on reading");
    let (profile, smoothed) = command(&run.data.time, angle, Smoothing::default());
    let valve = |cracking| crate::components::pressure_valve::PressureValve {
        cracking,
        gain: rig.relief_gain,
        width: rig.relief_width,
    };
    let load = RigLoad {
        relief_l: valve(run.relief),
        relief_r: valve(run.relief),
    };
    let mut system = System::new(with_supply(model, run.supply_flow), load, profile)?;
    // the measured angle is the column's angle: the model is driven by it kinematically and
    // its torque is what the rig motor must apply (no model actuator chasing the measurement)
    system.drive = ColumnDrive::Prescribed;
    Ok((system, smoothed))
}

/// Simulate a time series at the measured samples `samples` (indices, increasing).
pub fn simulate_run(
    rig: &Rig,
    model: &Model,
    run: &Run,
    samples: &[usize],
) -> Result<SimulatedRun, SimError> {
    let (system, smoothed) = run_system(rig, model, run)?;
    let t0 = run.data.time[0];
    let last = samples.last().copied().unwrap_or(0);
    // every sample up to the last asked for: the torque is low-passed over all of them
    let times: Vec<f64> = run.data.time[..=last].iter().map(|t| t - t0).collect();
    let mut x0 = system.initial_state();
    x0[idx::COLUMN_ANGLE] = smoothed[0].0;
    x0[idx::SLEEVE_ANGLE] = smoothed[0].0;
    x0[idx::COLUMN_SPEED] = smoothed[0].1;
    x0[idx::SLEEVE_SPEED] = smoothed[0].1;
    let t_end = *times.last().unwrap_or(&0.0);
    let (states, stats) = integrate(&system, &x0, &[t_end], &times, &rig.solver)?;
    let outputs = run.data.outputs();
    let mut dense: BTreeMap<Channel, Vec<f64>> = outputs
        .iter()
        .map(|c| (*c, Vec::with_capacity(times.len())))
        .collect();
    for (t, x) in times.iter().zip(&states) {
        let d = system.diagnostics(x, *t);
        for c in &outputs {
            dense.get_mut(c).unwrap().push(c.simulated(&system, x, &d));
        }
    }
    // The driver torque of a prescribed motion holds every fast spool-torque transient (orbit
    // commutation), because the column is taken to follow the smoothed angle exactly. The real
    // column moves under them (its inertia against the rig motor's finite stiffness) by far
    // less than the encoder's noise, so the measured torque does not show them and the motion
    // that would cancel them is not known above the smoother's cut-off. The model's torque is
    // therefore compared in the band the motion is known in: low-passed by the same smoother.
    // (Measured on the true model's own data: torque RMS 3.3× the noise unfiltered, 1.73×
    // filtered at the angle's 35 Hz, 1.9× at 25 or 50 Hz, 2.2× at 70 Hz.)
    if let Some(tq) = dense.get_mut(&Channel::SwTorque) {
        *tq = low_pass(&times, tq, Smoothing::default());
    }
    let channels: BTreeMap<Channel, Vec<f64>> = dense
        .into_iter()
        .map(|(c, v)| (c, samples.iter().map(|&k| v[k]).collect()))
        .collect();
    Ok(SimulatedRun {
        samples: samples.to_vec(),
        channels,
        command: smoothed,
        stats,
    })
}

/// Simulate one summary row on the rig manoeuvre of the rig file.
pub fn simulate_row(
    rig: &Rig,
    model: &Model,
    summary: &Summary,
    row: usize,
) -> Result<SimulatedRow, SimError> {
    let r = &summary.table.rows[row];
    let res = rig.run_with(
        &with_supply(model, summary.supply_flow),
        Case {
            relief: r.relief,
            speed: r.speed,
        },
        &rig.solver,
    )?;
    Ok(SimulatedRow {
        torque_cw: res.torque_cw,
        torque_ccw: res.torque_ccw,
    })
}

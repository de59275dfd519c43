//! Running the model for what was measured: each time series on the rig driven by its own
//! measured wheel angle, each summary row as the rig manoeuvre of the rig file.

use std::collections::BTreeMap;

use crate::error::SimError;
use crate::measurement::campaign::{Run, Summary};
use crate::measurement::channel::Channel;
use crate::measurement::command::{Smoothing, command};
use crate::model::Model;
use crate::rig::{Case, Rig};
use crate::solver::{SolverStats, integrate};
use crate::system::{RigLoad, System, idx};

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
    let system = System::new(with_supply(model, run.supply_flow), load, profile)?;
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
    let times: Vec<f64> = samples.iter().map(|&k| run.data.time[k] - t0).collect();
    let mut x0 = system.initial_state();
    x0[idx::COLUMN_ANGLE] = smoothed[0].0;
    x0[idx::SLEEVE_ANGLE] = smoothed[0].0;
    x0[idx::COLUMN_SPEED] = smoothed[0].1;
    x0[idx::SLEEVE_SPEED] = smoothed[0].1;
    let t_end = *times.last().unwrap_or(&0.0);
    let (states, stats) = integrate(&system, &x0, &[t_end], &times, &rig.solver)?;
    let outputs = run.data.outputs();
    let mut channels: BTreeMap<Channel, Vec<f64>> = outputs
        .iter()
        .map(|c| (*c, Vec::with_capacity(times.len())))
        .collect();
    for (t, x) in times.iter().zip(&states) {
        let d = system.diagnostics(x, *t);
        for c in &outputs {
            channels
                .get_mut(c)
                .unwrap()
                .push(c.simulated(&system, x, &d));
        }
    }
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

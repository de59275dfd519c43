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
    // the inertia torque J·α of the smoothed motion at each sample (N·m), kept out of the
    // torque's low-pass below
    let mut inertia = Vec::with_capacity(times.len());
    for (t, x) in times.iter().zip(&states) {
        let d = system.diagnostics(x, *t);
        for c in &outputs {
            dense.get_mut(c).unwrap().push(c.simulated(&system, x, &d));
        }
        inertia.push(system.model.column.inertia * system.command_acceleration(*t));
    }
    // The driver torque of a prescribed motion holds every fast spool-torque transient (orbit
    // commutation), because the column is taken to follow the smoothed angle exactly. The real
    // column moves under them (its inertia against the rig motor's finite stiffness) by far
    // less than the encoder's noise, so the measured torque does not show them and the motion
    // that would cancel them is not known above the smoother's cut-off. The model's torque is
    // therefore compared in the band the motion is known in: low-passed by the same smoother.
    // Only the torques of the spool side are: the inertia torque J·α is already that of the
    // smoothed motion, band-limited by the angle's smoother, and filtering it again would
    // attenuate the measured motion's own acceleration twice (to 0.52 instead of 0.72 of it at
    // 30 Hz). To first order this is the torque of the column motion that best fits the
    // measured angle when the rig motor's torque, not the column's angle, is taken to vary
    // smoothly: with ψ'' = T_spool/J and W the smoother (uniform samples),
    // J·(W(θ + ψ))'' = J·(Wθ)'' + W(T_spool).
    // (Measured with examples/floor_study.rs on the true model's own quick campaign, seed
    // 20261213, truth integrated at rtol 1e-6, model at 1e-4: torque RMS 1.76× the noise with
    // J·α filtered twice, 1.59× once; 35 Hz stays the best cut-off for it: 1.80× at 30 Hz,
    // 1.62× at 40, 1.75× at 45, 1.96× at 50. Filtering twice is best at 45–50 Hz, 1.63×.)
    if let Some(tq) = dense.get_mut(&Channel::SwTorque) {
        let spool_side: Vec<f64> = tq.iter().zip(&inertia).map(|(t, j)| t - j).collect();
        *tq = low_pass(&times, &spool_side, Smoothing::default())
            .iter()
            .zip(&inertia)
            .map(|(s, j)| s + j)
            .collect();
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

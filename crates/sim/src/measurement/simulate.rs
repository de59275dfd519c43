//! Running the model for what was measured: each time series, on the rig or on the road,
//! driven by its own measured steering-wheel angle; each summary row as the rig manoeuvre of
//! the rig file.

use std::collections::BTreeMap;

use crate::error::SimError;
use crate::measurement::campaign::{Run, Setup, Summary};
use crate::measurement::channel::Channel;
use crate::measurement::command::{Smoothing, command, low_pass};
use crate::model::Model;
use crate::profile::Profile;
use crate::rig::{Case, Rig};
use crate::solver::{SolverSettings, SolverStats, integrate};
use crate::system::{ColumnDrive, RigLoad, System, idx};
use crate::vehicle::load::lidx;
use crate::vehicle::manoeuvre::{Manoeuvre, WheelCommand};
use crate::vehicle::run::RunOptions;

/// The model's values for a time series.
#[derive(Debug, Clone)]
pub struct SimulatedRun {
    /// Indices of the measured samples simulated.
    pub samples: Vec<usize>,
    /// Each output channel of the run (column unit) at those samples.
    pub channels: BTreeMap<Channel, Vec<f64>>,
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

/// A time series' command: the same for every model, so computed once by whoever simulates
/// the run many times ([`crate::measurement::residuals::Evaluator`]; at 1 rpm it was a tenth of
/// a run's cost).
#[derive(Debug, Clone)]
pub struct RunCommand {
    /// The command profile through the smoothed angle (or through the set point).
    pub profile: Profile,
    /// Smoothed (angle rad, speed rad/s) at every measured sample.
    pub smoothed: Vec<(f64, f64)>,
    /// How the command moves the column: the measured angle kinematically
    /// ([`ColumnDrive::Prescribed`]), or the rig motor's logged set point through the model's
    /// actuator ([`ColumnDrive::Pid`]).
    pub drive: ColumnDrive,
}

impl RunCommand {
    /// The command of `run`: its rig motor's set point if it logged one, taken as it is
    /// (a controller's set point has no sensor noise), otherwise its measured angle, smoothed.
    pub fn of(run: &Run) -> Self {
        let (channel, smoothing, drive) = match run.data.drive() {
            Channel::SwSetpoint => (Channel::SwSetpoint, Smoothing::NONE, ColumnDrive::Pid),
            _ => (
                Channel::SwAngle,
                Smoothing::default(),
                ColumnDrive::Prescribed,
            ),
        };
        let angle = run.data.get(channel).expect("checked on reading");
        let (profile, smoothed) = command(&run.data.time, angle, smoothing);
        Self {
            profile,
            smoothed,
            drive,
        }
    }
}

/// The system a time series drives with its command: the rig with the run's reliefs, or the
/// campaign's tractor at the run's speeds.
pub fn run_system(
    rig: &Rig,
    model: &Model,
    run: &Run,
    command: &RunCommand,
) -> Result<System, SimError> {
    let mut system = match &run.setup {
        Setup::Rig { relief } => {
            let valve = |cracking| crate::components::pressure_valve::PressureValve {
                cracking,
                gain: rig.relief_gain,
                width: rig.relief_width,
            };
            let load = RigLoad {
                relief_l: valve(*relief),
                relief_r: valve(*relief),
            };
            System::new(
                with_supply(model, run.supply_flow),
                load,
                command.profile.clone(),
            )?
        }
        Setup::Vehicle {
            speed,
            engine_speed,
            tractor,
        } => {
            let model = with_supply(model, run.supply_flow);
            let manoeuvre = Manoeuvre {
                path: run.data.path.clone(),
                description: format!("measured run {}", run.name),
                speed: *speed,
                duration: command.profile.duration(),
                engine_speed: *engine_speed,
                supply_off: *engine_speed == 0.0,
                tractor: Some(tractor.path.clone()),
                wheel: WheelCommand::Measured(command.profile.clone()),
            };
            System::tractor(model.clone(), tractor.tractor_load(&model), manoeuvre)?
        }
    };
    // the measured angle is the column's angle: the model is driven by it kinematically and
    // its torque is what the rig motor (or the driver) must apply (no model actuator chasing
    // the measurement); with the rig motor's set point, the model's actuator chases that as
    // the rig motor did, and its torque is the motor's
    system.drive = command.drive;
    Ok(system)
}

/// Tolerance of a road run's integration: `steer run`'s 3e-4 left the true model 0.0017° of
/// road-wheel angle and 0.062 bar of p_L RMS from its own noise-free run (the 0.001° and
/// 0.25 bar sensors' scale), 1e-4 leaves 0.0002° and 0.023 bar, and the test file of road runs
/// took 29 s instead of 42 (fewer rejected steps where the valve switches).
const VEHICLE_RUN_RTOL: f64 = 1e-4;

/// Solver settings of a run: the rig file's on the rig; on the road the tractor runs' own
/// (`steer run`'s) at [`VEHICLE_RUN_RTOL`], or the rig file's tolerance if tighter (a fit
/// tightens it).
fn run_solver(rig: &Rig, run: &Run) -> SolverSettings {
    match run.setup {
        Setup::Rig { .. } => rig.solver,
        Setup::Vehicle { .. } => {
            let mut s = RunOptions::default().solver;
            s.rtol = VEHICLE_RUN_RTOL.min(rig.solver.rtol);
            s
        }
    }
}

/// Left-wheel angle state (rad) at which the tractor's mean road-wheel angle is `target`
/// (rad), the other states as in `x`. The linkage is monotonic between the locks, so bisection
/// converges, but only between the left-wheel angles at which each wheel is still clear of its
/// own stop (the right wheel reaches its lock first when steering right): a target beyond
/// those is an error with the reachable range.
fn left_wheel_for_mean(system: &System, x: &[f64], target: f64) -> Result<f64, String> {
    let k = system.load_start + lidx::WHEEL_ANGLE;
    let lock = system
        .tractor_setup()
        .map_or(1.0, |t| t.load.end_stop.max_angle);
    let mut y = x.to_vec();
    let mut wheels = |q: f64| {
        y[k] = q;
        system
            .tractor_flows(&y)
            .map_or((f64::NAN, f64::NAN), |f| (f.delta_mean, f.delta_right))
    };
    // the reachable left-wheel range, to 1/1000 of the travel
    let steps = 1000;
    let reachable: Vec<f64> = (0..=steps)
        .map(|i| lock * (2.0 * i as f64 / steps as f64 - 1.0))
        .filter(|&q| wheels(q).1.abs() <= lock)
        .collect();
    let (Some(&q_lo), Some(&q_hi)) = (reachable.first(), reachable.last()) else {
        return Err("the tractor's linkage reaches no angle clear of both stops".into());
    };
    let (m_lo, m_hi) = (wheels(q_lo).0, wheels(q_hi).0);
    let (least, most) = (m_lo.min(m_hi), m_lo.max(m_hi));
    if !(least..=most).contains(&target) {
        return Err(format!(
            "beyond the tractor's locks: its mean road-wheel angle reaches {:.2}° to {:.2}°; check the column's zero, sign and unit",
            least.to_degrees(),
            most.to_degrees()
        ));
    }
    let rising = m_hi > m_lo;
    let (mut lo, mut hi) = (q_lo, q_hi);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (wheels(mid).0 < target) == rising {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Half-width of the window the torque's low-pass is computed over around each sample asked
/// for, in periods of the smoother's cut-off (3.5 / f_c: 0.1 s, 50 samples at 500 Hz and
/// 35 Hz). The smoother's response to an impulse has fallen to 1.4e-6 of its peak 40 samples
/// away and a window's ends move the value at its centre by 5e-7 of the signal at 50 (8e-5 at
/// 2.0 / f_c), so each window gives the whole run's low-pass at its centre to that
/// (`torque_at_a_few_samples_is_the_whole_runs_low_pass_there` in tests/measurement_hidden.rs:
/// 1.0e-6 N·m). At 1 rpm (60 000 samples, 300 asked for) the torque, two thirds of such a
/// run's cost when it was evaluated at every sample, is then evaluated at half of them.
const LOW_PASS_HALF_WINDOW_PERIODS: f64 = 3.5;

/// Contiguous index ranges (inclusive, increasing, disjoint) that hold every sample of
/// `samples` with `half_width` seconds of `time` on each side, clipped to `..=last`.
fn windows(time: &[f64], samples: &[usize], half_width: f64) -> Vec<(usize, usize)> {
    let last = samples.last().copied().unwrap_or(0);
    let mut out: Vec<(usize, usize)> = Vec::new();
    for &k in samples {
        let lo = time[..k].partition_point(|t| *t < time[k] - half_width);
        let hi = k + time[k..=last].partition_point(|t| *t <= time[k] + half_width) - 1;
        match out.last_mut() {
            // overlapping or adjacent: one segment, so no end falls inside another's window
            Some(seg) if lo <= seg.1 + 1 => seg.1 = seg.1.max(hi),
            _ => out.push((lo, hi)),
        }
    }
    out
}

/// Simulate a time series at the measured samples `samples` (indices, increasing).
pub fn simulate_run(
    rig: &Rig,
    model: &Model,
    run: &Run,
    samples: &[usize],
) -> Result<SimulatedRun, SimError> {
    simulate_run_with(rig, model, run, samples, &RunCommand::of(run))
}

/// [`simulate_run`] with the run's command already computed.
pub fn simulate_run_with(
    rig: &Rig,
    model: &Model,
    run: &Run,
    samples: &[usize],
    command: &RunCommand,
) -> Result<SimulatedRun, SimError> {
    let system = run_system(rig, model, run, command)?;
    let smoothed = &command.smoothed;
    let t0 = run.data.time[0];
    let time: Vec<f64> = run.data.time.iter().map(|t| t - t0).collect();
    let outputs = run.data.outputs();
    let smoothing = Smoothing::default();
    // under a prescribed motion the torque is low-passed over a window around each sample
    // asked for (below); the other channels, and the torque of the actuator chasing a set
    // point, are needed at the samples only
    let low_passed = command.drive == ColumnDrive::Prescribed;
    let segments = if low_passed && outputs.contains(&Channel::SwTorque) {
        windows(
            &time,
            samples,
            LOW_PASS_HALF_WINDOW_PERIODS / smoothing.cutoff,
        )
    } else {
        samples.iter().map(|&k| (k, k)).collect()
    };
    let needed: Vec<usize> = segments.iter().flat_map(|&(a, b)| a..=b).collect();
    let times: Vec<f64> = needed.iter().map(|&k| time[k]).collect();
    let mut x0 = system.initial_state();
    x0[idx::COLUMN_ANGLE] = smoothed[0].0;
    // at rest where the valve settles (System::initial_state)
    x0[idx::SLEEVE_ANGLE] = smoothed[0].0;
    x0[idx::SLEEVE_ANGLE] -= system.centring_neutral(&x0);
    x0[idx::COLUMN_SPEED] = smoothed[0].1;
    x0[idx::SLEEVE_SPEED] = smoothed[0].1;
    let first_row_error = |message: String| SimError::Table {
        path: run.data.path.clone(),
        message: format!("row 1 (t = {} s): {message}", run.data.time[0]),
    };
    if let Setup::Vehicle { .. } = run.setup
        && let Some(&first) = run.data.get(Channel::WheelAngle).and_then(|w| w.first())
    {
        if !first.is_finite() {
            return Err(first_row_error(
                "wheel_angle_deg is masked: a road run starts with the wheels where its first sample measured them; give that cell, or drop the rows before the first measured wheel angle".into(),
            ));
        }
        // the wheels start where they were measured, not straight ahead, and the vehicle in
        // the steady turn of that steer angle: from straight running the front tyres' slip
        // angle would be the whole steer angle, and their aligning moment first push the
        // wheels back
        let ls = system.load_start;
        x0[ls + lidx::WHEEL_ANGLE] = left_wheel_for_mean(&system, &x0, first.to_radians())
            .map_err(|why| first_row_error(format!("wheel_angle_deg {first}°: {why}")))?;
        if let (Some(tr), Some(fl)) = (system.tractor_setup(), system.tractor_flows(&x0)) {
            let v = tr.drive.forward_speed.max(0.5);
            let (beta, r) = tr.load.vehicle.steady_state(fl.delta_mean, v);
            x0[ls + lidx::SIDE_SLIP] = beta;
            x0[ls + lidx::YAW_RATE] = r;
        }
    }
    if let Setup::Vehicle { .. } = run.setup {
        // the valve as open as it was measured: started at its centring neutral instead, the
        // orbit would first lag the wheel by the opening, and the road wheels stay behind by
        // that much metered oil for the whole run
        if let Some(v) = run
            .data
            .get(Channel::ValveAngle)
            .and_then(|v| v.first().copied())
            .filter(|v| v.is_finite())
        {
            x0[idx::SLEEVE_ANGLE] = x0[idx::COLUMN_ANGLE] - v.to_radians();
        }
        // and the unit's nodes at their measured pressures: a run that starts in a turn has
        // its cylinders loaded by the aligning moment, which unloaded oil would first give in
        // to (the rig's runs start at rest, as the model's initial state)
        for (c, v) in &run.data.channels {
            if let (Channel::Pressure(node), Some(p)) = (c, v.first().filter(|p| p.is_finite())) {
                x0[idx::PRESSURES + node.state_index()] = system.model.tank.pressure + p * 1e5;
            }
        }
    }
    let t_end = *times.last().unwrap_or(&0.0);
    let (states, stats) = integrate(&system, &x0, &[t_end], &times, &run_solver(rig, run))?;
    // states[position of sample k in `needed`]
    let at = |k: usize| needed.partition_point(|&j| j < k);
    let mut channels: BTreeMap<Channel, Vec<f64>> = outputs
        .iter()
        .filter(|c| **c != Channel::SwTorque)
        .map(|c| (*c, Vec::with_capacity(samples.len())))
        .collect();
    if !channels.is_empty() {
        for &k in samples {
            let (x, t) = (&states[at(k)], time[k]);
            let d = system.diagnostics(x, t);
            for (c, v) in channels.iter_mut() {
                v.push(c.simulated(&system, t, x, &d));
            }
        }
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
    if !low_passed && outputs.contains(&Channel::SwTorque) {
        // the actuator's torque is the rig motor's own, what its sensor reads: no band to
        // keep it in, the column's motion under the spool's transients is simulated
        let torque = samples
            .iter()
            .map(|&k| system.driver_torque(&states[at(k)], time[k]))
            .collect();
        channels.insert(Channel::SwTorque, torque);
    } else if outputs.contains(&Channel::SwTorque) {
        let inertia = system.model.column.inertia;
        let mut torque = Vec::with_capacity(samples.len());
        let mut wanted = samples.iter().peekable();
        let mut offset = 0;
        for &(a, b) in &segments {
            let n = b - a + 1;
            let seg_times = &times[offset..offset + n];
            let seg_states = &states[offset..offset + n];
            let spool_side: Vec<f64> = seg_times
                .iter()
                .zip(seg_states)
                .map(|(t, x)| {
                    system.driver_torque(x, *t) - inertia * system.command_acceleration(*t)
                })
                .collect();
            let filtered = low_pass(seg_times, &spool_side, smoothing);
            while let Some(&&k) = wanted.peek() {
                if k > b {
                    break;
                }
                let t = time[k];
                torque.push(filtered[k - a] + inertia * system.command_acceleration(t));
                wanted.next();
            }
            offset += n;
        }
        channels.insert(Channel::SwTorque, torque);
    }
    Ok(SimulatedRun {
        samples: samples.to_vec(),
        channels,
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

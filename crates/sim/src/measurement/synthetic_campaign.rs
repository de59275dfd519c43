//! Synthetic campaigns: the rig runs of a [`Spec`] (by default the paper's Table 1
//! conditions) simulated by a "true" model with hidden effects, sampled at a fixed rate with
//! Gaussian measurement noise on every channel (the angle too: it is the column angle the
//! rig motor, the truth's PID, actually reaches), written as a campaign the tools read like a
//! measured one. Effect magnitudes are drawn from a seed so a test need not know them.

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use crate::effects::Effects;
use crate::error::SimError;
use crate::measurement::channel::{Channel, Node};
use crate::measurement::time_series::{TimeSeries, to_csv};
use crate::model::Model;
use crate::output::write_text_atomic;
use crate::profile::Profile;
use crate::rig::{Case, Rig};
use crate::solver::integrate;
use crate::system::System;

/// A small deterministic generator (splitmix64) with Gaussian draws (Box–Muller).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// From a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn gauss(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (TAU * b).cos()
    }
}

/// Measurement noise, 1 σ per channel kind.
#[derive(Debug, Clone, Copy)]
pub struct Noise {
    /// Steering-wheel angle (deg).
    pub angle_deg: f64,
    /// Steering-wheel torque (N·m).
    pub torque_nm: f64,
    /// Pressures (bar).
    pub pressure_bar: f64,
    /// Road-wheel angle (deg): a king-pin angle sensor, far coarser than the steering-wheel
    /// encoder.
    pub wheel_angle_deg: f64,
}

impl Noise {
    /// No noise at all: the true model's own values.
    pub const NONE: Noise = Noise {
        angle_deg: 0.0,
        torque_nm: 0.0,
        pressure_bar: 0.0,
        wheel_angle_deg: 0.0,
    };
}

impl Default for Noise {
    fn default() -> Self {
        // a 19-bit encoder, a 20 N·m torque sensor at 0.05 % FS, 250 bar transducers at 0.1 % FS,
        // a ±45° king-pin potentiometer at 0.02 % FS
        Self {
            angle_deg: 0.001,
            torque_nm: 0.01,
            pressure_bar: 0.25,
            wheel_angle_deg: 0.02,
        }
    }
}

/// What to generate.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Relief pressures (Pa).
    pub reliefs: Vec<f64>,
    /// Wheel speeds (rad/s).
    pub speeds: Vec<f64>,
    /// Travel each way (rad).
    pub travel: f64,
    /// Still time before, between and after the strokes (s).
    pub hold: f64,
    /// Acceleration blend (s).
    pub blend: f64,
    /// Sampling rate (Hz).
    pub sample_rate: f64,
    /// Noise.
    pub noise: Noise,
    /// Output channels besides the angle.
    pub channels: Vec<Channel>,
    /// Noise seed.
    pub seed: u64,
}

const RPM: f64 = TAU / 60.0;

impl Spec {
    /// The paper's Table 1: relief 25..175 bar × 1, 10, 20, 50 rpm, one revolution each way,
    /// sampled at 500 Hz.
    pub fn table1(seed: u64) -> Self {
        Self {
            reliefs: (1..=7).map(|k| k as f64 * 25e5).collect(),
            speeds: [1.0, 10.0, 20.0, 50.0].iter().map(|r| r * RPM).collect(),
            travel: TAU,
            hold: 0.2,
            blend: 0.05,
            sample_rate: 500.0,
            noise: Noise::default(),
            channels: vec![
                Channel::SwTorque,
                Channel::Pressure(Node::P),
                Channel::Pressure(Node::LS),
                Channel::Pressure(Node::L),
                Channel::Pressure(Node::R),
            ],
            seed,
        }
    }

    /// A short version for tests: two reliefs (50, 150 bar), two speeds (10, 50 rpm), 90° each
    /// way.
    pub fn short(seed: u64) -> Self {
        Self {
            reliefs: vec![50e5, 150e5],
            speeds: vec![10.0 * RPM, 50.0 * RPM],
            travel: 90f64.to_radians(),
            hold: 0.15,
            ..Self::table1(seed)
        }
    }
}

/// One generated run.
#[derive(Debug, Clone)]
pub struct GeneratedRun {
    /// Name, e.g. `r100bar_10rpm`.
    pub name: String,
    /// Relief (Pa).
    pub relief: f64,
    /// The series.
    pub data: TimeSeries,
}

/// Switch `names` on in `model` with magnitudes drawn from `seed`: each fitted parameter at
/// 1.5–3 × its typical scale (random sign where the bounds allow both), inside its bounds.
/// Returns the model and the (key, SI value) set.
pub fn hidden_effects(
    model: &Model,
    names: &[&str],
    seed: u64,
) -> Result<(Model, Vec<(String, f64)>), String> {
    let mut rng = Rng::new(seed.wrapping_mul(31).wrapping_add(7));
    let mut m = model.clone();
    let mut set = Vec::new();
    for name in names {
        m.effects.switch_on(name)?;
    }
    for p in m.effects.parameters() {
        if !names.iter().any(|n| p.key.starts_with(&format!("{n}."))) {
            continue;
        }
        let mag = p.scale * (1.5 + 1.5 * rng.uniform());
        let sign = if p.lower < 0.0 && rng.uniform() < 0.5 {
            -1.0
        } else {
            1.0
        };
        let v = (p.value + sign * mag).clamp(p.lower, p.upper);
        m.effects.set_parameter(&p.key, v)?;
        set.push((p.key.clone(), v));
    }
    Ok((m, set))
}

/// A truth made by [`detectable_effects`].
#[derive(Debug, Clone)]
pub struct Detectable {
    /// The model with the hidden effects on.
    pub truth: Model,
    /// The (key, SI value) of each hidden parameter.
    pub values: Vec<(String, f64)>,
    /// RMS of the noise-free steering torque's difference from the model as given, N·m.
    pub imprint_nm: f64,
}

/// [`hidden_effects`] with the magnitudes raised, all by one factor and inside their bounds,
/// until the effects' *imprint* on `spec`'s runs is at least `min_imprint` N·m: the RMS
/// difference of the noise-free steering torque between the truth and `model`. Magnitudes that
/// leave a larger imprint are kept as drawn.
///
/// Why: at 1.5–3 typical scales some effects leave an imprint of 1.35–4.9× the torque noise on
/// the quick test campaign (flow torque, viscous drag, backlash), where no diagnosis can cut the
/// error 5× and to 1.5× the noise, which together need an imprint above 7.5× the noise. A
/// hidden-effect test needs an effect that can be seen; how large it is stays hidden.
pub fn detectable_effects(
    rig: &Rig,
    model: &Model,
    names: &[&str],
    seed: u64,
    spec: &Spec,
    min_imprint: f64,
) -> Result<Detectable, SimError> {
    let (drawn, set) = hidden_effects(model, names, seed).map_err(SimError::Calibration)?;
    let mut quiet = spec.clone();
    quiet.noise = Noise::NONE;
    quiet.channels = vec![Channel::SwTorque];
    let torque = |m: &Model| -> Result<Vec<f64>, SimError> {
        Ok(generate(rig, m, &quiet, None)?
            .into_iter()
            .flat_map(|r| r.data.channels[&Channel::SwTorque].clone())
            .collect())
    };
    let reference = torque(model)?;
    let imprint = |m: &Model| -> Result<f64, SimError> {
        let t = torque(m)?;
        let n = t.len().min(reference.len()).max(1);
        Ok((t
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            / n as f64)
            .sqrt())
    };
    // the defaults the draw departs from, and the bounds
    let mut on = model.clone();
    for name in names {
        on.effects.switch_on(name).map_err(SimError::Calibration)?;
    }
    let params: Vec<_> = on
        .effects
        .parameters()
        .into_iter()
        .filter(|p| set.iter().any(|(k, _)| *k == p.key))
        .collect();
    let scaled = |f: f64| -> Result<(Model, Vec<(String, f64)>), SimError> {
        let mut m = drawn.clone();
        let mut out = Vec::new();
        for (p, (key, v)) in params.iter().zip(&set) {
            let x = (p.value + f * (v - p.value)).clamp(p.lower, p.upper);
            m.effects
                .set_parameter(key, x)
                .map_err(SimError::Calibration)?;
            out.push((key.clone(), x));
        }
        Ok((m, out))
    };
    let mut factor = 1.0;
    let (mut truth, mut values) = (drawn.clone(), set.clone());
    let mut level = imprint(&truth)?;
    // the imprint grows about in proportion to the magnitudes: a few proportional steps, 5 %
    // over the target, up to the bounds
    for _ in 0..6 {
        if level >= min_imprint {
            break;
        }
        let next = factor * 1.05 * min_imprint / level.max(1e-6 * min_imprint);
        let (m, v) = scaled(next)?;
        if v == values {
            break; // every magnitude on its bound
        }
        factor = next;
        level = imprint(&m)?;
        truth = m;
        values = v;
    }
    Ok(Detectable {
        truth,
        values,
        imprint_nm: level,
    })
}

/// Names of the effects in the library.
pub fn library() -> Vec<&'static str> {
    Effects::available().iter().map(|(n, _)| *n).collect()
}

/// Relative tolerance the truth is integrated at (or the rig's, if tighter).
///
/// A rig's sensors read the physical motion and torque, with no integration error; the
/// generator's only departures from the truth must be the stated noise. At the rig file's
/// rtol 1e-3 the truth's torque departs from its converged value (rtol 1e-7) by 0.0032 N·m
/// RMS at 50 bar and 0.0129 N·m RMS at 150 bar (0.18 N·m at worst, where the return stroke
/// reaches the relief), i.e. up to 1.3× the torque sensor's noise; at 1e-6 it is converged
/// (the true model's floor is the same at 1e-6 and 1e-7). Cost on the quick test campaign
/// (10 rpm, 50 and 150 bar, 90°): ≈ 0.2 CPU-s more.
pub const TRUTH_RTOL: f64 = 1e-6;

/// Simulate every (relief, speed) of `spec` with `truth` on the rig's relief valves and
/// solver (at [`TRUTH_RTOL`] at most), sampled and noised; `perturb(time, clean angle deg,
/// channel, value)` may alter a clean value before the noise (an effect outside the library,
/// for tests).
pub fn generate(
    rig: &Rig,
    truth: &Model,
    spec: &Spec,
    perturb: Option<&(dyn Fn(f64, f64, Channel, f64) -> f64 + Sync)>,
) -> Result<Vec<GeneratedRun>, SimError> {
    use rayon::prelude::*;
    let cases: Vec<(usize, Case)> = spec
        .reliefs
        .iter()
        .flat_map(|&relief| spec.speeds.iter().map(move |&speed| Case { relief, speed }))
        .enumerate()
        .collect();
    cases
        .par_iter()
        .map(|&(k, case)| {
            let mut system = rig.system(truth, case)?;
            system.profile = Profile::rig(case.speed, spec.travel, spec.hold, spec.blend);
            let system: System = system;
            let t_end = system.profile.duration();
            let dt = 1.0 / spec.sample_rate;
            let n = (t_end / dt).floor() as usize + 1;
            let times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
            let x0 = system.initial_state();
            let mut solver = rig.solver;
            solver.rtol = solver.rtol.min(TRUTH_RTOL);
            let (states, _) =
                integrate(&system, &x0, &system.profile.breakpoints(), &times, &solver)?;
            let mut rng = Rng::new(spec.seed.wrapping_mul(1000).wrapping_add(k as u64));
            let mut channels = std::collections::BTreeMap::new();
            let mut all = vec![Channel::SwAngle];
            all.extend(spec.channels.iter().copied());
            for c in &all {
                channels.insert(*c, Vec::with_capacity(n));
            }
            for (t, x) in times.iter().zip(&states) {
                let d = system.diagnostics(x, *t);
                let angle = Channel::SwAngle.simulated(&system, *t, x, &d);
                for c in &all {
                    if *c == Channel::SwSetpoint {
                        // the rig motor controller's own set point, logged as it is: no
                        // sensor, no noise (and no draw, so the other channels' noise is
                        // that of the same campaign without it)
                        let v = c.simulated(&system, *t, x, &d);
                        channels.get_mut(c).unwrap().push(v);
                        continue;
                    }
                    // every channel is what the rig's sensors would read, the angle included:
                    // the truth's PID stands in for the rig motor, and its tracking lag is
                    // part of the motion the model is then driven by
                    let mut v = c.simulated(&system, *t, x, &d);
                    if let Some(f) = perturb {
                        v = f(*t, angle, *c, v);
                    }
                    let sigma = match c {
                        Channel::SwAngle | Channel::ValveAngle => spec.noise.angle_deg,
                        Channel::WheelAngle => spec.noise.wheel_angle_deg,
                        Channel::SwTorque => spec.noise.torque_nm,
                        Channel::Pressure(_) => spec.noise.pressure_bar,
                        Channel::SupplyFlow => 0.05,
                        Channel::SwSetpoint => unreachable!("logged without noise above"),
                    };
                    channels.get_mut(c).unwrap().push(v + sigma * rng.gauss());
                }
            }
            Ok(GeneratedRun {
                name: format!("r{:.0}bar_{:.0}rpm", case.relief / 1e5, case.speed / RPM),
                relief: case.relief,
                data: TimeSeries {
                    path: PathBuf::from(format!("generated run {k}")),
                    time: times,
                    channels,
                    masked: Vec::new(),
                },
            })
        })
        .collect()
}

/// Write generated runs as a campaign in `dir`: `campaign.toml` naming `rig` (a path written
/// as given, relative to `dir` or absolute) and `runs/<name>.csv`. Runs whose index is in
/// `held_out` are marked so. Returns the campaign file.
pub fn write_campaign(
    dir: &Path,
    rig: &Path,
    runs: &[GeneratedRun],
    description: &str,
    held_out: &[usize],
) -> Result<PathBuf, SimError> {
    let mut toml = format!(
        "description = {:?}\nrig = {:?}\n",
        description,
        rig.to_string_lossy()
    );
    for (k, r) in runs.iter().enumerate() {
        let csv = format!("runs/{}.csv", r.name);
        write_text_atomic(&dir.join(&csv), &to_csv(&r.data))?;
        toml.push_str(&format!(
            "\n[[run]]\nname = {:?}\ncsv = {:?}\nrelief = \"{} bar\"\n{}",
            r.name,
            csv,
            r.relief / 1e5,
            if held_out.contains(&k) {
                "held_out = true\n"
            } else {
                ""
            }
        ));
    }
    let path = dir.join("campaign.toml");
    write_text_atomic(&path, &toml)?;
    Ok(path)
}

/// The tractor run's column a channel is measured as (`wheel_mean_deg` for the road-wheel
/// angle, `q_into_P_l_min` for the supply flow).
fn road_column(c: Channel) -> String {
    match c {
        Channel::WheelAngle => "wheel_mean_deg".into(),
        Channel::SupplyFlow => "q_into_P_l_min".into(),
        other => other.column(),
    }
}

/// One road run: `manoeuvre` on `tractor` with `truth` as its steering unit, driven by the
/// tractor's PID driver (standing in for the test driver or steering robot), integrated at
/// [`TRUTH_RTOL`], sampled every `interval` s, with Gaussian noise of `noise` on each of
/// `channels` (the steering-wheel angle always: it drives the model). As on the rig, every
/// channel is what the vehicle's sensors would read, the angle the column's actual angle.
pub fn generate_road(
    truth: &Model,
    tractor: &crate::vehicle::config::TractorConfig,
    manoeuvre: &crate::vehicle::manoeuvre::Manoeuvre,
    channels: &[Channel],
    interval: f64,
    noise: Noise,
    seed: u64,
) -> Result<TimeSeries, SimError> {
    let mut options = crate::vehicle::run::RunOptions {
        sample_interval: interval,
        ..Default::default()
    };
    options.solver.rtol = options.solver.rtol.min(TRUTH_RTOL);
    let run = crate::vehicle::run::run_manoeuvre_with(truth, tractor, manoeuvre, &options)?;
    let column = |name: &str| {
        run.column(name).map(<[f64]>::to_vec).ok_or_else(|| {
            SimError::value(&manoeuvre.path, "channels", format!("no column {name}"))
        })
    };
    let mut rng = Rng::new(seed);
    let mut out = std::collections::BTreeMap::new();
    let mut all = vec![Channel::SwAngle];
    all.extend(channels.iter().filter(|c| **c != Channel::SwAngle));
    for c in all {
        let sigma = match c {
            Channel::SwAngle | Channel::ValveAngle => noise.angle_deg,
            Channel::WheelAngle => noise.wheel_angle_deg,
            Channel::SwTorque => noise.torque_nm,
            Channel::Pressure(_) => noise.pressure_bar,
            Channel::SupplyFlow => 0.05,
            Channel::SwSetpoint => {
                return Err(SimError::value(
                    &manoeuvre.path,
                    "channels",
                    "sw_setpoint_deg is a rig motor's set point; a road run has none (its driver is not logged)",
                ));
            }
        };
        let values = column(&road_column(c))?
            .into_iter()
            .map(|v| v + sigma * rng.gauss())
            .collect();
        out.insert(c, values);
    }
    Ok(TimeSeries {
        path: PathBuf::from(format!("road run of {}", manoeuvre.path.display())),
        time: column("time_s")?,
        channels: out,
        masked: Vec::new(),
    })
}

/// One generated road run, as [`write_road_campaign`] writes it.
#[derive(Debug, Clone)]
pub struct RoadRun {
    /// Name, e.g. `sine_30kmh`.
    pub name: String,
    /// Forward speed (m/s).
    pub speed: f64,
    /// Engine speed (rad/s).
    pub engine_speed: f64,
    /// The series ([`generate_road`]).
    pub data: TimeSeries,
}

/// Write road runs as a campaign in `dir`: `campaign.toml` naming `tractor` (a path written as
/// given, relative to `dir` or absolute), with the torque noise stated as `torque_noise` N·m,
/// and `runs/<name>.csv`. Returns the campaign file.
pub fn write_road_campaign(
    dir: &Path,
    tractor: &Path,
    runs: &[RoadRun],
    torque_noise: f64,
    description: &str,
) -> Result<PathBuf, SimError> {
    let mut toml = format!(
        "description = {:?}\ntractor = {:?}\n[noise]\nsw_torque_Nm = \"{torque_noise} N·m\"\n",
        description,
        tractor.to_string_lossy()
    );
    for r in runs {
        let csv = format!("runs/{}.csv", r.name);
        write_text_atomic(&dir.join(&csv), &to_csv(&r.data))?;
        // the default is left out, so that the run is at exactly the engine speed it was made at
        let engine = if r.engine_speed == crate::vehicle::manoeuvre::DEFAULT_ENGINE_SPEED {
            String::new()
        } else {
            let rpm = crate::units::rpm(r.engine_speed);
            format!("engine_speed = \"{rpm} rpm\"\n")
        };
        toml.push_str(&format!(
            "\n[[run]]\nname = {:?}\ncsv = {csv:?}\nsetup = \"vehicle\"\nvehicle_speed = \"{} km/h\"\n{engine}",
            r.name,
            crate::units::km_h(r.speed)
        ));
    }
    let path = dir.join("campaign.toml");
    write_text_atomic(&path, &toml)?;
    Ok(path)
}

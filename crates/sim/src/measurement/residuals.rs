//! The weighted residual vector of a model against a campaign, the common currency of
//! compare, diagnose and fit: for each time-series run and output channel, (model − measured)
//! / σ at every `stride`-th unmasked sample; for each summary row, the clockwise and
//! anticlockwise mean torque magnitudes, (model − measured) / σ. σ is the campaign's stated
//! noise for the channel or, failing that, the median over runs of the noise estimated from
//! the data ([`crate::measurement::noise`]); for summary rows the stated torque uncertainty.
//!
//! Each entry carries a label (run, channel, regime), so any residual vector can be split by
//! regime. Runs are simulated in parallel (rayon), for several models at once.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;

use crate::error::SimError;
use crate::measurement::campaign::{Campaign, Setup};
use crate::measurement::channel::Channel;
use crate::measurement::regime::{Direction, Phase, classify, plateau_speed};
use crate::measurement::simulate::{RunCommand, simulate_row, simulate_run_with};
use crate::measurement::{noise, parameters};
use crate::model::Model;
use crate::units::km_h;

/// Simulated values of one item, by (channel, sample, direction).
type ItemValues = BTreeMap<(Channel, usize, Direction), f64>;

/// Which measured item an entry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Item {
    /// Time-series run index.
    Run(usize),
    /// Summary table index and row.
    Row(usize, usize),
}

/// What a residual entry is.
#[derive(Debug, Clone)]
pub struct Label {
    /// The item.
    pub item: Item,
    /// Channel (the summary rows are `sw_torque_Nm`).
    pub channel: Channel,
    /// Sample index (time series) or 0.
    pub sample: usize,
    /// Direction.
    pub direction: Direction,
    /// Phase (summary rows: steady).
    pub phase: Phase,
    /// Nominal wheel speed of the item (rpm, rounded; NaN for a vehicle run).
    pub speed_rpm: f64,
    /// Relief pressure of the item (bar; NaN for a vehicle run).
    pub relief_bar: f64,
    /// Forward speed of a vehicle run (km/h; NaN on the rig).
    pub vehicle_speed_km_h: f64,
    /// Measured value (column unit; summary rows: mean torque, clockwise negative).
    pub measured: f64,
    /// σ used to weight it.
    pub sigma: f64,
}

impl Label {
    /// The item's operating condition as a report groups it: ("relief", "100 bar") on the
    /// rig, ("vehicle speed", "30 km/h") on the road.
    pub fn condition(&self) -> (&'static str, String) {
        if self.vehicle_speed_km_h.is_finite() {
            ("vehicle speed", format!("{} km/h", self.vehicle_speed_km_h))
        } else {
            ("relief", format!("{} bar", self.relief_bar))
        }
    }
}

/// A campaign prepared for repeated evaluation.
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    /// The campaign.
    pub campaign: &'a Campaign,
    /// σ per channel (column unit).
    pub noise: BTreeMap<Channel, f64>,
    /// Where each σ came from ("stated" / "estimated").
    pub noise_source: BTreeMap<Channel, &'static str>,
    /// Items in the residual, in order.
    pub items: Vec<Item>,
    /// Simulated samples per run (indices), for runs among the items.
    pub samples: BTreeMap<usize, Vec<usize>>,
    /// One label per residual entry.
    pub labels: Vec<Label>,
    /// Added to every weighted residual of [`Evaluator::residuals_many`]: the discrepancy
    /// between the model as given and a cheaper one standing in for it (diagnose's search).
    pub correction: Option<Vec<f64>>,
    /// Each simulated run's command, computed once.
    commands: BTreeMap<usize, RunCommand>,
    /// Learnt residual columns per unit of a baseline parameter (see
    /// [`Evaluator::baseline_is_affine`]), keyed by the parameter and the shape of the law it
    /// scales; shared by clones, whose corrections differ by constants only.
    affine_columns: Arc<Mutex<BTreeMap<AffineKey, Vec<f64>>>>,
}

/// A baseline parameter's key and the bits of the column Coulomb smoothing speed it was
/// learnt with (the Coulomb torque's column is that of tanh(ω/ω_C)).
type AffineKey = (String, u64);

/// Nominal speed label of a plateau speed: rpm to 2 significant figures.
fn rpm_label(w: f64) -> f64 {
    let rpm = w * 60.0 / std::f64::consts::TAU;
    if rpm <= 0.0 {
        return 0.0;
    }
    let mag = 10f64.powf(rpm.log10().floor() - 1.0);
    (rpm / mag).round() * mag
}

impl<'a> Evaluator<'a> {
    /// Prepare `campaign`; `held_out`: true = only held-out items, false = only the others,
    /// `None` = all; `max_points`: most samples per run and channel (stride chosen to fit).
    pub fn new(campaign: &'a Campaign, held_out: Option<bool>, max_points: usize) -> Self {
        let keep = |h: bool| held_out.is_none_or(|w| w == h);
        // noise per channel: stated, else the median of the runs' estimates
        let mut estimates: BTreeMap<Channel, Vec<f64>> = BTreeMap::new();
        for run in &campaign.runs {
            for c in run.data.outputs() {
                if let Some(s) = noise::estimate(run.data.get(c).unwrap()) {
                    estimates.entry(c).or_default().push(s);
                }
            }
        }
        let mut noise = BTreeMap::new();
        let mut noise_source = BTreeMap::new();
        for (c, mut v) in estimates {
            v.sort_by(f64::total_cmp);
            // floor: a noiseless channel would otherwise weigh infinitely
            let floor = match c {
                Channel::SwTorque => 1e-3,
                Channel::Pressure(_) => 1e-2,
                Channel::SwAngle | Channel::ValveAngle | Channel::WheelAngle => 1e-3,
                Channel::SupplyFlow => 1e-2,
                // an input, never among the outputs
                Channel::SwSetpoint => 1e-3,
            };
            noise.insert(c, v[v.len() / 2].max(floor));
            noise_source.insert(c, "estimated");
        }
        for (c, s) in &campaign.noise {
            noise.insert(*c, *s);
            noise_source.insert(*c, "stated");
        }
        let mut items = Vec::new();
        let mut samples = BTreeMap::new();
        let mut commands = BTreeMap::new();
        let mut labels = Vec::new();
        for (i, run) in campaign.runs.iter().enumerate() {
            if !keep(run.held_out) {
                continue;
            }
            items.push(Item::Run(i));
            let n = run.data.time.len();
            let stride = n.div_ceil(max_points.max(1)).max(1);
            let idx: Vec<usize> = (0..n).step_by(stride).collect();
            let command = RunCommand::of(run);
            let regimes = classify(&command.smoothed);
            // a rig run's nominal wheel speed; a road run's manoeuvre has none (a sine's
            // "plateau" would be a number of no meaning): it is grouped by vehicle speed
            let speed_rpm = match run.setup {
                Setup::Rig { .. } => rpm_label(plateau_speed(&command.smoothed)),
                Setup::Vehicle { .. } => f64::NAN,
            };
            for c in run.data.outputs() {
                let values = run.data.get(c).unwrap();
                for &k in &idx {
                    if values[k].is_nan() {
                        continue;
                    }
                    labels.push(Label {
                        item: Item::Run(i),
                        channel: c,
                        sample: k,
                        direction: regimes[k].0,
                        phase: regimes[k].1,
                        speed_rpm,
                        relief_bar: run.relief().map_or(f64::NAN, |p| p / 1e5),
                        vehicle_speed_km_h: run.vehicle_speed().map_or(f64::NAN, km_h),
                        measured: values[k],
                        sigma: noise[&c],
                    });
                }
            }
            samples.insert(i, idx);
            commands.insert(i, command);
        }
        for (s, summary) in campaign.summaries.iter().enumerate() {
            if !keep(summary.held_out) {
                continue;
            }
            for (r, row) in summary.table.rows.iter().enumerate() {
                items.push(Item::Row(s, r));
                for (direction, measured) in [
                    (Direction::Clockwise, -row.torque_cw),
                    (Direction::Anticlockwise, row.torque_ccw),
                ] {
                    if measured.is_nan() {
                        continue;
                    }
                    labels.push(Label {
                        item: Item::Row(s, r),
                        channel: Channel::SwTorque,
                        sample: 0,
                        direction,
                        phase: Phase::Steady,
                        speed_rpm: rpm_label(row.speed),
                        relief_bar: row.relief / 1e5,
                        vehicle_speed_km_h: f64::NAN,
                        measured,
                        sigma: summary.torque_uncertainty.sigma(measured),
                    });
                }
            }
        }
        Self {
            campaign,
            noise,
            noise_source,
            items,
            samples,
            labels,
            correction: None,
            commands,
            affine_columns: Arc::default(),
        }
    }

    /// Whether the weighted residual is affine in the baseline's column friction (Coulomb
    /// torque and viscous coefficient, [`crate::measurement::parameters::baseline`]) with a
    /// column that depends on nothing else: true when every item is a time-series run. Those
    /// are driven by the measured angle ([`crate::system::ColumnDrive::Prescribed`]), so the
    /// column's friction against the housing, a function of the commanded speed alone, enters
    /// only the driver torque, T = … + T_C·tanh(ω/ω_C) + c·ω + (breakaway − T_C, held fixed)
    /// terms, and none of the states; the low-pass on the torque is linear. A summary row is
    /// a rig run under the PID driver, where the friction moves the column, and so is a run
    /// driven by its rig motor's set point.
    pub fn baseline_is_affine(&self) -> bool {
        self.items.iter().all(|i| match i {
            Item::Run(r) => self.commands[r].drive == crate::system::ColumnDrive::Prescribed,
            Item::Row(..) => false,
        })
    }

    /// The learnt residual column of baseline parameter `key` per unit of it (SI), for a
    /// model whose column Coulomb smoothing speed is `coulomb_speed`.
    pub fn affine_column(&self, key: &str, coulomb_speed: f64) -> Option<Vec<f64>> {
        let cache = self.affine_columns.lock().ok()?;
        cache
            .get(&(key.to_string(), coulomb_speed.to_bits()))
            .cloned()
    }

    /// Remember `column` (per unit of `key`, SI) for [`Evaluator::affine_column`].
    pub fn learn_affine_column(&self, key: &str, coulomb_speed: f64, column: Vec<f64>) {
        if let Ok(mut cache) = self.affine_columns.lock() {
            cache
                .entry((key.to_string(), coulomb_speed.to_bits()))
                .or_insert(column);
        }
    }

    /// Number of residual entries.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// True when there is nothing to compare.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Simulated value of every entry (column unit, unweighted), for each model.
    pub fn simulate_many(&self, models: &[Model]) -> Result<Vec<Vec<f64>>, SimError> {
        let jobs: Vec<(usize, usize)> = (0..models.len())
            .flat_map(|m| (0..self.items.len()).map(move |i| (m, i)))
            .collect();
        let rig = &self.campaign.rig;
        let results: Vec<Result<ItemValues, SimError>> = jobs
            .par_iter()
            .map(|&(m, i)| {
                let mut out = BTreeMap::new();
                match self.items[i] {
                    Item::Run(r) => {
                        let run = &self.campaign.runs[r];
                        let sim = simulate_run_with(
                            rig,
                            &models[m],
                            run,
                            &self.samples[&r],
                            &self.commands[&r],
                        )
                        .map_err(|e| {
                            e.in_context(|| {
                                format!(
                                    "run {:?} of {}, {}",
                                    run.name,
                                    run.data.path.display(),
                                    trial(&models[m])
                                )
                            })
                        })?;
                        for (c, v) in &sim.channels {
                            for (k, x) in sim.samples.iter().zip(v) {
                                out.insert((*c, *k, Direction::Still), *x);
                            }
                        }
                    }
                    Item::Row(s, r) => {
                        let summary = &self.campaign.summaries[s];
                        let sim = simulate_row(rig, &models[m], summary, r).map_err(|e| {
                            let row = &summary.table.rows[r];
                            e.in_context(|| {
                                format!(
                                    "{} line {}: {} rpm, {} bar, {}",
                                    summary.table.path.display(),
                                    row.line,
                                    crate::units::rpm(row.speed),
                                    row.relief / 1e5,
                                    trial(&models[m])
                                )
                            })
                        })?;
                        out.insert((Channel::SwTorque, 0, Direction::Clockwise), -sim.torque_cw);
                        out.insert(
                            (Channel::SwTorque, 0, Direction::Anticlockwise),
                            sim.torque_ccw,
                        );
                    }
                }
                Ok(out)
            })
            .collect();
        let mut per: Vec<BTreeMap<Item, ItemValues>> = vec![BTreeMap::new(); models.len()];
        for (&(m, i), r) in jobs.iter().zip(results) {
            per[m].insert(self.items[i], r?);
        }
        Ok(per
            .iter()
            .map(|maps| {
                self.labels
                    .iter()
                    .map(|l| {
                        let map = &maps[&l.item];
                        let key = match l.item {
                            Item::Run(_) => (l.channel, l.sample, Direction::Still),
                            Item::Row(..) => (l.channel, 0, l.direction),
                        };
                        map[&key]
                    })
                    .collect()
            })
            .collect())
    }

    /// Weighted residuals (model − measured) / σ of simulated values.
    pub fn weigh(&self, simulated: &[f64]) -> Vec<f64> {
        simulated
            .iter()
            .zip(&self.labels)
            .map(|(s, l)| (s - l.measured) / l.sigma)
            .collect()
    }

    /// Weighted residuals for each model, plus [`Evaluator::correction`] if set.
    pub fn residuals_many(&self, models: &[Model]) -> Result<Vec<Vec<f64>>, SimError> {
        let mut r = self.residuals_uncorrected(models)?;
        if let Some(c) = &self.correction {
            for v in &mut r {
                for (x, d) in v.iter_mut().zip(c) {
                    *x += d;
                }
            }
        }
        Ok(r)
    }

    /// Weighted residuals of each model, without [`Evaluator::correction`].
    pub fn residuals_uncorrected(&self, models: &[Model]) -> Result<Vec<Vec<f64>>, SimError> {
        Ok(self
            .simulate_many(models)?
            .iter()
            .map(|s| self.weigh(s))
            .collect())
    }
}

/// The values of a model's free parameters ([`parameters::baseline_and_effects`]) in their
/// display units, to name the trial of a fit whose run failed.
fn trial(model: &Model) -> String {
    let values: Vec<String> = parameters::baseline_and_effects(model)
        .iter()
        .map(|p| format!("{} = {:.6} {}", p.key, p.value / p.factor, p.unit))
        .collect();
    format!("model with {}", values.join(", "))
}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Item {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        let key = |i: &Item| match *i {
            Item::Run(r) => (0, r, 0),
            Item::Row(s, r) => (1, s, r),
        };
        key(self).cmp(&key(other))
    }
}

//! Error statistics by regime: for each channel, the RMS and mean of model − measured over all
//! samples, per run, per direction, per phase, per wheel speed and per relief pressure, with
//! the share of the channel's weighted squared error each group holds; and the groups ranked
//! by RMS over noise, so the first row is where the model fails most.

use std::collections::BTreeMap;

use crate::measurement::channel::Channel;
use crate::measurement::residuals::{Item, Label};

/// One group's error.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorRow {
    /// Channel.
    pub channel: Channel,
    /// Grouping: `all`, `run`, `direction`, `phase`, `speed`, `relief`.
    pub group: &'static str,
    /// Group value (run name, `CW`, `steady`, `10 rpm`, `100 bar`).
    pub value: String,
    /// Samples.
    pub n: usize,
    /// RMS of model − measured (column unit).
    pub rms: f64,
    /// Mean of model − measured (column unit).
    pub bias: f64,
    /// Mean σ of the group's samples (column unit).
    pub noise: f64,
    /// Share of the channel's weighted squared error (0..1).
    pub share: f64,
}

impl ErrorRow {
    /// RMS over noise.
    pub fn rms_over_noise(&self) -> f64 {
        self.rms / self.noise
    }
}

/// Name of an item for reports.
pub fn item_name(item: Item, run_names: &[String], summary_names: &[String]) -> String {
    match item {
        Item::Run(r) => run_names[r].clone(),
        Item::Row(s, r) => format!("{}#{}", summary_names[s], r + 1),
    }
}

/// Error rows for simulated values `simulated` (column unit, one per label); the "all" row of
/// each channel first, then every other group ranked by RMS over noise, worst first.
pub fn error_table(
    labels: &[Label],
    simulated: &[f64],
    run_names: &[String],
    summary_names: &[String],
) -> Vec<ErrorRow> {
    #[derive(Default)]
    struct Acc {
        n: usize,
        sum: f64,
        sum2: f64,
        wsum2: f64,
        sigma: f64,
    }
    let mut acc: BTreeMap<(Channel, &'static str, String), Acc> = BTreeMap::new();
    let mut total: BTreeMap<Channel, f64> = BTreeMap::new();
    for (l, s) in labels.iter().zip(simulated) {
        let e = s - l.measured;
        let groups = [
            ("all", "all".to_string()),
            ("run", item_name(l.item, run_names, summary_names)),
            ("direction", l.direction.label().to_string()),
            ("phase", l.phase.label().to_string()),
            ("speed", format!("{} rpm", l.speed_rpm)),
            l.condition(),
        ];
        // a road run has no nominal wheel speed (its condition is the vehicle speed)
        let groups = groups
            .into_iter()
            .filter(|(g, _)| *g != "speed" || l.speed_rpm.is_finite());
        for (g, v) in groups {
            let a = acc.entry((l.channel, g, v)).or_default();
            a.n += 1;
            a.sum += e;
            a.sum2 += e * e;
            a.wsum2 += (e / l.sigma).powi(2);
            a.sigma += l.sigma;
        }
        *total.entry(l.channel).or_default() += (e / l.sigma).powi(2);
    }
    let mut rows: Vec<ErrorRow> = acc
        .into_iter()
        .map(|((channel, group, value), a)| ErrorRow {
            channel,
            group,
            value,
            n: a.n,
            rms: (a.sum2 / a.n as f64).sqrt(),
            bias: a.sum / a.n as f64,
            noise: a.sigma / a.n as f64,
            share: a.wsum2 / total[&channel].max(f64::MIN_POSITIVE),
        })
        .collect();
    rows.sort_by(|a, b| {
        (b.group == "all")
            .cmp(&(a.group == "all"))
            .then(b.rms_over_noise().total_cmp(&a.rms_over_noise()))
    });
    rows
}

/// RMS of model − measured over the entries of one channel (column unit), optionally only
/// those a filter keeps.
pub fn rms(labels: &[Label], simulated: &[f64], keep: impl Fn(&Label) -> bool) -> f64 {
    let (mut n, mut s) = (0usize, 0.0);
    for (l, x) in labels.iter().zip(simulated) {
        if keep(l) {
            n += 1;
            s += (x - l.measured).powi(2);
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}

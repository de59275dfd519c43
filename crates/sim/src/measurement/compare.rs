//! `compare`: every measured run through the model with its measured input, and the errors by
//! channel, run and regime, ranked so the first line says where the model fails most.

use crate::error::SimError;
use crate::measurement::campaign::Campaign;
use crate::measurement::channel::Channel;
use crate::measurement::errors::{ErrorRow, error_table};
use crate::measurement::residuals::Evaluator;
use crate::model::Model;

/// Result of a comparison.
#[derive(Debug, Clone)]
pub struct Comparison<'a> {
    /// The prepared campaign (all items, every sample).
    pub evaluator: Evaluator<'a>,
    /// Simulated value of each entry (column unit).
    pub simulated: Vec<f64>,
    /// Error rows: per channel the overall row first, then the groups ranked worst first.
    pub errors: Vec<ErrorRow>,
    /// Plain statements of the largest failures.
    pub findings: Vec<String>,
}

/// Names of the runs and summaries, for reports.
pub fn names(campaign: &Campaign) -> (Vec<String>, Vec<String>) {
    (
        campaign.runs.iter().map(|r| r.name.clone()).collect(),
        campaign.summaries.iter().map(|s| s.name.clone()).collect(),
    )
}

/// Compare `model` with every run of `campaign`.
pub fn compare<'a>(campaign: &'a Campaign, model: &Model) -> Result<Comparison<'a>, SimError> {
    campaign.check_model(model)?;
    let evaluator = Evaluator::new(campaign, None, usize::MAX);
    let simulated = evaluator
        .simulate_many(std::slice::from_ref(model))?
        .remove(0);
    let (runs, sums) = names(campaign);
    let errors = error_table(&evaluator.labels, &simulated, &runs, &sums);
    let findings = findings(&errors, &evaluator.noise_source);
    Ok(Comparison {
        evaluator,
        simulated,
        errors,
        findings,
    })
}

/// The worst groups of each channel, and a direction split when the biases differ.
/// `noise_source`: whether each time-series channel's noise was stated or estimated (a
/// channel without an entry is weighted by the summary tables' stated uncertainty).
pub fn findings(
    errors: &[ErrorRow],
    noise_source: &std::collections::BTreeMap<Channel, &'static str>,
) -> Vec<String> {
    let mut out = Vec::new();
    let mut channels: Vec<_> = errors.iter().map(|e| e.channel).collect();
    channels.dedup();
    channels.sort();
    channels.dedup();
    for c in channels {
        let all = errors
            .iter()
            .find(|e| e.channel == c && e.group == "all")
            .unwrap();
        let source = match noise_source.get(&c) {
            Some(&"estimated") => "estimated from the data",
            Some(_) => "stated in the campaign",
            None => "the summary's stated uncertainty",
        };
        out.push(format!(
            "{c}: RMS error {:.4} {u} ({:.1}× the noise, σ {:.4} {u}, {source}), mean model − measured {:+.4} {u} (signed: clockwise angles and torques are negative)",
            all.rms,
            all.rms_over_noise(),
            all.noise,
            all.bias,
            u = c.unit(),
        ));
        // a grouping whose every entry has one value (one relief in the whole campaign)
        // points nowhere: the worst of it is all of it
        let levels = |group: &str| {
            errors
                .iter()
                .filter(|e| e.channel == c && e.group == group)
                .count()
        };
        if let Some(worst) = errors
            .iter()
            .find(|e| e.channel == c && e.group != "all" && e.group != "run" && levels(e.group) > 1)
        {
            out.push(format!(
                "{c}: fails most where {} = {}: RMS {:.4} {u} ({:.1}× the noise), mean model − measured {:+.4} {u}, {:.0} % of the squared error",
                worst.group,
                worst.value,
                worst.rms,
                worst.rms_over_noise(),
                worst.bias,
                100.0 * worst.share,
                u = c.unit(),
            ));
        }
        let dir = |v: &str| {
            errors
                .iter()
                .find(|e| e.channel == c && e.group == "direction" && e.value == v)
        };
        if let (Some(cw), Some(ccw)) = (dir("CW"), dir("CCW")) {
            // in magnitudes: clockwise values are negative, so its magnitude error is −bias
            let (m_cw, m_ccw) = (-cw.bias, ccw.bias);
            let noise = 0.5 * (cw.noise + ccw.noise);
            if (m_cw - m_ccw).abs() > 3.0 * noise && m_cw * m_ccw < 0.0 {
                out.push(format!(
                    "{c}: the error depends on direction: the model's magnitude is {} by {:.4} {u} clockwise and {} by {:.4} {u} anticlockwise (a symmetric model cannot produce such a split)",
                    if m_cw > 0.0 { "too large" } else { "too small" },
                    m_cw.abs(),
                    if m_ccw > 0.0 { "too large" } else { "too small" },
                    m_ccw.abs(),
                    u = c.unit(),
                ));
            }
        }
    }
    out
}

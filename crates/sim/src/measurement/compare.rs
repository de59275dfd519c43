//! `compare`: every measured run through the model with its measured input, and the errors by
//! channel, run and regime, ranked so the first line says where the model fails most.

use crate::error::SimError;
use crate::measurement::campaign::Campaign;
use crate::measurement::errors::{ErrorRow, error_table};
use crate::measurement::residuals::{Evaluator, Label};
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
    let findings = findings(&errors, &evaluator.labels);
    Ok(Comparison {
        evaluator,
        simulated,
        errors,
        findings,
    })
}

/// The worst groups of each channel, and a direction split when the biases differ.
pub fn findings(errors: &[ErrorRow], _labels: &[Label]) -> Vec<String> {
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
        out.push(format!(
            "{c}: RMS error {:.4} {} ({:.1}× noise), bias {:+.4}",
            all.rms,
            c.unit(),
            all.rms_over_noise(),
            all.bias
        ));
        if let Some(worst) = errors
            .iter()
            .find(|e| e.channel == c && e.group != "all" && e.group != "run")
        {
            out.push(format!(
                "{c}: fails most where {} = {}: RMS {:.4} {} ({:.1}× noise), bias {:+.4}, {:.0} % of the squared error",
                worst.group,
                worst.value,
                worst.rms,
                c.unit(),
                worst.rms_over_noise(),
                worst.bias,
                100.0 * worst.share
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
                    "{c}: the error depends on direction: the model's magnitude is {} by {:.4} {} clockwise and {} by {:.4} anticlockwise (a symmetric model cannot produce such a split)",
                    if m_cw > 0.0 { "too large" } else { "too small" },
                    m_cw.abs(),
                    c.unit(),
                    if m_ccw > 0.0 { "too large" } else { "too small" },
                    m_ccw.abs()
                ));
            }
        }
    }
    out
}

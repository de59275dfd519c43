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
            "{c}: RMS error {:.4} {u} ({:.1}× the noise, σ {:.4} {u}, {source}), mean model − measured {:+.4} {u} ({sign})",
            all.rms,
            all.rms_over_noise(),
            all.noise,
            all.bias,
            u = c.unit(),
            sign = if c.signed_by_direction() {
                "signed: clockwise angles and torques are negative"
            } else {
                "a magnitude, of one sign both directions"
            },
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
        if let (Some(cw), Some(ccw)) = (dir("CW"), dir("CCW"))
            && let Some(f) = direction_finding(c, cw, ccw)
        {
            out.push(f);
        }
    }
    out
}

/// The direction finding of channel `c` from its clockwise and anticlockwise error rows, or
/// `None` when the two do not differ beyond the noise. The error is read as a change of the
/// magnitude: a channel signed by direction (angles, torque) is negative clockwise, so its
/// clockwise magnitude error is −bias; a pressure or flow is a magnitude both ways. A split
/// (too large one way, too small the other, which no symmetric model produces) is stated only
/// when both parts are beyond the noise σ; otherwise the difference is stated as what it is.
fn direction_finding(c: Channel, cw: &ErrorRow, ccw: &ErrorRow) -> Option<String> {
    let (m_cw, m_ccw) = if c.signed_by_direction() {
        (-cw.bias, ccw.bias)
    } else {
        (cw.bias, ccw.bias)
    };
    let noise = 0.5 * (cw.noise + ccw.noise);
    if (m_cw - m_ccw).abs() <= 3.0 * noise {
        return None;
    }
    let u = c.unit();
    let part = |m: f64| {
        format!(
            "{} by {:.4} {u} ({:.2} σ)",
            if m > 0.0 { "too large" } else { "too small" },
            m.abs(),
            m.abs() / noise
        )
    };
    if m_cw * m_ccw < 0.0 && m_cw.abs() > noise && m_ccw.abs() > noise {
        Some(format!(
            "{c}: the error depends on direction: the model's magnitude is {} clockwise and {} anticlockwise (a symmetric model cannot produce such a split)",
            part(m_cw),
            part(m_ccw),
        ))
    } else {
        let (larger, smaller) = if m_cw.abs() > m_ccw.abs() {
            ("clockwise", "anticlockwise")
        } else {
            ("anticlockwise", "clockwise")
        };
        let why = if m_cw.abs().min(m_ccw.abs()) <= noise {
            format!("{smaller} it is within the noise (σ {noise:.4} {u}), so no split is shown")
        } else {
            "the same way both directions, not a split".to_string()
        };
        Some(format!(
            "{c}: the error is larger {larger}: the model's magnitude is {} clockwise and {} anticlockwise; {why}",
            part(m_cw),
            part(m_ccw),
        ))
    }
}

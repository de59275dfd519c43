//! Paper Table 2 as a campaign: the calibrated, symmetric baseline matches the mean of the
//! clockwise and anticlockwise torques but not their split; `diagnose` points at the
//! direction-dependent spring asymmetry; after `fit --with spring_asymmetry` the clockwise and
//! anticlockwise torques each match Table 2 within 3 %, the rows fitted for their largest
//! error as the campaign asks (`criterion = "worst row"`). Runs the shipped campaign
//! (sim/campaigns/table2.toml) on the paper's rig, one revolution each way: a shorter stroke
//! is not the same experiment (with 90° strokes the baseline's 50 rpm mean is 1.353 N·m
//! instead of 1.472, because the stroke ends before the pressures settle, and the fit then
//! trades the 50 rpm deficit against the 20 rpm row).

mod common;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::diagnose::{DiagnoseOptions, diagnose};
use hydrosteer_sim::measurement::fit::{FitOptions, fit};
use hydrosteer_sim::measurement::residuals::{Evaluator, Item};
use hydrosteer_sim::model::Model;

/// (CW error %, CCW error %) of a model's magnitudes per Table 2 row.
fn split_errors(c: &Campaign, model: &Model) -> Vec<(f64, f64)> {
    let ev = Evaluator::new(c, None, 300);
    let sim = ev
        .simulate_many(std::slice::from_ref(model))
        .unwrap()
        .remove(0);
    let mut rows = vec![(f64::NAN, f64::NAN); c.summaries[0].table.rows.len()];
    for (l, s) in ev.labels.iter().zip(&sim) {
        if let Item::Row(_, r) = l.item {
            let e = 100.0 * (s.abs() / l.measured.abs() - 1.0);
            if l.measured < 0.0 {
                rows[r].0 = e;
            } else {
                rows[r].1 = e;
            }
        }
    }
    rows
}

/// Measured 2026-12-24 with the shipped campaign's `criterion = "worst row"` and the chain
/// rule's Jacobian for it: CW/CCW after the fit −0.67/+2.23 % (1 rpm), −2.38/−2.14 % (10 rpm),
/// +2.41/−2.28 % (20 rpm), −2.19/+2.17 % (50 rpm); diagnose 42.2 s, fit 116.7 s; 160 s in all.
/// The margin to 3 % is 0.6 points (0.3 with differences of the raised entries, which ended
/// at 2.72 %). With the sum of squares the same fit left 20
/// rpm clockwise at +3.1 % (the smallest measured split of the four, 0.411 N·m, which neither
/// an offset nor a stiffness ratio follows; docs/measurement.md).
#[test]
fn table2_split_needs_spring_asymmetry_and_fits_within_3_percent() {
    assert!(common::real_tables(), "areas/ tables missing (README)");
    let c = Campaign::load(&common::repo().join("sim/campaigns/table2.toml")).unwrap();
    assert_eq!(
        c.summaries[0].criterion,
        hydrosteer_sim::measurement::campaign::RowCriterion::WorstRow
    );
    let model = c.rig.model.clone();
    let before = split_errors(&c, &model);
    println!("baseline CW/CCW errors (%): {before:?}");
    for (cw, ccw) in &before {
        assert!(
            *cw < -3.0 && *ccw > 3.0,
            "baseline should miss the split: {cw} {ccw}"
        );
    }
    let t = std::time::Instant::now();
    let d = diagnose(&c, &model, DiagnoseOptions::default()).unwrap();
    println!(
        "diagnose {:.1} s: {:?} ({}) {}",
        t.elapsed().as_secs_f64(),
        d.named,
        d.confidence.label(),
        d.statement
    );
    for cand in &d.rounds[0].candidates {
        println!(
            "  {:<18} screen {:5.1} % refit {:?} ΔBIC {:+.0} {}",
            cand.name,
            100.0 * cand.screened,
            cand.refitted,
            cand.delta_bic,
            cand.signature
        );
    }
    assert_eq!(d.rounds[0].candidates[0].name, "spring_asymmetry");
    assert_eq!(
        d.named.first().map(String::as_str),
        Some("spring_asymmetry")
    );
    let t = std::time::Instant::now();
    let f = fit(
        &c,
        &model,
        &["spring_asymmetry".to_string()],
        FitOptions::default(),
    )
    .unwrap();
    let after = split_errors(&c, &f.model);
    println!(
        "fit {:.1} s: {:?}; CW/CCW errors after (%): {after:?}",
        t.elapsed().as_secs_f64(),
        f.parameters
            .iter()
            .map(|p| format!(
                "{} = {:.4} ± {:.4} {}",
                p.free.key,
                p.value / p.free.factor,
                p.sigma / p.free.factor,
                p.free.unit
            ))
            .collect::<Vec<_>>()
    );
    for (cw, ccw) in &after {
        assert!(
            cw.abs() <= 3.0 && ccw.abs() <= 3.0,
            "after the fit: {cw:+.2} % / {ccw:+.2} %"
        );
    }
}

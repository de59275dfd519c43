//! `steer diagnose CAMPAIGN --model MODEL --out DIR`: fit the baseline's free parameters, then
//! rank the candidate effects of the library by how much of the remaining residual each
//! explains, with the signature behind it, a confidence and its reasons (method:
//! `hydrosteer_sim::measurement::diagnose`). Writes `diagnosis.json`, `candidates.csv` and,
//! when a cause is named, `model.toml` with it fitted.

use std::path::PathBuf;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::diagnose::{DiagnoseOptions, diagnose, expected_signature};
use hydrosteer_sim::measurement::fit::Fitted;
use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::output::write_text_atomic;

/// Arguments of `steer diagnose`.
#[derive(clap::Args)]
pub struct Args {
    /// Campaign file (sim/campaigns/*.toml).
    pub input: PathBuf,
    /// Model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Most samples per run and channel in the residual (at least 20).
    #[arg(long, default_value_t = 300, value_parser = crate::common::parse_max_points)]
    pub max_points: usize,
    /// Orbit-motor model of the search: "mean-value" (6–7× cheaper evaluations, anchored on
    /// the model as given; it can miss effects the chamber dynamics shape, such as stiction),
    /// "chambers" (a pressure state per chamber, whatever the model file says) or "as-model"
    /// (the model file's own): docs/measurement.md.
    #[arg(long, default_value = "mean-value", value_parser = SEARCH_ORBITS)]
    pub search_orbit: String,
}

/// Values of `--search-orbit`, one list for the parser, its help and its error.
const SEARCH_ORBITS: [&str; 3] = ["mean-value", "chambers", "as-model"];

/// A fitted parameter as JSON, in its display unit.
pub fn fitted_json(p: &Fitted) -> serde_json::Value {
    serde_json::json!({
        "key": p.free.key, "unit": p.free.unit,
        "start": p.free.value / p.free.factor,
        "value": p.value / p.free.factor,
        "sigma": if p.sigma.is_finite() { Some(p.sigma / p.free.factor) } else { None },
        "at_bound": p.at_bound,
    })
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    let campaign = Campaign::load(&args.input).map_err(|e| e.to_string())?;
    let model = Model::load(&args.model).map_err(|e| e.to_string())?;
    crate::cmd_compare::warn_of(&campaign);
    let mut opts = DiagnoseOptions::default();
    opts.fit.max_points = args.max_points;
    opts.search_orbit = match args.search_orbit.as_str() {
        "as-model" => None,
        // the parser admits only SEARCH_ORBITS
        other => Some(OrbitModel::parse(other).map_err(|e| format!("--search-orbit: {e}"))?),
    };
    let d = crate::progress::counting_runs("diagnose", || diagnose(&campaign, &model, opts))
        .map_err(|e| e.to_string())?;
    let mut csv = String::from(
        "round,included,rank,effect,explained_screen,explained_refit,chi2_per_n_after,delta_bic,absorbed_by_baseline,distinct_rms_at_bound_noise_units,model_evaluations,seconds,signature,expected_signature\n",
    );
    for (k, r) in d.rounds.iter().enumerate() {
        for (rank, c) in r.candidates.iter().enumerate() {
            csv.push_str(&format!(
                "{},{},{},{},{:.4},{},{:.4},{:.1},{:.4},{},{},{:.2},\"{}\",\"{}\"\n",
                k + 1,
                r.included.join("+"),
                rank + 1,
                c.name,
                c.screened,
                c.refitted.map_or(String::new(), |f| format!("{f:.4}")),
                c.rss / d.n as f64,
                c.delta_bic,
                c.separability.absorbed,
                c.separability
                    .distinct_rms_at_bound
                    .map_or(String::new(), |x| format!("{x:.3}")),
                c.evaluations,
                c.seconds,
                c.signature,
                expected_signature(&c.name)
            ));
        }
    }
    write_text_atomic(&args.out.join("candidates.csv"), &csv).map_err(|e| e.to_string())?;
    let json = serde_json::json!({
        "model": args.model.display().to_string(),
        "campaign": campaign.path.display().to_string(),
        "runs": crate::cmd_compare::setups_json(&campaign),
        "warnings": campaign.warnings,
        "statement": d.statement,
        "named": d.named,
        "confidence": d.confidence.label(),
        "reasons": d.reasons,
        "residual_entries": d.n,
        "search_orbit_model": d.search_orbit.map_or("as-model", |o| o.name()),
        "chi2_per_n": {
            "model_as_given": d.chi2_initial,
            "after_baseline_fit": d.chi2_baseline,
            "with_named_effects": d.chi2_as_given,
        },
        "baseline_fit": d.baseline.iter().map(fitted_json).collect::<Vec<_>>(),
        // how far these runs tell each candidate from the baseline's free parameters
        "separability": d.separability.iter().map(|(name, s)| serde_json::json!({
            "effect": name,
            "absorbed_by_baseline": s.absorbed,
            "distinct_rms_at_bound_noise_units": s.distinct_rms_at_bound,
            "probed_at_bound": s.probed_at_bound,
            "hard_to_detect": s.hard_to_detect(),
        })).collect::<Vec<_>>(),
        "rounds": d.rounds.iter().map(|r| serde_json::json!({
            "included": r.included,
            "candidates": r.candidates.iter().map(|c| serde_json::json!({
                "effect": c.name, "explained_screen": c.screened, "explained_refit": c.refitted,
                "chi2_per_n_after": c.rss / d.n as f64, "delta_bic": c.delta_bic,
                "parameters": c.parameters.iter().map(fitted_json).collect::<Vec<_>>(),
                "signature": c.signature, "expected_signature": expected_signature(&c.name),
                "cost": { "model_evaluations": c.evaluations, "seconds": c.seconds },
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "seconds": { "baseline_fit": d.baseline_seconds, "total": d.seconds },
    });
    write_text_atomic(
        &args.out.join("diagnosis.json"),
        &serde_json::to_string_pretty(&json).unwrap(),
    )
    .map_err(|e| e.to_string())?;
    if !d.named.is_empty() {
        crate::cmd_fit::write_model(&args.model, &d.model, &args.out.join("model.toml"))?;
    }
    note!(
        "steer: {} (confidence: {})",
        d.statement,
        d.confidence.label()
    );
    for r in &d.reasons {
        note!("steer:   {r}");
    }
    Ok(())
}

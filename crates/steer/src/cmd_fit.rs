//! `steer fit CAMPAIGN --model MODEL --with EFFECT... --out DIR`: fit the chosen effects'
//! magnitudes with the baseline's free parameters (method: `hydrosteer_sim::measurement::fit`);
//! report the error before and after per regime, the parameters with uncertainties, the
//! information criteria and the held-out error; write the updated model (`DIR/model.toml`,
//! table paths rewritten for its folder; with `--update-model` also the model file in place).

use std::path::{Path, PathBuf};

use hydrosteer_sim::measurement::campaign::{Campaign, RowCriterion};
use hydrosteer_sim::measurement::compare::names;
use hydrosteer_sim::measurement::errors::error_table;
use hydrosteer_sim::measurement::fit::{FitOptions, fit};
use hydrosteer_sim::measurement::residuals::{Item, Label};
use hydrosteer_sim::model::Model;
use hydrosteer_sim::output::write_text_atomic;

use crate::cmd_compare::{errors_csv, errors_json, summary_csv, write_run_outputs};
use crate::cmd_diagnose::fitted_json;

/// Arguments of `steer fit`.
#[derive(clap::Args)]
pub struct Args {
    /// Campaign file (sim/campaigns/*.toml).
    pub input: PathBuf,
    /// Model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Effects to switch on and fit (names from the library, docs/effects.md): repeated,
    /// space- or comma-separated (`--with compliance,spring_asymmetry`).
    #[arg(long = "with", num_args = 1.., value_delimiter = ',')]
    pub with: Vec<String>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Also rewrite the model file in place.
    #[arg(long)]
    pub update_model: bool,
    /// Most samples per run and channel in the residual (at least 20).
    #[arg(long, default_value_t = 300, value_parser = crate::common::parse_max_points)]
    pub max_points: usize,
}

/// Canonical absolute form of `p` (as given if it cannot be resolved).
fn absolute(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf())
}

/// `target` relative to folder `from` (both absolute).
fn relative(target: &Path, from: &Path) -> PathBuf {
    let t: Vec<_> = target.components().collect();
    let f: Vec<_> = from.components().collect();
    let common = t.iter().zip(&f).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..f.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}

/// The model file's text with `[column.friction]` and `[effects.*]` from `fitted`, table
/// paths (`table`, `spring`) rewritten relative to the folder of `dest`.
pub fn model_text(source: &Path, fitted: &Model, dest: &Path) -> Result<String, String> {
    let text = std::fs::read_to_string(source).map_err(|e| format!("{}: {e}", source.display()))?;
    let text = crate::cmd_calibrate::rewrite_column_friction(&text, &fitted.column_friction)
        .map_err(|e| format!("{}: {e}", source.display()))?;
    let src_dir = absolute(source.parent().unwrap_or(Path::new(".")));
    std::fs::create_dir_all(dest.parent().unwrap_or(Path::new(".")))
        .map_err(|e| format!("{}: {e}", dest.display()))?;
    let dest_dir = absolute(dest.parent().unwrap_or(Path::new(".")));
    let mut out = String::new();
    let mut in_effects = false;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            in_effects = trimmed.starts_with("[effects");
        }
        if in_effects {
            continue; // replaced below
        }
        let key = trimmed.split('=').next().unwrap_or("").trim();
        let rest = trimmed.split_once('=').map(|x| x.1.trim()).unwrap_or("");
        if (key == "table" || key == "spring") && rest.starts_with('"') && src_dir != dest_dir {
            let end = rest[1..].find('"').map(|k| k + 1).unwrap_or(rest.len());
            let rel = &rest[1..end];
            let comment = &rest[(end + 1).min(rest.len())..];
            let new = relative(&absolute(&src_dir.join(rel)), &dest_dir);
            out.push_str(&format!("{key} = {:?}{comment}\n", new.to_string_lossy()));
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    let effects = fitted.effects.to_toml();
    if !fitted.effects.is_empty() {
        out.push_str("\n# effects fitted by `steer fit` / `steer diagnose`\n");
        out.push_str(&toml::to_string(&effects).map_err(|e| e.to_string())?);
    }
    Ok(out)
}

/// Write the fitted model next to the outputs (atomic).
pub fn write_model(source: &Path, fitted: &Model, dest: &Path) -> Result<(), String> {
    let text = model_text(source, fitted, dest)?;
    write_text_atomic(dest, &text).map_err(|e| e.to_string())?;
    // read it back: a file this command writes must load
    Model::load(dest).map_err(|e| format!("the written model does not load: {e}"))?;
    Ok(())
}

/// Largest |model / measured − 1| (%) over the rows of summary table `s` in `simulated`.
fn worst_row_percent(labels: &[Label], simulated: &[f64], s: usize) -> f64 {
    labels
        .iter()
        .zip(simulated)
        .filter(|(l, _)| matches!(l.item, Item::Row(k, _) if k == s))
        .map(|(l, v)| 100.0 * (v.abs() / l.measured.abs() - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    if args.with.is_empty() {
        return Err("--with needs at least one effect".into());
    }
    // a repeated effect would be fitted as two parameters of one magnitude
    for (k, name) in args.with.iter().enumerate() {
        if args.with[..k].contains(name) {
            return Err(format!(
                "--with {}: effect `{name}` is named twice; name each effect once",
                args.with.join(",")
            ));
        }
    }
    let campaign = Campaign::load(&args.input).map_err(|e| e.to_string())?;
    let model = Model::load(&args.model).map_err(|e| e.to_string())?;
    let opts = FitOptions {
        max_points: args.max_points,
        ..FitOptions::default()
    };
    let f = crate::progress::counting_runs("fit", || fit(&campaign, &model, &args.with, opts))
        .map_err(|e| e.to_string())?;
    let (runs, sums) = names(&campaign);
    let before = error_table(&f.labels, &f.before, &runs, &sums);
    let after = error_table(&f.labels, &f.after, &runs, &sums);
    write_text_atomic(&args.out.join("errors_before.csv"), &errors_csv(&before))
        .map_err(|e| e.to_string())?;
    write_text_atomic(&args.out.join("errors_after.csv"), &errors_csv(&after))
        .map_err(|e| e.to_string())?;
    let series: [(&str, &[f64]); 2] = [("before", &f.before), ("after", &f.after)];
    write_run_outputs(&args.out, &campaign, &f.labels, &series)?;
    if !campaign.summaries.is_empty() {
        write_text_atomic(
            &args.out.join("summary_rows.csv"),
            &summary_csv(&f.labels, &series, &sums),
        )
        .map_err(|e| e.to_string())?;
    }
    let (c0, c1) = f.criteria;
    let mut warnings = campaign.warnings.clone();
    if c1.bic - c0.bic > -10.0 {
        warnings.push(format!(
            "BIC improves by only {:.1} (< 10): the added parameters are not clearly supported; the fit may be over-fitting",
            c0.bic - c1.bic
        ));
    }
    if let Some((b, a)) = f.held_out_torque_rms {
        if a >= b {
            warnings.push(format!(
                "held-out torque error did not fall ({b:.4} → {a:.4} N·m): the fit does not generalise"
            ));
        }
    } else {
        warnings.push(
            "no run is marked held_out: over-fitting is judged by the information criteria only"
                .into(),
        );
    }
    let dest = args.out.join("model.toml");
    write_model(&args.model, &f.model, &dest)?;
    if args.update_model {
        write_model(&args.model, &f.model, &args.model)?;
    }
    let pairs = |rows: &[hydrosteer_sim::measurement::errors::ErrorRow]| {
        errors_json(
            &rows
                .iter()
                .filter(|e| e.group != "run")
                .cloned()
                .collect::<Vec<_>>(),
        )
    };
    // how each summary table's rows were fitted, and their largest error before and after
    let tables: Vec<serde_json::Value> = campaign
        .summaries
        .iter()
        .enumerate()
        .map(|(s, t)| {
            // a held-out table is not among the fitted items (its error is in held_out_*)
            let fitted = f
                .labels
                .iter()
                .any(|l| matches!(l.item, Item::Row(k, _) if k == s));
            let percent = |sim: &[f64]| fitted.then(|| worst_row_percent(&f.labels, sim, s));
            serde_json::json!({
                "summary": t.name,
                "criterion": match t.criterion {
                    RowCriterion::SumOfSquares => "sum of squares",
                    RowCriterion::WorstRow => "worst row",
                },
                "held_out": t.held_out,
                "worst_row_error_before_percent": percent(&f.before),
                "worst_row_error_after_percent": percent(&f.after),
            })
        })
        .collect();
    let json = serde_json::json!({
        "model": args.model.display().to_string(),
        "campaign": campaign.path.display().to_string(),
        "runs": crate::cmd_compare::setups_json(&campaign),
        "summaries": tables,
        "with": args.with,
        "parameters": f.parameters.iter().map(fitted_json).collect::<Vec<_>>(),
        "criteria": {
            // weighted: Σ ((model − measured) / σ)², so χ²/n = 1 is the noise level
            "before": { "n": c0.n, "k": c0.k, "weighted_rss": c0.rss, "chi2_per_n": c0.rss / c0.n.max(1) as f64, "aic": c0.aic, "bic": c0.bic },
            "after": { "n": c1.n, "k": c1.k, "weighted_rss": c1.rss, "chi2_per_n": c1.rss / c1.n.max(1) as f64, "aic": c1.aic, "bic": c1.bic },
        },
        "held_out_torque_rms_Nm": f.held_out_torque_rms.map(|(b, a)| serde_json::json!({"before": b, "after": a})),
        "errors_before": pairs(&before),
        "errors_after": pairs(&after),
        "warnings": warnings,
        "gauss_newton_iterations": f.iterations,
        "model_evaluations": f.evaluations,
        "written_model": dest.display().to_string(),
    });
    write_text_atomic(
        &args.out.join("fit.json"),
        &serde_json::to_string_pretty(&json).unwrap(),
    )
    .map_err(|e| e.to_string())?;
    for p in &f.parameters {
        let value = p.value / p.free.factor;
        // a unitless parameter (a ratio) has no unit and no space before it
        let unit = if p.free.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", p.free.unit)
        };
        // NaN σ: on a bound (the curvature there says nothing of the spread) or a singular J
        let spread = if p.at_bound {
            " (on a bound: no uncertainty)".to_string()
        } else if p.sigma.is_finite() {
            format!(" ± {:.2e}{unit}", p.sigma / p.free.factor)
        } else {
            " (uncertainty not determined: the data do not separate this parameter from the \
             others)"
                .to_string()
        };
        note!("steer: {} = {value:.5}{unit}{spread}", p.free.key);
    }
    for (b, a) in before.iter().zip(&after).filter(|(b, _)| b.group == "all") {
        note!(
            "steer: {}: RMS {:.4} → {:.4} {}",
            b.channel,
            b.rms,
            after
                .iter()
                .find(|x| x.group == "all" && x.channel == b.channel)
                .map_or(a.rms, |x| x.rms),
            b.channel.unit()
        );
    }
    for t in &tables {
        let name = t["summary"].as_str().unwrap_or_default();
        let how = if t["criterion"] == "worst row" {
            "for its largest weighted error (norm 16)"
        } else {
            "for its sum of squared weighted errors"
        };
        match (
            t["worst_row_error_before_percent"].as_f64(),
            t["worst_row_error_after_percent"].as_f64(),
        ) {
            (Some(b), Some(a)) => note!(
                "steer: {name}: fitted {how}; largest relative error of a mean {b:.2} % → {a:.2} %"
            ),
            _ => note!("steer: {name}: held out, not fitted"),
        }
    }
    for w in &warnings {
        note!("steer: warning: {w}");
    }
    Ok(())
}

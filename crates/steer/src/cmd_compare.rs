//! `steer compare CAMPAIGN --model MODEL --out DIR`: every measured run through the model with
//! its measured input; errors per channel, run and regime, ranked worst first; plots.
//!
//! Writes `errors.csv` (all groups, worst first after each channel's overall row),
//! `summary.json` (findings, noise levels, masked samples), `summary_rows.csv` (summary
//! tables), `runs/<run>.csv` and `plots/<run>_<channel>.svg`. The table and plot writers here
//! are shared with `steer diagnose` and `steer fit`.

use std::path::PathBuf;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::compare::{compare, names};
use hydrosteer_sim::model::Model;
use hydrosteer_sim::output::write_text_atomic;

use std::collections::BTreeMap;
use std::path::Path;

use hydrosteer_plot::{Chart, write_panels};
use hydrosteer_sim::measurement::channel::Channel;
use hydrosteer_sim::measurement::errors::ErrorRow;
use hydrosteer_sim::measurement::residuals::{Item, Label};

/// Arguments of `steer compare`.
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
}

/// What each run and summary table of a campaign was simulated as (its setup, in the units a
/// campaign file is written in), for the JSON summaries: a report read later must say which
/// rig pressure, vehicle speed or tractor each error belongs to.
pub fn setups_json(campaign: &Campaign) -> serde_json::Value {
    use hydrosteer_sim::measurement::campaign::Setup;
    let runs = campaign.runs.iter().map(|r| {
        let setup = match &r.setup {
            Setup::Rig { relief } => serde_json::json!({
                "setup": "rig",
                "rig": campaign.rig.path.display().to_string(),
                "relief_bar": relief / 1e5,
                "supply_flow_L_min": r.supply_flow.map(|q| q * 60_000.0),
            }),
            Setup::Vehicle {
                speed,
                engine_speed,
                tractor,
            } => serde_json::json!({
                "setup": "vehicle",
                "tractor": tractor.path.display().to_string(),
                "vehicle_speed_km_h": hydrosteer_sim::units::km_h(*speed),
                "engine_speed_rpm": hydrosteer_sim::units::rpm(*engine_speed),
            }),
        };
        let (t0, t1) = (r.data.time[0], r.data.time[r.data.time.len() - 1]);
        serde_json::json!({
            "run": r.name,
            "csv": r.data.path.display().to_string(),
            "samples": r.data.time.len(),
            "duration_s": t1 - t0,
            "channels": r.data.outputs().iter().map(|c| c.column()).collect::<Vec<_>>(),
            "driven_by": r.data.drive().column(),
            "held_out": r.held_out,
            "simulated_as": setup,
        })
    });
    let summaries = campaign.summaries.iter().map(|s| {
        serde_json::json!({
            "summary": s.name,
            "table": s.table.path.display().to_string(),
            "rows": s.table.rows.len(),
            "held_out": s.held_out,
            "simulated_as": {
                "setup": "rig",
                "rig": campaign.rig.path.display().to_string(),
                "supply_flow_L_min": s.supply_flow.map(|q| q * 60_000.0),
            },
        })
    });
    serde_json::Value::Array(runs.chain(summaries).collect())
}

/// Noise and masking facts of a campaign for the JSON summaries.
pub fn campaign_json(
    campaign: &Campaign,
    ev: &hydrosteer_sim::measurement::residuals::Evaluator,
) -> serde_json::Value {
    serde_json::json!({
        "campaign": campaign.path.display().to_string(),
        "runs": setups_json(campaign),
        "warnings": campaign.warnings,
        "noise": ev.noise.iter().map(|(c, s)| serde_json::json!({
            "channel": c.column(), "sigma": s, "unit": c.unit(), "source": ev.noise_source[c],
        })).collect::<Vec<_>>(),
        "masked": campaign.runs.iter().filter(|r| !r.data.masked.is_empty()).map(|r| serde_json::json!({
            "run": r.name, "cells": r.data.masked.len(),
            "first": r.data.masked.iter().take(10).map(|m| serde_json::json!({
                "line": m.line, "channel": m.channel.column(), "time_s": m.time})).collect::<Vec<_>>(),
        })).chain(campaign.summaries.iter().filter(|s| !s.table.masked.is_empty()).map(|s| serde_json::json!({
            "summary": s.name, "cells": s.table.masked.iter().map(|(l, c)| format!("line {l} {c}")).collect::<Vec<_>>(),
        }))).collect::<Vec<_>>(),
        "oil_temperature_C": campaign.runs.iter().filter_map(|r| r.oil_temperature.map(|t| serde_json::json!({
            "run": r.name, "temperature_C": t,
            "note": "recorded only: the model's viscosity is fixed"}))).collect::<Vec<_>>(),
    })
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    let campaign = Campaign::load(&args.input).map_err(|e| e.to_string())?;
    let model = Model::load(&args.model).map_err(|e| e.to_string())?;
    warn_of(&campaign);
    let c = crate::progress::counting_runs("compare", || compare(&campaign, &model))
        .map_err(|e| e.to_string())?;
    let (_, sums) = names(&campaign);
    let series: [(&str, &[f64]); 1] = [("model", &c.simulated)];
    write_run_outputs(&args.out, &campaign, &c.evaluator.labels, &series)?;
    if !campaign.summaries.is_empty() {
        write_text_atomic(
            &args.out.join("summary_rows.csv"),
            &summary_csv(&c.evaluator.labels, &series, &sums),
        )
        .map_err(|e| e.to_string())?;
    }
    write_text_atomic(&args.out.join("errors.csv"), &errors_csv(&c.errors))
        .map_err(|e| e.to_string())?;
    for f in &c.findings {
        note!("steer: {f}");
    }
    let json = serde_json::json!({
        "model": args.model.display().to_string(),
        "measurement": campaign_json(&campaign, &c.evaluator),
        "findings": c.findings,
        "worst": errors_json(&c.errors.iter().filter(|e| e.group != "all" && e.group != "run").take(10).cloned().collect::<Vec<_>>()),
        "overall": errors_json(&c.errors.iter().filter(|e| e.group == "all").cloned().collect::<Vec<_>>()),
    });
    write_text_atomic(
        &args.out.join("summary.json"),
        &serde_json::to_string_pretty(&json).unwrap(),
    )
    .map_err(|e| e.to_string())
}

/// Print what the campaign's data leave the model to assume ([`Campaign::warnings`]).
pub fn warn_of(campaign: &Campaign) {
    for w in &campaign.warnings {
        note!("steer: warning: {w}");
    }
}

// ---- shared report writers (also used by cmd_diagnose and cmd_fit) ----

/// Error rows as CSV text.
pub fn errors_csv(rows: &[ErrorRow]) -> String {
    let mut s = String::from(
        "channel,group,value,samples,rms,bias,noise,rms_over_noise,share_of_squared_error\n",
    );
    for e in rows {
        s.push_str(&format!(
            "{},{},{},{},{:.6},{:+.6},{:.6},{:.3},{:.4}\n",
            e.channel,
            e.group,
            e.value,
            e.n,
            e.rms,
            e.bias,
            e.noise,
            e.rms_over_noise(),
            e.share
        ));
    }
    s
}

/// Error rows as JSON.
pub fn errors_json(rows: &[ErrorRow]) -> serde_json::Value {
    serde_json::Value::Array(
        rows.iter()
            .map(|e| {
                serde_json::json!({
                    "channel": e.channel.column(), "unit": e.channel.unit(), "group": e.group,
                    "value": e.value, "samples": e.n, "rms": e.rms, "bias": e.bias,
                    "noise": e.noise, "rms_over_noise": e.rms_over_noise(), "share": e.share,
                })
            })
            .collect(),
    )
}

/// Per time-series run: `<run>_<channel>.svg` panels (measured and model against time;
/// residual against time; residual against angle) and `<run>.csv` with every channel.
pub fn write_run_outputs(
    out: &Path,
    campaign: &Campaign,
    labels: &[Label],
    series: &[(&str, &[f64])],
) -> Result<(), String> {
    // (run, channel) -> [(sample, label index)]
    let mut groups: BTreeMap<(usize, Channel), Vec<usize>> = BTreeMap::new();
    for (k, l) in labels.iter().enumerate() {
        if let Item::Run(r) = l.item {
            groups.entry((r, l.channel)).or_default().push(k);
        }
    }
    let mut per_run: BTreeMap<usize, String> = BTreeMap::new();
    let mut plots = std::collections::BTreeSet::new();
    for ((r, c), ks) in &groups {
        let run = &campaign.runs[*r];
        let t = &run.data.time;
        let angle = run.data.get(Channel::SwAngle).unwrap();
        // a gap in the samples (masked cells) breaks every line there instead of bridging it
        let gaps = gap_starts(t, ks.iter().map(|&k| labels[k].sample));
        let broken = |points: Vec<(f64, f64)>| break_at(points, &gaps);
        let measured = broken(
            ks.iter()
                .map(|&k| (t[labels[k].sample], labels[k].measured))
                .collect(),
        );
        let mut main = Chart::new(
            format!("{} {}", run.name, c),
            "time (s)",
            format!("{} ({})", c.column(), c.unit()),
        )
        .dashed_line("measured", measured);
        // The residual panels start with the measured line's zero, dashed like it above, so
        // that every model keeps its colour of the top panel and zero is drawn.
        let res_label = format!("{} residual, model − measured ({})", c.column(), c.unit());
        let span = |xs: &mut dyn Iterator<Item = f64>| {
            xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            })
        };
        let (t0, t1) = span(&mut ks.iter().map(|&k| t[labels[k].sample]));
        let (a0, a1) = span(&mut ks.iter().map(|&k| angle[labels[k].sample]));
        let mut res_t = Chart::new(
            format!("{} {c}: residual against time", run.name),
            "time (s)",
            res_label.as_str(),
        )
        .dashed_line("zero (measured)", vec![(t0, 0.0), (t1, 0.0)]);
        let mut res_a = Chart::new(
            format!("{} {c}: residual against steering-wheel angle", run.name),
            "steering-wheel angle (deg)",
            res_label.as_str(),
        )
        .dashed_line("zero (measured)", vec![(a0, 0.0), (a1, 0.0)]);
        for (name, sim) in series {
            main = main.line(
                *name,
                broken(ks.iter().map(|&k| (t[labels[k].sample], sim[k])).collect()),
            );
            res_t = res_t.line(
                *name,
                broken(
                    ks.iter()
                        .map(|&k| (t[labels[k].sample], sim[k] - labels[k].measured))
                        .collect(),
                ),
            );
            res_a = res_a.line(
                *name,
                broken(
                    ks.iter()
                        .map(|&k| (angle[labels[k].sample], sim[k] - labels[k].measured))
                        .collect(),
                ),
            );
        }
        let file = format!("{}_{}.svg", run.name, c.column());
        write_panels(&out.join("plots").join(&file), &[main, res_t, res_a], 1)
            .map_err(|e| e.to_string())?;
        plots.insert(file);
        let csv = per_run.entry(*r).or_default();
        for &k in ks {
            let l = &labels[k];
            csv.push_str(&format!(
                "{:.6},{:.6},{},{},{},{:.6}",
                t[l.sample],
                angle[l.sample],
                c.column(),
                l.direction.label(),
                l.phase.label(),
                l.measured
            ));
            for (_, sim) in series {
                csv.push_str(&format!(",{:.6}", sim[k]));
            }
            csv.push('\n');
        }
    }
    let csvs: std::collections::BTreeSet<String> = per_run
        .keys()
        .map(|&r| format!("{}.csv", campaign.runs[r].name))
        .collect();
    for (r, body) in per_run {
        let mut head = String::from("time_s,sw_angle_deg,channel,direction,phase,measured");
        for (name, _) in series {
            head.push_str(&format!(",{name}"));
        }
        head.push('\n');
        write_text_atomic(
            &out.join("runs")
                .join(format!("{}.csv", campaign.runs[r].name)),
            &(head + &body),
        )
        .map_err(|e| e.to_string())?;
    }
    remove_stale(&out.join("runs"), "csv", &csvs)?;
    remove_stale(&out.join("plots"), "svg", &plots)
}

/// Sample intervals beyond which a line is broken: longer than a few of the plotted points'
/// own (median) intervals is a gap, not the sampling.
const GAP_INTERVALS: f64 = 4.0;

/// Positions in the plotted sequence `samples` (indices into `time`) before which the time
/// step exceeds [`GAP_INTERVALS`] median steps of the sequence (the median of the plotted
/// steps, as a fit plots every stride-th sample).
fn gap_starts(time: &[f64], samples: impl Iterator<Item = usize>) -> Vec<usize> {
    let t: Vec<f64> = samples.map(|k| time[k]).collect();
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return Vec::new();
    }
    dt.sort_by(f64::total_cmp);
    let limit = GAP_INTERVALS * dt[dt.len() / 2];
    (1..t.len()).filter(|&j| t[j] - t[j - 1] > limit).collect()
}

/// `points` with a non-finite point before each position of `gaps` (the plot library splits a
/// line there).
fn break_at(points: Vec<(f64, f64)>, gaps: &[usize]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(points.len() + gaps.len());
    let mut next = gaps.iter().peekable();
    for (j, p) in points.into_iter().enumerate() {
        if next.next_if(|&&g| g == j).is_some() {
            out.push((f64::NAN, f64::NAN));
        }
        out.push(p);
    }
    out
}

/// Remove the files of `folder` ending in `.ext` that are not in `written`: a reused --out
/// must not keep an earlier campaign's runs and plots beside the new report. Only that one
/// kind of file in that one folder is touched; a missing folder has nothing stale.
fn remove_stale(
    folder: &Path,
    ext: &str,
    written: &std::collections::BTreeSet<String>,
) -> Result<(), String> {
    let entries = match std::fs::read_dir(folder) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(format!("{}: {e}", folder.display())),
    };
    for entry in entries {
        let entry = entry.map_err(|e| format!("{}: {e}", folder.display()))?;
        let path = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_kind = path.extension().is_some_and(|x| x == ext)
            && entry.file_type().is_ok_and(|t| t.is_file());
        if is_kind && !written.contains(&name) {
            std::fs::remove_file(&path)
                .map_err(|e| format!("{}: cannot remove the stale file: {e}", path.display()))?;
        }
    }
    Ok(())
}

/// Summary rows: measured and model mean torques (magnitudes) as CSV.
pub fn summary_csv(labels: &[Label], series: &[(&str, &[f64])], names: &[String]) -> String {
    let mut s = String::from("summary,row,speed_rpm,relief_bar,direction,measured_Nm");
    for (n, _) in series {
        s.push_str(&format!(",{n}_Nm,{n}_error_percent"));
    }
    s.push('\n');
    for (k, l) in labels.iter().enumerate() {
        if let Item::Row(sm, r) = l.item {
            s.push_str(&format!(
                "{},{},{},{},{},{:.4}",
                names[sm],
                r + 1,
                l.speed_rpm,
                l.relief_bar,
                l.direction.label(),
                l.measured.abs()
            ));
            for (_, sim) in series {
                s.push_str(&format!(
                    ",{:.4},{:+.2}",
                    sim[k].abs(),
                    100.0 * (sim[k].abs() / l.measured.abs() - 1.0)
                ));
            }
            s.push('\n');
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_of_masked_samples_breaks_the_line() {
        // 10 ms sampling, samples 60..140 (0.6–1.4 s) masked
        let time: Vec<f64> = (0..200).map(|k| k as f64 * 0.01).collect();
        let kept: Vec<usize> = (0..200).filter(|k| !(60..140).contains(k)).collect();
        let gaps = gap_starts(&time, kept.iter().copied());
        assert_eq!(gaps, vec![60]);
        let points: Vec<(f64, f64)> = kept.iter().map(|&k| (time[k], 1.0)).collect();
        let broken = break_at(points, &gaps);
        assert_eq!(broken.len(), kept.len() + 1);
        assert!(broken[60].0.is_nan() && broken[59].0 < 0.6 && broken[61].0 > 1.39);
        // every 5th sample (a fit's stride) is sampling, not a gap
        assert!(gap_starts(&time, (0..200).step_by(5)).is_empty());
    }
}

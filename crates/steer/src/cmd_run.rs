//! `steer run` (issue 6): one manoeuvre on the tractor. Writes `timeseries.csv` (units in the
//! column names), `summary.json` and the plots (`time.svg`, `loop.svg`, with a baseline peak
//! `loop_normalised.svg`, for emergency steering `emergency_torque_vs_dp.svg`) into `--out`.
//! Everything is made before anything is moved into `--out`, so a failure writes nothing.
//!
//! The tractor is, in order: `--tractor`, the manoeuvre's own `tractor` key, or
//! `../models/tractor.toml` beside the manoeuvre's folder (the shipped layout
//! `sim/manoeuvres` + `sim/models`). The steering unit is the tractor's `base`, or `--model`.

use std::path::{Path, PathBuf};

use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::study::freshness::ensure_tables_fresh_report;
use hydrosteer_sim::units::Kind;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{run_manoeuvre, write_outputs};

/// Arguments of `steer run`.
#[derive(clap::Args)]
pub struct Args {
    /// Manoeuvre file, e.g. sim/manoeuvres/sine_75deg_0p2hz.toml.
    pub input: PathBuf,
    /// Tractor file (default: the manoeuvre's `tractor` key, else ../models/tractor.toml
    /// beside the manoeuvre's folder).
    #[arg(long)]
    pub tractor: Option<PathBuf>,
    /// Steering-unit model instead of the tractor's `base`.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Peak torque of the baseline, e.g. "3.2 N·m": the loop is also drawn normalised by it.
    #[arg(long)]
    pub baseline_peak: Option<String>,
    /// Model every orbit set as "chambers" (a pressure state per chamber: commutation and
    /// ripple) or "mean-value" (displacement and leakage, no chamber states: several times
    /// faster); default: each set's `model` key in the model file.
    #[arg(long)]
    pub orbit_model: Option<String>,
}

/// The tractor file to use (see the module doc).
fn tractor_path(args: &Args, manoeuvre: &Manoeuvre) -> Result<PathBuf, String> {
    if let Some(t) = &args.tractor {
        return Ok(t.clone());
    }
    if let Some(t) = &manoeuvre.tractor {
        return Ok(t.clone());
    }
    let folder = args.input.parent().unwrap_or(Path::new("."));
    let guess = folder.join("../models/tractor.toml");
    if guess.is_file() {
        Ok(guess)
    } else {
        Err(format!(
            "{}: the manoeuvre names no tractor and {} does not exist: pass --tractor FILE or add `tractor = \"path/to/tractor.toml\"` to the manoeuvre",
            args.input.display(),
            guess.display()
        ))
    }
}

/// Parse `--baseline-peak` ("3.2 N·m") to N·m.
fn baseline_peak(text: &str) -> Result<f64, String> {
    let v = crate::common::option_quantity("--baseline-peak", text, Kind::Torque)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!(
            "--baseline-peak: \"{text}\" must be a positive torque, e.g. \"3.2 N·m\""
        ))
    }
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    // check every input before the run, so a typo costs no simulation
    let baseline = args
        .baseline_peak
        .as_deref()
        .map(baseline_peak)
        .transpose()?;
    let orbit_model = args
        .orbit_model
        .as_deref()
        .map(|t| OrbitModel::parse(t).map_err(|m| format!("--orbit-model: {m}")))
        .transpose()?;
    let manoeuvre = Manoeuvre::load(&args.input).map_err(|e| e.to_string())?;
    let tractor_file = tractor_path(&args, &manoeuvre)?;
    let tractor = TractorConfig::load(&tractor_file).map_err(|e| e.to_string())?;
    let model_file = args.model.clone().unwrap_or_else(|| tractor.base.clone());
    // A geometry edit (valve parameter file, a new STL) makes the tables stale: rebuild them
    // through the geometry library before the model loads them.
    let fresh = ensure_tables_fresh_report(&model_file).map_err(|e| e.to_string())?;
    for note in &fresh.notes {
        note!("steer run: {note}");
    }
    for file in &fresh.regenerated {
        note!("steer run: regenerated {}", tidy(file).display());
    }
    let mut model = Model::load(&model_file).map_err(|e| e.to_string())?;
    if let Some(kind) = orbit_model {
        model.set_orbit_model(kind);
    }
    let label = format!("{} on the tractor", args.input.display());
    let result = crate::progress::ticking(&label, || run_manoeuvre(&model, &tractor, &manoeuvre))
        .map_err(|e| {
        format!(
            "{} on {} with {}: {e}",
            args.input.display(),
            tractor_file.display(),
            model_file.display()
        )
    })?;
    write_outputs(&result, &args.out, baseline).map_err(|e| e.to_string())?;
    let s = &result.summary;
    say!(
        "{}: {:.1} s simulated in {:.3} s ({:.0}× real time), {} steps",
        args.input.display(),
        s.duration_s,
        s.wall_time_s,
        s.real_time_factor,
        s.solver.steps
    );
    say!(
        "  peak torque {:+.3} / {:+.3} N·m, loop area {:.3} J per cycle, wheels up to {:.2}° / {:.2}°",
        s.peak_torque_positive_Nm,
        s.peak_torque_negative_Nm,
        s.loop_area_J_per_cycle,
        s.max_wheel_angle_deg[0],
        s.max_wheel_angle_deg[1]
    );
    for r in &s.reversals {
        say!(
            "  reversal at {:.2} s, {:+.1}°: step {:+.3} N·m, sign change {}",
            r.time_s,
            r.angle_deg,
            r.torque_step_Nm,
            match (r.sign_change_angle_deg, r.sign_change_travel_deg) {
                (Some(a), Some(d)) => format!("at {a:+.1}° ({d:.1}° after the reversal)"),
                _ => "none before the next reversal".to_string(),
            }
        );
    }
    if let Some(e) = &s.emergency {
        say!(
            "  emergency: {:.1} N·m at {:.1} bar across the cylinders ({:.1} bar across the {:.1} cm³/rev set); Δp·V/(2π) = {:.1} N·m (cylinders), {:.1} N·m (orbit)",
            e.torque_Nm,
            e.cylinder_dp_bar,
            e.orbit_dp_bar,
            e.displacement_cm3_per_rev,
            e.ideal_torque_cylinder_Nm,
            e.ideal_torque_orbit_Nm
        );
    }
    say!(
        "  balances: volume {:.1e}, energy {:.1e}; written to {}",
        s.volume_balance.relative_error,
        s.energy_balance.relative_error,
        args.out.display()
    );
    Ok(())
}

/// `a/b/../c` → `a/c` without touching the file system, so the messages name a file the way a
/// person would type it (the freshness check joins paths relative to each file that names them).
fn tidy(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::tidy;
    use std::path::Path;

    #[test]
    fn tidy_removes_parent_steps_after_names_only() {
        assert_eq!(
            tidy(Path::new("sim/manoeuvres/../models/../../areas/x.csv")),
            Path::new("areas/x.csv")
        );
        assert_eq!(tidy(Path::new("../a/./b")), Path::new("../a/b"));
    }
}

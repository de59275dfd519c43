//! `steer calibrate`: fit the column friction to paper Table 2 and report the fit; with
//! `--update-model` the model file's `[column.friction]` values are rewritten in place.

use std::path::Path;

use hydrosteer_sim::calibration::{Calibration, PARALLEL_RUNS, calibrate};
use hydrosteer_sim::components::friction::Friction;
use hydrosteer_sim::output::write_text_atomic;
use hydrosteer_sim::rig::{RELIEF_MAX_PA, RELIEF_MIN_PA, Rig};
use hydrosteer_sim::units::Kind;

/// Replace breakaway/coulomb/viscous under `[column.friction]` in a model file's text.
pub fn rewrite_column_friction(text: &str, f: &Friction) -> Result<String, String> {
    let mut out = String::new();
    let mut inside = false;
    let mut replaced = 0;
    for line in text.lines() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') {
            inside = trimmed.starts_with("[column.friction]");
        }
        let key = trimmed.split('=').next().unwrap_or("").trim();
        let value = match (inside, key) {
            (true, "breakaway") => Some(format!("breakaway = \"{:.5} N·m\"", f.breakaway)),
            (true, "coulomb") => Some(format!("coulomb = \"{:.5} N·m\"", f.coulomb)),
            (true, "viscous") => Some(format!("viscous = \"{:.6} N·m·s/rad\"", f.viscous)),
            _ => None,
        };
        match value {
            Some(v) => {
                out.push_str(&v);
                replaced += 1;
            }
            None => out.push_str(line),
        }
        out.push('\n');
    }
    if replaced != 3 {
        return Err(
            "the model file has no [column.friction] with breakaway, coulomb and viscous".into(),
        );
    }
    Ok(out)
}

fn report(c: &Calibration, relief_bar: f64, rig: &Rig, update_model: bool) -> serde_json::Value {
    serde_json::json!({
        "rig_file": rig.path.display().to_string(),
        "model_file": rig.model.path.display().to_string(),
        "model_file_updated": update_model,
        "target": "paper Table 2: the mean of the clockwise and anticlockwise torques per speed (the split is diagnose's and fit's)",
        "relief_bar_assumed": relief_bar,
        "travel_deg": rig.travel.to_degrees(),
        "column_friction": {
            "breakaway_Nm": c.friction.breakaway,
            "coulomb_Nm": c.friction.coulomb,
            "viscous_Nm_s_per_rad": c.friction.viscous,
            "stribeck_speed_rad_s": c.friction.stribeck_speed,
            "coulomb_speed_rad_s": c.friction.coulomb_speed,
        },
        "fit": c.fit.iter().map(|(rpm, m, s)| serde_json::json!({
            "speed_rpm": rpm, "measured_mean_Nm": m, "simulated_mean_Nm": s,
            "error_percent": 100.0 * (s - m) / m,
        })).collect::<Vec<_>>(),
        "gauss_newton_iterations": c.iterations,
        "rig_runs": c.runs,
    })
}

/// `steer calibrate RUN --out DIR [--relief P] [--update-model]`.
pub fn run(
    run_file: &Path,
    out: &Path,
    relief: &str,
    jobs: Option<usize>,
    update_model: bool,
) -> Result<(), String> {
    // the bounds of a rig file's relief pressures: outside them the rig runs fail (0 bar) or
    // mean nothing (a negative cracking pressure), and only after the calibration's runs
    let relief_pa = crate::common::option_quantity("--relief", relief, Kind::Pressure)?;
    if !(RELIEF_MIN_PA..=RELIEF_MAX_PA).contains(&relief_pa) {
        return Err(format!(
            "--relief \"{relief}\" is out of bounds: give {} to {} bar, as in a rig file's relief_pressures",
            RELIEF_MIN_PA / 1e5,
            RELIEF_MAX_PA / 1e5
        ));
    }
    let rig = Rig::load(run_file).map_err(|e| e.to_string())?;
    rig.model.check_rig_relief(relief_pa).map_err(|m| {
        format!("--relief \"{relief}\": {m}; give a lower --relief or raise supply.max_pressure")
    })?;
    crate::common::pool(jobs, Some(PARALLEL_RUNS))?;
    let c = crate::progress::counting_runs("calibrate", || calibrate(&rig, relief_pa, 10))
        .map_err(|e| e.to_string())?;
    let json = report(&c, relief_pa / 1e5, &rig, update_model);
    for (rpm, m, s) in &c.fit {
        note!(
            "steer: {rpm:>4} rpm: measured {m:.3} N·m, simulated {s:.4} N·m ({:+.2} %)",
            100.0 * (s - m) / m
        );
    }
    write_text_atomic(
        &out.join("calibration.json"),
        &serde_json::to_string_pretty(&json).unwrap(),
    )
    .map_err(|e| e.to_string())?;
    if update_model {
        let path = &rig.model.path;
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let new = rewrite_column_friction(&text, &c.friction)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        write_text_atomic(path, &new).map_err(|e| e.to_string())?;
        note!("steer: updated [column.friction] in {}", path.display());
    }
    Ok(())
}

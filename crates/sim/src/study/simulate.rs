//! The simulator of a study: one materialised variant folder (`model.toml`, `tractor.toml`,
//! `manoeuvre.toml`) loaded with the ordinary loaders and run on the tractor
//! ([`crate::vehicle::run::run_manoeuvre`], the same run as `steer run`).

use std::path::Path;

use super::record::LoopSeries;
use super::runner::SimOutput;
use crate::error::SimError;
use crate::model::Model;
use crate::vehicle::config::TractorConfig;
use crate::vehicle::manoeuvre::Manoeuvre;
use crate::vehicle::run::run_manoeuvre;

/// Run the variant in `dir` (see the module doc).
pub fn simulate_tractor(dir: &Path) -> Result<SimOutput, SimError> {
    let model = Model::load(&dir.join("model.toml"))?;
    let tractor = TractorConfig::load(&dir.join("tractor.toml"))?;
    let manoeuvre = Manoeuvre::load(&dir.join("manoeuvre.toml"))?;
    let run = run_manoeuvre(&model, &tractor, &manoeuvre)?;
    let col = |name: &str| -> Result<Vec<f64>, SimError> {
        run.column(name)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| SimError::Output {
                path: dir.to_path_buf(),
                message: format!("the run has no column `{name}`"),
            })
    };
    let summary = serde_json::to_value(&run.summary).map_err(|e| SimError::Output {
        path: dir.to_path_buf(),
        message: e.to_string(),
    })?;
    Ok(SimOutput {
        series: LoopSeries {
            time_s: col("time_s")?,
            sw_angle_deg: col("sw_angle_deg")?,
            sw_torque_nm: col("sw_torque_Nm")?,
        },
        summary,
    })
}

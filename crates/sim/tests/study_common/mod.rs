//! Shared by the study tests: a copy of the shipped tractor, model and manoeuvre in a
//! temporary folder (tables pointed at the repository's), and a fast stand-in simulator.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use hydrosteer_sim::SimError;
use hydrosteer_sim::study::record::LoopSeries;
use hydrosteer_sim::study::runner::SimOutput;

pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// tractor.toml, baseline.toml, leaf_spring.csv and the sine manoeuvre copied into `dir`,
/// the model's table paths made absolute (into the repository's areas/).
pub fn copy_inputs(dir: &Path) -> (PathBuf, PathBuf) {
    let models = repo().join("sim/models");
    std::fs::copy(models.join("tractor.toml"), dir.join("tractor.toml")).unwrap();
    std::fs::copy(models.join("leaf_spring.csv"), dir.join("leaf_spring.csv")).unwrap();
    let areas = std::path::absolute(repo().join("areas")).unwrap();
    let model = std::fs::read_to_string(models.join("baseline.toml"))
        .unwrap()
        .replace("../../areas", &areas.to_string_lossy());
    std::fs::write(dir.join("baseline.toml"), model).unwrap();
    std::fs::copy(
        repo().join("sim/manoeuvres/sine_75deg_0p2hz.toml"),
        dir.join("sine.toml"),
    )
    .unwrap();
    (dir.join("tractor.toml"), dir.join("sine.toml"))
}

/// A value of a TOML file by dotted path, parsed as "<number> <unit>".
fn number_at(file: &Path, path: &str) -> f64 {
    let doc: toml::Table = toml::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    let v = hydrosteer_sim::study::overrides::get(&doc, path).unwrap_or_else(|| panic!("{path}"));
    hydrosteer_sim::study::quantity_text::QuantityText::from_value(v)
        .unwrap()
        .number
}

/// Stand-in for the tractor run: θ = A sin(2π f t), T = spring(θ/20) + c·sign(θ̇) with the
/// variant's spring table, column Coulomb friction c and manoeuvre amplitude/frequency/duration,
/// so every kind of input reaches the result. Counts its calls.
pub struct FakeSim {
    pub calls: AtomicUsize,
}

impl FakeSim {
    pub fn new() -> Self {
        FakeSim {
            calls: AtomicUsize::new(0),
        }
    }

    pub fn calls(&self) -> usize {
        self.calls.load(Ordering::SeqCst)
    }

    pub fn run(&self, dir: &Path) -> Result<SimOutput, SimError> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        let model = dir.join("model.toml");
        let man = dir.join("manoeuvre.toml");
        let c = number_at(&model, "column.friction.coulomb");
        let amp = number_at(&man, "wheel.amplitude");
        let f = number_at(&man, "wheel.frequency");
        let dur = number_at(&man, "duration");
        let spring_rel = {
            let doc: toml::Table =
                toml::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
            doc["valve"]["spring"].as_str().unwrap().to_string()
        };
        let spring = hydrosteer_sim::study::spring_csv::SpringCsv::read(&dir.join(spring_rel))?;
        let n = (dur / 0.005).round() as usize;
        let mut s = LoopSeries::default();
        for i in 0..=n {
            let t = i as f64 * 0.005;
            let w = 2.0 * std::f64::consts::PI * f;
            let th = amp * (w * t).sin();
            let rate = (w * t).cos();
            s.time_s.push(t);
            s.sw_angle_deg.push(th);
            s.sw_torque_nm
                .push(spring.at(th / 20.0) + c * rate.signum());
        }
        Ok(SimOutput {
            series: s,
            summary: serde_json::json!({"duration_s": dur, "loop_metrics_from_s": 0.0, "wall_time_s": 0.001 * i_noise()}),
        })
    }
}

/// A number that differs between calls (stands for the wall time, which must not reach results).
fn i_noise() -> f64 {
    static K: AtomicUsize = AtomicUsize::new(0);
    K.fetch_add(1, Ordering::SeqCst) as f64
}

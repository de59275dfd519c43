//! Running variants: in parallel (rayon, one variant per task), each through the cache.
//!
//! For each variant the input files are materialised and keyed ([`super::materialise`]); if
//! `<cache>/runs/<key>/record.json` exists with that key, it is the result (the inputs are
//! byte-for-byte those of the earlier run, with the same build); otherwise the files are
//! written there, the simulator is called on that folder, and the record is written beside
//! them. A record that does not pass its own check ([`RunRecord::read`]: a cut or edited
//! `loop.csv`, a changed key) is a miss, said on stderr, and the variant runs again. A failing
//! variant does not stop the others. Two variants with the same key in one process (a value
//! that equals the base, the baselines of several sweeps in one pool) do not run at once: the
//! second waits for the first and takes its record.

use std::path::{Path, PathBuf};
use std::sync::{Condvar, Mutex, MutexGuard};

use rayon::prelude::*;

use super::materialise::Base;
use super::metrics::StudyMetrics;
use super::record::{LoopSeries, RunRecord};
use super::sweep_file::{SweepFile, Variant, value_text};
use crate::error::SimError;

/// What the simulator gives for one run folder.
#[derive(Debug, Clone)]
pub struct SimOutput {
    /// Wheel series.
    pub series: LoopSeries,
    /// The run's summary (as `steer run` writes it).
    pub summary: serde_json::Value,
}

/// The simulator: loads `model.toml`, `tractor.toml`, `manoeuvre.toml` from the folder and runs.
pub type Simulate<'a> = dyn Fn(&Path) -> Result<SimOutput, SimError> + Sync + 'a;

/// One variant's outcome.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The record (named after this variant).
    pub record: RunRecord,
    /// Taken from the cache, not run.
    pub cached: bool,
    /// The run folder in the cache.
    pub dir: PathBuf,
}

/// Run folders being run in this process, and the signal that one has finished.
static RUNNING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static FINISHED: Condvar = Condvar::new();

/// The right to run into one cache folder, given up (and waiters woken) when dropped, also
/// when the run fails or panics.
struct Claim(PathBuf);

fn running() -> MutexGuard<'static, Vec<PathBuf>> {
    // a panic while the list was held leaves it whole (push and retain only)
    RUNNING.lock().unwrap_or_else(|e| e.into_inner())
}

impl Claim {
    /// Wait until no other thread runs into `dir`, then claim it.
    fn take(dir: &Path) -> Claim {
        let mut list = running();
        while list.iter().any(|d| d == dir) {
            list = FINISHED.wait(list).unwrap_or_else(|e| e.into_inner());
        }
        list.push(dir.to_path_buf());
        Claim(dir.to_path_buf())
    }
}

impl Drop for Claim {
    fn drop(&mut self) {
        running().retain(|d| d != &self.0);
        FINISHED.notify_all();
    }
}

/// Run one variant through the cache.
pub fn run_one(
    base: &Base,
    variant: &Variant,
    cache: &Path,
    simulate: &Simulate<'_>,
) -> Result<Outcome, SimError> {
    let m = base.materialise(&variant.changes, cache)?;
    let dir = cache.join("runs").join(&m.key);
    // the same inputs run by another thread: wait for its record instead of a second run
    // writing into the same folder
    let _claim = Claim::take(&dir);
    let named = |mut r: RunRecord| {
        r.id = variant.id.clone();
        r.name = variant.name.clone();
        r.labels = variant.labels.clone();
        r
    };
    if dir.join("record.json").is_file() {
        let why_not = match RunRecord::read(&dir) {
            Ok(r) if r.key == m.key => {
                return Ok(Outcome {
                    record: named(r),
                    cached: true,
                    dir,
                });
            }
            Ok(r) => format!(
                "{}: record.json has key {}, not the folder's {}",
                dir.display(),
                r.key,
                m.key
            ),
            Err(e) => e.to_string(),
        };
        // On stderr: a silently repeated run would hide a damaged cache.
        eprintln!(
            "steer: note: cached result of {} ({}) not used: {why_not}; running it again",
            variant.id, variant.name
        );
    }
    m.write(&dir)?;
    let out = simulate(&dir)?;
    let s = &out.series;
    let record = RunRecord {
        id: variant.id.clone(),
        name: variant.name.clone(),
        labels: variant.labels.clone(),
        key: m.key.clone(),
        metrics: StudyMetrics::of_run(s, &out.summary).map_err(|message| SimError::Output {
            path: dir.clone(),
            message,
        })?,
        summary: out.summary,
        series: out.series,
    };
    record.write(&dir)?;
    Ok(Outcome {
        record,
        cached: false,
        dir,
    })
}

/// Check every value of `sweep` on `base` before anything runs ([`Base::check`]): each
/// `[fixed]` key alone, then all of them, then each parameter value with them, in parallel.
/// A failure names the sweep file and the key that caused it: a misspelt key or a wrong unit
/// found only by the runs would fail every variant that has it, after the baseline's run,
/// and each message would name a file in the cache. Combinations of values are not checked
/// (a run reports those).
pub fn check_sweep(base: &Base, sweep: &SweepFile) -> Result<(), SimError> {
    let err = |key: String, message: String| SimError::value(&sweep.path, &key, message);
    for c in &sweep.fixed {
        base.check(std::slice::from_ref(c))
            .map_err(|m| err(format!("fixed.\"{}\"", c.target.key()), m))?;
    }
    base.check(&sweep.fixed)
        .map_err(|m| err("fixed".into(), m))?;
    let jobs: Vec<(usize, usize)> = sweep
        .parameters
        .iter()
        .enumerate()
        .flat_map(|(i, p)| (0..p.values.len()).map(move |j| (i, j)))
        .collect();
    let failures: Vec<SimError> = jobs
        .par_iter()
        .filter_map(|&(i, j)| {
            let p = &sweep.parameters[i];
            let mut changes = sweep.fixed.clone();
            changes.extend(p.changes(j));
            base.check(&changes).err().map(|m| {
                err(
                    format!("parameter[{i}]"),
                    format!(
                        "`{}` = {} (value {} of {}): {m}",
                        p.name,
                        value_text(&p.values[j]),
                        j + 1,
                        p.values.len()
                    ),
                )
            })
        })
        .collect();
    match failures.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Run `variants` in parallel on the current rayon pool; `progress` is called after each.
pub fn run_variants(
    base: &Base,
    variants: &[Variant],
    cache: &Path,
    simulate: &Simulate<'_>,
    progress: &(dyn Fn(&Variant, &Result<Outcome, SimError>) + Sync),
) -> Vec<Result<Outcome, SimError>> {
    variants
        .par_iter()
        .with_max_len(1)
        .map(|v| {
            let r = run_one(base, v, cache, simulate);
            progress(v, &r);
            r
        })
        .collect()
}

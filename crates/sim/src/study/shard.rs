//! Slices of a large sweep for a batch scheduler, and their merge.
//!
//! Shard i of n (1-based) takes the variants whose index k satisfies k mod n = i − 1 (the
//! baseline, k = 0, is in shard 1), so shards are balanced whatever the grid's shape. Every
//! run of `steer sweep` (sharded or not) writes `<out>/shard.json` (the sweep file's SHA-256,
//! i, n, the variants it owns, the failures) and `<out>/variants/<id>/record.json` +
//! `loop.csv`. The merge reads any number of such folders, checks they come from the same sweep
//! file, that the shards 1..n are each present once and that every variant is there exactly
//! once, and returns the records in variant order, from which the report is written as for
//! an unsharded run.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::record::RunRecord;
use super::report::Failure;
use super::sweep_file::{SweepFile, Variant};
use crate::error::SimError;
use crate::output::write_text_atomic;

/// Shard i of n.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole sweep.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// Parse `i/n` (1 ≤ i ≤ n).
    pub fn parse(s: &str) -> Result<Self, String> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("--shard `{s}`: write i/n, e.g. 3/10"))?;
        let (i, n): (usize, usize) = (
            i.trim()
                .parse()
                .map_err(|_| format!("--shard `{s}`: `{i}` is not a whole number"))?,
            n.trim()
                .parse()
                .map_err(|_| format!("--shard `{s}`: `{n}` is not a whole number"))?,
        );
        if n == 0 || i == 0 || i > n {
            return Err(format!("--shard `{s}`: need 1 ≤ i ≤ n"));
        }
        Ok(Shard { index: i, count: n })
    }

    /// Whether variant `k` belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }

    /// The variants of this shard.
    pub fn select(&self, variants: &[Variant]) -> Vec<Variant> {
        variants
            .iter()
            .filter(|v| self.owns(v.index))
            .cloned()
            .collect()
    }
}

/// `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// The sweep file as given.
    pub sweep: String,
    /// Its SHA-256.
    pub sweep_sha256: String,
    /// Which shard.
    pub shard: Shard,
    /// Variant ids run here (failed ones included).
    pub variants: Vec<String>,
    /// Failed variants: id, name, message.
    pub failures: Vec<Failure>,
}

/// Refuse to write the whole sweep's result into a folder that holds one shard (i/n, n > 1)
/// of the same sweep: that is what `--merge s1 s2 --out s1` does, and it would turn the shard
/// into a 1/1 folder, so the shards could never be merged again. A shard of another version of
/// the sweep file is stale and may be overwritten; so may a shard by a shard.
fn refuse_to_replace_a_shard(out: &Path, sweep: &SweepFile, shard: Shard) -> Result<(), SimError> {
    let p = out.join("shard.json");
    if shard.count != 1 {
        return Ok(());
    }
    let Some(old) = std::fs::read_to_string(&p)
        .ok()
        .and_then(|t| serde_json::from_str::<ShardManifest>(&t).ok())
    else {
        return Ok(());
    };
    if old.sweep_sha256 == sweep.sha256 && old.shard.count > 1 {
        return Err(SimError::Output {
            path: p,
            message: format!(
                "{} holds shard {}/{} of this sweep; writing the whole sweep there (as `--merge ... --out {}` would) replaces that shard: give --out a new folder (or delete this shard.json to overwrite the shard)",
                out.display(),
                old.shard.index,
                old.shard.count,
                out.display()
            ),
        });
    }
    Ok(())
}

/// Write a run's records and `shard.json` into `out`. An error, before anything is written,
/// when `out` holds a shard of the same sweep and `shard` is the whole sweep.
pub fn write_shard(
    out: &Path,
    sweep: &SweepFile,
    shard: Shard,
    owned: &[Variant],
    records: &[RunRecord],
    failures: &[Failure],
) -> Result<(), SimError> {
    refuse_to_replace_a_shard(out, sweep, shard)?;
    for r in records {
        r.write(&out.join("variants").join(&r.id))?;
    }
    // an earlier run into the same folder must not leave variants this run does not have
    // (they would be merged as this sweep's), nor, under a shard, its whole-run report
    let kept: Vec<&str> = records.iter().map(|r| r.id.as_str()).collect();
    if let Ok(entries) = std::fs::read_dir(out.join("variants")) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            let ours = name.len() > 1
                && name.starts_with('v')
                && name[1..].chars().all(|c| c.is_ascii_digit());
            if ours && !kept.contains(&name.as_str()) && e.path().is_dir() {
                std::fs::remove_dir_all(e.path()).map_err(|err| SimError::Output {
                    path: e.path(),
                    message: format!("cannot remove the earlier run's variant: {err}"),
                })?;
            }
        }
    }
    if shard.count > 1 {
        for f in crate::study::report::REPORT_FILES {
            crate::study::report::remove_if_there(&out.join(f))?;
        }
    }
    let m = ShardManifest {
        sweep: sweep.path.display().to_string(),
        sweep_sha256: sweep.sha256.clone(),
        shard,
        variants: owned.iter().map(|v| v.id.clone()).collect(),
        failures: failures.to_vec(),
    };
    let text = serde_json::to_string_pretty(&m).expect("json") + "\n";
    write_text_atomic(&out.join("shard.json"), &text)
}

/// Read and check shard folders against `sweep`; records in variant order, and failures.
pub fn merge(
    sweep: &SweepFile,
    dirs: &[PathBuf],
) -> Result<(Vec<RunRecord>, Vec<Failure>), SimError> {
    let bad = |p: &Path, m: String| SimError::Table {
        path: p.to_path_buf(),
        message: m,
    };
    let variants = sweep.variants();
    let mut seen_shards: Vec<Shard> = Vec::new();
    let mut found: Vec<Option<RunRecord>> = vec![None; variants.len()];
    let mut failures = Vec::new();
    let mut count = None;
    for d in dirs {
        let p = d.join("shard.json");
        let text = std::fs::read_to_string(&p).map_err(|e| SimError::Io {
            path: p.clone(),
            source: e,
        })?;
        let m: ShardManifest = serde_json::from_str(&text)
            .map_err(|e| bad(&p, format!("not a shard manifest: {e}")))?;
        if m.sweep_sha256 != sweep.sha256 {
            return Err(bad(
                &p,
                format!(
                    "comes from another version of the sweep file ({}): rerun that shard with {}",
                    m.sweep,
                    sweep.path.display()
                ),
            ));
        }
        if *count.get_or_insert(m.shard.count) != m.shard.count {
            return Err(bad(
                &p,
                format!(
                    "is a shard of {} but others are of {}",
                    m.shard.count,
                    count.unwrap_or(0)
                ),
            ));
        }
        if seen_shards.contains(&m.shard) {
            return Err(bad(
                &p,
                format!("shard {}/{} is given twice", m.shard.index, m.shard.count),
            ));
        }
        seen_shards.push(m.shard);
        for id in &m.variants {
            let Some(k) = variants.iter().position(|v| &v.id == id) else {
                return Err(bad(
                    &p,
                    format!("names variant {id}, which the sweep does not have"),
                ));
            };
            if let Some((_, name, e)) = m.failures.iter().find(|f| &f.0 == id) {
                failures.push((id.clone(), name.clone(), e.clone()));
                continue;
            }
            if found[k].is_some() {
                return Err(bad(&p, format!("variant {id} is in two shards")));
            }
            let record = RunRecord::read(&d.join("variants").join(id)).map_err(|e| {
                bad(
                    &p,
                    format!(
                        "variant {id} of shard {}/{}: {e}: run that shard again",
                        m.shard.index, m.shard.count
                    ),
                )
            })?;
            found[k] = Some(record);
        }
    }
    let n = count.unwrap_or(0);
    let missing_shards: Vec<String> = (1..=n)
        .filter(|i| !seen_shards.iter().any(|s| s.index == *i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing_shards.is_empty() {
        return Err(bad(
            &sweep.path,
            format!("merge: shards {} are missing", missing_shards.join(", ")),
        ));
    }
    let mut records = Vec::new();
    for (v, r) in variants.iter().zip(found) {
        match r {
            Some(r) => records.push(r),
            None if failures.iter().any(|f| f.0 == v.id) => {}
            None => {
                return Err(bad(
                    &sweep.path,
                    format!("merge: no result for variant {} ({})", v.id, v.name),
                ));
            }
        }
    }
    Ok((records, failures))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_variants() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["0/3", "4/3", "a/3", "3", "1/0"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        for n in 1..6 {
            for k in 0..20 {
                let owners = (1..=n)
                    .filter(|i| {
                        Shard {
                            index: *i,
                            count: n,
                        }
                        .owns(k)
                    })
                    .count();
                assert_eq!(owners, 1);
            }
        }
        assert!(Shard::ALL.owns(0) && Shard::ALL.owns(7));
    }
}

//! `steer sweep SWEEP.toml --out DIR`: every variant of a sweep file (issue 7), in parallel,
//! through the result cache; `--shard i/n` runs one slice (batch job arrays), `--merge DIR...`
//! joins the slices' folders into the report an unsharded run writes. See docs/studies.md.

use std::path::PathBuf;
use std::time::Instant;

use hydrosteer_sim::study::freshness::ensure_tables_fresh_report;
use hydrosteer_sim::study::materialise::Base;
use hydrosteer_sim::study::report::{Failure, write_report};
use hydrosteer_sim::study::runner::{check_sweep, run_variants};
use hydrosteer_sim::study::shard::{Shard, merge, write_shard};
use hydrosteer_sim::study::simulate::simulate_tractor;
use hydrosteer_sim::study::sweep_file::SweepFile;

/// Arguments of `steer sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// Sweep file, e.g. sim/sweeps/fig15_column_friction.toml.
    pub input: PathBuf,
    /// Output folder (metrics.csv, summary.txt, loops.svg/png, variants/, shard.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Result cache (default: OUT/cache). Give one shared folder to reuse runs across
    /// output folders and shards.
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Run only slice i of n (1-based), e.g. `--shard $SLURM_ARRAY_TASK_ID/50`.
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// Do not run: merge the output folders of the shards into OUT.
    #[arg(long, value_name = "DIR", num_args = 1.., conflicts_with = "shard")]
    pub merge: Vec<PathBuf>,
    /// Worker threads, 1 to 256 (default: all cores).
    #[arg(long, value_parser = crate::common::parse_jobs)]
    pub jobs: Option<usize>,
}

fn title(sweep: &SweepFile) -> String {
    let stem = sweep
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    if sweep.description.is_empty() {
        stem
    } else {
        format!("{stem}: {}", sweep.description)
    }
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    crate::common::pool(args.jobs, None)?;
    let sweep = SweepFile::load(&args.input).map_err(|e| e.to_string())?;
    if !args.merge.is_empty() {
        let (records, failures) = merge(&sweep, &args.merge).map_err(|e| e.to_string())?;
        write_shard(
            &args.out,
            &sweep,
            Shard::ALL,
            &sweep.variants(),
            &records,
            &failures,
        )
        .map_err(|e| e.to_string())?;
        let written = write_report(&args.out, &title(&sweep), &records, &failures)
            .map_err(|e| e.to_string())?;
        say!(
            "merged {} shard folders: {} variants, {} failed",
            args.merge.len(),
            records.len(),
            failures.len()
        );
        for p in written {
            say!("wrote {}", p.display());
        }
        return if failures.is_empty() {
            Ok(())
        } else {
            Err(format!(
                "{} variants failed (see {})",
                failures.len(),
                args.out.join("summary.txt").display()
            ))
        };
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    let fresh = ensure_tables_fresh_report(&sweep.tractor).map_err(|e| e.to_string())?;
    for p in &fresh.regenerated {
        say!("regenerated {}", p.display());
    }
    for n in &fresh.notes {
        note!("steer: note: {n}");
    }
    let base = Base::load(&sweep.tractor, &sweep.manoeuvre, sweep.geometry.as_deref())
        .map_err(|e| e.to_string())?;
    check_sweep(&base, &sweep).map_err(|e| e.to_string())?;
    let owned = shard.select(&sweep.variants());
    let cache = args.cache.clone().unwrap_or_else(|| args.out.join("cache"));
    let bar = crate::progress::Bar::new(owned.len(), "variants");
    let t0 = Instant::now();
    let results = run_variants(&base, &owned, &cache, &simulate_tractor, &|v, r| {
        bar.done(match r {
            Ok(o) if o.cached => format!("{} cached", v.id),
            Ok(_) => format!("{} run", v.id),
            Err(_) => format!("{} FAILED", v.id),
        });
    });
    bar.clear();
    let mut records = Vec::new();
    let mut failures: Vec<Failure> = Vec::new();
    let mut cached = 0;
    for (v, r) in owned.iter().zip(results) {
        match r {
            Ok(o) => {
                cached += usize::from(o.cached);
                records.push(o.record);
            }
            Err(e) => failures.push((v.id.clone(), v.name.clone(), e.to_string())),
        }
    }
    write_shard(&args.out, &sweep, shard, &owned, &records, &failures)
        .map_err(|e| e.to_string())?;
    say!(
        "{} variants ({} from the cache, {} failed) in {:.2} s",
        owned.len(),
        cached,
        failures.len(),
        t0.elapsed().as_secs_f64()
    );
    if shard.count == 1 {
        let written = write_report(&args.out, &title(&sweep), &records, &failures)
            .map_err(|e| e.to_string())?;
        for p in written {
            say!("wrote {}", p.display());
        }
    } else {
        say!(
            "shard {}/{} written to {}; when all are done: steer sweep {} --merge DIR1 DIR2 ... --out DIR",
            shard.index,
            shard.count,
            args.out.display(),
            args.input.display()
        );
    }
    for (id, name, e) in &failures {
        note!("steer: {id} ({name}) failed: {e}");
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} of {} variants failed",
            failures.len(),
            owned.len()
        ))
    }
}

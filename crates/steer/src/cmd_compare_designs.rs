//! `steer compare-designs A B --manoeuvre M... --out DIR`: two designs on the same manoeuvres
//! (issue 7). A design is a tractor file (`sim/models/*.toml` with `base = ...`) or a
//! reference-valve parameter file (`meshes/*.toml` with `[valve]`, `[spool]`, `[sleeve]`),
//! which is meshed and swept into its own flow-area table and run on `--tractor`.
//! Outputs: `loops_<manoeuvre>.svg/png` (A solid, B dashed), `metric_deltas.csv/json`,
//! `table_diff.csv/json/svg` (flow areas per connection, B − A), and each run's record under
//! `A/<manoeuvre>/`, `B/<manoeuvre>/`.

use std::path::{Path, PathBuf};

use hydrosteer_sim::study::compare::{
    manoeuvre_names, metric_deltas, overlay_chart, table_diff, write_deltas, write_table_diff,
};
use hydrosteer_sim::study::freshness::ensure_tables_fresh_report;
use hydrosteer_sim::study::materialise::{Base, valve_table_of_run};
use hydrosteer_sim::study::runner::{Outcome, run_one};
use hydrosteer_sim::study::simulate::simulate_tractor;
use hydrosteer_sim::study::sweep_file::Variant;
use hydrosteer_sim::study::valve_csv::ValveCsv;
use rayon::prelude::*;

/// Arguments of `steer compare-designs`.
#[derive(clap::Args)]
pub struct Args {
    /// Design A: a tractor file or a reference-valve parameter file.
    pub a: PathBuf,
    /// Design B: a tractor file or a reference-valve parameter file.
    pub b: PathBuf,
    /// Manoeuvre files to run both designs on.
    #[arg(long, num_args = 1.., required = true)]
    pub manoeuvre: Vec<PathBuf>,
    /// Tractor file for a design given as geometry.
    #[arg(long, default_value = "sim/models/tractor.toml")]
    pub tractor: PathBuf,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Result cache (default: OUT/cache).
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// Worker threads, 1 to 256 (default: all cores).
    #[arg(long, value_parser = crate::common::parse_jobs)]
    pub jobs: Option<usize>,
}

/// A design: its tractor file and, for a geometry, the parameter file.
#[derive(Debug, Clone)]
struct Design {
    tractor: PathBuf,
    geometry: Option<PathBuf>,
}

fn design(path: &Path, tractor: &Path) -> Result<Design, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let doc: toml::Table =
        toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message().trim()))?;
    if doc.contains_key("base") {
        Ok(Design {
            tractor: path.to_path_buf(),
            geometry: None,
        })
    } else if doc.contains_key("spool") && doc.contains_key("sleeve") {
        if !tractor.is_file() {
            return Err(format!(
                "{}: a reference-valve parameter file runs on the tractor of --tractor, and {} \
                 is not a file (the default is relative to the repository's root); give \
                 --tractor <tractor file>",
                path.display(),
                tractor.display()
            ));
        }
        Ok(Design {
            tractor: tractor.to_path_buf(),
            geometry: Some(path.to_path_buf()),
        })
    } else {
        Err(format!(
            "{}: neither a tractor file (with `base = \"<model>.toml\"`) nor a reference-valve parameter file (with [valve], [spool], [sleeve])",
            path.display()
        ))
    }
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "manoeuvre".into())
}

/// Execute the command.
pub fn run(args: Args) -> Result<(), String> {
    crate::common::pool(args.jobs, None)?;
    // one name per manoeuvre, checked before any run: two files of one name would share
    // A/<name>/, B/<name>/ and loops_<name>.svg
    let names = manoeuvre_names(&args.out, &args.manoeuvre).map_err(|e| e.to_string())?;
    let designs = [
        design(&args.a, &args.tractor)?,
        design(&args.b, &args.tractor)?,
    ];
    for d in &designs {
        let fresh = ensure_tables_fresh_report(&d.tractor).map_err(|e| e.to_string())?;
        for p in &fresh.regenerated {
            say!("regenerated {}", p.display());
        }
        for n in &fresh.notes {
            note!("steer: note: {n}");
        }
    }
    let cache = args.cache.clone().unwrap_or_else(|| args.out.join("cache"));
    let baseline = Variant {
        index: 0,
        id: "v000".into(),
        name: "design".into(),
        labels: Vec::new(),
        changes: Vec::new(),
    };
    let jobs: Vec<(usize, &PathBuf)> = (0..2)
        .flat_map(|k| args.manoeuvre.iter().map(move |m| (k, m)))
        .collect();
    let bar = crate::progress::Bar::new(jobs.len(), "runs");
    let results: Vec<Result<Outcome, String>> = jobs
        .par_iter()
        .with_max_len(1)
        .map(|(k, m)| {
            let d = &designs[*k];
            let mut base =
                Base::load(&d.tractor, m, d.geometry.as_deref()).map_err(|e| e.to_string())?;
            base.generate_geometry = d.geometry.is_some();
            let mut v = baseline.clone();
            v.name = format!("{} on {}", ["A", "B"][*k], stem(m));
            let r = run_one(&base, &v, &cache, &simulate_tractor)
                .map_err(|e| format!("design {} on {}: {e}", ["A", "B"][*k], m.display()));
            bar.done(v.name);
            r
        })
        .collect();
    bar.clear();
    let mut outcomes = Vec::new();
    for r in results {
        outcomes.push(r?);
    }
    let n = args.manoeuvre.len();
    let mut deltas = Vec::new();
    let mut written = Vec::new();
    for (i, s) in names.iter().enumerate() {
        let (a, b) = (&outcomes[i], &outcomes[n + i]);
        a.record
            .write(&args.out.join("A").join(s))
            .and_then(|_| b.record.write(&args.out.join("B").join(s)))
            .map_err(|e| e.to_string())?;
        deltas.extend(metric_deltas(s, &a.record, &b.record));
        let chart = overlay_chart(
            &format!("{s}: A = {}, B = {}", args.a.display(), args.b.display()),
            &a.record,
            &b.record,
        );
        for ext in ["svg", "png"] {
            let p = args.out.join(format!("loops_{s}.{ext}"));
            hydrosteer_plot::write_chart(&p, &chart).map_err(|e| e.to_string())?;
            written.push(p);
        }
    }
    written.extend(write_deltas(&args.out, &deltas).map_err(|e| e.to_string())?);
    let ta = ValveCsv::read(&valve_table_of_run(&outcomes[0].dir).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    let tb = ValveCsv::read(&valve_table_of_run(&outcomes[n].dir).map_err(|e| e.to_string())?)
        .map_err(|e| e.to_string())?;
    let diff = table_diff(&ta, &tb);
    written.extend(write_table_diff(&args.out, &ta, &tb, &diff).map_err(|e| e.to_string())?);
    say!("flow-area tables: {}", diff.identical_summary());
    for name in &diff.only_in_a {
        say!("{name:>6}: only in A's table");
    }
    for name in &diff.only_in_b {
        say!("{name:>6}: only in B's table");
    }
    for c in &diff.connections {
        if !c.identical() {
            say!(
                "{:>6}: max |B − A| {:.4} mm², best shift {:+.2}°, residual {:.4} mm²",
                c.connection,
                c.max_abs_diff_mm2,
                c.best_shift_deg,
                c.residual_after_shift_mm2
            );
        }
    }
    for d in deltas.iter().filter(|d| {
        [
            "peak_torque_Nm",
            "loop_area_J_per_cycle",
            "sign_change_travel_deg",
        ]
        .contains(&d.metric.as_str())
    }) {
        if d.a.is_finite() && d.b.is_finite() {
            say!(
                "{}: {} A {:.4} B {:.4} ({:+.1} %)",
                d.manoeuvre,
                d.metric,
                d.a,
                d.b,
                d.change_percent
            );
        } else {
            // a manoeuvre without a complete cycle or a sign change has no such metric
            say!(
                "{}: {}: not applicable to this manoeuvre (A {}, B {})",
                d.manoeuvre,
                d.metric,
                d.a,
                d.b
            );
        }
    }
    for p in written {
        say!("wrote {}", p.display());
    }
    Ok(())
}

//! `diagnose` over the whole Table 1 campaign (7 reliefs × 4 speeds, one revolution each way,
//! 500 Hz, synthetic with a hidden spring asymmetry): first the cost of one evaluation of the
//! campaign (every run simulated once at diagnose's solver tolerance, serially, per speed,
//! from the runs' commands computed beforehand as the evaluator holds them),
//! for the model as given (chamber orbit motors) and for the search's model (mean-value),
//! then the whole diagnosis: wall and CPU time in total, for the baseline fit and per
//! candidate effect. Target: under 60 s on the 2-core development machine.
//!
//! `cargo bench -p hydrosteer-sim --bench diagnose` (needs the generated areas/ tables);
//! `-- --eval-only` stops after the cost of one evaluation; `-- --as-model` searches with the
//! model's own (chamber) orbit motors instead of the default mean-value ones.

use std::collections::BTreeMap;
use std::time::Instant;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::diagnose::{DiagnoseOptions, diagnose};
use hydrosteer_sim::measurement::fit::tightened;
use hydrosteer_sim::measurement::residuals::Evaluator;
use hydrosteer_sim::measurement::simulate::{RunCommand, simulate_run_with};
use hydrosteer_sim::measurement::synthetic_campaign::{
    Spec, generate, hidden_effects, write_campaign,
};
use hydrosteer_sim::rig::Rig;

/// CPU time of this process (user + system, s), from /proc/self/stat (Linux; NaN elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the parenthesised command name: utime is the 14th field, stime the 15th
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // fields[0] is the state (3rd field): utime = index 11, stime = index 12; 100 ticks/s
    (ticks(11) + ticks(12)) / 100.0
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn main() {
    let eval_only = std::env::args().any(|a| a == "--eval-only");
    let as_model = std::env::args().any(|a| a == "--as-model");
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let rig = Rig::load(&repo.join("sim/rig/table1.toml")).expect("rig (areas/ tables generated?)");
    let seed = 7;
    let (truth, set) = hidden_effects(&rig.model, &["spring_asymmetry"], seed).unwrap();
    let spec = Spec::table1(seed);
    let t = Instant::now();
    let runs = generate(&rig, &truth, &spec, None).unwrap();
    let samples: usize = runs.iter().map(|r| r.data.time.len()).sum();
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &rig.path, &runs, "Table 1 synthetic", &[]).unwrap();
    let campaign = Campaign::load(&path).unwrap();
    println!(
        "campaign: {} runs, {samples} samples, hidden {set:?}; generated and read in {:.1} s (load {})",
        runs.len(),
        t.elapsed().as_secs_f64(),
        load()
    );

    // one evaluation, serially, run by run: the model as given (chamber orbit motors) and
    // the search's (mean-value orbit motors)
    let mut opts = DiagnoseOptions::default();
    if as_model {
        opts.search_orbit = None;
    }
    let tight = tightened(&campaign, opts.fit.solver_rtol);
    let ev = Evaluator::new(&tight, Some(false), opts.fit.max_points);
    let mut search_model = rig.model.clone();
    search_model.set_orbit_model(hydrosteer_sim::model::OrbitModel::MeanValue);
    // each run's command once, as the evaluator holds it
    let commands: Vec<RunCommand> = tight.runs.iter().map(RunCommand::of).collect();
    for (label, model) in [
        ("model as given", &rig.model),
        ("mean-value model", &search_model),
    ] {
        let mut by_speed: BTreeMap<String, (usize, f64, usize)> = BTreeMap::new();
        let mut one_eval = 0.0;
        let c0 = cpu_seconds();
        for (i, run) in tight.runs.iter().enumerate() {
            let t = Instant::now();
            let sim =
                simulate_run_with(&tight.rig, model, run, &ev.samples[&i], &commands[i]).unwrap();
            let s = t.elapsed().as_secs_f64();
            one_eval += s;
            let speed = run.name.rsplit('_').next().unwrap_or("?").to_string();
            let e = by_speed.entry(speed).or_default();
            e.0 += 1;
            e.1 += s;
            e.2 += sim.stats.steps;
        }
        println!(
            "\none evaluation of the campaign, {label} (orbit {}; rtol {:.0e}, serial, load {}): {one_eval:.1} s wall, {:.1} CPU-s\n",
            model.orbits.first().map_or("-", |o| o.model.name()),
            tight.rig.solver.rtol,
            load(),
            cpu_seconds() - c0
        );
        println!("| speed | runs | seconds | solver steps |\n|---|---|---|---|");
        for (speed, (n, s, steps)) in &by_speed {
            println!("| {speed} | {n} | {s:.1} | {steps} |");
        }
    }
    if eval_only {
        return;
    }

    let t = Instant::now();
    let c0 = cpu_seconds();
    let d = diagnose(&campaign, &rig.model, opts).unwrap();
    let total = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let evaluations: usize = d
        .rounds
        .iter()
        .flat_map(|r| &r.candidates)
        .map(|c| c.evaluations)
        .sum();
    println!(
        "\nsearch with the orbit motors as {}",
        opts.search_orbit.map_or("in the model file", |o| o.name())
    );
    println!("\n| step | model evaluations | seconds |\n|---|---|---|");
    println!("| baseline fit | - | {:.1} |", d.baseline_seconds);
    for (k, r) in d.rounds.iter().enumerate() {
        for c in &r.candidates {
            println!(
                "| round {} {:<18} ({:>5.1} % explained) | {} | {:.1} |",
                k + 1,
                c.name,
                100.0 * c.explained(),
                c.evaluations,
                c.seconds
            );
        }
    }
    println!("| total | {evaluations} (candidates) | {total:.1} wall, {cpu:.1} CPU |");
    println!(
        "\nnamed {:?} (confidence {}): {}\nχ²/n: model as given {:.2}, after the baseline fit {:.2}, named effects on the model as given {:.2}\nload at the end {}",
        d.named,
        d.confidence.label(),
        d.statement,
        d.chi2_initial,
        d.chi2_baseline,
        d.chi2_as_given,
        load()
    );
    for r in &d.reasons {
        println!("  reason: {r}");
    }
    println!(
        "target < 60 s: {}",
        if total < 60.0 { "met" } else { "NOT met" }
    );
}

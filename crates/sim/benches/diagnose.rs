//! `diagnose` over the whole Table 1 campaign (7 reliefs × 4 speeds, one revolution each way,
//! 500 Hz, synthetic with a hidden spring asymmetry): wall time in total, for the baseline fit
//! and per candidate effect. Target: under 60 s on the 2-core development machine.
//! `cargo bench -p hydrosteer-sim --bench diagnose` (needs the generated areas/ tables).

use std::time::Instant;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::diagnose::{DiagnoseOptions, diagnose};
use hydrosteer_sim::measurement::synthetic_campaign::{
    Spec, generate, hidden_effects, write_campaign,
};
use hydrosteer_sim::rig::Rig;

fn main() {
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
        "campaign: {} runs, {samples} samples, hidden {set:?}; generated and read in {:.1} s",
        runs.len(),
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    let d = diagnose(&campaign, &rig.model, DiagnoseOptions::default()).unwrap();
    let total = t.elapsed().as_secs_f64();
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
    println!("| total | | {total:.1} |");
    println!(
        "\nnamed {:?} (confidence {}): {}",
        d.named,
        d.confidence.label(),
        d.statement
    );
    println!(
        "target < 60 s: {}",
        if total < 60.0 { "met" } else { "NOT met" }
    );
}

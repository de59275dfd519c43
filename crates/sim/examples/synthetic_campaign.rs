//! Write a synthetic time-series campaign: the short-stroke rig runs of
//! `sim/campaigns/short_rig.toml` (50 and 150 bar, 10 rpm, 90° each way, 500 Hz, noise)
//! simulated by the baseline with hidden effects whose magnitudes come from a seed.
//!
//! ```sh
//! cargo run --release -p hydrosteer-sim --example synthetic_campaign -- \
//!     sim/campaigns/synthetic 42 spring_asymmetry [more effects...]
//! ```
//! The truth (effect parameters) is printed, not written into the campaign.

use std::path::Path;

use hydrosteer_sim::measurement::synthetic_campaign::{
    Spec, generate, hidden_effects, write_campaign,
};
use hydrosteer_sim::rig::Rig;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: synthetic_campaign OUT_DIR SEED [EFFECT...]");
        std::process::exit(2);
    }
    let out = Path::new(&args[0]);
    let seed: u64 = args[1].parse().unwrap_or_else(|_| {
        eprintln!(
            "synthetic_campaign: seed `{}` is not a whole number",
            args[1]
        );
        std::process::exit(2)
    });
    let effects: Vec<&str> = args[2..].iter().map(String::as_str).collect();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let rig_path = repo.join("sim/campaigns/short_rig.toml");
    let run = || -> Result<(), String> {
        let rig = Rig::load(&rig_path).map_err(|e| e.to_string())?;
        let (truth, set) = hidden_effects(&rig.model, &effects, seed)?;
        let mut spec = Spec::short(seed);
        spec.speeds.truncate(1);
        let runs = generate(&rig, &truth, &spec, None).map_err(|e| e.to_string())?;
        std::fs::create_dir_all(out).map_err(|e| e.to_string())?;
        let rig_rel = pathdiff(&rig_path, out);
        let path = write_campaign(
            out,
            &rig_rel,
            &runs,
            &format!("synthetic: short-stroke rig, hidden effects from seed {seed}"),
            &[],
        )
        .map_err(|e| e.to_string())?;
        println!("wrote {}; hidden: {set:?}", path.display());
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("synthetic_campaign: {e}");
        std::process::exit(1);
    }
}

/// `target` relative to folder `from`.
fn pathdiff(target: &Path, from: &Path) -> std::path::PathBuf {
    let abs = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (t, f) = (abs(target), abs(from));
    let tc: Vec<_> = t.components().collect();
    let fc: Vec<_> = f.components().collect();
    let common = tc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    let mut out = std::path::PathBuf::new();
    for _ in common..fc.len() {
        out.push("..");
    }
    for c in &tc[common..] {
        out.push(c);
    }
    out
}

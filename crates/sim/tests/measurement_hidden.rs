//! Hidden effects: a synthetic campaign (Table 1 conditions, shortened; 500 Hz; noise) made
//! by the model with an effect switched on at a magnitude drawn from a seed; `diagnose` must
//! name it first and `fit --with` it must cut the RMS torque error ≥ 5× and to within 1.5× the
//! noise. Effects outside the library must not be named with confidence. The sweep over every
//! effect of the library is the ignored test `every_effect_of_the_library` (run it with
//! `--ignored`); the regular tests draw one effect from the seed.

mod common;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::channel::Channel;
use hydrosteer_sim::measurement::diagnose::{Confidence, DiagnoseOptions, diagnose};
use hydrosteer_sim::measurement::errors::rms;
use hydrosteer_sim::measurement::fit::{FitOptions, fit, tightened};
use hydrosteer_sim::measurement::residuals::Evaluator;
use hydrosteer_sim::measurement::simulate::simulate_run;
use hydrosteer_sim::measurement::synthetic_campaign::{
    Spec, detectable_effects, generate, hidden_effects, library, write_campaign,
};
use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::rig::Rig;

const SEED: u64 = 20261213;

fn seed() -> u64 {
    std::env::var("HYDROSTEER_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED)
}

fn rig() -> Rig {
    assert!(
        common::real_tables(),
        "areas/ tables missing: generate them with flowareas (README)"
    );
    Rig::load(&common::repo().join("sim/rig/table1.toml")).unwrap()
}

type Perturb = dyn Fn(f64, f64, Channel, f64) -> f64 + Sync;

/// Generate and load a campaign from `truth` in a temp dir.
fn campaign(
    rig: &Rig,
    truth: &Model,
    spec: &Spec,
    perturb: Option<&Perturb>,
) -> (Campaign, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let runs = generate(rig, truth, spec, perturb).unwrap();
    let path = write_campaign(dir.path(), &rig.path, &runs, "synthetic", &[]).unwrap();
    (Campaign::load(&path).unwrap(), dir)
}

struct Outcome {
    named: Vec<String>,
    confidence: Confidence,
    before: f64,
    after: f64,
    noise: f64,
}

/// The test campaign: 50 and 150 bar at 10 rpm, 90° each way (two runs).
fn quick(seed: u64) -> Spec {
    let mut spec = Spec::short(seed);
    spec.speeds.truncate(1);
    spec
}

/// Least imprint of a hidden effect on the test campaign, in torque noises.
const IMPRINT_NOISES: f64 = 10.0;

/// [`quick`] with the rig motor's set point logged beside the measured angle: the model is
/// then driven by it through its actuator, as the truth was.
fn quick_with_setpoint(seed: u64) -> Spec {
    let mut spec = quick(seed);
    spec.channels.push(Channel::SwSetpoint);
    spec
}

fn hidden(
    rig: &Rig,
    effects: &[&str],
    seed: u64,
    do_fit: bool,
    perturb: Option<&Perturb>,
) -> Outcome {
    let spec = quick(seed);
    hidden_in(
        rig,
        effects,
        seed,
        do_fit,
        perturb,
        spec,
        DiagnoseOptions::default(),
    )
}

/// [`hidden`] on the campaign of `spec`, diagnosed with `dopts`.
fn hidden_in(
    rig: &Rig,
    effects: &[&str],
    seed: u64,
    do_fit: bool,
    perturb: Option<&Perturb>,
    spec: Spec,
    dopts: DiagnoseOptions,
) -> Outcome {
    // magnitudes drawn from the seed, raised where needed to an imprint of 10× the torque
    // noise: a 5× cut to 1.5× the noise needs more than 7.5× (detectable_effects)
    let (truth, set, imprint) = if effects.is_empty() {
        (rig.model.clone(), Vec::new(), 0.0)
    } else {
        detectable_effects(
            rig,
            &rig.model,
            effects,
            seed,
            &spec,
            IMPRINT_NOISES * spec.noise.torque_nm,
        )
        .map(|d| (d.truth, d.values, d.imprint_nm))
        .unwrap()
    };
    println!(
        "hidden {set:?}: imprint {imprint:.4} N·m ({:.1}× the noise)",
        imprint / spec.noise.torque_nm
    );
    let (c, _dir) = campaign(rig, &truth, &spec, perturb);
    let t = std::time::Instant::now();
    let d = diagnose(&c, &rig.model, dopts).unwrap();
    println!(
        "hidden {set:?}: diagnose {:.1} s: named {:?} ({}), {}",
        t.elapsed().as_secs_f64(),
        d.named,
        d.confidence.label(),
        d.statement
    );
    for r in &d.rounds {
        for cand in &r.candidates {
            println!(
                "   {:?} {:<18} screened {:5.1} % refit {:>6} ΔBIC {:+.0} [{} evals, {:.1} s] {}",
                r.included,
                cand.name,
                100.0 * cand.screened,
                cand.refitted
                    .map_or("-".into(), |f| format!("{:.1} %", 100.0 * f)),
                cand.delta_bic,
                cand.evaluations,
                cand.seconds,
                cand.signature
            );
        }
    }
    for reason in &d.reasons {
        println!("   reason: {reason}");
    }
    let (mut before, mut after) = (f64::NAN, f64::NAN);
    if do_fit {
        let with: Vec<String> = effects.iter().map(|s| s.to_string()).collect();
        let t = std::time::Instant::now();
        let f = fit(&c, &rig.model, &with, FitOptions::default()).unwrap();
        let torque = |s: &[f64]| rms(&f.labels, s, |l| l.channel == Channel::SwTorque);
        before = torque(&f.before);
        after = torque(&f.after);
        println!(
            "   fit {:.1} s, {} iterations, {} evaluations: torque RMS {before:.4} → {after:.4} N·m (noise {}); {:?}",
            t.elapsed().as_secs_f64(),
            f.iterations,
            f.evaluations,
            spec.noise.torque_nm,
            f.parameters
                .iter()
                .map(|p| format!("{} = {:.4e} ± {:.1e}", p.free.key, p.value, p.sigma))
                .collect::<Vec<_>>()
        );
    }
    Outcome {
        named: d.named,
        confidence: d.confidence,
        before,
        after,
        noise: spec.noise.torque_nm,
    }
}

/// Every effect of `effects` named (a single one first), with some confidence.
fn check_named(o: &Outcome, effects: &[&str]) {
    for (k, e) in effects.iter().enumerate() {
        assert!(
            o.named.iter().any(|n| n == e),
            "{e} not named: {:?}",
            o.named
        );
        if k == 0 && effects.len() == 1 {
            assert_eq!(o.named[0], *e);
        }
    }
    assert!(o.confidence > Confidence::None);
}

fn check_named_and_fitted(o: &Outcome, effects: &[&str]) {
    check_named(o, effects);
    assert!(
        o.before >= 5.0 * o.after,
        "fit cut the RMS torque error only {:.2}×",
        o.before / o.after
    );
    assert!(
        o.after <= 1.5 * o.noise,
        "RMS torque error after the fit {:.4} N·m above 1.5× noise {}",
        o.after,
        o.noise
    );
}

// Measured 2026-12-19 01:30 UTC (2-core machine shared): 27 s (diagnose 11 s, fit 16 s); seed
// 20261213 draws compliance: named alone (medium), fit 0.3184 -> 0.0144 N·m (22×, 1.44× the
// noise; the true model scores 1.64× on these data); 0.0339 N·m (3.4×) on 2026-12-14.
#[test]
fn one_hidden_effect_drawn_from_the_seed_is_found_and_fitted() {
    let rig = rig();
    let lib = library();
    let s = seed();
    let effect = lib[(s % lib.len() as u64) as usize];
    let o = hidden(&rig, &[effect], s, true, None);
    check_named_and_fitted(&o, &[effect]);
}

// Measured 2026-12-24 13:45 UTC: 31 s; seed 20261213 draws compliance: named alone (high), fit
// 0.3296 -> 0.0098 N·m (0.98× the noise). Other seeds (HYDROSTEER_SEED): 20261214 backlash
// 0.1020 -> 0.0099 (high), 20261215 flow torque on the short campaign 0.1118 -> 0.0149 (high;
// 1.49× the noise, a thin margin), 20261217 pressure friction 0.2482 -> 0.0101 (medium).
/// The same draw with the rig motor's set point logged (and, for an effect the quick campaign
/// cannot show, the short campaign's four runs: [`showing_with_setpoint`]).
#[test]
fn one_hidden_effect_drawn_from_the_seed_with_the_rigs_set_point_is_found_and_fitted() {
    let rig = rig();
    let lib = library();
    let s = seed();
    let effect = lib[(s % lib.len() as u64) as usize];
    let spec = showing_with_setpoint(&rig, effect, s);
    let o = hidden_in(
        &rig,
        &[effect],
        s,
        true,
        None,
        spec,
        DiagnoseOptions::default(),
    );
    check_named_and_fitted(&o, &[effect]);
}

/// Whether `o` passes `check_named_and_fitted`, printed on one line under `tag`: the loops
/// over effects and pairs report every case before failing.
fn passes(tag: &str, o: &Outcome, effects: &[&str]) -> bool {
    let ok = std::panic::catch_unwind(|| check_named_and_fitted(o, effects)).is_ok();
    println!(
        "{tag} {}: named {:?} ({:?}) torque {:.4} → {:.4} N·m: {}",
        effects.join(","),
        o.named,
        o.confidence,
        o.before,
        o.after,
        if ok { "pass" } else { "FAIL" }
    );
    ok
}

#[test]
#[ignore = "sweep over the whole library, 3 of 8 fail (about 85 s; HYDROSTEER_EFFECTS=a,b runs only those effects): measured 2026-12-19 17:55 UTC, again 2026-12-21 16:58 UTC with magnitudes raised to an imprint of 10× the noise, and 2026-12-21 19:38 UTC with the affine baseline (83 s, was 128 s; the same outcomes to the last digit but two); pass: spring_asymmetry (0.6517 -> 0.0133 N·m), viscous_drag (0.1047 -> 0.0138), leakage (0.1444 -> 0.0132), compliance (0.3261 -> 0.0135), backlash (0.1000 -> 0.0127); fail the 1.5× noise: pressure_friction 0.0337 N·m (below the true model's own floor on that campaign, 0.0361: at 150 bar the column's 25 Hz motion under the rig's PID, which the angle-driven model cannot know, through the spool-sleeve friction; with the rig's set point logged every effect passes, every_effect_of_the_library_with_the_rigs_set_point); stiction named (medium) since 2026-12-21 22:05 UTC (its refit removes 46 % of the residual above the noise in the mean-value search, 76 % judged again on the model as given) but the fit with it reaches 0.0270, at the truth's own 0.0279 (0.0881 -> 0.0270, 3.3×; run again 2026-12-23 19:50 UTC: 0.0881 -> 0.0266, the other seven as before, still 5 of 8; 2026-12-24 09:40 UTC with the fit's second start, 180 s: 5 of 8, pressure_friction 0.0336, stiction 0.0267, compliance 0.0137, the others as before); not named: flow_torque (3.2× the noise at its upper bound, absorbed by the baseline fit; since 2026-12-23 the diagnosis says these runs cannot show it: probed at its bound, 94 % absorbed, 0.34× the noise left): cargo test --release --test measurement_hidden -- --ignored"]
fn every_effect_of_the_library() {
    library_sweep(|_, _, s| quick(s));
}

#[test]
#[ignore = "sweep over the whole library with the rig motor's set point logged, about 4 min (HYDROSTEER_EFFECTS=a,b runs only those effects); all 8 pass, measured 2026-12-24 13:10 UTC with the first effect refitted on before a second round (before it, at 12:45 UTC, the same torques, pressure_friction medium and compliance named with viscous_drag): spring_asymmetry 0.6514 -> 0.0098 N·m (high), pressure_friction 0.3144 -> 0.0106 (high), stiction 0.1076 -> 0.0113 (medium), viscous_drag 0.1049 -> 0.0097 (high), leakage 0.1456 -> 0.0098 (high), compliance 0.3372 -> 0.0098 (high, alone), backlash 0.1031 -> 0.0101 (high); flow_torque, 3.2× the noise at its bound on the quick campaign, on the short campaign's four runs (50 rpm too, 8.1×): 0.1113 -> 0.0146 (high)"]
fn every_effect_of_the_library_with_the_rigs_set_point() {
    library_sweep(showing_with_setpoint);
}

/// The quick campaign with the set point, or, for an effect that it cannot show at
/// [`IMPRINT_NOISES`] within the effect's bounds, the short campaign's four runs (50 rpm
/// too, where the flow is five times as large), also with the set point.
fn showing_with_setpoint(rig: &Rig, effect: &str, seed: u64) -> Spec {
    let spec = quick_with_setpoint(seed);
    let target = IMPRINT_NOISES * spec.noise.torque_nm;
    let d = detectable_effects(rig, &rig.model, &[effect], seed, &spec, target).unwrap();
    if d.imprint_nm >= target {
        return spec;
    }
    let mut short = Spec::short(seed);
    short.channels.push(Channel::SwSetpoint);
    println!(
        "{effect}: imprint {:.4} N·m on the quick campaign at its bounds, below {target} N·m: the short campaign's four runs",
        d.imprint_nm
    );
    short
}

/// Each effect of the library hidden alone (seed + its index) in the campaign `spec` gives
/// it, diagnosed and fitted; fails listing those that do not pass.
fn library_sweep(spec: impl Fn(&Rig, &str, u64) -> Spec) {
    let rig = rig();
    let mut failures = Vec::new();
    // HYDROSTEER_EFFECTS=a,b runs only those (same seeds as in the whole sweep)
    let only = std::env::var("HYDROSTEER_EFFECTS").ok();
    for (k, e) in library().iter().enumerate() {
        if only
            .as_ref()
            .is_some_and(|o| !o.split(',').any(|x| x == *e))
        {
            continue;
        }
        let s = seed() + k as u64;
        let o = hidden_in(
            &rig,
            &[e],
            s,
            true,
            None,
            spec(&rig, e, s),
            DiagnoseOptions::default(),
        );
        if !passes("SWEEP", &o, &[e]) {
            failures.push(e.to_string());
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}

/// A flow torque hidden at its bound on the quick campaign (the sweep's seed for it) grows
/// with the flow as the column's viscous friction grows with the speed: the baseline fit leaves
/// the residual at noise level, and the diagnosis says these runs cannot show a flow torque
/// (probed at its bound: 94 % of its imprint absorbed, 0.34× the noise left) rather than only
/// that there is nothing to explain. Linear from one typical scale the probe had overstated
/// the rest (46 % absorbed, 1.44×).
#[test]
fn a_hidden_flow_torque_is_reported_as_one_these_runs_cannot_show() {
    let rig = rig();
    let k = library().iter().position(|e| *e == "flow_torque").unwrap();
    let spec = quick(seed() + k as u64);
    let d = detectable_effects(
        &rig,
        &rig.model,
        &["flow_torque"],
        seed() + k as u64,
        &spec,
        IMPRINT_NOISES * spec.noise.torque_nm,
    )
    .unwrap();
    let (c, _dir) = campaign(&rig, &d.truth, &spec, None);
    let diag = diagnose(&c, &rig.model, DiagnoseOptions::default()).unwrap();
    for r in &diag.reasons {
        println!("   reason: {r}");
    }
    assert!(diag.named.is_empty(), "{:?}", diag.named);
    let flow = diag.separability_of("flow_torque").unwrap();
    assert!(flow.probed_at_bound && flow.hard_to_detect(), "{flow:?}");
    assert!(
        diag.reasons
            .iter()
            .any(|r| r.starts_with("these runs cannot show flow_torque")),
        "{:?}",
        diag.reasons
    );
    // the runs do show the effects that leave a mark of their own
    let spring = diag.separability_of("spring_asymmetry").unwrap();
    assert!(!spring.hard_to_detect(), "{spring:?}");
}

/// The search on the mean-value orbit model, anchored on the model as given, names the hidden
/// effect alone, and the second round starts from the first effect's refit: the residual it
/// has to explain is what that refit left on the model as given, not what the first baseline
/// fit left (the bug of 2026-12-18: round two started at χ²/n 15.3 instead of 5.4 on Table 2).
#[test]
fn mean_value_search_names_the_effect_and_round_two_starts_from_the_refit() {
    let rig = rig();
    let (truth, set) = hidden_effects(&rig.model, &["compliance"], SEED).unwrap();
    let (c, _dir) = campaign(&rig, &truth, &quick(SEED), None);
    let opts = DiagnoseOptions::default();
    assert_eq!(opts.search_orbit, Some(OrbitModel::MeanValue));
    let tight = tightened(&c, opts.fit.solver_rtol);
    let ev = Evaluator::new(&tight, Some(false), opts.fit.max_points);
    let r = ev
        .residuals_many(std::slice::from_ref(&truth))
        .unwrap()
        .remove(0);
    let chi2_truth = r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64;
    let t = std::time::Instant::now();
    let d = diagnose(&c, &rig.model, opts).unwrap();
    println!(
        "hidden {set:?}: {:.1} s, named {:?} ({}), χ²/n on the model as given {:.2} → {:.2} → {:.2} (truth {chi2_truth:.2})",
        t.elapsed().as_secs_f64(),
        d.named,
        d.confidence.label(),
        d.chi2_initial,
        d.chi2_baseline,
        d.chi2_as_given,
    );
    assert_eq!(d.named, vec!["compliance".to_string()]);
    assert!(d.confidence > Confidence::None);
    // this campaign leaves χ²/n above 2 after compliance, so a second round runs
    assert_eq!(d.rounds.len(), 2, "{:?}", d.reasons);
    let start = d.rounds[1].rss / d.n as f64;
    assert!(
        (start - d.chi2_as_given).abs() < 1e-9 * start,
        "round two explains χ²/n {start} against the refit's {}",
        d.chi2_as_given
    );
}

#[test]
fn model_against_its_own_data_has_nothing_to_explain() {
    let rig = rig();
    let mut spec = quick(seed());
    spec.reliefs.truncate(1);
    let (c, _dir) = campaign(&rig, &rig.model, &spec, None);
    let cmp = hydrosteer_sim::measurement::compare::compare(&c, &rig.model).unwrap();
    for e in cmp.errors.iter().take(40) {
        println!(
            "  {} {} {} n={} rms={:.4} bias={:+.4} noise={:.4} share={:.2}",
            e.channel, e.group, e.value, e.n, e.rms, e.bias, e.noise, e.share
        );
    }
    let d = diagnose(&c, &rig.model, DiagnoseOptions::default()).unwrap();
    println!(
        "own data: χ²/n {:.3} → {:.3}: {}",
        d.chi2_initial, d.chi2_baseline, d.statement
    );
    assert!(d.chi2_initial < 1.5, "χ²/n {:.3}", d.chi2_initial);
    assert_eq!(d.confidence, Confidence::None);
    assert!(d.named.is_empty());
    // nothing to explain, but every candidate is still probed for what these runs could show
    println!("separability: {:?}", d.separability);
    assert_eq!(
        d.separability.len(),
        hydrosteer_sim::effects::Effects::available().len()
    );
    // a spring asymmetry's direction-dependent step is nothing the column friction makes
    let spring = d.separability_of("spring_asymmetry").unwrap();
    assert!(
        spring.absorbed < 0.05 && !spring.hard_to_detect(),
        "{spring:?}"
    );
}

/// The two-effect cases: `effects` hidden on the quick campaign of seed + 1, diagnosed and,
/// with `do_fit`, fitted with all of them.
fn hidden_pair(effects: &[&str], do_fit: bool) -> Outcome {
    hidden(&rig(), effects, seed() + 1, do_fit, None)
}

#[test]
#[ignore = "fails and slow, measured 2026-12-21 17:00 UTC: diagnose 9.7 s, fit 15.2 s (166 evaluations), and 20:05 UTC with the staged multi-effect fit (203 evaluations, 0.0354 N·m); spring_asymmetry and pressure_friction both named (high), torque RMS 0.3621 -> 0.0355 N·m (10.2×) is 3.55× the 0.01 noise (limit 1.5×), below the true model's own floor on this campaign, 3.83× (the column's fast motion at 150 bar through the spool-sleeve friction: examples/floor_study.rs effects=spring_asymmetry,pressure_friction; with the rig's set point logged the pair passes, two_hidden_effects_with_the_rigs_set_point_are_named_and_fitted)"]
fn two_hidden_effects_are_both_named() {
    let effects = ["spring_asymmetry", "pressure_friction"];
    check_named_and_fitted(&hidden_pair(&effects, true), &effects);
}

/// The same pair with the rig motor's set point logged: the model is driven as the truth was,
/// and the friction's response to the column's fast motion, which the angle-driven model
/// cannot know, is simulated. Searched with the model as given (`--search-orbit as-model`):
/// driven so, the column moves under the commutation torques, which the mean-value search
/// leaves out, and there pressure friction explained 10.8 % of what spring asymmetry left.
#[test]
fn two_hidden_effects_with_the_rigs_set_point_are_named_and_fitted() {
    let effects = ["spring_asymmetry", "pressure_friction"];
    let s = seed() + 1;
    let dopts = DiagnoseOptions {
        search_orbit: None,
        ..DiagnoseOptions::default()
    };
    let o = hidden_in(
        &rig(),
        &effects,
        s,
        true,
        None,
        quick_with_setpoint(s),
        dopts,
    );
    check_named_and_fitted(&o, &effects);
}

// Measured 2026-12-21 16:40 UTC: 26 s (diagnose 10.1 s, fit 15.3 s, 172 evaluations); seed
// 20261214: spring asymmetry named in round 1 (75 %), backlash in round 2 (99 % of what was
// left), medium confidence (compliance's round-1 refit leaves only 1.36× the best's residual);
// torque RMS 0.3068 -> 0.0140 N·m (21.9×, 1.40× the noise); 20:05 UTC with the staged fit of
// several effects: the same torque, 175 evaluations.
/// Two hidden effects whose true model reaches the noise on this campaign (each passes alone):
/// a direction-dependent one and the play in the column, found in two rounds.
#[test]
fn two_hidden_effects_spring_asymmetry_and_backlash_are_both_named_and_fitted() {
    let effects = ["spring_asymmetry", "backlash"];
    check_named_and_fitted(&hidden_pair(&effects, true), &effects);
}

// Measured 2026-12-21 20:05 UTC: about 40 s (diagnose 6 s, fit 30 s, 315 evaluations); torque
// RMS 0.4884 -> 0.0149 N·m (32.8×, 1.49× the noise).
/// Compliance beside spring asymmetry, both named, and fitted to the noise only by the staged,
/// re-centred fit of several effects (src/measurement/fit.rs): the joint fit alone stops where
/// the line air stands in for the column friction (Coulomb at 0, 0.1843 N·m).
#[test]
fn compliance_beside_spring_asymmetry_is_named_and_fitted_in_stages() {
    let effects = ["spring_asymmetry", "compliance"];
    check_named_and_fitted(&hidden_pair(&effects, true), &effects);
}

// Measured 2026-12-21 17:03 UTC: 12 s; named leakage then spring asymmetry (high).
/// A flow effect beside spring asymmetry: the mean-value search does not carry the hidden
/// leakage over to the model as given (χ²/n 263 in the search, 3486 as given at the same
/// values), so the diagnosis refits it re-anchored on the model as given before looking for
/// the second effect; without that only leakage was named. Diagnosis only (the fit is in the
/// ignored test below).
#[test]
fn leakage_beside_spring_asymmetry_is_re_anchored_and_both_are_named() {
    let effects = ["spring_asymmetry", "leakage"];
    check_named(&hidden_pair(&effects, false), &effects);
}

/// Pairs with a flow effect (leakage, compliance) beside spring asymmetry, diagnosed and
/// fitted; `HYDROSTEER_PAIR=a,b` runs that pair alone (the compliance pair is also the regular
/// test `compliance_beside_spring_asymmetry_is_named_and_fitted_in_stages`).
#[test]
#[ignore = "slow (about 160 s with the other tests, 80 s alone); passes, measured 2026-12-21 20:05 UTC with the staged and re-centred multi-effect fit: with leakage, both named (high) after the re-anchored refits (chi2/n as given 3521 -> 785 -> 450; spring asymmetry then explains 70.1 %), fit 0.2673 -> 0.0138 N·m (438 evaluations); with compliance, both named (high; no re-anchoring: 203.9 in the search, 208.3 as given), fit 0.4884 -> 0.0149 N·m (1.49× the noise, 315 evaluations; the joint fit alone stopped at 0.1843, column Coulomb friction at 0) (docs/measurement.md)"]
fn two_hidden_effects_with_a_flow_effect_are_both_named_and_fitted() {
    let pairs = match std::env::var("HYDROSTEER_PAIR") {
        Ok(p) => vec![p],
        Err(_) => vec![
            "spring_asymmetry,leakage".to_string(),
            "spring_asymmetry,compliance".to_string(),
        ],
    };
    let mut failures = Vec::new();
    for pair in &pairs {
        let effects: Vec<&str> = pair.split(',').collect();
        let o = hidden_pair(&effects, true);
        if !passes("PAIR", &o, &effects) {
            failures.push(pair.clone());
        }
    }
    assert!(failures.is_empty(), "failed: {failures:?}");
}

/// The noise floor: the true model, driven by the measured angle of its own noisy campaign
/// (the hidden effect of the seed switched on), leaves a torque error at the noise level. The
/// hidden-effect targets (1.5× the noise after a fit) need this floor well below them.
#[test]
#[ignore = "fails, measured 2026-12-19 01:30 UTC: the true model scores torque RMS 0.0164 N·m = 1.64× the noise (steady 0.0143, hold 0.0221, ramp 0.0271, reversal 0.0227; 2.28× before the truth was integrated at rtol 1e-6 and J·α kept out of the low-pass); what is left is the true torque above the 35 Hz cut-off (0.0093 N·m, 3/4 of it within 30 ms of the profile corners) and the angle noise through J·α (examples/floor_study.rs); 1 s"]
fn the_true_model_on_its_own_data_is_at_noise_level() {
    true_model_on_its_own_data(quick(seed()), 1.2);
}

/// With the rig motor's set point logged, the model is driven as the truth was, by its
/// actuator chasing the set point, and the true model's torque error is the noise's.
#[test]
fn the_true_model_driven_by_the_rigs_set_point_is_at_noise_level() {
    true_model_on_its_own_data(quick_with_setpoint(seed()), 1.05);
}

/// The true model (the seed's hidden effect switched on) against its own campaign of `spec`:
/// its torque RMS must be within `limit` × the noise.
fn true_model_on_its_own_data(spec: Spec, limit: f64) {
    let rig = rig();
    let lib = library();
    let s = spec.seed;
    let effect = lib[(s % lib.len() as u64) as usize];
    let (truth, set) = hidden_effects(&rig.model, &[effect], s).unwrap();
    let (c, _dir) = campaign(&rig, &truth, &spec, None);
    let tight = hydrosteer_sim::measurement::fit::tightened(&c, FitOptions::default().solver_rtol);
    let cmp = hydrosteer_sim::measurement::compare::compare(&tight, &truth).unwrap();
    let mut overall = f64::NAN;
    for e in cmp.errors.iter().filter(|e| e.channel == Channel::SwTorque) {
        println!(
            "  {set:?} {} {} n={} rms={:.4} bias={:+.4}",
            e.group, e.value, e.n, e.rms, e.bias
        );
        if e.group == "all" {
            overall = e.rms;
        }
    }
    println!(
        "true model torque RMS {overall:.4} N·m = {:.2}× the noise",
        overall / spec.noise.torque_nm
    );
    assert!(
        overall <= limit * spec.noise.torque_nm,
        "true model torque RMS {overall:.4} N·m above {limit}× the noise {}",
        spec.noise.torque_nm
    );
    // driven by the set point, the measured angle is an output, and the true model's is the
    // truth's to the encoder's noise and the integration: at the fits' rtol 1e-4 the model
    // leaves 0.0004° of its own (measured: 1.07× the noise; 1.02× with the model at 1e-6)
    if spec.channels.contains(&Channel::SwSetpoint) {
        let limit = 1.1;
        let angle = cmp
            .errors
            .iter()
            .find(|e| e.channel == Channel::SwAngle && e.group == "all")
            .expect("the angle is compared");
        println!("true model angle RMS {:.5} deg", angle.rms);
        assert!(
            angle.rms <= limit * spec.noise.angle_deg,
            "true model angle RMS {:.5}° above {limit}× the noise {}°",
            angle.rms,
            spec.noise.angle_deg
        );
    }
}

/// The torque's low-pass is computed over a window around each sample asked for: at every
/// 150th sample (and the last; windows 101 samples wide, so they do not merge) it must equal,
/// there, the low-pass over every sample of the run. The solver's steps do not depend on the
/// samples (dense output), so what is left is the windows' ends, 5e-7 of the signal by the
/// smoother's decay (src/measurement/simulate.rs). Measured: 1.0e-6 N·m on a 1.14 N·m peak.
#[test]
fn torque_at_a_few_samples_is_the_whole_runs_low_pass_there() {
    let rig = rig();
    let spec = quick(seed());
    let (c, _dir) = campaign(&rig, &rig.model, &spec, None);
    let run = &c.runs[1];
    let n = run.data.time.len();
    let all: Vec<usize> = (0..n).collect();
    // ending on the run's last sample, as `all` does: the solver stops at the last sample
    let mut some: Vec<usize> = (0..n - 1).step_by(150).collect();
    some.push(n - 1);
    let whole = simulate_run(&c.rig, &rig.model, run, &all).unwrap();
    let few = simulate_run(&c.rig, &rig.model, run, &some).unwrap();
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for channel in whole.channels.keys() {
        let (w, f) = (&whole.channels[channel], &few.channels[channel]);
        assert_eq!(f.len(), some.len(), "{channel}");
        for (j, &k) in some.iter().enumerate() {
            if *channel == Channel::SwTorque {
                worst = worst.max((w[k] - f[j]).abs());
                peak = peak.max(w[k].abs());
            } else {
                assert_eq!(w[k], f[j], "{channel} at sample {k}");
            }
        }
    }
    println!("torque: worst difference {worst:.2e} N·m, peak {peak:.3} N·m");
    assert!(peak > 0.5, "the run has a torque to compare ({peak} N·m)");
    assert!(
        worst <= 2e-6 * peak,
        "windowed torque differs by {worst:.2e} N·m (peak {peak:.3} N·m)"
    );
}

/// Gerotor commutation ripple, 42 (= N(N−1), N = 7) periods per revolution of the wheel, on
/// the torque: not in the library.
#[test]
fn an_effect_outside_the_library_is_not_named_with_confidence() {
    let rig = rig();
    let ripple = |_t: f64, angle_deg: f64, c: Channel, v: f64| {
        if c == Channel::SwTorque {
            v + 0.1 * (42.0 * angle_deg.to_radians()).sin()
        } else {
            v
        }
    };
    let o = hidden(&rig, &[], seed(), false, Some(&ripple));
    assert!(
        o.confidence < Confidence::High,
        "named {:?} with high confidence for a ripple outside the library",
        o.named
    );
}

/// A weak effect is raised, by one factor and inside its bounds, to the imprint asked; one
/// already above it is kept as drawn.
#[test]
fn weak_effects_are_raised_to_the_imprint_asked_and_strong_ones_kept() {
    let rig = rig();
    let lib = library();
    let k = lib.iter().position(|e| *e == "backlash").unwrap();
    let seed = SEED + k as u64;
    let spec = quick(seed);
    let target = IMPRINT_NOISES * spec.noise.torque_nm;
    let (_, drawn) = hidden_effects(&rig.model, &["backlash"], seed).unwrap();
    let d = detectable_effects(&rig, &rig.model, &["backlash"], seed, &spec, target).unwrap();
    println!(
        "drawn {drawn:?} → {:?}: imprint {:.4} N·m",
        d.values, d.imprint_nm
    );
    assert!(d.imprint_nm >= target, "{} < {target}", d.imprint_nm);
    // not overshot by much: the steps aim 5 % over the target
    assert!(d.imprint_nm < 1.5 * target, "{}", d.imprint_nm);
    let mut on = rig.model.clone();
    on.effects.switch_on("backlash").unwrap();
    let params = on.effects.parameters();
    let mut factors = Vec::new();
    for ((key, v), (_, v0)) in d.values.iter().zip(&drawn) {
        let p = params.iter().find(|p| &p.key == key).unwrap();
        assert!(*v >= p.lower && *v <= p.upper, "{key} = {v} outside bounds");
        if *v > p.lower && *v < p.upper {
            factors.push((v - p.value) / (v0 - p.value));
        }
    }
    assert!(factors.iter().all(|f| *f > 1.0), "{factors:?}");
    assert!(
        factors
            .iter()
            .all(|f| (f - factors[0]).abs() < 1e-9 * f.abs()),
        "{factors:?}"
    );
    // compliance drawn from SEED leaves 32.9× the noise: kept as drawn
    let (_, drawn) = hidden_effects(&rig.model, &["compliance"], SEED).unwrap();
    let d = detectable_effects(
        &rig,
        &rig.model,
        &["compliance"],
        SEED,
        &quick(SEED),
        target,
    )
    .unwrap();
    assert_eq!(d.values, drawn);
    assert!(d.imprint_nm > 3.0 * target, "{}", d.imprint_nm);
}

/// The residual of time-series runs is affine in the baseline's column friction, with a column
/// that does not depend on the model (Evaluator::baseline_is_affine): the measured angle drives
/// the column, so its friction against the housing enters the driver torque only. diagnose and
/// fit rely on it to difference those columns once and to skip re-anchoring after the baseline
/// fit. Checked with an effect switched on (spring asymmetry, backlash) and both orbit models:
/// doubling a step doubles the change to rounding, the two steps add, and no other channel
/// moves at all; a summary-table campaign (rig runs under the PID driver) is not affine.
#[test]
fn time_series_residuals_are_affine_in_the_column_friction() {
    use hydrosteer_sim::measurement::parameters::{self, COLUMN_COULOMB, COLUMN_VISCOUS};
    let rig = rig();
    let spec = quick(seed());
    let (c, _dir) = campaign(&rig, &rig.model, &spec, None);
    let c = tightened(&c, 1e-4);
    let ev = Evaluator::new(&c, Some(false), 300);
    assert!(ev.baseline_is_affine());
    let mut with_effects = rig.model.clone();
    for (name, key, value) in [
        ("spring_asymmetry", "spring_asymmetry.offset", 0.01),
        ("backlash", "backlash.width", 0.01),
    ] {
        with_effects.effects.switch_on(name).unwrap();
        with_effects.effects.set_parameter(key, value).unwrap();
    }
    let mut mean_value = with_effects.clone();
    mean_value.set_orbit_model(OrbitModel::MeanValue);
    let params = parameters::baseline(&rig.model);
    assert_eq!(
        params.iter().map(|p| p.key.as_str()).collect::<Vec<_>>(),
        [COLUMN_COULOMB, COLUMN_VISCOUS]
    );
    let mut columns = Vec::new();
    for base in [&with_effects, &mean_value] {
        let v0: Vec<f64> = params.iter().map(|p| p.value).collect();
        let at =
            |dc: f64, dv: f64| parameters::apply(base, &params, &[v0[0] + dc, v0[1] + dv]).unwrap();
        let (dc, dv) = (0.02, 0.004);
        let models = [
            at(0.0, 0.0),
            at(dc, 0.0),
            at(2.0 * dc, 0.0),
            at(0.0, dv),
            at(dc, dv),
        ];
        let r = ev.residuals_many(&models).unwrap();
        let d = |k: usize| -> Vec<f64> { r[k].iter().zip(&r[0]).map(|(a, b)| a - b).collect() };
        let (c1, c2, v1, cv) = (d(1), d(2), d(3), d(4));
        let size = c1.iter().chain(&v1).fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(size > 0.1, "the friction moves the torque residual: {size}");
        let mut worst: f64 = 0.0;
        for (i, l) in ev.labels.iter().enumerate() {
            if l.channel != Channel::SwTorque {
                assert_eq!(c2[i], 0.0, "{} moved at sample {}", l.channel, l.sample);
                assert_eq!(cv[i], 0.0, "{} moved at sample {}", l.channel, l.sample);
            }
            worst = worst
                .max((c2[i] - 2.0 * c1[i]).abs())
                .max((cv[i] - c1[i] - v1[i]).abs());
        }
        println!("largest departure from affine: {worst:.2e} of a change up to {size:.3}");
        assert!(worst <= 1e-9 * size, "not affine: {worst:e} against {size}");
        columns.push((c1, v1));
    }
    // the same columns for the chamber and the mean-value orbit models
    let (a, b) = (&columns[0], &columns[1]);
    for (x, y) in a.0.iter().zip(&b.0).chain(a.1.iter().zip(&b.1)) {
        assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} {y}");
    }
    let table2 = Campaign::load(&common::repo().join("sim/campaigns/table2.toml")).unwrap();
    assert!(!Evaluator::new(&table2, Some(false), 300).baseline_is_affine());
}

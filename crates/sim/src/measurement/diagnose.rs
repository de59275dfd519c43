//! `diagnose`: which candidate effect the model is missing.
//!
//! Method. (1) Fit the baseline's free parameters (column Coulomb and viscous friction) to the
//! campaign; what remains is the residual to explain. (2) Screen every candidate of the
//! library: switch it on and probe each of its magnitudes at one typical scale, giving secant
//! sensitivities of the weighted residuals (all probes of all candidates in one parallel
//! batch); project the residual on the span of the baseline's sensitivities and the
//! candidate's, keeping the candidate's magnitudes inside their bounds. The fraction of the
//! residual's squared norm removed beyond what the baseline already removes is the
//! candidate's explained fraction: this is the candidate's sensitivity orthogonalised against
//! the baseline's. (3) Refit (Levenberg–Marquardt, baseline + candidate) the best screened
//! candidates, since the effects are nonlinear; the refitted fraction replaces the screened
//! one. (4) If the best candidate leaves residual well above the noise, repeat once with it
//! included, to find a second missing effect; its model is the first effect's refit, baseline
//! parameters included.
//!
//! The search (baseline fit, screen, refits, second round) may run with the rig's orbit
//! motors on the mean-value model ([`DiagnoseOptions::search_orbit`], the default): one
//! evaluation then costs 6–7× less. Its residuals carry the model as given's discrepancy
//! from it as a constant correction, re-measured with the model as given after the baseline
//! fit (only for summary tables: on time series the residual is affine in the baseline with
//! the same columns in both models, [`Evaluator::baseline_is_affine`]) and after the first
//! named effect, and every decision on the level of the residual
//! (nothing to explain, a second round, the confidence) is taken on the model as given. When
//! the first named effect scores more than 2× worse on the model as given than in the search,
//! it is refitted in the search re-anchored there, and re-anchored again, before the second
//! round ([`DiagnoseOptions::reanchor_refits`]); and whenever a second round is due, the first
//! effect is first refitted on, so that the second round is not credited with finishing its
//! refit. A best candidate that falls short of
//! explaining in the search but removes at least a quarter of the residual above the noise is
//! judged again at its refitted values on the model as given (one evaluation), since the
//! search's model may carry it less well than the model does (a hidden stiction).
//!
//! Confidence. The residuals are weighted by the noise, so a residual at noise level has a
//! χ²/n of 1. A candidate explains the residual when it removes at least half of its part
//! above the noise (the weighted RSS less one per sample) and its BIC improves by more than
//! 10; the verdict is *high* when in addition the residual left is within 2× the noise
//! variance (χ²/n ≤ 2) and what it leaves is at most half of what the runner-up leaves;
//! *medium* when it explains but one of those fails; otherwise the report states that no
//! candidate explains the residual. A residual within 1.5× the noise variance (χ²/n ≤ 1.5,
//! [`NOISE_LEVEL_CHI2`]) after the baseline fit has nothing to explain.
//!
//! Blind spots. Nothing to explain is not nothing missing: for every candidate the report
//! gives how much of its imprint on these runs the baseline's free parameters reproduce, and
//! how large the rest is with the candidate at its bound ([`Separability`]); the candidates
//! whose rest could hide within the noise level are named as ones these runs cannot show.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::effects::Effects;
use crate::error::SimError;
use crate::measurement::campaign::Campaign;
use crate::measurement::channel::Channel;
use crate::measurement::fit::{Criteria, Family, FitOptions, Fitted, uncertainties};
use crate::measurement::lsq;
use crate::measurement::parameters::{self, Free};
use crate::measurement::regime::Direction;
use crate::measurement::residuals::{Evaluator, Label};
use crate::model::{Model, OrbitModel};

/// What each effect is expected to leave in the data (physics.md section 4).
pub fn expected_signature(name: &str) -> &'static str {
    match name {
        "spring_asymmetry" => {
            "a direction-dependent torque step, the same at every speed and pressure"
        }
        "pressure_friction" => "torque offset and loop width growing with the load pressure",
        "stiction" => "a reversal step of about twice the breakaway torque, a dip after breakaway",
        "viscous_drag" => "a torque term linear in speed",
        "leakage" => "more valve deflection (torque) as the pressure rises; creep",
        "compliance" => "lost motion and a lag at the start of a stroke, softer at low pressure",
        "backlash" => "a flat spot in the feedback at reversal",
        "flow_torque" => "a stiffer-looking spring at high flow, growing with Q·sqrt(Δp)",
        _ => "(not described)",
    }
}

/// Diagnosis settings.
#[derive(Debug, Clone, Copy)]
pub struct DiagnoseOptions {
    /// Fit settings (baseline and refits).
    pub fit: FitOptions,
    /// Candidates refitted after the screen.
    pub refit: usize,
    /// Levenberg–Marquardt iterations of a candidate refit.
    pub refit_iterations: u64,
    /// Search for a second effect when the first leaves χ²/n above this.
    pub second_round_chi2: f64,
    /// Refits of the first named effect in the search re-anchored on the model as given,
    /// when the two disagree by more than 2× at its refit; and, when a second round is due,
    /// refits of it on from there before that round (see [`diagnose`]).
    pub reanchor_refits: usize,
    /// Orbit model of the search (default `Some(OrbitModel::MeanValue)`: 6–7× cheaper
    /// evaluations, anchored on the model as given; `None`: as the model file says;
    /// docs/measurement.md compares them).
    pub search_orbit: Option<OrbitModel>,
}

impl Default for DiagnoseOptions {
    fn default() -> Self {
        let mut fit = FitOptions::default();
        fit.lsq.secant_updates = 3;
        Self {
            fit,
            refit: 2,
            refit_iterations: 10,
            second_round_chi2: 2.0,
            reanchor_refits: 2,
            search_orbit: Some(OrbitModel::MeanValue),
        }
    }
}

/// How sure the diagnosis is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Confidence {
    /// No candidate explains the residual (or there is none to explain).
    None,
    /// A candidate explains most of it, with reservations.
    Medium,
    /// A candidate explains it to noise level and clearly better than the others.
    High,
}

impl Confidence {
    /// Label.
    pub fn label(&self) -> &'static str {
        match self {
            Confidence::None => "none",
            Confidence::Medium => "medium",
            Confidence::High => "high",
        }
    }
}

/// One candidate's assessment.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Effect name.
    pub name: String,
    /// Fraction of the residual the linear screen explains.
    pub screened: f64,
    /// Fraction after a refit, if refitted.
    pub refitted: Option<f64>,
    /// Weighted RSS left (refit if any, else the screen's).
    pub rss: f64,
    /// BIC with the candidate minus the baseline's (negative = better).
    pub delta_bic: f64,
    /// Parameters (refitted, or the screen's linear estimate without uncertainties).
    pub parameters: Vec<Fitted>,
    /// What the data show of the candidate's correction.
    pub signature: String,
    /// Model evaluations spent on it (each simulates every run of the campaign).
    pub evaluations: usize,
    /// Wall time spent on it (s); the screen's batch is shared out by evaluations.
    pub seconds: f64,
    /// Baseline parameters as refitted with the candidate (the screen's linear estimate if
    /// not refitted).
    pub baseline: Vec<Fitted>,
    /// Weighted residual and Jacobian columns (baseline, then the candidate's parameters;
    /// normalised) at the refit (empty if not refitted).
    pub jacobian: (Vec<f64>, Vec<Vec<f64>>),
    /// How far these runs can tell the candidate from the baseline's free parameters.
    pub separability: Separability,
}

/// How much of a candidate's imprint on these runs the baseline's free parameters can make
/// too, for its most separable parameter: from a round's screen (linear from one typical
/// scale) or from probes at the bounds (when there is nothing to explain). An effect
/// whose imprint the baseline absorbs cannot be found on these runs whatever its size: a
/// hidden flow torque on the Table 1 conditions grows with the flow as column viscous
/// friction grows with the speed, so after the baseline fit nothing is left to explain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separability {
    /// Share of the imprint (sum of squares) that the baseline's parameters reproduce, 0–1.
    pub absorbed: f64,
    /// RMS of the part they cannot reproduce with the parameter at its bound, in units of the
    /// noise (weighted residual per entry; probed there, or extrapolated linearly from a probe
    /// one typical scale in); `None` without a finite bound.
    pub distinct_rms_at_bound: Option<f64>,
    /// Whether the parameter was probed at its bound (else: linear from one typical scale,
    /// which can overstate the rest for an effect that is not linear in its magnitude).
    pub probed_at_bound: bool,
}

impl Separability {
    /// Below this RMS of what the baseline cannot absorb, at the candidate's bound, the
    /// candidate is reported as hard to detect on these runs (the noise's own RMS is 1): it
    /// adds less than 0.5 to χ²/n, so on its own it leaves a residual the diagnosis calls
    /// noise level ([`NOISE_LEVEL_CHI2`]).
    pub const HARD_TO_DETECT: f64 = std::f64::consts::FRAC_1_SQRT_2; // √(NOISE_LEVEL_CHI2 − 1)

    /// Of one candidate's screen (its columns: per typical scale, or at the bound where
    /// probed there), against the baseline's columns `base_cols`; `n` residual entries.
    fn of(screen: &Screen, base_cols: &[Vec<f64>], n: usize) -> Self {
        let mut best = Separability {
            absorbed: 1.0,
            distinct_rms_at_bound: None,
            probed_at_bound: false,
        };
        let mut best_distinct = -1.0;
        for ((p, c), &probe) in screen.params.iter().zip(&screen.cols).zip(&screen.probes) {
            let total: f64 = c.iter().map(|x| x * x).sum();
            if total <= 0.0 {
                continue;
            }
            let distinct = lsq::project(c, base_cols).1.min(total);
            let share = distinct / total;
            let room = probe.to_bound(p);
            let rms = room
                .is_finite()
                .then(|| (distinct * room * room / n.max(1) as f64).sqrt());
            if share > best_distinct {
                best_distinct = share;
                best = Separability {
                    absorbed: 1.0 - share,
                    distinct_rms_at_bound: rms,
                    probed_at_bound: probe == Probe::UpperBound,
                };
            }
        }
        best
    }

    /// Whether the candidate could not stand out of the noise on these runs even at its bound.
    pub fn hard_to_detect(&self) -> bool {
        self.distinct_rms_at_bound
            .is_some_and(|r| r < Self::HARD_TO_DETECT)
    }
}

/// `explained`, a fraction of a round's weighted RSS `round_rss`, as a fraction of the part
/// of it above the noise (χ²/n = 1 per sample, `n` samples). Why not the fraction of the
/// whole: for a weak effect the noise is much of what is left, and a candidate that removes
/// all the rest would still fall short of half (the hidden viscous drag of the tests: χ²/n
/// 2.32 → 1.21, 48 % of the whole, 84 % of the part above the noise).
fn above_noise(explained: f64, round_rss: f64, n: usize) -> f64 {
    let excess = round_rss - n as f64;
    if excess <= 0.0 {
        return 0.0;
    }
    (explained * round_rss / excess).clamp(0.0, 1.0)
}

impl Candidate {
    /// The best estimate of the explained fraction.
    pub fn explained(&self) -> f64 {
        self.refitted.unwrap_or(self.screened)
    }
}

/// One round: the candidates ranked against the residual left by the model of the round.
#[derive(Debug, Clone)]
pub struct Round {
    /// Effects already included in this round's model.
    pub included: Vec<String>,
    /// Weighted RSS to explain.
    pub rss: f64,
    /// Ranked candidates, best first.
    pub candidates: Vec<Candidate>,
}

/// The diagnosis.
#[derive(Debug, Clone)]
pub struct Diagnosis {
    /// Baseline parameters fitted first.
    pub baseline: Vec<Fitted>,
    /// Residual entries.
    pub n: usize,
    /// χ²/n of the model as given.
    pub chi2_initial: f64,
    /// After the baseline fit, on the model as given (its own orbit models).
    pub chi2_baseline: f64,
    /// Of [`Diagnosis::model`] (the named effects at their refitted values), on the model as
    /// given.
    pub chi2_as_given: f64,
    /// Orbit model of the search (`None`: the model's own).
    pub search_orbit: Option<OrbitModel>,
    /// The rounds (one, or two when a second effect is sought).
    pub rounds: Vec<Round>,
    /// Every candidate's [`Separability`] from the baseline on these runs (round one's screen,
    /// or probes of their own when the baseline fit leaves nothing to explain).
    pub separability: Vec<(String, Separability)>,
    /// Named causes, in order (empty when none explains).
    pub named: Vec<String>,
    /// Confidence in the first named cause.
    pub confidence: Confidence,
    /// Reasons for the confidence.
    pub reasons: Vec<String>,
    /// Plain statement.
    pub statement: String,
    /// Baseline-fit time (s).
    pub baseline_seconds: f64,
    /// Total time (s).
    pub seconds: f64,
    /// The model with the named effects fitted (baseline-fitted model if none).
    pub model: Model,
}

impl Diagnosis {
    /// The [`Separability`] of candidate `effect` (`None` if it was not screened: already in
    /// the model, or not in the library).
    pub fn separability_of(&self, effect: &str) -> Option<&Separability> {
        self.separability
            .iter()
            .find(|(name, _)| name == effect)
            .map(|(_, s)| s)
    }
}

/// Least fraction of the residual above the noise that a best candidate must remove in the
/// search to be judged again on the model as given (see [`diagnose`]).
const CONFIRM_AS_GIVEN: f64 = 0.25;

/// χ²/n at or below which the residual is at noise level and there is nothing to explain.
pub const NOISE_LEVEL_CHI2: f64 = 1.5;

fn chi2(r: &[f64]) -> f64 {
    r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64
}

/// Signature of a correction d (weighted units) in the data: the mean change of the torque's
/// magnitude by direction (the torque is signed, clockwise negative, so a correction that
/// makes clockwise steering heavier is negative there; in magnitudes a direction-dependent
/// effect reads as + one way and − the other), and where it acts most.
fn signature(labels: &[Label], d: &[f64]) -> String {
    let mut by_dir: BTreeMap<&str, (f64, usize)> = BTreeMap::new();
    let mut by_phase: BTreeMap<&str, f64> = BTreeMap::new();
    let mut by_relief: BTreeMap<String, f64> = BTreeMap::new();
    let mut total = 0.0;
    for (l, x) in labels.iter().zip(d) {
        if l.channel == Channel::SwTorque {
            let magnitude = match l.direction {
                Direction::Clockwise => -x,
                Direction::Anticlockwise => *x,
                Direction::Still => f64::NAN,
            };
            if magnitude.is_finite() {
                let e = by_dir.entry(l.direction.label()).or_default();
                e.0 += magnitude;
                e.1 += 1;
            }
        }
        *by_phase.entry(l.phase.label()).or_default() += x * x;
        let (group, value) = l.condition();
        *by_relief.entry(format!("{group} {value}")).or_default() += x * x;
        total += x * x;
    }
    let mean = |k: &str| {
        by_dir.get(k).map_or("n/a".to_string(), |(s, n)| {
            format!("{:+.2}σ", s / (*n).max(1) as f64)
        })
    };
    if total <= 0.0 {
        return "no imprint on these runs".into();
    }
    // where it acts most, for a grouping with more than one level (one relief or one phase
    // in the whole campaign says nothing)
    let top = |m: &BTreeMap<&str, f64>| -> Option<String> {
        (m.len() > 1)
            .then(|| m.iter().max_by(|a, b| a.1.total_cmp(b.1)))
            .flatten()
            .map(|(k, v)| format!("{k} ({:.0} %)", 100.0 * v / total))
    };
    let reliefs: BTreeMap<&str, f64> = by_relief.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let mut s = format!(
        "torque magnitude changed by CW {}, CCW {} on average",
        mean("CW"),
        mean("CCW")
    );
    if let Some(p) = top(&by_phase) {
        s += &format!("; most in phase {p}");
    }
    if let Some(r) = top(&reliefs) {
        // "relief 100 bar" on the rig, "vehicle speed 30 km/h" on the road
        s += &format!("; most at {r}");
    }
    s
}

struct Screen {
    name: String,
    params: Vec<Free>,
    /// Change of the residual per typical scale (linear probes), or at the bound (probes
    /// there), per parameter.
    cols: Vec<Vec<f64>>,
    /// Where each parameter was probed.
    probes: Vec<Probe>,
}

/// Where a screen probes one candidate parameter (its value in the model is its default,
/// the effect's "off").
#[derive(Debug, Clone, Copy, PartialEq)]
enum Probe {
    /// One typical scale up (the linear screen).
    Up,
    /// One typical scale down: going up would cross the upper bound.
    Down,
    /// At the upper bound (the blind-spot probe when there is nothing to explain).
    UpperBound,
}

impl Probe {
    /// The probe for parameter `p`: at its upper bound if `to_bound` and it has one beyond a
    /// typical scale, else one scale up, else one scale down.
    fn choose(p: &Free, to_bound: bool) -> Self {
        let up_fits = p.value + p.scale <= p.upper;
        if to_bound && up_fits && p.upper.is_finite() {
            Probe::UpperBound
        } else if up_fits {
            Probe::Up
        } else {
            Probe::Down
        }
    }

    /// The probed value of `p`.
    fn value(self, p: &Free) -> f64 {
        match self {
            Probe::Up => p.value + p.scale,
            Probe::Down => p.value - p.scale,
            Probe::UpperBound => p.upper,
        }
    }

    /// Sign that turns the probe's change of the residual into its screen column (per scale
    /// up, or the imprint at the bound).
    fn sign(self) -> f64 {
        match self {
            Probe::Down => -1.0,
            Probe::Up | Probe::UpperBound => 1.0,
        }
    }

    /// Factor from the screen column to the imprint at the bound the probe went toward
    /// (infinite without a finite bound).
    fn to_bound(self, p: &Free) -> f64 {
        match self {
            Probe::UpperBound => 1.0,
            Probe::Up => (p.upper - p.value) / p.scale,
            Probe::Down => (p.value - p.lower) / p.scale,
        }
    }
}

/// The screen's linear estimate of parameters `params` (coefficients in typical scales),
/// kept inside their bounds.
fn linear_estimate(params: &[Free], coef: &[f64]) -> Vec<Fitted> {
    params
        .iter()
        .zip(coef)
        .map(|(p, c)| Fitted {
            free: p.clone(),
            value: (p.value + c * p.scale).clamp(p.lower, p.upper),
            sigma: f64::NAN,
            at_bound: false,
        })
        .collect()
}

/// Whether two models have their orbit sets modelled alike.
fn same_orbits(a: &Model, b: &Model) -> bool {
    a.orbits
        .iter()
        .zip(&b.orbits)
        .all(|(x, y)| x.model == y.model)
}

/// The search's evaluator re-anchored on the model as given at one point: `m` (a search
/// model) is evaluated with the orbit models of `given`, and the correction of `current` is
/// replaced so that the search's residual there, `r_search` (as `current` returned it),
/// becomes the model as given's. Returns χ²/n of the model as given at `m`, the re-anchored
/// evaluator and the residual there. Without a separate search model, nothing is evaluated.
fn anchored<'a>(
    current: &Evaluator<'a>,
    m: &Model,
    given: &Model,
    r_search: Vec<f64>,
) -> Result<(f64, Evaluator<'a>, Vec<f64>), SimError> {
    if same_orbits(m, given) {
        return Ok((chi2(&r_search), current.clone(), r_search));
    }
    let mut m = m.clone();
    for (o, g) in m.orbits.iter_mut().zip(&given.orbits) {
        o.model = g.model;
    }
    let r_given = current
        .residuals_uncorrected(std::slice::from_ref(&m))?
        .remove(0);
    let old = current.correction.as_deref();
    let correction = r_given
        .iter()
        .zip(&r_search)
        .enumerate()
        .map(|(i, (g, s))| g - (s - old.map_or(0.0, |c| c[i])))
        .collect();
    let mut ev = current.clone();
    ev.correction = Some(correction);
    Ok((chi2(&r_given), ev, r_given))
}

/// The baseline and every effect switched on in `m` refitted together in the search of
/// `evaluator`, from `m`, for a candidate refit's iterations: the model there and the search's
/// residual.
fn refit_in_search(
    evaluator: &Evaluator,
    m: &Model,
    opts: &DiagnoseOptions,
) -> Result<(Model, Vec<f64>), SimError> {
    let fam = Family {
        evaluator,
        model: m,
        params: parameters::baseline_and_effects(m),
    };
    let mut lsq_opts = opts.fit.lsq;
    lsq_opts.max_iterations = opts.refit_iterations;
    let sol = lsq::solve(&fam, vec![0.0; fam.params.len()], lsq_opts)?;
    Ok((fam.model_at(&sol.z)?, sol.residual))
}

/// Candidate `c` switched on at its refitted values, judged on the model as given: that
/// model, and [`anchored`]'s χ²/n, re-anchored evaluator and residual there.
fn refitted_as_given<'a>(
    evaluator: &Evaluator<'a>,
    fitted: &Model,
    c: &Candidate,
    given: &Model,
) -> Result<(Model, f64, Evaluator<'a>, Vec<f64>), SimError> {
    let m = refitted(fitted, c)?;
    let r_search = residual_of(evaluator, c, &m)?;
    let (chi2_given, ev, r) = anchored(evaluator, &m, given, r_search)?;
    Ok((m, chi2_given, ev, r))
}

/// The residual of candidate `c` at its values (`m`): its refit's, or one evaluation if it
/// was not refitted.
fn residual_of(evaluator: &Evaluator, c: &Candidate, m: &Model) -> Result<Vec<f64>, SimError> {
    if c.jacobian.0.is_empty() {
        Ok(evaluator.residuals_many(std::slice::from_ref(m))?.remove(0))
    } else {
        Ok(c.jacobian.0.clone())
    }
}

/// `model` with the candidate switched on and its refit's values (baseline and effects).
fn refitted(model: &Model, c: &Candidate) -> Result<Model, SimError> {
    let mut m = model.clone();
    m.effects
        .switch_on(&c.name)
        .map_err(SimError::Calibration)?;
    let all: Vec<&Fitted> = c.baseline.iter().chain(&c.parameters).collect();
    for f in &all {
        if let Some((effect, _)) = f.free.key.split_once('.')
            && !m.effects.is_on(effect)
            && Effects::available().iter().any(|(e, _)| *e == effect)
        {
            m.effects.switch_on(effect).map_err(SimError::Calibration)?;
        }
    }
    let free: Vec<Free> = all.iter().map(|f| f.free.clone()).collect();
    let values: Vec<f64> = all.iter().map(|f| f.value).collect();
    parameters::apply(&m, &free, &values).map_err(SimError::Calibration)
}

/// One evaluation per parameter of every candidate not yet in `model`, each a typical scale
/// away from its value: the screen's columns (change of the residual `r0`) per candidate, and
/// the batch's wall time (s).
fn probe(
    evaluator: &Evaluator,
    model: &Model,
    r0: &[f64],
    to_bound: bool,
) -> Result<(Vec<Screen>, f64), SimError> {
    let t0 = Instant::now();
    let mut screens = Vec::new();
    let mut probes = Vec::new();
    for (name, _) in Effects::available() {
        if model.effects.is_on(name) {
            continue;
        }
        let mut m = model.clone();
        m.effects.switch_on(name).map_err(SimError::Calibration)?;
        let all = parameters::effects(&m);
        let params: Vec<Free> = all
            .into_iter()
            .filter(|p| p.key.starts_with(&format!("{name}.")))
            .collect();
        let mut chosen = Vec::new();
        for (j, p) in params.iter().enumerate() {
            let probe = Probe::choose(p, to_bound);
            chosen.push(probe);
            let mut values: Vec<f64> = params.iter().map(|q| q.value).collect();
            values[j] = probe.value(p);
            probes.push(parameters::apply(&m, &params, &values).map_err(SimError::Calibration)?);
        }
        screens.push(Screen {
            name: name.to_string(),
            params,
            cols: Vec::new(),
            probes: chosen,
        });
    }
    let sims = evaluator.residuals_many(&probes)?;
    let probe_seconds = t0.elapsed().as_secs_f64();
    let mut it = sims.into_iter();
    for s in &mut screens {
        for probe in &s.probes {
            let r = it.next().unwrap();
            let sign = probe.sign();
            s.cols
                .push(r.iter().zip(r0).map(|(a, b)| (a - b) * sign).collect());
        }
    }
    Ok((screens, probe_seconds))
}

/// The candidates these runs could not show even at their bounds, if any, as a reason.
fn hard_to_detect_reason(separability: &[(String, Separability)]) -> Option<String> {
    let hard: Vec<String> = separability
        .iter()
        .filter(|(_, s)| s.hard_to_detect())
        .map(|(name, s)| {
            format!(
                "{name} ({:.0} % of its imprint absorbed by the baseline; the rest {:.2}× the noise \
                 at its bound, {})",
                100.0 * s.absorbed,
                s.distinct_rms_at_bound.unwrap_or(0.0),
                if s.probed_at_bound {
                    "probed there"
                } else {
                    "linear estimate"
                }
            )
        })
        .collect();
    (!hard.is_empty()).then(|| {
        format!(
            "these runs cannot show {}: even at its bounds, what the baseline's parameters \
             cannot reproduce of each stays within the noise level; runs under other conditions \
             would be needed to rule it out",
            hard.join(", ")
        )
    })
}

/// Screen + refit of every candidate not yet in `model`, against residual `r0` of `model`
/// whose baseline sensitivities are `base_cols`.
#[allow(clippy::too_many_arguments)]
fn round(
    evaluator: &Evaluator,
    model: &Model,
    included: &[String],
    r0: &[f64],
    base_params: &[Free],
    base_cols: &[Vec<f64>],
    opts: &DiagnoseOptions,
    criteria0: Criteria,
) -> Result<Round, SimError> {
    let rss0: f64 = r0.iter().map(|x| x * x).sum();
    let (screens, probe_seconds) = probe(evaluator, model, r0, false)?;
    let total_probes = screens.iter().map(|s| s.params.len()).sum::<usize>().max(1);
    // linear screen with bounds kept by dropping columns that would cross them
    let mut candidates: Vec<Candidate> = Vec::new();
    for s in &screens {
        let mut active: Vec<usize> = (0..s.params.len()).collect();
        let (coef, base_coef, rss) = loop {
            let mut cols: Vec<Vec<f64>> = base_cols.to_vec();
            cols.extend(active.iter().map(|&j| s.cols[j].clone()));
            let (c, rss) = lsq::project(r0, &cols);
            let crossing: Vec<usize> = active
                .iter()
                .enumerate()
                .filter(|(k, j)| {
                    let p = &s.params[**j];
                    let v = p.value + c[base_cols.len() + k] * p.scale;
                    v < p.lower || v > p.upper
                })
                .map(|(_, j)| *j)
                .collect();
            if crossing.is_empty() || active.is_empty() {
                let mut full = vec![0.0; s.params.len()];
                for (k, j) in active.iter().enumerate() {
                    full[*j] = c[base_cols.len() + k];
                }
                break (full, c[..base_cols.len()].to_vec(), rss);
            }
            active.retain(|j| !crossing.contains(j));
        };
        let base_rss = lsq::project(r0, base_cols).1;
        let explained = ((base_rss - rss) / rss0.max(1e-300)).clamp(0.0, 1.0);
        let d: Vec<f64> = (0..r0.len())
            .map(|i| (0..s.params.len()).map(|j| coef[j] * s.cols[j][i]).sum())
            .collect();
        let n_probe = s.params.len();
        candidates.push(Candidate {
            name: s.name.clone(),
            screened: explained,
            refitted: None,
            rss,
            delta_bic: Criteria::of_rss(rss, criteria0.n, criteria0.k + s.params.len()).bic
                - criteria0.bic,
            parameters: linear_estimate(&s.params, &coef),
            signature: signature(&evaluator.labels, &d),
            evaluations: n_probe,
            seconds: probe_seconds * n_probe as f64 / total_probes as f64,
            baseline: linear_estimate(base_params, &base_coef),
            jacobian: (Vec::new(), Vec::new()),
            separability: Separability::of(s, base_cols, r0.len()),
        });
    }
    candidates.sort_by(|a, b| b.explained().total_cmp(&a.explained()));
    // refits: the best screened, then whichever unrefitted candidate rises to the top two
    let mut refits = 0;
    loop {
        let next = candidates
            .iter()
            .take(opts.refit.max(1))
            .position(|c| c.refitted.is_none() && c.screened > 0.02);
        let Some(k) = next else { break };
        if refits >= opts.refit + 2 {
            break;
        }
        refits += 1;
        let t = Instant::now();
        let name = candidates[k].name.clone();
        let mut m = model.clone();
        m.effects.switch_on(&name).map_err(SimError::Calibration)?;
        let mut params = base_params.to_vec();
        params.extend(
            parameters::effects(&m)
                .into_iter()
                .filter(|p| p.key.starts_with(&format!("{name}."))),
        );
        let family = Family {
            evaluator,
            model: &m,
            params: params.clone(),
        };
        // start from the screen's estimate of the magnitudes
        let z0: Vec<f64> = candidates[k]
            .baseline
            .iter()
            .chain(&candidates[k].parameters)
            .map(|f| (f.value - f.free.value) / f.free.scale)
            .collect();
        let mut lsq_opts = opts.fit.lsq;
        lsq_opts.max_iterations = opts.refit_iterations;
        let sol = lsq::solve(&family, z0, lsq_opts)?;
        let rss: f64 = sol.residual.iter().map(|x| x * x).sum();
        // uncertainties need the Jacobian at the solution: one more batch
        let cols = lsq::jacobian(&family, &sol.z, Some(&sol.residual), lsq_opts.fd_step)?.1;
        let fitted = uncertainties(&params, &sol.z, &sol.residual, &cols);
        let evaluations = sol.evaluations + cols.len();
        let c = &mut candidates[k];
        c.refitted = Some(((rss0 - rss) / rss0.max(1e-300)).clamp(0.0, 1.0));
        c.rss = rss;
        c.delta_bic = Criteria::of_rss(rss, criteria0.n, params.len()).bic - criteria0.bic;
        let d: Vec<f64> = sol.residual.iter().zip(r0).map(|(a, b)| a - b).collect();
        c.signature = signature(&evaluator.labels, &d);
        c.baseline = fitted[..base_params.len()].to_vec();
        c.parameters = fitted.into_iter().skip(base_params.len()).collect();
        c.evaluations += evaluations;
        c.jacobian = (sol.residual, cols);
        c.seconds += t.elapsed().as_secs_f64();
        candidates.sort_by(|a, b| b.explained().total_cmp(&a.explained()));
    }
    Ok(Round {
        included: included.to_vec(),
        rss: rss0,
        candidates,
    })
}

/// Diagnose `model` against the campaign's items that are not held out.
pub fn diagnose(
    campaign: &Campaign,
    model: &Model,
    opts: DiagnoseOptions,
) -> Result<Diagnosis, SimError> {
    let t_all = Instant::now();
    campaign.check_model(model)?;
    let campaign = &*crate::measurement::fit::tightened(campaign, opts.fit.solver_rtol);
    let mut evaluator = Evaluator::new(campaign, Some(false), opts.fit.max_points);
    if evaluator.is_empty() {
        return Err(SimError::Value {
            path: campaign.path.clone(),
            key: "held_out".into(),
            message: "every run and summary table is held out: nothing to diagnose; set held_out = false (or drop the key) on at least one".into(),
        });
    }
    let n = evaluator.len();
    let search_model = match opts.search_orbit {
        Some(orbit) => {
            let mut m = model.clone();
            m.set_orbit_model(orbit);
            m
        }
        None => model.clone(),
    };
    // 1. baseline fit
    let t = Instant::now();
    let initial = evaluator
        .residuals_uncorrected(std::slice::from_ref(model))?
        .remove(0);
    let chi2_initial = chi2(&initial);
    // The search model's residuals carry the model as given's discrepancy from it as a
    // constant correction, measured where the search stands (an additive correction, as in
    // multi-fidelity optimisation): the candidates are then ranked against the residual of
    // the model as given, with the search model's sensitivities. Without it the search
    // model's own misfit hides small effects: a hidden stiction explained 18 % of the
    // mean-value model's residual (41 % with the correction, 84 % with the chamber model).
    if !same_orbits(&search_model, model) {
        let start_search = evaluator
            .residuals_uncorrected(std::slice::from_ref(&search_model))?
            .remove(0);
        evaluator.correction = Some(
            initial
                .iter()
                .zip(&start_search)
                .map(|(g, s)| g - s)
                .collect(),
        );
    }
    let base_params = parameters::baseline(&search_model);
    let family = Family {
        evaluator: &evaluator,
        model: &search_model,
        params: base_params.clone(),
    };
    let sol = lsq::solve(&family, vec![0.0; base_params.len()], opts.fit.lsq)?;
    let (r_b, base_cols) =
        lsq::jacobian(&family, &sol.z, Some(&sol.residual), opts.fit.lsq.fd_step)?;
    let baseline = uncertainties(&base_params, &sol.z, &r_b, &base_cols);
    let fitted_model = family.model_at(&sol.z)?;
    // re-centre the baseline parameters on the fitted values for the candidates
    let base_params = parameters::baseline(&fitted_model);
    // whether the residual is at noise level is decided on the model as given; where the
    // residual is affine in the baseline with the same column in both models
    // (Evaluator::baseline_is_affine), the baseline fit moves the model as given's residual
    // exactly as the search's, so the correction measured at the start still holds and the
    // search's residual is already the model as given's: no evaluation needed
    let (chi2_baseline, evaluator, r_b) = if evaluator.baseline_is_affine() {
        (chi2(&r_b), evaluator.clone(), r_b)
    } else {
        anchored(&evaluator, &fitted_model, model, r_b)?
    };
    let baseline_seconds = t.elapsed().as_secs_f64();
    let crit_b = Criteria::of(&r_b, base_params.len());

    let mut rounds = Vec::new();
    let mut named = Vec::new();
    // the first named effect re-anchored on the model as given, if it was
    let mut first_refined: Option<Model> = None;
    let mut reasons = Vec::new();
    let mut chi2_named = chi2_initial.min(chi2_baseline);
    let confidence;
    let statement;
    let separability: Vec<(String, Separability)>;
    // the search's baseline fit is not the model as given's: keep whichever is closer
    let given_is_closer = chi2_initial < chi2_baseline;
    if chi2_initial.min(chi2_baseline) <= NOISE_LEVEL_CHI2 {
        confidence = Confidence::None;
        statement = if given_is_closer {
            format!(
                "the model as given is at noise level (χ²/n = {chi2_initial:.2}): there is nothing for a candidate effect to explain"
            )
        } else {
            format!(
                "after fitting the baseline the residual is at noise level (χ²/n = {chi2_baseline:.2}): there is nothing for a candidate effect to explain"
            )
        };
        reasons.push(statement.clone());
        // nothing to explain is not the same as nothing missing: say which candidates these
        // runs could not show (one probe per parameter)
        // at the bounds: an effect's imprint need not grow in proportion to its magnitude (a
        // hidden flow torque at its 20 mm bound: linear from 1 mm, 46 % absorbed and 1.44× the
        // noise left; probed there, 94 % and 0.34×); a model that cannot be run that far
        // falls back to the linear probes
        let (screens, _) = match probe(&evaluator, &fitted_model, &r_b, true) {
            Ok(s) => s,
            Err(_) => probe(&evaluator, &fitted_model, &r_b, false)?,
        };
        separability = screens
            .iter()
            .map(|sc| (sc.name.clone(), Separability::of(sc, &base_cols, n)))
            .collect();
        reasons.extend(hard_to_detect_reason(&separability));
    } else {
        let r1 = round(
            &evaluator,
            &fitted_model,
            &[],
            &r_b,
            &base_params,
            &base_cols,
            &opts,
            crit_b,
        )?;
        separability = r1
            .candidates
            .iter()
            .map(|c| (c.name.clone(), c.separability))
            .collect();
        let best = r1.candidates[0].clone();
        let second = r1.candidates.get(1).cloned();
        let mut f1 = best.explained();
        let chi2_1 = best.rss / n as f64;
        let left_ratio = second
            .as_ref()
            .map_or(f64::INFINITY, |s| s.rss / best.rss.max(1e-300));
        let mut e1 = above_noise(f1, r1.rss, n);
        let mut delta_bic = best.delta_bic;
        let mut explains = e1 >= 0.5 && delta_bic < -10.0;
        reasons.push(format!(
            "best candidate {} explains {:.1} % of the residual left by the baseline, {:.1} % of its part above the noise (χ²/n {:.2} → {:.2}), BIC change {:+.0}",
            best.name,
            100.0 * f1,
            100.0 * e1,
            chi2_baseline,
            chi2_1,
            best.delta_bic
        ));
        // The search's own model may represent a candidate worse than the model as given
        // does: a hidden stiction's refit removed 46 % of the part above the noise in the
        // mean-value search and, at the same values, 76 % on the chamber model. So a best
        // candidate that falls short in the search but clearly helps (at least a quarter, BIC
        // better by 10) is judged again at its refitted values on the model as given: one
        // evaluation, which the named branch below needs anyway.
        let mut as_given = None;
        if !explains
            && e1 >= CONFIRM_AS_GIVEN
            && delta_bic < -10.0
            && !same_orbits(&search_model, model)
        {
            let (best_model, chi2_g, ev_g, r_g) =
                refitted_as_given(&evaluator, &fitted_model, &best, model)?;
            let k = base_params.len() + best.parameters.len();
            let bic_g = Criteria::of(&r_g, k).bic - crit_b.bic;
            let e_g = above_noise(1.0 - chi2_g / chi2_baseline, chi2_baseline * n as f64, n);
            reasons.push(format!(
                "{} at its refitted values on the model as given: χ²/n {chi2_baseline:.2} → {chi2_g:.2}, {:.1} % of the part above the noise, BIC change {bic_g:+.0}",
                best.name,
                100.0 * e_g
            ));
            (f1, e1, delta_bic) = (1.0 - chi2_g / chi2_baseline, e_g, bic_g);
            explains = e1 >= 0.5 && delta_bic < -10.0;
            as_given = Some((best_model, chi2_g, ev_g, r_g));
        }
        if let Some(s) = &second {
            reasons.push(format!(
                "runner-up {} explains {:.1} %; it leaves {:.2}× the residual the best leaves",
                s.name,
                100.0 * s.explained(),
                left_ratio
            ));
        }
        if !explains {
            confidence = Confidence::None;
            statement = format!(
                "no candidate in the library explains the residual: the best, {}, removes only {:.0} % of its part above the noise (BIC change {:+.0}); the missing effect is probably outside the library — look at where the error is largest (compare) and at the residual against angle and time",
                best.name,
                100.0 * e1,
                delta_bic
            );
            rounds.push(r1);
        } else {
            named.push(best.name.clone());
            // as for the baseline, the level left is judged on the model as given, and the
            // second round's search is anchored there
            let chi2_1_search = chi2_1;
            let (best_model, mut chi2_1, mut evaluator2, mut r_best) = match as_given {
                Some(g) => g,
                None => refitted_as_given(&evaluator, &fitted_model, &best, model)?,
            };
            if chi2_1 != chi2_1_search {
                reasons.push(format!(
                    "{} leaves χ²/n {chi2_1_search:.2} in the search, {chi2_1:.2} on the model as given",
                    best.name
                ));
            }
            let mut best_model = best_model;
            // Far apart, the search does not carry the effect over to the model as given
            // (flow effects beside the mean-value orbit: a hidden leakage left χ²/n 263 in
            // the search and 3486 as given), and a second round anchored there credits its
            // candidates with that mismatch or cannot reach it. So refit the baseline and
            // the effect again in the search anchored at the refit, re-anchor at the new
            // point (one evaluation as given), and repeat while it helps.
            let mut refined = false;
            if chi2_1 > opts.second_round_chi2 && chi2_1 > 2.0 * chi2_1_search {
                for _ in 0..opts.reanchor_refits {
                    let (m_new, r_search) = refit_in_search(&evaluator2, &best_model, &opts)?;
                    let (chi2_new, ev_new, r_new) = anchored(&evaluator2, &m_new, model, r_search)?;
                    let kept = chi2_new < 0.9 * chi2_1;
                    reasons.push(format!(
                        "{} refitted in the search anchored on the model as given: χ²/n as given {chi2_1:.2} → {chi2_new:.2}{}",
                        best.name,
                        if kept { "" } else { " (not kept)" }
                    ));
                    if !kept {
                        break;
                    }
                    (chi2_1, evaluator2, r_best, best_model) = (chi2_new, ev_new, r_new, m_new);
                    refined = true;
                }
            }
            // A candidate's refit stops after `refit_iterations`, and what it leaves is the
            // second round's target: a second candidate, whose refit moves the first effect's
            // parameters too, would be credited with finishing the first one's refit (a hidden
            // pressure friction driven by the rig's set point left χ²/n 4.69 after its refit,
            // and compliance "explained" 75 % of that). So the first effect and the baseline are
            // refitted on for as many iterations more, and kept if that lowers χ²/n as given by
            // more than 10 %, up to `reanchor_refits` times: what is left is then the second
            // round's.
            for _ in 0..opts.reanchor_refits {
                if chi2_1 <= opts.second_round_chi2 {
                    break;
                }
                let (m_new, r_search) = refit_in_search(&evaluator2, &best_model, &opts)?;
                if chi2(&r_search) >= 0.9 * chi2(&r_best) {
                    reasons.push(format!(
                        "{} refitted on before a second effect is sought: χ²/n {:.2} → {:.2} in the search, less than 10 % (not kept)",
                        best.name,
                        chi2(&r_best),
                        chi2(&r_search)
                    ));
                    break;
                }
                let (chi2_new, ev_new, r_new) = anchored(&evaluator2, &m_new, model, r_search)?;
                let kept = chi2_new < 0.9 * chi2_1;
                reasons.push(format!(
                    "{} refitted on before a second effect is sought: χ²/n as given {chi2_1:.2} → {chi2_new:.2}{}",
                    best.name,
                    if kept { "" } else { " (not kept)" }
                ));
                if !kept {
                    break;
                }
                (chi2_1, evaluator2, r_best, best_model) = (chi2_new, ev_new, r_new, m_new);
                refined = true;
            }
            chi2_named = chi2_1;
            if refined {
                first_refined = Some(best_model.clone());
                // what the statements say it explains is then the refined effect's, as given
                f1 = (1.0 - chi2_1 / chi2_baseline).clamp(0.0, 1.0);
            }
            let to_noise = chi2_1 <= opts.second_round_chi2;
            let clear = left_ratio >= 2.0;
            let mut second_round = None;
            if !to_noise {
                reasons.push(format!(
                    "{} leaves χ²/n = {chi2_1:.2}, above {:.1}: looking for a second effect",
                    best.name, opts.second_round_chi2
                ));
                // the best candidate's refit, its baseline values included, is the model of
                // round two: from the first baseline fit's friction the round would start far
                // above the refit's residual, and its candidates would be credited with
                // recovering that friction
                let m = best_model;
                let params2 = parameters::baseline_and_effects(&m);
                let fam2 = Family {
                    evaluator: &evaluator2,
                    model: &m,
                    params: params2.clone(),
                };
                // the refit's last Jacobian is at this point, in these parameters and scales
                // (a constant correction does not change it)
                let cols2 = if !refined && best.jacobian.1.len() == params2.len() {
                    best.jacobian.1.clone()
                } else {
                    let z0 = vec![0.0; params2.len()];
                    lsq::jacobian(&fam2, &z0, Some(&r_best), opts.fit.lsq.fd_step)?.1
                };
                let r2 = r_best;
                let crit2 = Criteria::of(&r2, params2.len());
                let rd = round(
                    &evaluator2,
                    &m,
                    std::slice::from_ref(&best.name),
                    &r2,
                    &params2,
                    &cols2,
                    &opts,
                    crit2,
                )?;
                let b2 = &rd.candidates[0];
                if above_noise(b2.explained(), rd.rss, n) >= 0.5 && b2.delta_bic < -10.0 {
                    reasons.push(format!(
                        "with {} included, {} explains {:.1} % of what is left (BIC change {:+.0})",
                        best.name,
                        b2.name,
                        100.0 * b2.explained(),
                        b2.delta_bic
                    ));
                    named.push(b2.name.clone());
                    let b2_model = refitted(&m, b2)?;
                    let r_b2 = residual_of(&evaluator2, b2, &b2_model)?;
                    chi2_named = anchored(&evaluator2, &b2_model, model, r_b2)?.0;
                } else {
                    reasons.push(format!(
                        "with {} included no second candidate explains the rest (best {} at {:.1} %)",
                        best.name,
                        b2.name,
                        100.0 * b2.explained()
                    ));
                }
                second_round = Some(rd);
            }
            let second_found = named.len() > 1;
            confidence = if clear && (to_noise || second_found) {
                Confidence::High
            } else {
                Confidence::Medium
            };
            if !clear {
                reasons.push(format!(
                    "the runner-up leaves only {left_ratio:.2}× the best's residual (< 2): the data do not separate them well"
                ));
            }
            statement = if second_found {
                format!(
                    "the model misses {} and {}: together they bring the residual toward noise level",
                    named[0], named[1]
                )
            } else if to_noise {
                format!(
                    "the model misses {}: it explains {:.0} % of the residual and leaves it at noise level (χ²/n = {chi2_1:.2})",
                    best.name,
                    100.0 * f1
                )
            } else {
                format!(
                    "{} explains {:.0} % of the residual, but what is left (χ²/n = {chi2_1:.2}) is still above the noise: another effect, outside the library or not identified, is missing too",
                    best.name,
                    100.0 * f1
                )
            };
            rounds.push(r1);
            rounds.extend(second_round);
        }
    }
    // the model with the named effects at their refitted values: the last named effect's
    // refit holds the baseline and every effect named before it
    let mut out_model = if named.is_empty() && given_is_closer {
        model.clone()
    } else {
        fitted_model.clone()
    };
    if let Some((k, name)) = named.iter().enumerate().next_back()
        && let Some(c) = rounds
            .get(k)
            .and_then(|r| r.candidates.iter().find(|c| &c.name == name))
    {
        out_model = refitted(&fitted_model, c)?;
    }
    if named.len() == 1
        && let Some(m) = first_refined
    {
        out_model = m;
    }
    // back to the orbit models of the model as given, and its χ²/n there
    for (o, given) in out_model.orbits.iter_mut().zip(&model.orbits) {
        o.model = given.model;
    }
    if opts.search_orbit.is_some() {
        reasons.push(format!(
            "searched with the orbit motors as {} models; χ²/n on the model as given: {:.2} after the baseline fit, {chi2_named:.2} with the named effects",
            search_model
                .orbits
                .first()
                .map_or("given", |o| o.model.name()),
            chi2_baseline
        ));
    }
    if !rounds.is_empty() {
        reasons.extend(hard_to_detect_reason(&separability));
    }
    Ok(Diagnosis {
        baseline,
        separability,
        n,
        chi2_initial,
        chi2_baseline,
        chi2_as_given: chi2_named,
        search_orbit: opts.search_orbit,
        rounds,
        named,
        confidence,
        reasons,
        statement,
        baseline_seconds,
        seconds: t_all.elapsed().as_secs_f64(),
        model: out_model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(upper: f64) -> Free {
        Free {
            key: "x.magnitude".into(),
            unit: "1",
            factor: 1.0,
            value: 0.0,
            lower: 0.0,
            upper,
            scale: 1.0,
        }
    }

    fn screen(params: Vec<Free>, cols: Vec<Vec<f64>>, probes: Vec<Probe>) -> Screen {
        Screen {
            name: "x".into(),
            params,
            cols,
            probes,
        }
    }

    #[test]
    fn signature_by_hand() {
        use crate::measurement::regime::Phase;
        use crate::measurement::residuals::Item;
        let label = |direction, channel, relief_bar| Label {
            item: Item::Row(0, 0),
            channel,
            sample: 0,
            direction,
            phase: Phase::Steady,
            speed_rpm: 10.0,
            relief_bar,
            vehicle_speed_km_h: f64::NAN,
            measured: 1.0,
            sigma: 0.01,
        };
        // a correction of −1 σ on the signed torque both ways: heavier clockwise (CW torque
        // is negative), lighter anticlockwise; the valve-angle entry is no torque and one phase
        // and one relief say nothing about where
        let labels = [
            label(Direction::Clockwise, Channel::SwTorque, 100.0),
            label(Direction::Anticlockwise, Channel::SwTorque, 100.0),
            label(Direction::Clockwise, Channel::ValveAngle, 100.0),
        ];
        let s = signature(&labels, &[-1.0, -1.0, 7.0]);
        assert_eq!(
            s,
            "torque magnitude changed by CW +1.00σ, CCW -1.00σ on average"
        );
        // two reliefs: the one where it acts most, by its share of the squared correction
        let mut two = labels.clone();
        two[1].relief_bar = 150.0;
        let s = signature(&two, &[-1.0, -3.0, 0.0]);
        assert!(s.ends_with("; most at relief 150 bar (90 %)"), "{s}");
        assert_eq!(signature(&labels, &[0.0; 3]), "no imprint on these runs");
    }

    #[test]
    fn probes_by_hand() {
        // room above: one scale up, or the bound when asked; none above: one scale down,
        // and the column then points up again, its bound the lower one
        let p = free(3.0);
        assert_eq!(Probe::choose(&p, false), Probe::Up);
        assert_eq!(Probe::choose(&p, true), Probe::UpperBound);
        assert_eq!(Probe::UpperBound.value(&p), 3.0);
        assert_eq!(Probe::Up.to_bound(&p), 3.0);
        let top = Free {
            value: 2.5,
            lower: -1.5,
            ..free(3.0)
        };
        for to_bound in [false, true] {
            assert_eq!(Probe::choose(&top, to_bound), Probe::Down);
        }
        assert_eq!(Probe::Down.value(&top), 1.5);
        assert_eq!(Probe::Down.sign(), -1.0);
        assert_eq!(Probe::Down.to_bound(&top), 4.0);
        // no finite upper bound: never probed "at" it
        assert_eq!(Probe::choose(&free(f64::INFINITY), true), Probe::Up);
    }

    #[test]
    fn separability_by_hand() {
        // the threshold is the RMS that adds exactly the noise level's margin to χ²/n
        let t = Separability::HARD_TO_DETECT;
        assert!((t * t - (NOISE_LEVEL_CHI2 - 1.0)).abs() < 1e-15);
        let base = vec![vec![1.0, 1.0, 0.0, 0.0]];
        // the candidate's column (1, 1, 1, 1) per unit scale: the baseline reproduces
        // (1, 1, 0, 0), half of its sum of squares; the rest (0, 0, 1, 1) at the bound, 3
        // scales up, has a sum of squares 2·9 = 18 over 4 entries: RMS √4.5
        let one = |c: Vec<f64>, upper: f64| screen(vec![free(upper)], vec![c], vec![Probe::Up]);
        let s = Separability::of(&one(vec![1.0; 4], 3.0), &base, 4);
        assert!((s.absorbed - 0.5).abs() < 1e-12, "{s:?}");
        assert!((s.distinct_rms_at_bound.unwrap() - 4.5f64.sqrt()).abs() < 1e-12);
        assert!(!s.hard_to_detect() && !s.probed_at_bound);
        // the same imprint a tenth as strong: RMS 0.212 at the bound, within the noise level
        let weak = Separability::of(&one(vec![0.1; 4], 3.0), &base, 4);
        assert!(weak.hard_to_detect(), "{weak:?}");
        // an imprint the baseline makes exactly is absorbed whole, whatever its size
        let same = Separability::of(&one(vec![5.0, 5.0, 0.0, 0.0], 1e6), &base, 4);
        assert!(
            (same.absorbed - 1.0).abs() < 1e-12 && same.hard_to_detect(),
            "{same:?}"
        );
        // probed at the bound: the column is the imprint there, not scaled again
        let there = Separability::of(
            &screen(vec![free(3.0)], vec![vec![2.0; 4]], vec![Probe::UpperBound]),
            &base,
            4,
        );
        assert!((there.distinct_rms_at_bound.unwrap() - 2f64.sqrt()).abs() < 1e-12);
        assert!(there.probed_at_bound && !there.hard_to_detect());
        // the most separable of two parameters decides; no finite bound, no RMS at it
        let two = Separability::of(
            &screen(
                vec![free(f64::INFINITY), free(2.0)],
                vec![vec![1.0, 1.0, 1.0, 1.0], vec![2.0, 2.0, 0.0, 0.0]],
                vec![Probe::Up, Probe::Up],
            ),
            &base,
            4,
        );
        assert!((two.absorbed - 0.5).abs() < 1e-12 && two.distinct_rms_at_bound.is_none());
        assert!(!two.hard_to_detect());
    }
}

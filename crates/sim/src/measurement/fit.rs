//! `fit`: the chosen effects' magnitudes together with the baseline's free parameters, by
//! Levenberg–Marquardt on the weighted residuals of the campaign ([`crate::measurement::lsq`]).
//!
//! Uncertainties: the covariance of the parameters is (JᵀJ)⁻¹ · s², J the weighted-residual
//! Jacobian at the solution and s² = RSS / (n − k) the residual variance per degree of freedom;
//! a parameter that ends on a bound is reported as such, without an uncertainty. Over-fitting
//! guards: the information criteria AIC = n ln(RSS/n) + 2k and BIC = n ln(RSS/n) + k ln n of
//! the model before (its baseline parameters counted as free) and after, and, when the
//! campaign marks runs `held_out`, the error on those runs, which the fit never sees.
//! Samples of a time series are not independent, so n overstates the evidence: the BIC
//! difference is a guide, the held-out error the test.
//!
//! A summary table whose campaign entry asks for `criterion = "worst row"` is fitted, after the
//! least-squares fit and from its point, for its largest weighted error instead of its sum of
//! squares: the solver sees each of the table's entries r as s·sign(r)·|r/s|^(p/2), s the
//! table's largest |r| at the least-squares point, so that it makes Σ|r|^p small
//! ([`WORST_ROW_POWER`]) while the table weighs about as much as one entry of size s does in
//! least squares. The end is kept only if its largest |r| is smaller. The reported criteria
//! and uncertainties are the least-squares formulas evaluated on r itself there, which is not
//! the least-squares point: an approximation, and the RSS is larger than least squares'.

use crate::error::SimError;
use crate::measurement::campaign::{Campaign, RowCriterion};
use crate::measurement::channel::Channel;
use crate::measurement::errors::rms;
use crate::measurement::lsq::{self, Options, Residuals};
use crate::measurement::parameters::{self, Free};
use crate::measurement::residuals::{Evaluator, Item};
use crate::model::Model;

/// Fit settings.
#[derive(Debug, Clone, Copy)]
pub struct FitOptions {
    /// Least-squares options.
    pub lsq: Options,
    /// Most samples per run and channel in the residual.
    pub max_points: usize,
    /// Solver relative tolerance of the fits, used where it is tighter than the rig file's.
    /// At the rig's 1e-3 the adaptive steps make the residual jagged in the parameters, so
    /// the finite-difference Jacobians mislead the solver (measured on two hidden effects:
    /// the fit stalls at 0.19 N·m torque RMS with 1e-3, reaches 0.049 N·m with 1e-4).
    pub solver_rtol: f64,
    /// A second start of the joint solve, with the effect magnitudes that start at zero this
    /// many typical scales in (the first start: one); the better end is kept (`None`: one
    /// start). See [`fit`].
    pub second_start: Option<f64>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            lsq: Options::default(),
            max_points: 300,
            solver_rtol: 1e-4,
            second_start: Some(2.0),
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The parameter (value = start).
    pub free: Free,
    /// Fitted value (SI).
    pub value: f64,
    /// 1 σ uncertainty (SI); NaN on a bound or when J is singular.
    pub sigma: f64,
    /// Ended on a bound.
    pub at_bound: bool,
}

/// Information criteria of a residual vector with k free parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Residual entries.
    pub n: usize,
    /// Free parameters.
    pub k: usize,
    /// Weighted residual sum of squares.
    pub rss: f64,
    /// Akaike.
    pub aic: f64,
    /// Bayesian (Schwarz).
    pub bic: f64,
}

impl Criteria {
    /// From weighted residuals.
    pub fn of(residual: &[f64], k: usize) -> Self {
        Self::of_rss(residual.iter().map(|r| r * r).sum(), residual.len(), k)
    }

    /// From a weighted residual sum of squares over n entries.
    pub fn of_rss(rss: f64, n: usize, k: usize) -> Self {
        let n = n.max(1);
        let rss = rss.max(f64::MIN_POSITIVE);
        let nf = n as f64;
        let base = nf * (rss / nf).ln();
        Self {
            n,
            k,
            rss,
            aic: base + 2.0 * k as f64,
            bic: base + k as f64 * nf.ln(),
        }
    }
}

/// Result of a fit.
#[derive(Debug, Clone)]
pub struct FitResult {
    /// The fitted model.
    pub model: Model,
    /// Parameters.
    pub parameters: Vec<Fitted>,
    /// What each entry of `before` / `after` is (the fitted items, sub-sampled).
    pub labels: Vec<crate::measurement::residuals::Label>,
    /// Simulated values on the fitted items before and after (column unit).
    pub before: Vec<f64>,
    /// After.
    pub after: Vec<f64>,
    /// Criteria before (baseline parameters counted) and after.
    pub criteria: (Criteria, Criteria),
    /// RMS torque error (N·m) on held-out items before and after, if any are held out.
    pub held_out_torque_rms: Option<(f64, f64)>,
    /// Levenberg–Marquardt iterations.
    pub iterations: u64,
    /// Model evaluations (each one simulates every fitted run).
    pub evaluations: usize,
}

/// The norm p of a "worst row" summary table's entries (a row's clockwise and anticlockwise
/// means): the minimiser of Σ|r|^p over n entries has a largest |r| within n^(1/p) of the
/// least one possible (Table 2's 4 rows, 8 entries: within 14 %; in practice
/// the largest errors come out nearly equal, as a Chebyshev fit's do). Larger p is closer and
/// harder for the solver: the objective's curvature grows as |r|^(p−2).
pub const WORST_ROW_POWER: f64 = 16.0;

/// For each entry of `evaluator`'s residual `r`: the scale s of its summary table if that table
/// is fitted for its worst row (the table's largest |r| here), else `None`.
fn worst_row_scales(evaluator: &Evaluator, r: &[f64]) -> Vec<Option<f64>> {
    let table = |k: usize| match evaluator.labels[k].item {
        Item::Row(s, _) if evaluator.campaign.summaries[s].criterion == RowCriterion::WorstRow => {
            Some(s)
        }
        _ => None,
    };
    let mut largest = vec![0.0f64; evaluator.campaign.summaries.len()];
    for (k, x) in r.iter().enumerate() {
        if let Some(s) = table(k) {
            largest[s] = largest[s].max(x.abs());
        }
    }
    (0..r.len())
        .map(|k| table(k).map(|s| largest[s].max(f64::MIN_POSITIVE)))
        .collect()
}

/// Largest |r| over the entries with a scale.
fn largest_scaled(r: &[f64], scales: &[Option<f64>]) -> f64 {
    r.iter()
        .zip(scales)
        .filter(|(_, s)| s.is_some())
        .fold(0.0, |m, (x, _)| m.max(x.abs()))
}

/// A residual function as the solver sees it: each entry with a scale s raised to
/// s·sign(r)·|r/s|^(p/2) ([`WORST_ROW_POWER`]), the others as they are.
struct Judged<'r, R: Residuals> {
    inner: &'r R,
    scales: &'r [Option<f64>],
}

impl<R: Residuals> Judged<'_, R> {
    fn raise(&self, r: &mut [f64]) {
        for (x, s) in r.iter_mut().zip(self.scales) {
            if let Some(s) = s {
                *x = s * x.signum() * (x.abs() / s).powf(WORST_ROW_POWER / 2.0);
            }
        }
    }

    /// The residual itself from what the solver saw.
    fn lower(&self, r: &mut [f64]) {
        for (x, s) in r.iter_mut().zip(self.scales) {
            if let Some(s) = s {
                *x = s * x.signum() * (x.abs() / s).powf(2.0 / WORST_ROW_POWER);
            }
        }
    }

    fn raises(&self) -> bool {
        self.scales.iter().any(Option::is_some)
    }
}

impl<R: Residuals> Residuals for Judged<'_, R> {
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
        let mut r = self.inner.evaluate(points)?;
        for v in &mut r {
            self.raise(v);
        }
        Ok(r)
    }

    fn bounds(&self) -> Option<Vec<(f64, f64)>> {
        self.inner.bounds()
    }

    // a raised entry is not affine in anything
    fn affine_column(&self, k: usize) -> Option<Vec<f64>> {
        if self.raises() {
            None
        } else {
            self.inner.affine_column(k)
        }
    }

    fn learn_column(&self, k: usize, column: &[f64]) {
        if !self.raises() {
            self.inner.learn_column(k, column);
        }
    }

    // the chain rule: the inner residual differenced, times the raise's slope
    // (p/2)·|ρ/s|^(p/2 − 1) at the point; a difference of the raised entries themselves is
    // biased by O(step) through |ρ|^(p/2)'s curvature, which moved the end of Table 2's fit
    fn difference_column(&self, r0: &[f64], rk: &[f64], step: f64) -> Vec<f64> {
        let (mut rho0, mut rhok) = (r0.to_vec(), rk.to_vec());
        self.lower(&mut rho0);
        self.lower(&mut rhok);
        let half = WORST_ROW_POWER / 2.0;
        let mut col = self.inner.difference_column(&rho0, &rhok, step);
        for ((c, rho), s) in col.iter_mut().zip(&rho0).zip(self.scales) {
            if let Some(s) = s {
                *c *= half * (rho / s).abs().powf(half - 1.0);
            }
        }
        col
    }
}

/// Residuals of a model family on a campaign: z ↦ model(start + z · scale).
pub struct Family<'e, 'a> {
    /// Prepared campaign.
    pub evaluator: &'e Evaluator<'a>,
    /// Model the parameters modify.
    pub model: &'e Model,
    /// The parameters.
    pub params: Vec<Free>,
}

impl Family<'_, '_> {
    /// SI values at a normalised point.
    pub fn values(&self, z: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(z)
            .map(|(p, z)| (p.value + z * p.scale).clamp(p.lower, p.upper))
            .collect()
    }

    /// The model at a normalised point.
    pub fn model_at(&self, z: &[f64]) -> Result<Model, SimError> {
        parameters::apply(self.model, &self.params, &self.values(z)).map_err(SimError::Calibration)
    }

    /// Parameter `k` if the residual is affine in it ([`Evaluator::baseline_is_affine`]).
    fn affine_parameter(&self, k: usize) -> Option<&Free> {
        let p = self.params.get(k)?;
        let baseline = p.key == parameters::COLUMN_COULOMB || p.key == parameters::COLUMN_VISCOUS;
        (baseline && self.evaluator.baseline_is_affine()).then_some(p)
    }
}

impl Residuals for Family<'_, '_> {
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
        let models = points
            .iter()
            .map(|z| self.model_at(z))
            .collect::<Result<Vec<_>, _>>()?;
        self.evaluator.residuals_many(&models)
    }

    fn bounds(&self) -> Option<Vec<(f64, f64)>> {
        Some(
            self.params
                .iter()
                .map(|p| ((p.lower - p.value) / p.scale, (p.upper - p.value) / p.scale))
                .collect(),
        )
    }

    fn affine_column(&self, k: usize) -> Option<Vec<f64>> {
        let p = self.affine_parameter(k)?;
        let column = self
            .evaluator
            .affine_column(&p.key, self.model.column_friction.coulomb_speed)?;
        Some(column.iter().map(|x| x * p.scale).collect())
    }

    fn learn_column(&self, k: usize, column: &[f64]) {
        // a step clamped onto a bound differences nothing: not the column
        if column.iter().all(|x| *x == 0.0) {
            return;
        }
        if let Some(p) = self.affine_parameter(k) {
            self.evaluator.learn_affine_column(
                &p.key,
                self.model.column_friction.coulomb_speed,
                column.iter().map(|x| x / p.scale).collect(),
            );
        }
    }
}

/// `campaign` with its rig's solver tolerance tightened to `rtol` if that is tighter.
pub fn tightened(campaign: &Campaign, rtol: f64) -> std::borrow::Cow<'_, Campaign> {
    if campaign.rig.solver.rtol > rtol {
        let mut c = campaign.clone();
        c.rig.solver.rtol = rtol;
        std::borrow::Cow::Owned(c)
    } else {
        std::borrow::Cow::Borrowed(campaign)
    }
}

/// `model` with the named effects switched on (at zero magnitude if they were off).
pub fn with_effects(model: &Model, with: &[String]) -> Result<Model, SimError> {
    let mut m = model.clone();
    for name in with {
        m.effects
            .switch_on(name)
            .map_err(|e| SimError::Input(format!("--with {name}: {e}")))?;
    }
    Ok(m)
}

/// Parameter uncertainties from the Jacobian columns (normalised) at the solution.
pub fn uncertainties(
    params: &[Free],
    z: &[f64],
    residual: &[f64],
    cols: &[Vec<f64>],
) -> Vec<Fitted> {
    let values: Vec<f64> = params
        .iter()
        .zip(z)
        .map(|(p, z)| p.value + z * p.scale)
        .collect();
    let at_bound: Vec<bool> = params
        .iter()
        .zip(&values)
        .map(|(p, v)| *v <= p.lower || *v >= p.upper)
        .collect();
    let inside: Vec<usize> = (0..params.len()).filter(|&j| !at_bound[j]).collect();
    let sub: Vec<Vec<f64>> = inside.iter().map(|&j| cols[j].clone()).collect();
    let n = residual.len();
    let dof = n.saturating_sub(inside.len()).max(1) as f64;
    let s2 = residual.iter().map(|r| r * r).sum::<f64>() / dof;
    let inv = lsq::inverse_normal(&sub);
    params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let sigma = inside
                .iter()
                .position(|&i| i == j)
                .and_then(|k| inv.as_ref().map(|m| (m[k][k] * s2).sqrt() * p.scale))
                .unwrap_or(f64::NAN);
            Fitted {
                free: p.clone(),
                value: values[j].clamp(p.lower, p.upper),
                sigma,
                at_bound: at_bound[j],
            }
        })
        .collect()
}

/// Fit the baseline's free parameters and the effects `with` (switched on if off) to the
/// campaign's items that are not held out.
pub fn fit(
    campaign: &Campaign,
    model: &Model,
    with: &[String],
    opts: FitOptions,
) -> Result<FitResult, SimError> {
    campaign.check_model(model)?;
    let campaign = &*tightened(campaign, opts.solver_rtol);
    let start = with_effects(model, with)?;
    let params = parameters::baseline_and_effects(&start);
    let evaluator = Evaluator::new(campaign, Some(false), opts.max_points);
    if evaluator.is_empty() {
        return Err(SimError::Value {
            path: campaign.path.clone(),
            key: "held_out".into(),
            message: "every run and summary table is held out: nothing to fit; set held_out = false (or drop the key) on at least one".into(),
        });
    }
    let family = Family {
        evaluator: &evaluator,
        model: &start,
        params: params.clone(),
    };
    let before = evaluator
        .simulate_many(std::slice::from_ref(model))?
        .remove(0);
    // an effect magnitude at zero starts one typical scale in: at zero many effects have no
    // slope (air, backlash, stiction), so the solver would see nothing to follow
    let z0: Vec<f64> = params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let is_effect = j >= parameters::baseline(&start).len();
            if is_effect && p.value == 0.0 && p.value + p.scale <= p.upper {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    // The residual has more than one basin in some effects' magnitudes, and which one the
    // solver falls into from one start can turn on rounding: the hidden compliance of the
    // tests ends at 0.0143 N·m from one scale in, but at 0.0213 (χ² 4.85e4 against 5.39e3,
    // line air 1.6e-6 against 2.0e-6) with a tanh that differs from libm's by 2 ulp, and
    // restarts from that end do not leave it (a local minimum, not an early stop). From two
    // scales in both arithmetics reach the low basin (0.0142, 0.0143; half a scale: 0.0145).
    let mut starts = vec![z0.clone()];
    if let Some(k) = opts.second_start.filter(|k| k.is_finite() && *k > 0.0)
        && z0.iter().any(|v| *v != 0.0)
    {
        // the magnitudes that start one scale in start k scales in, within their bound
        let z1 = z0
            .iter()
            .zip(&params)
            .map(|(&z, p)| {
                if z == 0.0 {
                    0.0
                } else {
                    k.min((p.upper - p.value) / p.scale)
                }
            })
            .collect();
        starts.push(z1);
    }
    let mut sol = lsq::solve_from_starts(&family, starts, opts.lsq)?;
    if with.len() >= 2 {
        // Several nonlinear effects together: from all magnitudes at once the solver can
        // settle where one effect stands in for another (hidden compliance + spring asymmetry:
        // column Coulomb friction at 0, torque 0.1843 N·m). Also fit them one at a time, in
        // the order given, each stage from the previous one, and keep the better; then
        // restart the solver once from the kept point, re-centred there so that its trust
        // region starts afresh (the staged fit's last stage stopped at a cost of 7590, the
        // restart went on to 4122; from the same point in the first centring it stopped).
        let staged = staged_solve(&evaluator, &start, &params, with, &z0, opts)?;
        // compared on the residual alone, as the fit reports its error
        let cost = |r: &[f64], _: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        lsq::keep_better(&mut sol, staged, cost);
        let polished = solve_recentred(&evaluator, &family, &sol.z, opts)?;
        lsq::keep_better(&mut sol, polished, cost);
    }
    let scales = worst_row_scales(&evaluator, &sol.residual);
    let judged = Judged {
        inner: &family,
        scales: &scales,
    };
    if judged.raises() {
        // from the least-squares point, where the worst rows are already near their least
        // (on Table 2, with differences of the raised entries: from the starts themselves 251
        // evaluations and 2.50 %, from the least-squares point 58 more and 2.69 %; with the
        // chain rule's Jacobian from the least-squares point, 83 more and 2.40 %)
        let mut raised = lsq::solve(&judged, sol.z.clone(), opts.lsq)?;
        judged.lower(&mut raised.residual);
        raised.iterations += sol.iterations;
        raised.evaluations += sol.evaluations;
        if largest_scaled(&raised.residual, &scales) < largest_scaled(&sol.residual, &scales) {
            sol = raised;
        } else {
            sol.iterations = raised.iterations;
            sol.evaluations = raised.evaluations;
        }
    }
    let (residual, cols) = lsq::jacobian(&family, &sol.z, Some(&sol.residual), opts.lsq.fd_step)?;
    let parameters = uncertainties(&params, &sol.z, &residual, &cols);
    let fitted = family.model_at(&sol.z)?;
    let after = evaluator
        .simulate_many(std::slice::from_ref(&fitted))?
        .remove(0);
    let k_base = parameters::baseline(model).len();
    let criteria = (
        Criteria::of(&evaluator.weigh(&before), k_base),
        Criteria::of(&evaluator.weigh(&after), params.len()),
    );
    let held = Evaluator::new(campaign, Some(true), opts.max_points);
    let held_out_torque_rms = if held.is_empty() {
        None
    } else {
        let sims = held.simulate_many(&[model.clone(), fitted.clone()])?;
        let torque = |s: &[f64]| rms(&held.labels, s, |l| l.channel == Channel::SwTorque);
        Some((torque(&sims[0]), torque(&sims[1])))
    };
    Ok(FitResult {
        model: fitted,
        parameters,
        labels: evaluator.labels.clone(),
        before,
        after,
        criteria,
        held_out_torque_rms,
        iterations: sol.iterations,
        evaluations: sol.evaluations + cols.len() + 2,
    })
}

/// The effects `with` fitted one at a time with the baseline, in the order given, each stage
/// from where the previous one stopped (an effect's first stage starts at its `z0`); the last
/// stage is the whole family `params` of `start`. Returns the point in `params`' coordinates.
fn staged_solve(
    evaluator: &Evaluator,
    start: &Model,
    params: &[Free],
    with: &[String],
    z0: &[f64],
    opts: FitOptions,
) -> Result<lsq::Solution, SimError> {
    let of =
        |p: &Free, effects: &[String]| effects.iter().any(|e| p.key.starts_with(&format!("{e}.")));
    let baseline = parameters::baseline(start);
    let is_baseline = |p: &Free| baseline.iter().any(|b| b.key == p.key);
    let mut model = start.clone();
    let (mut iterations, mut evaluations) = (0, 0);
    let mut residual = Vec::new();
    for k in 0..with.len() {
        // the same parameters as `params`, in its order, re-centred on the stage's model
        let stage: Vec<(usize, Free)> = parameters::baseline_and_effects(&model)
            .into_iter()
            .enumerate()
            .filter(|(_, p)| is_baseline(p) || of(p, &with[..=k]))
            .collect();
        let family = Family {
            evaluator,
            model: &model,
            params: stage.iter().map(|(_, p)| p.clone()).collect(),
        };
        let z: Vec<f64> = stage
            .iter()
            .map(|(j, p)| if of(p, &with[k..=k]) { z0[*j] } else { 0.0 })
            .collect();
        let sol = lsq::solve(&family, z, opts.lsq)?;
        iterations += sol.iterations;
        evaluations += sol.evaluations;
        model = family.model_at(&sol.z)?;
        residual = sol.residual;
    }
    let z = parameters::baseline_and_effects(&model)
        .iter()
        .zip(params)
        .map(|(now, p)| (now.value - p.value) / p.scale)
        .collect();
    Ok(lsq::Solution {
        z,
        residual,
        iterations,
        evaluations,
    })
}

/// A solve of `family`'s parameters from `z`, re-centred there (every z = 0 at the start, so
/// the solver's first trust region is set by the scales, not by how far `z` is from the
/// family's centre); the solution in `family`'s coordinates.
fn solve_recentred(
    evaluator: &Evaluator,
    family: &Family,
    z: &[f64],
    opts: FitOptions,
) -> Result<lsq::Solution, SimError> {
    let model = family.model_at(z)?;
    let here = Family {
        evaluator,
        model: &model,
        params: parameters::baseline_and_effects(&model),
    };
    let mut sol = lsq::solve(&here, vec![0.0; here.params.len()], opts.lsq)?;
    sol.z = here
        .values(&sol.z)
        .iter()
        .zip(&family.params)
        .map(|(v, p)| (v - p.value) / p.scale)
        .collect();
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant c against the data 0, 0, 0, 3: r = c − y.
    struct Constant;

    impl Residuals for Constant {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points
                .iter()
                .map(|z| [0.0, 0.0, 0.0, 3.0].iter().map(|y| z[0] - y).collect())
                .collect())
        }
    }

    /// Least squares puts c at the mean, 0.75 (largest error 2.25); the worst-row criterion,
    /// from there, at the minimiser of 3c^p + (3 − c)^p, c = 3 / (1 + 3^(1/(p−1))) = 1.4451
    /// for p = 16 (largest error 1.555, within 4^(1/p) of the Chebyshev fit's 1.5). The
    /// Jacobian is the chain rule's (the inner residual differenced), so the end is the same
    /// for any difference step and comes to the minimiser as the stopping tolerance tightens.
    #[test]
    fn worst_rows_are_fitted_for_the_norm_p_from_the_least_squares_point() {
        let p = WORST_ROW_POWER;
        let expected = 3.0 / (1.0 + 3f64.powf(1.0 / (p - 1.0)));
        // the scale does not move the minimiser
        let scales = [Some(2.25); 4];
        let judged = Judged {
            inner: &Constant,
            scales: &scales,
        };
        let solve = |fd_step: f64, tolerance: f64| {
            let opts = Options {
                fd_step,
                tolerance,
                ..Options::default()
            };
            let ls = lsq::solve(&Constant, vec![0.0], opts).unwrap();
            assert!((ls.z[0] - 0.75).abs() < 1e-6, "{:?}", ls.z);
            lsq::solve(&judged, ls.z.clone(), opts).unwrap()
        };
        let d = Options::default();
        // the column at c = 0.75 is the raise's slope 8·|r/s|^7 exactly (r affine in c)
        let at = |c: f64| judged.evaluate(&[vec![c]]).unwrap().remove(0);
        let col = judged.difference_column(&at(0.75), &at(0.75 + d.fd_step), d.fd_step);
        for (c, y) in col.iter().zip([0.0, 0.0, 0.0, 3.0]) {
            let slope = p / 2.0 * ((0.75 - y) / 2.25f64).abs().powf(p / 2.0 - 1.0);
            assert!(
                (c - slope).abs() < 1e-9 * slope.max(1.0),
                "{c} against {slope}"
            );
        }
        let coarse = solve(d.fd_step, d.tolerance);
        let fine = solve(d.fd_step / 10.0, d.tolerance);
        let tight = solve(d.fd_step, 1e-4 * d.tolerance);
        let e = |s: &lsq::Solution| (s.z[0] - expected).abs();
        let e_coarse = e(&coarse);
        assert!(e_coarse < 5e-3, "{} against {expected}", coarse.z[0]);
        // the inner residual is affine, so its difference is exact at any step: the end does
        // not depend on the step (a difference of the raised entries stopped at 1.4426 with the
        // step 0.05 and 10× closer with 0.005)
        assert!(
            (coarse.z[0] - fine.z[0]).abs() < 1e-9,
            "{} against {}",
            coarse.z[0],
            fine.z[0]
        );
        // what is left is the stopping tolerance's (measured 1.8e-3 at 1e-3, 2.1e-6 at 1e-7)
        assert!(
            e(&tight) < 1e-5 && e(&tight) < e_coarse / 100.0,
            "{} against {expected}",
            tight.z[0]
        );
        let mut sol = coarse;
        // what is reported is the residual itself
        judged.lower(&mut sol.residual);
        for (r, y) in sol.residual.iter().zip([0.0, 0.0, 0.0, 3.0]) {
            assert!((r - (sol.z[0] - y)).abs() < 1e-9, "{r}");
        }
        let largest = sol.residual.iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(
            largest < 1.5 * 4f64.powf(1.0 / p) && largest < 2.25,
            "{largest}"
        );
        // entries not marked are left as they are
        let none = [None; 4];
        let plain = Judged {
            inner: &Constant,
            scales: &none,
        };
        assert_eq!(
            plain.evaluate(&[vec![1.0]]).unwrap(),
            Constant.evaluate(&[vec![1.0]]).unwrap()
        );
    }
}

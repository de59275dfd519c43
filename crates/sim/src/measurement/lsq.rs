//! Nonlinear least squares for the measurement fits: Levenberg–Marquardt from the
//! `levenberg-marquardt` crate (a port of MINPACK's lmder) on nalgebra, and the linear algebra
//! around it (covariance, projections). The one module of `measurement` that names either.
//!
//! Unknowns are normalised, z = (value − start) / scale, so every direction has a step of
//! order one. The Jacobian is a forward difference of step `fd_step` in z (a backward one at an
//! upper bound; for a residual that maps another one, the chain rule's difference,
//! [`Residuals::difference_column`]), every perturbed point evaluated in one parallel batch;
//! the point the solver already holds is not evaluated again, nor a column the problem knows
//! to be constant ([`Residuals::affine_column`]: the baseline's column friction on time
//! series). A small ridge (extra residuals √ridge · z) keeps JᵀJ invertible when a parameter
//! has no visible effect (a magnitude at zero on a bound, an effect the data do not excite).
//! Bounds are kept by projecting every point the solver asks for onto them, so beyond a bound
//! the cost is flat and the trust region turns back.
//!
//! Why Levenberg–Marquardt and not plain Gauss–Newton: the effects are strongly nonlinear in
//! their magnitudes (backlash, stiction, compliance), so a full Gauss–Newton step often
//! overshoots and the undamped solver stopped after a few iterations far from the minimum.
//! The solver stops when the actual and predicted relative reductions of the cost are below
//! `tolerance`, or after about `max_iterations` Jacobians' worth of residual evaluations.
//!
//! Secant updates (`secant_updates` > 0): between forward-difference Jacobians, the Jacobian
//! of an iteration is the previous one with Broyden's rank-one update along the step taken,
//! J ← J + (Δr − J s) sᵀ / (sᵀ s), one evaluation per iteration instead of n + 1 (the
//! "secant version" of Levenberg–Marquardt in Madsen, Nielsen & Tingleff, *Methods for
//! non-linear least squares problems*, 2004, §3.4). A forward difference is taken again after
//! `secant_updates` updates in a row, or as soon as the update's linear model mispredicted
//! the change of the residual over the step by more than half of it.

use std::cell::{Cell, RefCell};

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra_lsq::storage::Owned;
use nalgebra_lsq::{DMatrix, DVector, Dyn};

use crate::error::SimError;

/// A residual function evaluated in batches: residual vectors at each of `points` (in z).
pub trait Residuals: Sync {
    /// Residuals at each point.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError>;

    /// Bounds (lower, upper) of each unknown in z, if any; steps are projected onto them.
    fn bounds(&self) -> Option<Vec<(f64, f64)>> {
        None
    }

    /// The Jacobian column of unknown `k` (in z) if the residual is known to be affine in it,
    /// with the same column at every point, and that column has been learnt
    /// ([`Residuals::learn_column`]); such a column is not differenced again.
    fn affine_column(&self, _k: usize) -> Option<Vec<f64>> {
        None
    }

    /// A forward- or backward-difference column of unknown `k` (in z), offered for
    /// [`Residuals::affine_column`] to answer from next time; ignored unless the residual is
    /// affine in that unknown.
    fn learn_column(&self, _k: usize, _column: &[f64]) {}

    /// The difference column of an unknown from the residual `r0` at a point and `rk` at the
    /// point moved by `step` along it: (rk − r0) / step. A residual that is a smooth map of
    /// another one, r = g(ρ), may difference ρ and multiply by g′(ρ) at the point instead (the
    /// chain rule): the plain difference of g(ρ) is off by step · g″ as well as by ρ's own
    /// curvature, and for a steep g (a raised power) that bias moves where the solver stops.
    fn difference_column(&self, r0: &[f64], rk: &[f64], step: f64) -> Vec<f64> {
        rk.iter().zip(r0).map(|(a, b)| (a - b) / step).collect()
    }
}

/// Difference columns at `z` with a step `steps[k]` per unknown, every perturbed point in one
/// batch through `evaluate`; a column the problem knows ([`Residuals::affine_column`]) is
/// taken as it is, and every differenced one is offered to it ([`Residuals::learn_column`]).
/// `r0` is the residual at `z`, evaluated first (in the same batch) if not given.
fn difference_columns<R: Residuals>(
    problem: &R,
    evaluate: impl FnOnce(&[Vec<f64>]) -> Option<Vec<Vec<f64>>>,
    z: &[f64],
    r0: Option<&[f64]>,
    steps: &[f64],
) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut cols: Vec<Option<Vec<f64>>> = (0..z.len()).map(|k| problem.affine_column(k)).collect();
    let todo: Vec<usize> = (0..z.len()).filter(|&k| cols[k].is_none()).collect();
    let mut points = Vec::with_capacity(todo.len() + 1);
    if r0.is_none() {
        points.push(z.to_vec());
    }
    for &k in &todo {
        let mut q = z.to_vec();
        q[k] += steps[k];
        points.push(q);
    }
    let mut r = if points.is_empty() {
        Vec::new()
    } else {
        evaluate(&points)?
    };
    let r0 = match r0 {
        Some(r0) => r0.to_vec(),
        None => r.remove(0),
    };
    for (&k, rk) in todo.iter().zip(&r) {
        let col = problem.difference_column(&r0, rk, steps[k]);
        problem.learn_column(k, &col);
        cols[k] = Some(col);
    }
    Some((
        r0,
        cols.into_iter().map(|c| c.unwrap_or_default()).collect(),
    ))
}

/// Solver options.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Most Levenberg–Marquardt iterations (Jacobians).
    pub max_iterations: u64,
    /// Forward-difference step (normalised units).
    pub fd_step: f64,
    /// Ridge weight on z (normalised units).
    pub ridge: f64,
    /// Stop when a step lowers the cost ‖r‖² (actually and as predicted) by less than this
    /// fraction of it.
    pub tolerance: f64,
    /// Broyden updates of the Jacobian in a row between forward differences (0: a forward
    /// difference at every iteration).
    pub secant_updates: usize,
    /// Restarts from a probe one unit inside a bound the solution holds (see [`solve`]).
    pub bound_restarts: usize,
    /// Once solved, one more run from the solution with the forward-difference step this
    /// many times `fd_step` (0 or 1: none; see [`solve`]).
    pub coarse_restart: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 20,
            fd_step: 0.05,
            ridge: 1e-6,
            tolerance: 1e-3,
            secant_updates: 0,
            bound_restarts: 1,
            coarse_restart: 10.0,
        }
    }
}

/// A solution.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Best point (normalised).
    pub z: Vec<f64>,
    /// Residuals there (without the ridge rows).
    pub residual: Vec<f64>,
    /// Iterations done (Jacobians computed).
    pub iterations: u64,
    /// Residual evaluations (points).
    pub evaluations: usize,
}

/// The problem as the crate sees it: the current point, its residual (with the ridge rows),
/// and the first evaluation error, which ends the solve.
struct Adapter<'a, R: Residuals> {
    problem: &'a R,
    bounds: Vec<(f64, f64)>,
    opts: Options,
    z: Vec<f64>,
    residual: Option<Vec<f64>>,
    previous: Option<(Vec<f64>, Option<Vec<f64>>)>,
    error: RefCell<Option<SimError>>,
    evaluations: Cell<usize>,
    jacobians: Cell<u64>,
    secant: RefCell<Option<Secant>>,
}

/// The last Jacobian (without the ridge rows), the point and residual it belongs to, and how
/// many secant updates it has had since its forward difference.
struct Secant {
    z: Vec<f64>,
    r: Vec<f64>,
    j: DMatrix<f64>,
    updates: usize,
}

impl Secant {
    /// Broyden's update to `(z, r)`, if the previous linear model predicted the change of the
    /// residual over the step within half of it; `None` asks for a forward difference.
    fn update(&mut self, z: &[f64], r: &[f64]) -> Option<()> {
        let s = DVector::from_iterator(z.len(), z.iter().zip(&self.z).map(|(a, b)| a - b));
        let ss = s.dot(&s);
        if ss == 0.0 {
            return None;
        }
        let dr = DVector::from_iterator(r.len(), r.iter().zip(&self.r).map(|(a, b)| a - b));
        let miss = &dr - &self.j * &s;
        if miss.norm() > 0.5 * dr.norm() {
            return None;
        }
        self.j += &miss * s.transpose() / ss;
        self.z = z.to_vec();
        self.r = r.to_vec();
        self.updates += 1;
        Some(())
    }
}

impl<R: Residuals> Adapter<'_, R> {
    fn project(&self, z: &mut [f64]) {
        for (v, &(lo, hi)) in z.iter_mut().zip(&self.bounds) {
            *v = v.clamp(lo, hi);
        }
    }

    fn fail(&self, e: SimError) {
        let mut slot = self.error.borrow_mut();
        if slot.is_none() {
            *slot = Some(e);
        }
    }

    fn evaluate(&self, points: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
        self.evaluations.set(self.evaluations.get() + points.len());
        match self.problem.evaluate(points) {
            Ok(r) => Some(r),
            Err(e) => {
                self.fail(e);
                None
            }
        }
    }
}

impl<R: Residuals> LeastSquaresProblem<f64, Dyn, Dyn> for Adapter<'_, R> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        let mut z: Vec<f64> = x.iter().copied().collect();
        self.project(&mut z);
        // the crate goes back to the previous point after a rejected step: reuse its residual
        let current = (std::mem::take(&mut self.z), self.residual.take());
        let residual = match self.previous.take() {
            Some((zp, Some(rp))) if zp == z => Some(rp),
            _ => self
                .evaluate(std::slice::from_ref(&z))
                .map(|mut r| r.remove(0)),
        };
        self.previous = Some(current);
        self.z = z;
        self.residual = residual;
    }

    fn params(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.z)
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residual.as_ref()?;
        let w = self.opts.ridge.sqrt();
        let rows = r.iter().copied().chain(self.z.iter().map(|z| w * z));
        Some(DVector::from_iterator(r.len() + self.z.len(), rows))
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        self.jacobians.set(self.jacobians.get() + 1);
        let r = self.residual.as_ref()?;
        let (n, m, h) = (self.z.len(), r.len(), self.opts.fd_step);
        let w = self.opts.ridge.sqrt();
        let with_ridge = |j: &DMatrix<f64>| {
            DMatrix::from_fn(m + n, n, |i, k| {
                if i < m {
                    j[(i, k)]
                } else if i - m == k {
                    w
                } else {
                    0.0
                }
            })
        };
        let mut secant = self.secant.borrow_mut();
        if let Some(sec) = secant.as_mut()
            && sec.updates < self.opts.secant_updates
            && sec.update(&self.z, r).is_some()
        {
            return Some(with_ridge(&sec.j));
        }
        // forward differences, backward where a forward step would leave the bounds
        let steps: Vec<f64> = (0..n)
            .map(|k| {
                if self.z[k] + h > self.bounds[k].1 {
                    -h
                } else {
                    h
                }
            })
            .collect();
        let (_, cols) = difference_columns(
            self.problem,
            |p| self.evaluate(p),
            &self.z,
            Some(r.as_slice()),
            &steps,
        )?;
        let j = DMatrix::from_fn(m, n, |i, k| cols[k][i]);
        let full = with_ridge(&j);
        if self.opts.secant_updates > 0 {
            *secant = Some(Secant {
                z: self.z.clone(),
                r: r.clone(),
                j,
                updates: 0,
            });
        }
        Some(full)
    }
}

/// Minimise ‖r(z)‖² + ridge·‖z‖² from `z0` (projected onto the problem's bounds).
///
/// Then, up to `bound_restarts` times: every unknown the solution holds on a bound is probed
/// one unit (one typical scale) inside it, all probes in one batch; if the best probe lowers
/// the cost by more than `10 · tolerance` of it, the solver starts again from there. Several
/// effects have no slope at a zero magnitude (air, backlash, a capacitance that another one
/// stands in for), so a step that lands on the bound stays there: the hidden compliance of
/// the tests ended with its supply part at 0 and χ²/n 9.5 against the truth's 5.8.
///
/// Last, with `coarse_restart` set: one run from the solution with a forward-difference step
/// `coarse_restart` times larger, kept if it lowers the cost. Why: the residuals come from an
/// adaptive ODE solver (relative tolerance 1e-4), whose error is not smooth in the
/// parameters; for a weak parameter the small step's difference is mostly that error, the
/// Jacobian points nowhere and the solver stops early. The hidden viscous drag of the tests
/// stopped after 2 iterations at 0.0278 N·m (spool–sleeve coefficient 0.20 against 4.53);
/// the step of 0.5 takes it to 0.0137, the truth's own 0.0138. The small step stays first
/// because with the large one alone the hidden leakage stopped at 0.0511 N·m instead of 0.0132.
pub fn solve<R: Residuals>(problem: &R, z0: Vec<f64>, opts: Options) -> Result<Solution, SimError> {
    let n = z0.len();
    let bounds = problem
        .bounds()
        .unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); n]);
    let mut best = minimize(problem, &bounds, z0, None, opts)?;
    let cost = |r: &[f64], z: &[f64]| {
        r.iter().map(|x| x * x).sum::<f64>() + opts.ridge * z.iter().map(|x| x * x).sum::<f64>()
    };
    for _ in 0..opts.bound_restarts {
        let probes: Vec<Vec<f64>> = (0..n)
            .filter_map(|j| {
                let (lo, hi) = bounds[j];
                let inward = if best.z[j] <= lo {
                    1.0
                } else if best.z[j] >= hi {
                    -1.0
                } else {
                    return None;
                };
                let mut q = best.z.clone();
                q[j] = (q[j] + inward).clamp(lo, hi);
                Some(q)
            })
            .collect();
        if probes.is_empty() {
            break;
        }
        let r = problem.evaluate(&probes)?;
        best.evaluations += probes.len();
        let current = cost(&best.residual, &best.z);
        let Some((k, c)) = r
            .iter()
            .zip(&probes)
            .map(|(r, z)| cost(r, z))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        if c >= current * (1.0 - 10.0 * opts.tolerance) {
            break;
        }
        let again = minimize(
            problem,
            &bounds,
            probes[k].clone(),
            Some(r[k].clone()),
            opts,
        )?;
        keep_better(&mut best, again, cost);
    }
    if opts.coarse_restart > 0.0 && opts.coarse_restart != 1.0 {
        let coarse = Options {
            fd_step: opts.fd_step * opts.coarse_restart,
            ..opts
        };
        let again = minimize(
            problem,
            &bounds,
            best.z.clone(),
            Some(best.residual.clone()),
            coarse,
        )?;
        keep_better(&mut best, again, cost);
    }
    Ok(best)
}

/// [`solve`] from each start in turn, the end with the lowest ‖r‖² kept, every run's work
/// counted: for a residual with more than one basin, where a single start's basin can turn on
/// rounding (the fit's second start, `FitOptions::second_start`). The first start's error is
/// the result's; a later start that fails (a model the solver cannot integrate there) is
/// passed over, and the best end so far stands.
pub fn solve_from_starts<R: Residuals>(
    problem: &R,
    starts: Vec<Vec<f64>>,
    opts: Options,
) -> Result<Solution, SimError> {
    let mut starts = starts.into_iter();
    let first = starts
        .next()
        .ok_or_else(|| SimError::Calibration("least squares: no start point".to_string()))?;
    let mut best = solve(problem, first, opts)?;
    let cost = |r: &[f64], _: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
    for z in starts {
        if let Ok(again) = solve(problem, z, opts) {
            keep_better(&mut best, again, cost);
        }
    }
    Ok(best)
}

/// `again` in place of `best` if its cost (of residual and z) is lower; every run's work
/// counts, whichever point is kept.
pub fn keep_better(best: &mut Solution, again: Solution, cost: impl Fn(&[f64], &[f64]) -> f64) {
    let (iterations, evaluations) = (
        best.iterations + again.iterations,
        best.evaluations + again.evaluations,
    );
    if cost(&again.residual, &again.z) < cost(&best.residual, &best.z) {
        *best = again;
    }
    best.iterations = iterations;
    best.evaluations = evaluations;
}

/// One Levenberg–Marquardt run from `z0`; `known`, if given, is the residual at `z0` (a
/// restart's start point has been evaluated already, and one evaluation of the campaign is
/// the unit of cost).
fn minimize<R: Residuals>(
    problem: &R,
    bounds: &[(f64, f64)],
    z0: Vec<f64>,
    known: Option<Vec<f64>>,
    opts: Options,
) -> Result<Solution, SimError> {
    let n = z0.len();
    let mut adapter = Adapter {
        problem,
        bounds: bounds.to_vec(),
        opts,
        z: Vec::new(),
        residual: None,
        // `set_params(z0)` below takes a remembered previous point's residual as its own
        previous: known.map(|r| {
            let mut z = z0.clone();
            for (v, &(lo, hi)) in z.iter_mut().zip(bounds) {
                *v = v.clamp(lo, hi);
            }
            (z, Some(r))
        }),
        error: RefCell::new(None),
        evaluations: Cell::new(0),
        jacobians: Cell::new(0),
        secant: RefCell::new(None),
    };
    adapter.set_params(&DVector::from_column_slice(&z0));
    if n > 0 && adapter.error.borrow().is_none() {
        // the crate counts residual evaluations: allow about `max_iterations` Jacobians
        let solver = LevenbergMarquardt::new()
            .with_ftol(opts.tolerance)
            .with_xtol(1e-6)
            .with_patience(opts.max_iterations.max(1) as usize);
        adapter = solver.minimize(adapter).0;
    }
    if let Some(e) = adapter.error.take() {
        return Err(e);
    }
    let residual = adapter.residual.take().ok_or_else(|| {
        SimError::Calibration("least squares: no residual at the final point".to_string())
    })?;
    Ok(Solution {
        z: adapter.z,
        residual,
        iterations: adapter.jacobians.get(),
        evaluations: adapter.evaluations.get(),
    })
}

/// Forward-difference Jacobian columns at `z` (one batch), with the residual there; `known`,
/// if given, is that residual (a solver's final point has it), which is then not evaluated
/// again.
pub fn jacobian<R: Residuals>(
    problem: &R,
    z: &[f64],
    known: Option<&[f64]>,
    step: f64,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), SimError> {
    let mut failure = None;
    let steps = vec![step; z.len()];
    let evaluate = |p: &[Vec<f64>]| problem.evaluate(p).map_err(|e| failure = Some(e)).ok();
    match difference_columns(problem, evaluate, z, known, &steps) {
        Some(out) => Ok(out),
        None => Err(failure.unwrap_or_else(|| {
            SimError::Calibration("least squares: no residual for the Jacobian".into())
        })),
    }
}

/// (JᵀJ)⁻¹ of the columns `cols`, or `None` if singular.
pub fn inverse_normal(cols: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let k = cols.len();
    if k == 0 {
        return Some(Vec::new());
    }
    let n = DMatrix::from_fn(k, k, |i, j| {
        cols[i]
            .iter()
            .zip(&cols[j])
            .map(|(a, b)| a * b)
            .sum::<f64>()
    });
    let inv = n.try_inverse()?;
    Some(
        (0..k)
            .map(|i| (0..k).map(|j| inv[(i, j)]).collect())
            .collect(),
    )
}

/// Least-squares fit of `r` by the columns `cols`: (coefficients c minimising ‖r + J c‖, the
/// remaining ‖r + J c‖²). Columns of (relative) zero norm are ignored (coefficient 0).
pub fn project(r: &[f64], cols: &[Vec<f64>]) -> (Vec<f64>, f64) {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let biggest = cols.iter().map(|c| norm(c)).fold(0.0, f64::max);
    let used: Vec<usize> = (0..cols.len())
        .filter(|&j| norm(&cols[j]) > 1e-9 * biggest.max(f64::MIN_POSITIVE))
        .collect();
    let mut coef = vec![0.0; cols.len()];
    if used.is_empty() {
        return (coef, r.iter().map(|x| x * x).sum());
    }
    let m = r.len();
    let a = DMatrix::from_fn(m, used.len(), |i, j| cols[used[j]][i]);
    let b = DVector::from_iterator(m, r.iter().map(|x| -x));
    let svd = a.clone().svd(true, true);
    let c = svd
        .solve(&b, 1e-10)
        .unwrap_or_else(|_| DVector::zeros(used.len()));
    let fitted = &a * &c;
    let rss = (0..m).map(|i| (r[i] + fitted[i]).powi(2)).sum();
    for (j, &u) in used.iter().enumerate() {
        coef[u] = c[j];
    }
    (coef, rss)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock's curved valley as residuals, from the classic start: minimum 0 at (1, 1).
    struct Rosenbrock;

    impl Residuals for Rosenbrock {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points
                .iter()
                .map(|z| vec![10.0 * (z[1] - z[0] * z[0]), 1.0 - z[0]])
                .collect())
        }
    }

    /// r = z − 2 with z ≤ 1: the bounded minimum is on the bound.
    struct Bounded;

    impl Residuals for Bounded {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points.iter().map(|z| vec![z[0] - 2.0]).collect())
        }
        fn bounds(&self) -> Option<Vec<(f64, f64)>> {
            Some(vec![(-1.0, 1.0)])
        }
    }

    /// A double well, cost 4(z² − 1)² + (z − 1)²/4: the global minimum 0 at z = 1, a local
    /// one of about 1 near z = −1.
    struct DoubleWell;

    impl Residuals for DoubleWell {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points
                .iter()
                .map(|z| vec![2.0 * (z[0] * z[0] - 1.0), 0.5 * (z[0] - 1.0)])
                .collect())
        }
    }

    #[test]
    fn of_several_starts_the_best_end_is_kept_and_all_work_counted() {
        let opts = Options {
            fd_step: 1e-6,
            coarse_restart: 0.0,
            ..Options::default()
        };
        let cost = |s: &Solution| s.residual.iter().map(|r| r * r).sum::<f64>();
        let local = solve(&DoubleWell, vec![-1.5], opts).unwrap();
        assert!(
            (local.z[0] + 1.0).abs() < 0.1 && cost(&local) > 0.9,
            "{local:?}"
        );
        let global = solve(&DoubleWell, vec![0.6], opts).unwrap();
        assert!(
            (global.z[0] - 1.0).abs() < 1e-3 && cost(&global) < 1e-6,
            "{global:?}"
        );
        for starts in [vec![vec![-1.5], vec![0.6]], vec![vec![0.6], vec![-1.5]]] {
            let both = solve_from_starts(&DoubleWell, starts, opts).unwrap();
            assert_eq!(both.z, global.z);
            assert_eq!(both.evaluations, local.evaluations + global.evaluations);
        }
        assert!(solve_from_starts(&DoubleWell, Vec::new(), opts).is_err());
        // a later start that fails leaves the earlier end standing; a failing first start fails
        let kept = solve_from_starts(&FailsBeyond(3.0), vec![vec![0.6], vec![5.0]], opts).unwrap();
        assert_eq!(kept.z, global.z);
        assert!(solve_from_starts(&FailsBeyond(3.0), vec![vec![5.0], vec![0.6]], opts).is_err());
    }

    /// [`DoubleWell`] whose evaluation fails beyond z = the bound (a model the ODE solver
    /// cannot integrate there).
    struct FailsBeyond(f64);

    impl Residuals for FailsBeyond {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            if points.iter().any(|z| z[0] > self.0) {
                return Err(SimError::Calibration("no solution there".to_string()));
            }
            DoubleWell.evaluate(points)
        }
    }

    #[test]
    fn levenberg_marquardt_follows_rosenbrocks_valley() {
        let opts = Options {
            max_iterations: 200,
            fd_step: 1e-7,
            ridge: 0.0,
            tolerance: 1e-12,
            secant_updates: 0,
            bound_restarts: 0,
            coarse_restart: 0.0,
        };
        let sol = solve(&Rosenbrock, vec![-1.2, 1.0], opts).unwrap();
        assert!(
            (sol.z[0] - 1.0).abs() < 1e-4 && (sol.z[1] - 1.0).abs() < 1e-4,
            "{:?} after {} iterations",
            sol.z,
            sol.iterations
        );
    }

    /// Exponential decay y = 2 e^{−1.5 t} + small deterministic wiggle, fitted by a e^{b t}
    /// from (1, 0).
    struct Decay;

    impl Residuals for Decay {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points
                .iter()
                .map(|z| {
                    (0..40)
                        .map(|i| {
                            let t = i as f64 * 0.05;
                            let y = 2.0 * (-1.5 * t).exp() + 1e-3 * (7.0 * t).sin();
                            z[0] * (z[1] * t).exp() - y
                        })
                        .collect()
                })
                .collect())
        }
    }

    #[test]
    fn secant_updates_reach_the_same_minimum_with_fewer_evaluations() {
        let opts = |secant_updates| Options {
            max_iterations: 100,
            fd_step: 1e-6,
            ridge: 0.0,
            tolerance: 1e-10,
            secant_updates,
            bound_restarts: 0,
            coarse_restart: 0.0,
        };
        let fd = solve(&Decay, vec![1.0, 0.0], opts(0)).unwrap();
        let secant = solve(&Decay, vec![1.0, 0.0], opts(4)).unwrap();
        let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        println!(
            "forward differences: z {:?}, {} evaluations; secant: z {:?}, {} evaluations",
            fd.z, fd.evaluations, secant.z, secant.evaluations
        );
        for sol in [&fd, &secant] {
            assert!((sol.z[0] - 2.0).abs() < 1e-3 && (sol.z[1] + 1.5).abs() < 1e-3);
        }
        assert!(cost(&secant.residual) <= cost(&fd.residual) * (1.0 + 1e-6));
        assert!(
            secant.evaluations < fd.evaluations,
            "secant {} against {} evaluations",
            secant.evaluations,
            fd.evaluations
        );
    }

    /// r = max(z − 0.5, 0)² − 1 on [0, 10]: flat from the bound z = 0 to 0.5 (like a backlash
    /// or an air volume below what the data can see), minimum at z = 1.5.
    struct FlatAtBound;

    impl Residuals for FlatAtBound {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            Ok(points
                .iter()
                .map(|z| vec![(z[0] - 0.5).max(0.0).powi(2) - 1.0])
                .collect())
        }
        fn bounds(&self) -> Option<Vec<(f64, f64)>> {
            Some(vec![(0.0, 10.0)])
        }
    }

    #[test]
    fn a_solution_stuck_on_a_flat_bound_is_restarted_inside() {
        let opts = |bound_restarts| Options {
            bound_restarts,
            coarse_restart: 0.0,
            ridge: 0.0,
            fd_step: 1e-6,
            ..Options::default()
        };
        let stuck = solve(&FlatAtBound, vec![0.0], opts(0)).unwrap();
        assert_eq!(stuck.z, vec![0.0]);
        let restarted = solve(&FlatAtBound, vec![0.0], opts(1)).unwrap();
        assert!((restarted.z[0] - 1.5).abs() < 1e-3, "{:?}", restarted.z);
        assert!(restarted.evaluations > stuck.evaluations);
    }

    #[test]
    fn steps_are_projected_onto_the_bounds() {
        let sol = solve(&Bounded, vec![0.0], Options::default()).unwrap();
        assert_eq!(sol.z, vec![1.0]);
        assert!((sol.residual[0] + 1.0).abs() < 1e-12);
    }

    /// r_i = 0.01 (z − 3) + 3e-3 · u_i(z), u_i a pseudo-random number in [−1, 1] that jumps
    /// with every change of z (like the error of an adaptive ODE solver, which is not smooth
    /// in its parameters): a step of 0.05 changes the slope part by 5e-4, a tenth of a jump.
    struct Jumpy;

    impl Residuals for Jumpy {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            let u = |z: f64, i: u64| {
                let mut h = z.to_bits() ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15);
                h ^= h >> 33;
                h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
                h ^= h >> 33;
                (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            };
            Ok(points
                .iter()
                .map(|z| {
                    (0..20)
                        .map(|i| 0.01 * (z[0] - 3.0) + 3e-3 * u(z[0], i))
                        .collect()
                })
                .collect())
        }
    }

    #[test]
    fn the_coarse_restart_sees_through_a_jumpy_residual() {
        let opts = |coarse_restart| Options {
            coarse_restart,
            ridge: 0.0,
            ..Options::default()
        };
        let fine = solve(&Jumpy, vec![0.0], opts(0.0)).unwrap();
        let coarse = solve(&Jumpy, vec![0.0], opts(10.0)).unwrap();
        let cost = |r: &[f64]| r.iter().map(|x| x * x).sum::<f64>();
        println!(
            "fine only: z {:.3} ({} evaluations); with the coarse restart: z {:.3} ({})",
            fine.z[0], fine.evaluations, coarse.z[0], coarse.evaluations
        );
        assert!(
            (fine.z[0] - 3.0).abs() > 0.5,
            "the fine step alone got there: {fine:?}"
        );
        assert!((coarse.z[0] - 3.0).abs() < 0.3, "{:?}", coarse.z);
        assert!(cost(&coarse.residual) < cost(&fine.residual));
    }

    /// r = z² − 4 on 0 ≤ z ≤ 10, with every point asked for logged: from z = 0 (no slope) the
    /// first run stays put, the bound restart probes z = 1 and goes on to 2.
    struct Flat {
        asked: std::sync::Mutex<Vec<Vec<f64>>>,
    }

    impl Residuals for Flat {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            self.asked.lock().unwrap().extend(points.iter().cloned());
            Ok(points.iter().map(|z| vec![z[0] * z[0] - 4.0]).collect())
        }
        fn bounds(&self) -> Option<Vec<(f64, f64)>> {
            Some(vec![(0.0, 10.0)])
        }
    }

    /// r_i = z₀·(1 + t_i) + e^(z₁ t_i) − y_i: affine in z₀. With `declare`, the problem says
    /// so and answers z₀'s column from the first one it learns; every point asked for is kept.
    struct HalfLinear {
        declare: bool,
        learnt: std::sync::Mutex<Option<Vec<f64>>>,
        asked: std::sync::Mutex<Vec<Vec<f64>>>,
    }

    impl HalfLinear {
        fn new(declare: bool) -> Self {
            Self {
                declare,
                learnt: std::sync::Mutex::new(None),
                asked: std::sync::Mutex::new(Vec::new()),
            }
        }
    }

    impl Residuals for HalfLinear {
        fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
            self.asked.lock().unwrap().extend_from_slice(points);
            Ok(points
                .iter()
                .map(|z| {
                    (0..30)
                        .map(|i| {
                            let t = i as f64 * 0.1;
                            let y = 0.7 * (1.0 + t) + (-0.8 * t).exp() + 1e-3 * (5.0 * t).cos();
                            z[0] * (1.0 + t) + (z[1] * t).exp() - y
                        })
                        .collect()
                })
                .collect())
        }
        fn affine_column(&self, k: usize) -> Option<Vec<f64>> {
            (self.declare && k == 0)
                .then(|| self.learnt.lock().unwrap().clone())
                .flatten()
        }
        fn learn_column(&self, k: usize, column: &[f64]) {
            if self.declare && k == 0 {
                self.learnt
                    .lock()
                    .unwrap()
                    .get_or_insert_with(|| column.to_vec());
            }
        }
    }

    #[test]
    fn an_affine_unknown_is_differenced_once_and_the_solve_is_the_same() {
        let opts = Options {
            coarse_restart: 0.0,
            ..Options::default()
        };
        let plain = HalfLinear::new(false);
        let affine = HalfLinear::new(true);
        let a = solve(&plain, vec![0.0, 0.0], opts).unwrap();
        let b = solve(&affine, vec![0.0, 0.0], opts).unwrap();
        assert!(a.iterations >= 3, "too easy a problem: {a:?}");
        for (x, y) in a.z.iter().zip(&b.z) {
            assert!((x - y).abs() < 1e-9, "{:?} against {:?}", a.z, b.z);
        }
        // one evaluation saved per Jacobian after the first
        assert_eq!(
            b.evaluations + a.iterations as usize - 1,
            a.evaluations,
            "{a:?} {b:?}"
        );
        // no point with z₀ alone moved from a point evaluated before it, after the first
        let asked = affine.asked.lock().unwrap().clone();
        let z0_steps = asked
            .iter()
            .enumerate()
            .filter(|(i, q)| {
                asked[..*i]
                    .iter()
                    .any(|p| p[1] == q[1] && (q[0] - p[0] - opts.fd_step).abs() < 1e-12)
            })
            .count();
        assert_eq!(z0_steps, 1, "z₀ differenced more than once");
        let (_, ca) = jacobian(&plain, &a.z, Some(&a.residual), opts.fd_step).unwrap();
        let (_, cb) = jacobian(&affine, &b.z, Some(&b.residual), opts.fd_step).unwrap();
        for (x, y) in ca[0].iter().zip(&cb[0]) {
            assert!((x - y).abs() < 1e-9, "{x} {y}");
        }
    }

    #[test]
    fn restarts_and_the_final_jacobian_evaluate_no_point_twice() {
        let problem = Flat {
            asked: std::sync::Mutex::new(Vec::new()),
        };
        let sol = solve(&problem, vec![0.0], Options::default()).unwrap();
        assert!((sol.z[0] - 2.0).abs() < 1e-2, "{sol:?}");
        let (r, cols) = jacobian(&problem, &sol.z, Some(&sol.residual), 1e-3).unwrap();
        assert_eq!(r, sol.residual);
        assert!((cols[0][0] - 4.0).abs() < 1e-2, "{cols:?}");
        let asked = problem.asked.lock().unwrap();
        assert_eq!(
            asked.len(),
            sol.evaluations + cols.len(),
            "evaluations miscounted"
        );
        for (i, z) in asked.iter().enumerate() {
            assert!(
                !asked[..i].contains(z),
                "point {z:?} evaluated twice (at {i} of {})",
                asked.len()
            );
        }
    }
}

//! Nonlinear least squares for the measurement fits: Levenberg–Marquardt on nalgebra, and the
//! linear algebra around it (covariance, projections). The one module of `measurement` that
//! names nalgebra.
//!
//! Unknowns are normalised, z = (value − start) / scale, so every direction has a step of
//! order one. The Jacobian is a forward difference of step `fd_step` in z (a backward one at an
//! upper bound), every perturbed point of an iteration evaluated in one parallel batch; the
//! point the solver already holds is not evaluated again. A small ridge (extra residuals
//! √ridge · z) keeps JᵀJ invertible when a parameter has no visible effect (a magnitude at zero
//! on a bound, an effect the data do not excite).
//!
//! Why Levenberg–Marquardt and not plain Gauss–Newton: the effects are strongly nonlinear in
//! their magnitudes (backlash, stiction, compliance), so a full Gauss–Newton step often
//! overshoots and the undamped solver stopped after a few iterations far from the minimum.
//! Each iteration here tries two damping factors λ and 8λ in one parallel batch (the second
//! costs no wall time on two cores), keeps the better one if it lowers the cost, and raises λ
//! otherwise; steps are projected onto the parameter bounds. It stops when an accepted step
//! lowers the cost by less than `tolerance` of its value, or after `max_iterations`
//! Jacobians.

use nalgebra_lsq::{DMatrix, DVector};

use crate::error::SimError;

/// A residual function evaluated in batches: residual vectors at each of `points` (in z).
pub trait Residuals: Sync {
    /// Residuals at each point.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError>;

    /// Bounds (lower, upper) of each unknown in z, if any; steps are projected onto them.
    fn bounds(&self) -> Option<Vec<(f64, f64)>> {
        None
    }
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
    /// Stop when an accepted step lowers the cost ‖r‖² by less than this fraction of it.
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            max_iterations: 20,
            fd_step: 0.05,
            ridge: 1e-6,
            tolerance: 1e-3,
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

fn sum_sq(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

/// Most damping-factor increases in one iteration before the solver gives up.
const MAX_REJECTIONS: usize = 5;

/// Minimise ‖r(z)‖² + ridge·‖z‖² from `z0` (projected onto the problem's bounds).
pub fn solve<R: Residuals>(problem: &R, z0: Vec<f64>, opts: Options) -> Result<Solution, SimError> {
    let n = z0.len();
    let bounds = problem
        .bounds()
        .unwrap_or_else(|| vec![(f64::NEG_INFINITY, f64::INFINITY); n]);
    let project = |z: &mut [f64]| {
        for (v, &(lo, hi)) in z.iter_mut().zip(&bounds) {
            *v = v.clamp(lo, hi);
        }
    };
    let cost_of = |z: &[f64], r: &[f64]| sum_sq(r) + opts.ridge * sum_sq(z);
    let mut z = z0;
    project(&mut z);
    let mut r = problem.evaluate(std::slice::from_ref(&z))?.remove(0);
    let mut evaluations = 1;
    let mut cost = cost_of(&z, &r);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    if n == 0 {
        return Ok(Solution {
            z,
            residual: r,
            iterations,
            evaluations,
        });
    }
    let h = opts.fd_step;
    'outer: while iterations < opts.max_iterations {
        iterations += 1;
        // forward differences, backward where a forward step would leave the bounds
        let steps: Vec<f64> = (0..n)
            .map(|j| if z[j] + h > bounds[j].1 { -h } else { h })
            .collect();
        let points: Vec<Vec<f64>> = (0..n)
            .map(|j| {
                let mut q = z.clone();
                q[j] += steps[j];
                q
            })
            .collect();
        let rp = problem.evaluate(&points)?;
        evaluations += n;
        let m = r.len();
        let jac = DMatrix::from_fn(m, n, |i, j| (rp[j][i] - r[i]) / steps[j]);
        let mut a = jac.transpose() * &jac;
        for j in 0..n {
            a[(j, j)] += opts.ridge;
        }
        let rv = DVector::from_column_slice(&r);
        let zv = DVector::from_column_slice(&z);
        let g = jac.transpose() * rv + zv * opts.ridge;
        let diag_floor = (0..n).map(|j| a[(j, j)]).fold(0.0, f64::max) * 1e-9;
        let trial = |lam: f64| -> Vec<f64> {
            let mut b = a.clone();
            for j in 0..n {
                b[(j, j)] += lam * a[(j, j)].max(diag_floor);
            }
            let step = b
                .cholesky()
                .map(|c| c.solve(&(-&g)))
                .unwrap_or_else(|| DVector::zeros(n));
            let mut q: Vec<f64> = z.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            project(&mut q);
            q
        };
        for _ in 0..MAX_REJECTIONS {
            let candidates = vec![trial(lambda), trial(8.0 * lambda)];
            let rs = problem.evaluate(&candidates)?;
            evaluations += candidates.len();
            let costs: Vec<f64> = candidates
                .iter()
                .zip(&rs)
                .map(|(q, r)| cost_of(q, r))
                .collect();
            let best = if costs[0] <= costs[1] { 0 } else { 1 };
            if costs[best].is_finite() && costs[best] < cost {
                let decrease = (cost - costs[best]) / cost.max(f64::MIN_POSITIVE);
                z = candidates[best].clone();
                r = rs[best].clone();
                cost = costs[best];
                lambda = if best == 0 {
                    (lambda / 3.0).max(1e-9)
                } else {
                    8.0 * lambda
                };
                if decrease < opts.tolerance {
                    break 'outer;
                }
                continue 'outer;
            }
            lambda *= 64.0;
        }
        // no damping found a lower cost: at a minimum as far as the differences resolve
        break;
    }
    Ok(Solution {
        z,
        residual: r,
        iterations,
        evaluations,
    })
}

/// Forward-difference Jacobian columns at `z` (one batch), with the residual there.
pub fn jacobian<R: Residuals>(
    problem: &R,
    z: &[f64],
    step: f64,
) -> Result<(Vec<f64>, Vec<Vec<f64>>), SimError> {
    let mut points = vec![z.to_vec()];
    for j in 0..z.len() {
        let mut q = z.to_vec();
        q[j] += step;
        points.push(q);
    }
    let r = problem.evaluate(&points)?;
    let cols = (1..points.len())
        .map(|j| {
            r[j].iter()
                .zip(&r[0])
                .map(|(a, b)| (a - b) / step)
                .collect()
        })
        .collect();
    Ok((r[0].clone(), cols))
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

    #[test]
    fn levenberg_marquardt_follows_rosenbrocks_valley() {
        let opts = Options {
            max_iterations: 200,
            fd_step: 1e-7,
            ridge: 0.0,
            tolerance: 1e-12,
        };
        let sol = solve(&Rosenbrock, vec![-1.2, 1.0], opts).unwrap();
        assert!(
            (sol.z[0] - 1.0).abs() < 1e-4 && (sol.z[1] - 1.0).abs() < 1e-4,
            "{:?} after {} iterations",
            sol.z,
            sol.iterations
        );
    }

    #[test]
    fn steps_are_projected_onto_the_bounds() {
        let sol = solve(&Bounded, vec![0.0], Options::default()).unwrap();
        assert_eq!(sol.z, vec![1.0]);
        assert!((sol.residual[0] + 1.0).abs() < 1e-12);
    }
}

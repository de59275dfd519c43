//! The one module that names the ODE library (diffsol): BDF with a dense LU, Jacobian from
//! exact dual-number J·v products, tolerances from the run file, a step limit so it never hangs,
//! and failures reported with time and state.

use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicU64, Ordering};

use diffsol::{
    Bdf, LaError, LaLinearOp, Matrix, MatrixCommon, NalgebraContext, NalgebraMat, NalgebraVec,
    OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector,
};
use diffsol_la::LinearSolver as LaLinearSolver;
use nalgebra::DMatrix;

use crate::error::SimError;

/// Solver settings (from the run file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    /// Relative tolerance.
    pub rtol: f64,
    /// Multiplies the per-state absolute tolerances `rtol × nominal` (1 = default).
    pub atol_factor: f64,
    /// Maximum number of steps for one run.
    pub max_steps: usize,
    /// Initial step (s).
    pub first_step: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol_factor: 1.0,
            max_steps: 400_000,
            first_step: 1e-6,
        }
    }
}

/// Work counters of one integration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolverStats {
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand-side evaluations (f64).
    pub rhs_evaluations: usize,
    /// Jacobian-vector products (dual evaluations).
    pub jacobian_vector_products: usize,
    /// Full Jacobians formed (J·v products / states).
    pub jacobian_evaluations: usize,
    /// LU factorisations (linear solver setups).
    pub factorisations: usize,
    /// Rejected steps (error test failures).
    pub error_test_failures: usize,
}

/// Integrations finished in this process, successful or not (see [`integrations_finished`]).
static INTEGRATIONS_FINISHED: AtomicU64 = AtomicU64::new(0);

/// How many integrations (runs of a model: rig cases, measured runs, manoeuvres) have finished
/// in this process so far. A command that cannot know how many a diagnosis or fit will need
/// shows this as its progress: the count rises while the work goes on.
pub fn integrations_finished() -> u64 {
    INTEGRATIONS_FINISHED.load(Ordering::Relaxed)
}

/// An ODE problem for [`integrate`]: f, J·v, the initial state and per-state scales.
pub trait OdeProblem {
    /// Number of states.
    fn len(&self) -> usize;
    /// No states (never true for a model).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// f(x, t).
    fn rhs(&self, x: &[f64], t: f64, dx: &mut [f64]);
    /// J(x, t)·v.
    fn jac_mul(&self, x: &[f64], t: f64, v: &[f64], jv: &mut [f64]);
    /// The dense Jacobian (row-major) if the problem can form it faster than n products;
    /// returns false if not.
    fn jacobian(&self, _x: &[f64], _t: f64, _jac: &mut [f64]) -> bool {
        false
    }
    /// Nominal magnitude of each state (absolute tolerance = rtol × atol_factor × nominal).
    fn nominal(&self) -> Vec<f64>;
    /// The coordinates y the BDF solver integrates in (error control applies to these), from
    /// the state x at time t; identity unless the problem says otherwise.
    fn to_solver(&self, _t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x)
    }
    /// x from y (inverse of [`OdeProblem::to_solver`]).
    fn to_physical(&self, _t: f64, y: &[f64], x: &mut [f64]) {
        x.copy_from_slice(y)
    }
    /// dy/dt in solver coordinates (a problem that overrides the coordinates overrides this,
    /// [`OdeProblem::solver_jacobian`] and [`OdeProblem::solver_jac_mul`] with them).
    fn solver_rhs(&self, y: &[f64], t: f64, dy: &mut [f64]) {
        self.rhs(y, t, dy)
    }
    /// Dense Jacobian of [`OdeProblem::solver_rhs`] (row-major), false if not available.
    fn solver_jacobian(&self, y: &[f64], t: f64, jac: &mut [f64]) -> bool {
        self.jacobian(y, t, jac)
    }
    /// J·v of [`OdeProblem::solver_rhs`].
    fn solver_jac_mul(&self, y: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        self.jac_mul(y, t, v, jv)
    }
    /// Nominal magnitude of each solver coordinate (default: [`OdeProblem::nominal`]).
    fn solver_nominal(&self) -> Vec<f64> {
        self.nominal()
    }
    /// Describe a state vector for an error message.
    fn describe(&self, x: &[f64]) -> String;
}

/// Integrate from `x0` at t = 0 to the last of `stops`, stopping exactly at each stop (where
/// the input has a kink), and return the state at each of `samples` (sorted, within range).
pub fn integrate<P: OdeProblem>(
    problem: &P,
    x0: &[f64],
    stops: &[f64],
    samples: &[f64],
    settings: &SolverSettings,
) -> Result<(Vec<Vec<f64>>, SolverStats), SimError> {
    let result = integrate_counted(problem, x0, stops, samples, settings);
    INTEGRATIONS_FINISHED.fetch_add(1, Ordering::Relaxed);
    result
}

fn integrate_counted<P: OdeProblem>(
    problem: &P,
    x0: &[f64],
    stops: &[f64],
    samples: &[f64],
    settings: &SolverSettings,
) -> Result<(Vec<Vec<f64>>, SolverStats), SimError> {
    let n = problem.len();
    let rhs_count = Cell::new(0usize);
    let jv_count = Cell::new(0usize);
    let jac_count = Cell::new(0usize);
    // diffsol forms its Jacobian column by column from J·e_j at one (x, t): form the whole
    // matrix once per (x, t) and answer each product from it.
    let cache = RefCell::new((f64::NAN, Vec::<f64>::new(), vec![0.0; n * n], false));
    let atol: Vec<f64> = problem
        .solver_nominal()
        .iter()
        .map(|s| s * settings.rtol * settings.atol_factor)
        .collect();
    let mut ode = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(settings.rtol)
        .atol(atol)
        .h0(settings.first_step)
        .rhs_implicit(
            |x, _p, t, dx| {
                rhs_count.set(rhs_count.get() + 1);
                problem.solver_rhs(x, t, dx)
            },
            |x, _p, t, v, jv| {
                jv_count.set(jv_count.get() + 1);
                let mut c = cache.borrow_mut();
                if !(c.0 == t && c.1.as_slice() == x) {
                    c.0 = t;
                    c.1.clear();
                    c.1.extend_from_slice(x);
                    c.3 = problem.solver_jacobian(x, t, &mut c.2);
                    if c.3 {
                        jac_count.set(jac_count.get() + 1);
                    }
                }
                if c.3 {
                    // diffsol asks for the matrix as J·e_j, column by column: copy the column
                    // instead of a dense product (was a seventh of the run time)
                    let mut nonzero = v.iter().enumerate().filter(|(_, a)| **a != 0.0);
                    if let (Some((j, &a)), None) = (nonzero.next(), nonzero.next()) {
                        for (i, o) in jv.iter_mut().enumerate() {
                            *o = c.2[i * n + j] * a;
                        }
                        return;
                    }
                    for (i, o) in jv.iter_mut().enumerate() {
                        *o = c.2[i * n..(i + 1) * n]
                            .iter()
                            .zip(v)
                            .map(|(a, b)| a * b)
                            .sum();
                    }
                } else {
                    problem.solver_jac_mul(x, t, v, jv)
                }
            },
        )
        .init(|_p, _t, y| problem.to_solver(0.0, x0, y), n)
        .build()
        .map_err(|e| SimError::Solver {
            time: 0.0,
            reason: e.to_string(),
            state: problem.describe(x0),
        })?;
    ode.ode_options.max_number_timesteps = settings.max_steps;
    // diffsol gives up on a step after 10 Newton failures; each failure shrinks the step, and
    // a stick-slip onset (column friction near its breakaway at 1 rpm, oil at 20 mm²/s)
    // needed more. Only a step that would have failed sees the difference.
    ode.ode_options.max_nonlinear_solver_failures = 40;
    // Newton stops at 0.5 of the error tolerance instead of diffsol's 0.2: on the rig run 11 %
    // fewer right-hand sides and 10 % fewer Jacobians, 3 % more steps, the same agreement with
    // rtol 1e-7 and Radau5 (tests/rig_checks.rs)
    ode.ode_options.nonlinear_solver_tolerance = 0.5;
    let fail = |time: f64, reason: String, x: &[f64]| SimError::Solver {
        time,
        reason,
        state: problem.describe(x),
    };
    // the same from a state in solver coordinates
    let fail_y = |time: f64, reason: String, y: &[f64]| {
        let mut x = vec![0.0; n];
        problem.to_physical(time, y, &mut x);
        fail(time, reason, &x)
    };
    let mut solver: Bdf<'_, _, ZeroSkippingLu> =
        ode.bdf().map_err(|e| fail(0.0, e.to_string(), x0))?;
    let mut out = Vec::with_capacity(samples.len());
    let mut next = 0;
    while next < samples.len() && samples[next] <= 0.0 {
        out.push(x0.to_vec());
        next += 1;
    }
    for &stop in stops {
        if stop <= solver.state().t {
            continue;
        }
        solver.set_stop_time(stop).map_err(|e| {
            fail_y(
                solver.state().t,
                e.to_string(),
                &solver.state().y.clone_as_vec(),
            )
        })?;
        loop {
            let reason = solver.step().map_err(|e| {
                fail_y(
                    solver.state().t,
                    e.to_string(),
                    &solver.state().y.clone_as_vec(),
                )
            })?;
            let t = solver.state().t;
            if solver
                .state()
                .y
                .clone_as_vec()
                .iter()
                .any(|v| !v.is_finite())
            {
                return Err(fail_y(
                    t,
                    "state is not finite".into(),
                    &solver.state().y.clone_as_vec(),
                ));
            }
            while next < samples.len() && samples[next] <= t {
                let y = if samples[next] == t {
                    solver.state().y.clone_as_vec()
                } else {
                    solver
                        .interpolate(samples[next])
                        .map_err(|e| fail_y(t, e.to_string(), &solver.state().y.clone_as_vec()))?
                        .clone_as_vec()
                };
                let mut x = vec![0.0; n];
                problem.to_physical(samples[next], &y, &mut x);
                out.push(x);
                next += 1;
            }
            if matches!(reason, OdeSolverStopReason::TstopReached) {
                break;
            }
        }
    }
    let st = solver.get_statistics();
    let stats = SolverStats {
        steps: st.number_of_steps,
        rhs_evaluations: rhs_count.get(),
        jacobian_vector_products: jv_count.get(),
        jacobian_evaluations: if jac_count.get() > 0 {
            jac_count.get()
        } else {
            jv_count.get() / n.max(1)
        },
        factorisations: st.number_of_linear_solver_setups,
        error_test_failures: st.number_of_error_test_failures,
    };
    drop(solver);
    if out.len() < samples.len() {
        let last = samples[out.len()];
        return Err(SimError::Solver {
            time: last,
            reason: "sample time beyond the last stop".into(),
            state: String::new(),
        });
    }
    Ok((out, stats))
}

/// Dense LU with partial pivoting that leaves out the column updates a zero makes no-ops.
///
/// The arithmetic of diffsol's own dense LU (nalgebra's elimination steps: the same pivots,
/// multipliers by the reciprocal of the pivot, each update `(−u)·l + y`, the same triangular
/// solves), except that a column whose entry u in the pivot row is zero is not updated:
/// `(−0)·l + y` is `y`. The factors are the same to the bit (signed zeros aside; an infinite
/// multiplier, which would make the dense factors NaN, does not spread), so no simulation
/// changes, and the work falls with the zeros of the Newton matrix I − cJ. On the tractor
/// (51 states) 86–91 % of J is zero: the 17 balance states feed no derivative, so their
/// columns are unit columns, and each chamber couples to a few nodes. (Skipping the zeros of
/// the pivot column l as well, through a list of its nonzero rows, was slower: the contiguous
/// update vectorises, and fill-in leaves l mostly nonzero.)
/// Why not a sparse LU (faer's, through diffsol): it needs the sparsity pattern up front, and
/// the pattern at the first state misses entries that appear later (231 nonzeros at t = 0,
/// 356 a second later, on the sine).
#[derive(Default)]
struct ZeroSkippingLu {
    /// The Newton matrix as diffsol writes it, factored in place.
    matrix: Option<NalgebraMat<f64>>,
    /// Row swaps of the factorisation, in order.
    swaps: Vec<(usize, usize)>,
}

impl ZeroSkippingLu {
    /// Factor `a` in place (L below the diagonal with a unit diagonal, U on and above it).
    ///
    /// nalgebra's step for pivot i is, for every column k > i, `a[i+1.., k] += (−a[i, k]) ·
    /// l` with l the scaled pivot column, each element `(−u)·l_r + y`; here the same, for the
    /// columns with u ≠ 0 only.
    fn factor(a: &mut DMatrix<f64>, swaps: &mut Vec<(usize, usize)>) {
        swaps.clear();
        let n = a.nrows();
        for i in 0..n {
            let p = a.view_range(i.., i).icamax() + i;
            let diag = a[(p, i)];
            if diag == 0.0 {
                // as nalgebra: the solve reports the singular matrix
                continue;
            }
            if p != i {
                swaps.push((i, p));
                a.swap_rows(i, p);
            }
            let inv_diag = 1.0 / diag;
            let (factored, rest) = a.as_mut_slice().split_at_mut((i + 1) * n);
            let pivot_col = &mut factored[i * n + i + 1..];
            for l in pivot_col.iter_mut() {
                *l *= inv_diag;
            }
            for col in rest.chunks_exact_mut(n) {
                let u = col[i];
                if u != 0.0 {
                    for (y, l) in col[i + 1..].iter_mut().zip(pivot_col.iter()) {
                        *y += -u * l;
                    }
                }
            }
        }
    }

    /// Solve `M·x = b` in place (`x` holds `b` on entry): nalgebra's column-oriented
    /// triangular solves, element for element (`b[i] / 1` is `b[i]`), a column skipped where
    /// its factor `b[i]` is zero.
    fn solve(a: &DMatrix<f64>, swaps: &[(usize, usize)], x: &mut [f64]) -> Result<(), LaError> {
        let n = x.len();
        for &(i, p) in swaps {
            x.swap(i, p);
        }
        let lu = a.as_slice();
        for i in 0..n {
            let coeff = x[i];
            if coeff != 0.0 {
                let l = &lu[i * n + i + 1..(i + 1) * n];
                for (y, l) in x[i + 1..].iter_mut().zip(l) {
                    *y += -coeff * l;
                }
            }
        }
        for i in (0..n).rev() {
            let diag = lu[i * n + i];
            if diag == 0.0 {
                return Err(LaError::Other("singular Newton matrix".into()));
            }
            let coeff = x[i] / diag;
            x[i] = coeff;
            if coeff != 0.0 {
                let u = &lu[i * n..i * n + i];
                for (y, u) in x[..i].iter_mut().zip(u) {
                    *y += -coeff * u;
                }
            }
        }
        Ok(())
    }
}

impl LaLinearSolver<NalgebraMat<f64>> for ZeroSkippingLu {
    fn set_sparsity<
        C: LaLinearOp<T = f64, V = NalgebraVec<f64>, M = NalgebraMat<f64>, C = NalgebraContext>,
    >(
        &mut self,
        op: &C,
    ) {
        self.matrix = Some(NalgebraMat::new_from_sparsity(
            op.nrows(),
            op.ncols(),
            op.sparsity(),
            *op.context(),
        ));
    }

    fn set_linearisation<
        C: LaLinearOp<T = f64, V = NalgebraVec<f64>, M = NalgebraMat<f64>, C = NalgebraContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let matrix = self
            .matrix
            .as_mut()
            .expect("set_sparsity before set_linearisation");
        op.matrix_inplace(matrix);
        Self::factor(matrix.inner_mut(), &mut self.swaps);
    }

    fn solve_in_place(&self, b: &mut NalgebraVec<f64>) -> Result<(), LaError> {
        let Some(matrix) = self.matrix.as_ref() else {
            return Err(LaError::Other("LU solve before a factorisation".into()));
        };
        Self::solve(matrix.inner(), &self.swaps, b.batch_as_mut_slice(0))
    }

    fn solve_transpose_in_place(&self, _b: &mut NalgebraVec<f64>) -> Result<(), LaError> {
        // only adjoint sensitivities need it, and this crate uses none
        Err(LaError::Other(
            "transposed solve not provided (no adjoint sensitivities)".into(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sparse 6 × 6 matrix whose elimination swaps rows, with two trailing unit columns.
    fn sparse_matrix() -> DMatrix<f64> {
        DMatrix::from_row_slice(
            6,
            6,
            &[
                0.5, 0.0, 2.0, 0.0, 0.0, 0.0, //
                3.0, 1.0, 0.0, 0.0, 0.0, 0.0, //
                0.0, 4.0, 1.0, 0.5, 0.0, 0.0, //
                1.0, 0.0, 0.0, 2.0, 0.0, 0.0, //
                0.7, 0.0, 0.3, 0.0, 1.0, 0.0, //
                0.0, -2.0, 0.0, 0.1, 0.0, 1.0,
            ],
        )
    }

    #[test]
    fn the_lu_is_nalgebras_to_the_bit_and_solves() {
        let m = sparse_matrix();
        let mut a = m.clone();
        let mut swaps = Vec::new();
        ZeroSkippingLu::factor(&mut a, &mut swaps);
        assert!(!swaps.is_empty(), "the test matrix must need pivoting");
        // nalgebra's LU of the same matrix: the same packed factors and the same solution
        let lu = m.clone().lu();
        let (l, u) = (lu.l(), lu.u());
        for i in 0..6 {
            for j in 0..6 {
                let want = if i > j { l[(i, j)] } else { u[(i, j)] };
                assert_eq!(a[(i, j)].to_bits(), want.to_bits(), "({i}, {j})");
            }
        }
        let b: Vec<f64> = (0..6).map(|i| 1.0 + 0.25 * i as f64).collect();
        let mut x = b.clone();
        ZeroSkippingLu::solve(&a, &swaps, &mut x).unwrap();
        let want = lu.solve(&nalgebra::DVector::from_vec(b.clone())).unwrap();
        for i in 0..6 {
            assert_eq!(x[i].to_bits(), want[i].to_bits(), "x[{i}]");
        }
        let r = &m * nalgebra::DVector::from_vec(x) - nalgebra::DVector::from_vec(b);
        assert!(r.amax() < 1e-14, "residual {}", r.amax());
    }

    #[test]
    fn a_singular_matrix_is_an_error_not_a_panic() {
        let mut a = sparse_matrix();
        a.column_mut(2).fill(0.0);
        let mut swaps = Vec::new();
        ZeroSkippingLu::factor(&mut a, &mut swaps);
        let mut x = vec![1.0; 6];
        assert!(ZeroSkippingLu::solve(&a, &swaps, &mut x).is_err());
    }
}

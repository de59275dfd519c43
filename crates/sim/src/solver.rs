//! The one module that names the ODE library (diffsol): BDF with a dense LU, Jacobian from
//! exact dual-number J·v products, tolerances from the run file, a step limit so it never hangs,
//! and failures reported with time and state.

use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicU64, Ordering};

use diffsol::{
    Bdf, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason, Vector,
};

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
    let mut solver: Bdf<'_, _, NalgebraLU<f64>> =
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

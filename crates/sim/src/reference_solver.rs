//! An independent integrator for cross-checks: russell_ode's Radau5 (implicit Runge–Kutta,
//! order 5), fed the same f and the same dual-number Jacobian. The one module that names
//! russell_ode. Radau5 runs with `concurrent = false` (its threaded factorisation is far slower
//! on systems this small).

use russell_lab::Vector;
use russell_ode::{Method, OdeSolver, Params, System as RussellSystem};

use crate::error::SimError;
use crate::solver::{OdeProblem, SolverStats};

/// Integrate with Radau5 to each of `samples`, restarting at every time of `stops` (where the
/// input has a kink) and at every sample; returns the state at each sample.
pub fn integrate_radau5<P: OdeProblem + Sync>(
    problem: &P,
    x0: &[f64],
    stops: &[f64],
    samples: &[f64],
    rtol: f64,
    atol_factor: f64,
) -> Result<(Vec<Vec<f64>>, SolverStats), SimError> {
    let n = problem.len();
    let fail = |t: f64, m: &str| SimError::Solver {
        time: t,
        reason: format!("Radau5: {m}"),
        state: String::new(),
    };
    let mut system =
        RussellSystem::new(n, move |f: &mut Vector, t: f64, y: &Vector, _a: &mut ()| {
            problem.rhs(y.as_data(), t, f.as_mut_data());
            Ok(())
        });
    system
        .set_jacobian(
            None,
            russell_sparse::Sym::No,
            move |jj, alpha, t, y: &Vector, _a: &mut ()| {
                let mut jac = vec![0.0; n * n];
                if !problem.jacobian(y.as_data(), t, &mut jac) {
                    let mut v = vec![0.0; n];
                    let mut col = vec![0.0; n];
                    for j in 0..n {
                        v.fill(0.0);
                        v[j] = 1.0;
                        problem.jac_mul(y.as_data(), t, &v, &mut col);
                        for i in 0..n {
                            jac[i * n + j] = col[i];
                        }
                    }
                }
                jj.reset();
                for i in 0..n {
                    for j in 0..n {
                        jj.put(i, j, alpha * jac[i * n + j])?;
                    }
                }
                Ok(())
            },
        )
        .map_err(|m| fail(0.0, m))?;
    let mut params = Params::new(Method::Radau5);
    params.radau5.concurrent = false;
    params.step.h_ini = 1e-6;
    params.step.n_step_max = 1_000_000;
    let atol = rtol * atol_factor * 1e6; // pressures dominate: 10 bar nominal, as in solver.rs
    params
        .set_tolerances(atol, rtol, None)
        .map_err(|m| fail(0.0, m))?;
    let mut solver = OdeSolver::new(params, system).map_err(|m| fail(0.0, m))?;
    let mut y = Vector::from(&x0.to_vec());
    let mut times: Vec<f64> = stops
        .iter()
        .chain(samples)
        .copied()
        .filter(|t| *t > 0.0)
        .collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut out = Vec::new();
    let mut next = 0;
    while next < samples.len() && samples[next] <= 0.0 {
        out.push(x0.to_vec());
        next += 1;
    }
    let mut t = 0.0;
    let mut stats = SolverStats::default();
    for &t1 in &times {
        solver
            .solve(&mut y, t, t1, None, &mut (), None)
            .map_err(|m| fail(t, m))?;
        let s = solver.stats();
        stats.steps += s.n_accepted;
        stats.rhs_evaluations += s.n_function;
        stats.jacobian_evaluations += s.n_jacobian;
        stats.factorisations += s.n_factor;
        stats.error_test_failures += s.n_rejected;
        t = t1;
        while next < samples.len() && samples[next] <= t {
            out.push(y.as_data().to_vec());
            next += 1;
        }
    }
    Ok((out, stats))
}

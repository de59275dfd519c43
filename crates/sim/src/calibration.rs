//! Calibration of the column friction to paper Table 2 by Gauss–Newton least squares (argmin,
//! on its nalgebra backend). The one module that names argmin.
//!
//! Residuals: for each wheel speed of Table 2, the mean of the clockwise and anticlockwise
//! average driver torque on the rig minus the measured mean. Unknowns: Coulomb torque, viscous
//! coefficient and breakaway excess (breakaway − Coulomb ≥ 0) of the column/spool friction; the
//! Jacobian is a forward difference of rig runs (the runs of one evaluation go in parallel).
//! The bound is kept by an active set: if the three-parameter fit wants a negative excess (or
//! its normal matrix is singular), the excess is fixed at 0 and Coulomb and viscous are refitted.

use argmin::core::{Error as ArgminError, Executor, Jacobian, Operator, State};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra_lsq::{DMatrix, DVector};
use rayon::prelude::*;

use crate::components::friction::Friction;
use crate::error::SimError;
use crate::model::Model;
use crate::rig::{Case, Rig};

/// Paper Table 2: (wheel speed rpm, mean of CW and CCW measured torque N·m).
pub const TABLE2: [(f64, f64); 4] = [(1.0, 1.077), (10.0, 1.139), (20.0, 1.193), (50.0, 1.472)];

const RPM: f64 = std::f64::consts::TAU / 60.0;

/// Outcome of a calibration.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Fitted column friction.
    pub friction: Friction,
    /// Per Table 2 speed: (rpm, measured mean N·m, simulated mean N·m).
    pub fit: Vec<(f64, f64, f64)>,
    /// Gauss–Newton iterations.
    pub iterations: u64,
    /// Rig runs performed.
    pub runs: usize,
}

struct Problem<'a> {
    rig: &'a Rig,
    relief: f64,
    base: Friction,
    runs: &'a std::sync::atomic::AtomicUsize,
    /// Number of free parameters (3, or 2 with the breakaway excess fixed at 0).
    free: usize,
}

impl Problem<'_> {
    fn friction(&self, p: &[f64]) -> Friction {
        let excess = if self.free == 3 { p[2].max(0.0) } else { 0.0 };
        Friction {
            coulomb: p[0].max(0.0),
            viscous: p[1].max(0.0),
            breakaway: p[0].max(0.0) + excess,
            ..self.base
        }
    }

    /// Simulated Table 2 means for several parameter vectors, all runs in parallel.
    fn means(&self, params: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, SimError> {
        let jobs: Vec<(usize, usize)> = (0..params.len())
            .flat_map(|k| (0..TABLE2.len()).map(move |s| (k, s)))
            .collect();
        let values: Vec<Result<f64, SimError>> = jobs
            .par_iter()
            .map(|&(k, s)| {
                let mut model: Model = self.rig.model.clone();
                let f = self.friction(&params[k]);
                model.column_friction = f;
                let r = self
                    .rig
                    .run_with(
                        &model,
                        Case {
                            relief: self.relief,
                            speed: TABLE2[s].0 * RPM,
                        },
                        &self.rig.solver,
                    )
                    // which trial failed: the fit's values are in no file yet
                    .map_err(|e| {
                        e.in_context(|| {
                            format!(
                                "Table 2 run at {} rpm, {} bar, column friction: Coulomb {} N·m, breakaway {} N·m, viscous {} N·m·s/rad",
                                TABLE2[s].0,
                                self.relief / 1e5,
                                f.coulomb,
                                f.breakaway,
                                f.viscous
                            )
                        })
                    })?;
                Ok(0.5 * (r.torque_cw + r.torque_ccw))
            })
            .collect();
        self.runs
            .fetch_add(jobs.len(), std::sync::atomic::Ordering::Relaxed);
        let mut out = vec![vec![0.0; TABLE2.len()]; params.len()];
        for (&(k, s), v) in jobs.iter().zip(values) {
            out[k][s] = v?;
        }
        Ok(out)
    }
}

const STEPS: [f64; 3] = [2e-3, 2e-4, 2e-3];

/// Most rig runs a calibration has in flight at once: a Jacobian evaluation runs every Table 2
/// speed at the current parameters and at each parameter's step. More worker threads idle.
pub const PARALLEL_RUNS: usize = TABLE2.len() * (1 + STEPS.len());

impl Operator for Problem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &Self::Param) -> Result<Self::Output, ArgminError> {
        let m = self
            .means(&[p.as_slice().to_vec()])
            .map_err(|e| ArgminError::msg(e.to_string()))?;
        Ok(DVector::from_iterator(
            TABLE2.len(),
            m[0].iter().zip(&TABLE2).map(|(s, t)| s - t.1),
        ))
    }
}

impl Jacobian for Problem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &Self::Param) -> Result<Self::Jacobian, ArgminError> {
        let mut params = vec![p.as_slice().to_vec()];
        for (j, h) in STEPS.iter().enumerate().take(self.free) {
            let mut q = p.as_slice().to_vec();
            q[j] += h;
            params.push(q);
        }
        let m = self
            .means(&params)
            .map_err(|e| ArgminError::msg(e.to_string()))?;
        Ok(DMatrix::from_fn(TABLE2.len(), self.free, |i, j| {
            (m[j + 1][i] - m[0][i]) / STEPS[j]
        }))
    }
}

fn gauss_newton(
    problem: Problem<'_>,
    start: Vec<f64>,
    max_iterations: u64,
) -> Result<(Vec<f64>, u64), SimError> {
    let solver: GaussNewton<f64> = GaussNewton::new()
        .with_tolerance(1e-10)
        .map_err(|e| SimError::Calibration(e.to_string()))?;
    let result = Executor::new(problem, solver)
        .configure(|s| s.param(DVector::from_vec(start)).max_iters(max_iterations))
        .run()
        .map_err(|e| SimError::Calibration(e.to_string()))?;
    let state = result.state();
    let best = state
        .get_best_param()
        .or(state.get_param())
        .cloned()
        .ok_or_else(|| SimError::Calibration("no parameters returned".into()))?;
    Ok((best.as_slice().to_vec(), state.get_iter()))
}

/// Fit the rig model's column friction to Table 2 at relief pressure `relief` (Pa).
pub fn calibrate(rig: &Rig, relief: f64, max_iterations: u64) -> Result<Calibration, SimError> {
    // Table 2's means are of one revolution each way: another travel is another experiment
    // (a shorter stroke has proportionally more acceleration and reversal in its average)
    if (rig.travel - std::f64::consts::TAU).abs() > 1e-9 {
        return Err(SimError::Value {
            path: rig.path.clone(),
            key: "travel".into(),
            message: format!(
                "{} deg: paper Table 2 was measured over one revolution each way; set travel = \"360 deg\" to calibrate to it",
                crate::units::readable(rig.travel.to_degrees())
            ),
        });
    }
    for (rpm, _) in TABLE2 {
        if !rig.speeds.iter().any(|s| (s / RPM - rpm).abs() < 1e-9) {
            return Err(SimError::Value {
                path: rig.path.clone(),
                key: "speeds".into(),
                message: format!(
                    "no {rpm} rpm run; paper Table 2 needs 1, 10, 20 and 50 rpm: add them to `speeds`"
                ),
            });
        }
    }
    let base = rig.model.column_friction;
    let runs = std::sync::atomic::AtomicUsize::new(0);
    let make = |free| Problem {
        rig,
        relief,
        base,
        runs: &runs,
        free,
    };
    let full = gauss_newton(
        make(3),
        vec![
            base.coulomb,
            base.viscous,
            (base.breakaway - base.coulomb).max(0.01),
        ],
        max_iterations,
    );
    let (best, iterations, free) = match full {
        Ok((p, it)) if p[2] >= 0.0 => (p, it, 3),
        _ => {
            let (p, it) = gauss_newton(make(2), vec![base.coulomb, base.viscous], max_iterations)?;
            (p, it, 2)
        }
    };
    let problem = make(free);
    let friction = problem.friction(&best);
    let means = problem.means(std::slice::from_ref(&best))?;
    let fit = TABLE2
        .iter()
        .zip(&means[0])
        .map(|(&(rpm, t), &s)| (rpm, t, s))
        .collect();
    Ok(Calibration {
        friction,
        fit,
        iterations,
        runs: runs.load(std::sync::atomic::Ordering::Relaxed),
    })
}

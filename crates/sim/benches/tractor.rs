//! Cost of the whole tractor model: the paper's 10 s sine manoeuvre (target ≥ 100× real
//! time, 0.1 s of wall time on one core), cost against simulated time (2.5, 5, 10, 20 s), and
//! against the number of orbit chambers (the geometry helper's 7-chamber sets, against one set
//! only), the convergence of the loop metrics in the tolerance, and the same for the
//! mean-value orbit model (`OrbitModel::MeanValue`: no chamber states) with its agreement with
//! the chamber model. Plain `Instant` timing and the thread's CPU time
//! (`/proc/thread-self/schedstat`), best of a few runs; run once on a quiet machine:
//! `cargo bench -p hydrosteer-sim --bench tractor`
//! (`-- quick`: the default sine with each orbit model, once; `-- mean`: the mean-value
//! sections only).

use std::cell::RefCell;
use std::path::Path;
use std::time::Instant;

use hydrosteer_sim::model::{Model, OrbitModel};
use hydrosteer_sim::solver::{OdeProblem, SolverStats, integrate};
use hydrosteer_sim::system::System;
use hydrosteer_sim::vehicle::config::TractorConfig;
use hydrosteer_sim::vehicle::load::lidx;
use hydrosteer_sim::vehicle::loop_metrics::loop_metrics;
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::{RunOptions, TractorRun, run_manoeuvre_with};

/// CPU time of this thread (s), from the scheduler's statistics (ns); NaN if unavailable.
fn cpu_time() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}

/// One load average figure (1 min) for the table.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().next().unwrap_or("?").to_string())
        .unwrap_or_else(|_| "?".into())
}

struct Timing {
    wall: f64,
    cpu: f64,
    stats: SolverStats,
    run: TractorRun,
}

fn best_of(
    n: usize,
    model: &Model,
    tractor: &TractorConfig,
    m: &Manoeuvre,
    o: &RunOptions,
) -> Timing {
    let mut best: Option<Timing> = None;
    for _ in 0..n {
        let (t0, c0) = (Instant::now(), cpu_time());
        let r = run_manoeuvre_with(model, tractor, m, o).expect("run");
        let (wall, cpu) = (t0.elapsed().as_secs_f64(), cpu_time() - c0);
        if best.as_ref().is_none_or(|b| cpu < b.cpu) {
            let s = &r.summary.solver;
            let stats = SolverStats {
                steps: s.steps,
                rhs_evaluations: s.rhs_evaluations,
                jacobian_vector_products: 0,
                jacobian_evaluations: s.jacobian_evaluations,
                factorisations: s.factorisations,
                error_test_failures: s.error_test_failures,
            };
            best = Some(Timing {
                wall,
                cpu,
                stats,
                run: r,
            });
        }
    }
    best.unwrap()
}

fn row(label: &str, sim: f64, t: &Timing) {
    let s = &t.stats;
    println!(
        "| {label} | {:.3} | {:.3} | {:.0}× | {} | {} | {} | {} | {} | {:.1} | {} |",
        t.wall,
        t.cpu,
        sim / t.cpu,
        s.steps,
        s.rhs_evaluations,
        s.jacobian_evaluations,
        s.factorisations,
        s.error_test_failures,
        t.cpu / s.steps as f64 * 1e6,
        load()
    );
}

fn header() {
    println!(
        "| case | wall s | CPU s | × real time (CPU) | steps | rhs | Jacobians | LU | rejected | CPU µs/step | load |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
}

/// The loop metrics and end-of-run figures of `b` against `a` (the reference), as a table.
fn agreement(a: &TractorRun, b: &TractorRun) {
    let (x, y) = (&a.metrics, &b.metrics);
    let rel = |p: f64, q: f64| 100.0 * (q / p - 1.0);
    let peak = x.peak_positive.max(-x.peak_negative);
    // largest difference after the start-up (the loop metrics' 0.1 s), relative to the
    // largest value there
    let t = a.column("time_s").unwrap();
    let max_diff = |name: &str| {
        let (p, q) = (a.column(name).unwrap(), b.column(name).unwrap());
        let after: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= 0.1).collect();
        let big = after.iter().fold(0.0f64, |m, &k| m.max(p[k].abs()));
        after
            .iter()
            .map(|&k| (p[k] - q[k]).abs())
            .fold(0.0, f64::max)
            / big
    };
    println!("| figure | chambers | mean-value | difference |");
    println!("|---|---|---|---|");
    println!(
        "| peak + (N·m) | {:.4} | {:.4} | {:+.2} % |",
        x.peak_positive,
        y.peak_positive,
        rel(x.peak_positive, y.peak_positive)
    );
    println!(
        "| peak − (N·m) | {:.4} | {:.4} | {:+.2} % |",
        x.peak_negative,
        y.peak_negative,
        rel(x.peak_negative, y.peak_negative)
    );
    println!(
        "| loop area (J/cycle) | {:.4} | {:.4} | {:+.2} % |",
        x.area_per_cycle,
        y.area_per_cycle,
        rel(x.area_per_cycle, y.area_per_cycle)
    );
    println!(
        "| symmetry error | {:.4} | {:.4} | |",
        x.symmetry_error.unwrap_or(f64::NAN),
        y.symmetry_error.unwrap_or(f64::NAN)
    );
    let step = x
        .reversals
        .iter()
        .zip(&y.reversals)
        .map(|(p, q)| (p.torque_step - q.torque_step).abs())
        .fold(0.0, f64::max);
    println!(
        "| largest reversal-step difference | | | {:.2} % of the peak |",
        100.0 * step / peak
    );
    for name in [
        "sw_torque_Nm",
        "cyl1_x_mm",
        "wheel_mean_deg",
        "p_L_bar",
        "p_R_bar",
    ] {
        println!(
            "| {name}: largest difference after 0.1 s | | | {:.2} % of its largest |",
            100.0 * max_diff(name)
        );
    }
    let (v, w) = (&a.summary, &b.summary);
    println!(
        "| volume balance | {:.1e} | {:.1e} | |",
        v.volume_balance.relative_error, w.volume_balance.relative_error
    );
    println!(
        "| energy balance | {:.1e} | {:.1e} | |",
        v.energy_balance.relative_error, w.energy_balance.relative_error
    );
    println!("| states | {} | {} | |", v.solver.states, w.solver.states);
}

fn main() {
    let quick = std::env::args().any(|a| a == "quick");
    let only_mean = std::env::args().any(|a| a == "mean");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let tractor = TractorConfig::load(&repo.join("sim/models/tractor.toml")).expect("tractor");
    let model = Model::load(&tractor.base).expect("model (needs the areas/ tables)");
    let sine = Manoeuvre::load(&repo.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let o = RunOptions::default();
    let mut mean = model.clone();
    mean.set_orbit_model(OrbitModel::MeanValue);

    println!(
        "## the paper's sine manoeuvre, 10 s, rtol {:e} (default)\n",
        o.solver.rtol
    );
    header();
    let t = best_of(if quick { 1 } else { 3 }, &model, &tractor, &sine, &o);
    row("sine 10 s, chambers (default)", 10.0, &t);
    let tm = best_of(if quick { 1 } else { 3 }, &mean, &tractor, &sine, &o);
    row("sine 10 s, mean-value orbit", 10.0, &tm);
    println!(
        "\nmean-value speed-up: {:.2}× in CPU, {:.2}× in steps\n",
        t.cpu / tm.cpu,
        t.stats.steps as f64 / tm.stats.steps as f64
    );
    agreement(&t.run, &tm.run);
    if quick {
        return;
    }
    mean_value_sections(&mean, &tractor, &sine, &o, &tm);
    if only_mean {
        return;
    }
    let base = t.run.metrics.clone();
    let mut conv = Vec::new();
    for f in [10.0, 0.1] {
        let mut o2 = o;
        o2.solver.rtol = o.solver.rtol / f;
        let t = best_of(1, &model, &tractor, &sine, &o2);
        row(&format!("sine 10 s, rtol {:.0e}", o2.solver.rtol), 10.0, &t);
        conv.push((o2.solver.rtol, t.run.metrics.clone()));
    }

    println!("\n## convergence of the loop metrics against the tolerance\n");
    println!("| rtol | peak + N·m | peak − N·m | loop area J/cycle | symmetry error |");
    println!("|---|---|---|---|---|");
    for (rtol, m) in std::iter::once((o.solver.rtol, base)).chain(conv) {
        println!(
            "| {rtol:.0e} | {:.4} | {:.4} | {:.4} | {:.4} |",
            m.peak_positive,
            m.peak_negative,
            m.area_per_cycle,
            m.symmetry_error.unwrap_or(f64::NAN)
        );
    }

    println!("\n## cost against simulated time (two cycles per 10 s)\n");
    header();
    for d in [2.5, 5.0, 10.0, 20.0] {
        let mut m = sine.clone();
        m.duration = d;
        let t = best_of(1, &model, &tractor, &m, &o);
        row(&format!("{d} s"), d, &t);
    }

    println!("\n## cost against orbit chambers (one set removed: the large set isolated)\n");
    header();
    let mut small = model.clone();
    small.orbits.retain(|o| !o.behind_shift_valve);
    for m in [&model, &small] {
        let n: usize = m.orbits.iter().map(|o| o.motor.chambers()).sum();
        let t = best_of(1, m, &tractor, &sine, &o);
        row(&format!("{n} chambers"), 10.0, &t);
    }
}

/// Cost against simulated time and convergence in the tolerance, mean-value orbit model.
fn mean_value_sections(
    mean: &Model,
    tractor: &TractorConfig,
    sine: &Manoeuvre,
    o: &RunOptions,
    base: &Timing,
) {
    println!("\n## mean-value orbit: cost against simulated time\n");
    header();
    for d in [5.0, 10.0, 20.0] {
        let mut m = sine.clone();
        m.duration = d;
        let t = best_of(1, mean, tractor, &m, o);
        row(&format!("{d} s, mean-value"), d, &t);
    }
    println!(
        "\n## mean-value orbit: where the steps go (runs ending at t; the steps of [t − 0.5 s, t])\n"
    );
    println!("| t s | steps | in the last 0.5 s | rejected | Jacobians | LU |");
    println!("|---|---|---|---|---|---|");
    let mut last = 0;
    for k in 1..=20 {
        let mut m = sine.clone();
        m.duration = 0.5 * k as f64;
        let t = best_of(1, mean, tractor, &m, o);
        let s = &t.stats;
        println!(
            "| {:.1} | {} | {} | {} | {} | {} |",
            m.duration,
            s.steps,
            s.steps as i64 - last as i64,
            s.error_test_failures,
            s.jacobian_evaluations,
            s.factorisations
        );
        last = s.steps;
    }

    profile_steps(mean, tractor, sine, o);

    println!("\n## mean-value orbit: convergence of the loop metrics against the tolerance\n");
    println!(
        "| rtol | peak + N·m | peak − N·m | loop area J/cycle | symmetry error | steps | CPU s |"
    );
    println!("|---|---|---|---|---|---|---|");
    let line = |rtol: f64, t: &Timing| {
        let m = &t.run.metrics;
        println!(
            "| {rtol:.0e} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.3} |",
            m.peak_positive,
            m.peak_negative,
            m.area_per_cycle,
            m.symmetry_error.unwrap_or(f64::NAN),
            t.stats.steps,
            t.cpu
        );
    };
    line(o.solver.rtol, base);
    for f in [10.0, 0.1] {
        let mut o2 = *o;
        o2.solver.rtol = o.solver.rtol / f;
        let t = best_of(1, mean, tractor, sine, &o2);
        line(o2.solver.rtol, &t);
    }
}

/// The system with chosen nominal magnitudes (absolute tolerances) and a record of the times
/// the solver evaluates the right-hand side at.
struct Probe<'a> {
    sys: &'a System,
    nominal: Vec<f64>,
    rhs_times: RefCell<Vec<f64>>,
}

impl OdeProblem for Probe<'_> {
    fn len(&self) -> usize {
        self.sys.n
    }
    fn rhs(&self, x: &[f64], t: f64, dx: &mut [f64]) {
        self.sys.rhs_f64(x, t, dx)
    }
    fn jac_mul(&self, x: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        self.sys.jac_mul(x, t, v, jv)
    }
    fn nominal(&self) -> Vec<f64> {
        self.nominal.clone()
    }
    fn to_solver(&self, t: f64, x: &[f64], y: &mut [f64]) {
        self.sys.to_solver(t, x, y)
    }
    fn to_physical(&self, t: f64, y: &[f64], x: &mut [f64]) {
        self.sys.to_physical(t, y, x)
    }
    fn solver_rhs(&self, y: &[f64], t: f64, dy: &mut [f64]) {
        self.rhs_times.borrow_mut().push(t);
        self.sys.solver_rhs(y, t, dy)
    }
    fn solver_jacobian(&self, y: &[f64], t: f64, jac: &mut [f64]) -> bool {
        self.sys.solver_jacobian(y, t, jac);
        true
    }
    fn solver_jac_mul(&self, y: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        self.sys.solver_jac_mul(y, t, v, jv)
    }
    fn solver_nominal(&self) -> Vec<f64> {
        self.nominal.clone()
    }
    fn describe(&self, _x: &[f64]) -> String {
        String::new()
    }
}

/// Where the mean-value run's steps go: right-hand sides per 0.5 s, and the steps when the
/// absolute tolerance of one group of states is relaxed 100× (the groups that limit the step
/// are those whose relaxation removes steps).
fn profile_steps(mean: &Model, tractor: &TractorConfig, sine: &Manoeuvre, o: &RunOptions) {
    let sys = System::tractor(mean.clone(), tractor.tractor_load(mean), sine.clone()).unwrap();
    let base = sys.solver_nominal();
    let samples: Vec<f64> = (0..=2000).map(|k| k as f64 * 5e-3).collect();
    let run_with = |nominal: Vec<f64>, rtol: f64| {
        let probe = Probe {
            sys: &sys,
            nominal,
            rhs_times: RefCell::new(Vec::new()),
        };
        let x0 = sys.initial_state();
        let mut settings = o.solver;
        settings.rtol = rtol;
        let c0 = cpu_time();
        let (states, stats) =
            integrate(&probe, &x0, &sys.breakpoints(), &samples, &settings).expect("run");
        let cpu = cpu_time() - c0;
        // the loop metrics as vehicle::run takes them: from 0.1 s, 2 % hysteresis, 1 % window
        let from = samples.partition_point(|t| *t < 0.1);
        let angle: Vec<f64> = states[from..]
            .iter()
            .map(|x| x[hydrosteer_sim::system::idx::COLUMN_ANGLE])
            .collect();
        let torque: Vec<f64> = states[from..]
            .iter()
            .zip(&samples[from..])
            .map(|(x, t)| sys.driver_torque(x, *t))
            .collect();
        let metrics = loop_metrics(&samples[from..], &angle, &torque, 0.02, 0.01);
        (stats, cpu, probe.rhs_times.into_inner(), metrics)
    };
    let run = |nominal: Vec<f64>| {
        let (s, c, t, _) = run_with(nominal, o.solver.rtol);
        (s, c, t)
    };
    let (stats, _, times) = run(base.clone());
    println!(
        "\n## mean-value orbit: right-hand sides per 0.5 s of the sine (the command: 75° sin(2π 0.2 Hz t))\n"
    );
    println!("| from s | rhs |");
    println!("|---|---|");
    for k in 0..20 {
        let (lo, hi) = (0.5 * k as f64, 0.5 * (k + 1) as f64);
        let n = times.iter().filter(|t| **t >= lo && **t < hi).count();
        println!("| {lo:.1} | {n} |");
    }
    println!("\n## mean-value orbit: steps with one group's absolute tolerance relaxed 100×\n");
    println!("| relaxed | steps | rejected | CPU s |");
    println!("|---|---|---|---|");
    println!(
        "| none | {} | {} | |",
        stats.steps, stats.error_test_failures
    );
    let p = |k: usize| hydrosteer_sim::system::idx::PRESSURES + k;
    let l = |k: usize| sys.load_start + k;
    let groups: Vec<(&str, Vec<usize>)> = vec![
        ("mechanics (column, PID, sleeve)", (0..5).collect()),
        ("p_P", vec![p(0)]),
        ("p_LS", vec![p(1)]),
        ("p_LG, p_RG", vec![p(2), p(3)]),
        ("p_L, p_R", vec![p(4), p(5)]),
        ("p_LG2, p_RG2", vec![p(6), p(7)]),
        (
            "wheel angle and rate",
            vec![l(lidx::WHEEL_ANGLE), l(lidx::WHEEL_RATE)],
        ),
        (
            "side slip, yaw rate",
            vec![l(lidx::SIDE_SLIP), l(lidx::YAW_RATE)],
        ),
        ("pump fraction", vec![l(lidx::PUMP_FRACTION)]),
        ("priority spool", vec![l(lidx::PRIORITY_SPOOL)]),
        ("pump line pressure", vec![l(lidx::PUMP_LINE_PRESSURE)]),
        ("quadratures", (sys.q_tank..sys.n).collect()),
    ];
    for (name, states) in groups {
        let mut nominal = base.clone();
        for k in states {
            nominal[k] *= 100.0;
        }
        let (s, cpu, _) = run(nominal);
        println!(
            "| {name} | {} | {} | {cpu:.3} |",
            s.steps, s.error_test_failures
        );
    }

    // the group that limited the step before its scale was set to the full stroke: the pump's
    // displacement fraction, whose jitter at the lower corner of its smooth clamp set the step
    // at nominal 1e-2 (atol 3e-6 at rtol 3e-4); shipped: nominal 1 (System::solver_nominal)
    println!(
        "\n## mean-value orbit: the pump fraction's scale (shipped nominal 1, the full stroke, against the former 1e-2)\n"
    );
    println!(
        "| pump nominal | rtol | steps | CPU s | peak + N·m | peak − N·m | loop area J/cycle |"
    );
    println!("|---|---|---|---|---|---|---|");
    let pump = sys.load_start + lidx::PUMP_FRACTION;
    for (scale, rtol) in [
        (1.0, o.solver.rtol),
        (0.01, o.solver.rtol),
        (0.01, o.solver.rtol / 100.0),
        (1.0, o.solver.rtol / 100.0),
    ] {
        let mut nominal = base.clone();
        nominal[pump] *= scale;
        let (s, cpu, _, m) = run_with(nominal, rtol);
        println!(
            "| {:.0e} | {rtol:.0e} | {} | {cpu:.3} | {:.4} | {:.4} | {:.4} |",
            base[pump] * scale,
            s.steps,
            m.peak_positive,
            m.peak_negative,
            m.area_per_cycle
        );
    }
}

//! Physics checks of the rig model (on analytic stand-in tables in a temp tree, with the
//! shipped model, spring and rig files): volume balance, closed centre, displacement per
//! revolution, convergence in tolerance and against an independent integrator.

mod common;

use std::f64::consts::TAU;

use hydrosteer_sim::model::Model;
use hydrosteer_sim::profile::Profile;
use hydrosteer_sim::reference_solver::integrate_radau5;
use hydrosteer_sim::rig::{Case, run_system};
use hydrosteer_sim::solver::{SolverSettings, integrate, integrations_finished};
use hydrosteer_sim::system::{System, idx};

const RPM: f64 = TAU / 60.0;

#[test]
fn volume_balance_within_a_tenth_of_a_percent() {
    for (label, rig, _d) in common::rigs() {
        let r = rig
            .run(Case {
                relief: 100e5,
                speed: 10.0 * RPM,
            })
            .unwrap();
        // supply = tank + relief + compressibility (nodes and chambers) + chamber volume change
        println!(
            "{label}: balance {:e} of supply, {:e} of throughput",
            r.balance_error, r.balance_error_throughput
        );
        assert!(
            r.balance_error.abs() < 1e-3,
            "{label}: relative to supply: {:e}",
            r.balance_error
        );
        assert!(
            r.balance_error_throughput.abs() < 1e-3,
            "{label}: relative to throughput: {:e}",
            r.balance_error_throughput
        );
    }
}

/// The rig's system at 100 bar with the wheel held still for 2 s.
fn held_still(rig: &hydrosteer_sim::rig::Rig) -> System {
    System::new(
        rig.model.clone(),
        rig.system(
            &rig.model,
            Case {
                relief: 100e5,
                speed: RPM,
            },
        )
        .unwrap()
        .load,
        Profile::still(2.0),
    )
    .unwrap()
}

/// The progress the commands show for a diagnosis or a fit is this count: every integration
/// adds one when it ends, also one that fails (other tests run in this process at the same
/// time, so the count may rise by more).
#[test]
fn every_integration_is_counted_when_it_ends_also_a_failed_one() {
    let (_, rig, _d) = common::rigs().remove(0);
    let sys = held_still(&rig);
    let x0 = sys.initial_state();
    let before = integrations_finished();
    integrate(&sys, &x0, &[2.0], &[2.0], &rig.solver).unwrap();
    let after_one = integrations_finished();
    assert!(after_one > before, "{before} -> {after_one}");
    let starved = SolverSettings {
        max_steps: 1,
        ..rig.solver
    };
    assert!(integrate(&sys, &x0, &[2.0], &[2.0], &starved).is_err());
    assert!(integrations_finished() > after_one);
}

#[test]
fn closed_centre_passes_no_flow_from_p() {
    for (label, rig, _d) in common::rigs() {
        let sys = held_still(&rig);
        let x0 = sys.initial_state();
        let (xs, _) = integrate(&sys, &x0, &[2.0], &[1.0, 2.0], &rig.solver).unwrap();
        for x in &xs {
            let d = sys.diagnostics(x, 2.0);
            assert!(
                d.valve_angle.abs() < 1e-6,
                "valve moved: {} rad",
                d.valve_angle
            );
            assert!(
                d.q_valve_from_p.abs() < 1e-12,
                "flow from P: {} m³/s",
                d.q_valve_from_p
            );
            // the supply spills everything at stand-by (margin above a drained LS)
            assert!(
                d.q_supply.abs() < 1e-3 * rig.model.supply.flow,
                "supply into P: {}",
                d.q_supply
            );
            let p_p = x[idx::PRESSURES];
            assert!(
                (p_p - rig.model.supply.bypass.cracking).abs() < 3e5,
                "{label}: stand-by pressure {} bar",
                p_p / 1e5
            );
        }
    }
}

#[test]
fn one_wheel_revolution_displaces_the_orbit_displacement() {
    for (label, rig, _d) in common::rigs() {
        let table = rig.model.displacement();
        assert!(
            (table / 245e-6 - 1.0).abs() < 0.01,
            "{label}: tables give {} cm³/rev",
            table * 1e6
        );
        for speed in [1.0, 10.0] {
            let r = rig
                .run(Case {
                    relief: 25e5,
                    speed: speed * RPM,
                })
                .unwrap();
            let err = r.displacement_per_rev / 245e-6 - 1.0;
            println!(
                "{label}: {speed} rpm, 25 bar: {:.2} cm³ per revolution ({:+.2} %)",
                r.displacement_per_rev * 1e6,
                err * 100.0
            );
            assert!(
                err.abs() < 0.02,
                "{label}: {} cm³ per revolution ({:+.2} %)",
                r.displacement_per_rev * 1e6,
                err * 100.0
            );
        }
    }
}

/// Mean CW and CCW torque and mid-stroke P and R pressures from sampled states.
fn summary(sys: &System, times: &[f64], xs: &[Vec<f64>]) -> [f64; 4] {
    let mut acc = [(0.0, 0usize); 2];
    for (t, x) in times.iter().zip(xs) {
        for (k, a) in acc.iter_mut().enumerate() {
            let w = sys.profile.averaging_window(k);
            if *t >= w.0 && *t <= w.1 {
                a.0 += sys.diagnostics(x, *t).driver_torque;
                a.1 += 1;
            }
        }
    }
    let w = sys.profile.averaging_window(0);
    let mid = times.iter().position(|t| *t >= 0.5 * (w.0 + w.1)).unwrap();
    [
        -acc[0].0 / acc[0].1 as f64,
        acc[1].0 / acc[1].1 as f64,
        xs[mid][idx::PRESSURES],
        xs[mid][idx::PRESSURES + 5],
    ]
}

#[test]
fn converges_in_tolerance_and_agrees_with_radau5() {
    for (label, rig, _d) in common::rigs() {
        let sys = rig
            .system(
                &rig.model,
                Case {
                    relief: 100e5,
                    speed: 50.0 * RPM,
                },
            )
            .unwrap();
        let x0 = sys.initial_state();
        let stops = sys.profile.breakpoints();
        // samples every 2° of wheel angle
        let dt = 2f64.to_radians() / sys.profile.speed;
        let times: Vec<f64> = (0..(sys.profile.duration() / dt) as usize)
            .map(|k| k as f64 * dt)
            .collect();
        let run = |rtol| {
            let (xs, _) = integrate(
                &sys,
                &x0,
                &stops,
                &times,
                &SolverSettings { rtol, ..rig.solver },
            )
            .unwrap();
            summary(&sys, &times, &xs)
        };
        // the run file's (shipped) tolerance against a tight one
        let coarse = run(rig.solver.rtol);
        let fine = run(1e-7);
        let (xs, _) = integrate_radau5(&sys, &x0, &stops, &times, 1e-6, 1.0).unwrap();
        let radau = summary(&sys, &times, &xs);
        println!(
            "{label}: [T_cw, T_ccw, p_P, p_R] rtol {:e} {coarse:?}, 1e-7 {fine:?}, Radau5 {radau:?}",
            rig.solver.rtol
        );
        for k in 0..4 {
            assert!(
                (coarse[k] / fine[k] - 1.0).abs() < 5e-3,
                "{label}: quantity {k}: rtol {:e} {} vs 1e-7 {}",
                rig.solver.rtol,
                coarse[k],
                fine[k]
            );
            assert!(
                (radau[k] / fine[k] - 1.0).abs() < 5e-3,
                "{label}: quantity {k}: Radau5 {} vs BDF {}",
                radau[k],
                fine[k]
            );
        }
        // and a whole rig evaluation at the run file's tolerance
        let r = run_system(sys.clone(), rig.interval, &rig.solver).unwrap();
        assert!((r.torque_cw / fine[0] - 1.0).abs() < 5e-3);
    }
}

/// Thin oil (20 mm²/s, VG32 near 50 °C) at 1 rpm with the column friction of a calibration
/// trial: diffsol's default of 10 Newton failures in one step stopped this run at t = 2.318 s
/// (found by `steer calibrate` on such a model: the failure now names the trial's values); the
/// solver allows 40 (src/solver.rs), and the run completes with its volume balance closed.
/// The model is written as a file, as `steer calibrate` read it.
#[test]
fn thin_oil_at_1_rpm_runs_through_the_stick_slip_onset() {
    if !common::real_tables() {
        println!("areas/ tables missing: skipped (they are generated by the README's command)");
        return;
    }
    let repo = common::repo();
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("sim/models");
    let rigs = dir.path().join("sim/rig");
    std::fs::create_dir_all(&models).unwrap();
    std::fs::create_dir_all(&rigs).unwrap();
    std::fs::copy(
        repo.join("sim/models/leaf_spring.csv"),
        models.join("leaf_spring.csv"),
    )
    .unwrap();
    std::fs::copy(repo.join("sim/rig/table1.toml"), rigs.join("table1.toml")).unwrap();
    let text = std::fs::read_to_string(repo.join("sim/models/baseline.toml")).unwrap();
    let areas = repo.join("areas");
    let mut edited = 0;
    let text: String = text
        .lines()
        .map(|l| {
            // the trial's values to the last digit: where the solver gives up depends on them
            let l = if l.starts_with("viscosity = ") {
                "viscosity = \"20 mm²/s\"".to_string()
            } else if l.starts_with("breakaway = \"0.08844") || l.starts_with("coulomb = \"0.08844")
            {
                let key = l.split(' ').next().unwrap();
                format!("{key} = \"0.09249993581322093 N·m\"")
            } else if l.starts_with("viscous = \"0.013070") {
                "viscous = \"0.012076341648999112 N·m·s/rad\"".to_string()
            } else {
                return l.replace("../../areas", &areas.to_string_lossy());
            };
            edited += 1;
            l
        })
        .map(|l| l + "\n")
        .collect();
    assert_eq!(edited, 4, "baseline.toml changed: update this test's edits");
    std::fs::write(models.join("baseline.toml"), text).unwrap();
    let rig = hydrosteer_sim::rig::Rig::load(&rigs.join("table1.toml")).unwrap();
    let r = rig
        .run(Case {
            relief: 100e5,
            speed: RPM,
        })
        .unwrap_or_else(|e| panic!("{e}"));
    println!(
        "CW {:.4} N·m, CCW {:.4} N·m, balance {:e}",
        r.torque_cw, r.torque_ccw, r.balance_error
    );
    assert!(r.balance_error.abs() < 1e-3, "{:e}", r.balance_error);
    assert!(r.torque_cw > 0.5 && r.torque_ccw > 0.5);
}

/// Every restrictor takes the oil from the model's `fluid` at each call, so a model whose
/// viscosity is changed in memory (as a study or a fit may) behaves exactly as the same model
/// read from a file, and differs from the model it was copied from. Until 21 December the
/// orifice law kept its own copy of ρ and ν, taken when the file was read, and the in-memory
/// change reached only the effects.
#[test]
fn oil_viscosity_changed_in_memory_is_the_model_read_with_it() {
    let dir = common::fixture();
    let models = dir.path().join("sim/models");
    let text = std::fs::read_to_string(models.join("baseline.toml")).unwrap();
    let mut edited = 0;
    let thin: String = text
        .lines()
        .map(|l| {
            if l.starts_with("viscosity = ") {
                edited += 1;
                "viscosity = \"20 mm²/s\"\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    assert_eq!(edited, 1, "baseline.toml changed: update this test's edit");
    std::fs::write(models.join("thin.toml"), thin).unwrap();
    let base = Model::load(&models.join("baseline.toml")).unwrap();
    let read = Model::load(&models.join("thin.toml")).unwrap();
    assert!((read.fluid.viscosity / 20e-6 - 1.0).abs() < 1e-12);
    let mut changed = base.clone();
    // the value as read, to the last bit ("20 mm²/s" is 20 × 1e-6, not the literal 20e-6)
    changed.fluid.viscosity = read.fluid.viscosity;
    let rig = hydrosteer_sim::rig::Rig::load(&dir.path().join("sim/rig/table1.toml")).unwrap();
    let case = Case {
        relief: 100e5,
        speed: 10.0 * RPM,
    };
    let rates = |m: &Model| {
        let sys = rig.system(m, case).unwrap();
        let mut x = sys.initial_state();
        // valve open 4° towards a right turn, node pressures spread over 0.3–120 bar so that
        // some passages are laminar and some turbulent
        x[idx::COLUMN_ANGLE] = -4f64.to_radians();
        for (k, v) in x[idx::PRESSURES..idx::PRESSURES + 8].iter_mut().enumerate() {
            *v = [120e5, 100e5, 101e5, 100.5e5, 0.3e5, 100e5, 101e5, 100.5e5][k];
        }
        let mut dx = vec![0.0; x.len()];
        sys.rhs_f64(&x, 0.5, &mut dx);
        dx
    };
    let (b, r, c) = (rates(&base), rates(&read), rates(&changed));
    assert_eq!(r, c, "in memory and read from the file differ");
    let moved = (idx::PRESSURES..idx::PRESSURES + 8)
        .filter(|&k| (b[k] - c[k]).abs() > 1e-6 * b[k].abs())
        .count();
    assert!(
        moved >= 2,
        "the viscosity moved {moved} node pressure rates"
    );
}

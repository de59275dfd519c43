//! The prescribed column drive ([`ColumnDrive::Prescribed`]): the commanded steering-wheel
//! angle drives the model exactly, and the reported driver torque is the column's torque
//! balance. Checked against the PID-driven run on a slow ramp (the rig at 10 rpm) and by the
//! tractor's energy balance on the paper's sine manoeuvre.

mod common;
mod tractor_common;

use std::f64::consts::TAU;

use hydrosteer_sim::rig::{Case, run_system};
use hydrosteer_sim::solver::integrate;
use hydrosteer_sim::system::{ColumnDrive, System, idx};
use hydrosteer_sim::vehicle::manoeuvre::Manoeuvre;
use hydrosteer_sim::vehicle::run::energy_balance;

const RPM: f64 = TAU / 60.0;

/// The rig at 10 rpm, PID against prescribed: the column is the command exactly, and the mean
/// driver torque over the middle 80 % of each constant-speed stroke (the Table 1 figure) agrees.
#[test]
fn prescribed_rig_run_follows_the_profile_and_matches_the_pid_torque() {
    for (label, rig, _d) in common::rigs() {
        let case = Case {
            relief: 100e5,
            speed: 10.0 * RPM,
        };
        let pid = rig.run(case).unwrap();
        let mut sys = rig.system(&rig.model, case).unwrap();
        sys.drive = ColumnDrive::Prescribed;
        let pre = run_system(sys, rig.interval, &rig.solver).unwrap();
        // the column is the command, exactly, at every sample
        for (t, x) in pre.times.iter().zip(&pre.states) {
            let (a, w) = pre.system.profile.command(*t);
            assert_eq!(x[idx::COLUMN_ANGLE], a, "{label}: angle at {t} s");
            assert_eq!(x[idx::COLUMN_SPEED], w, "{label}: speed at {t} s");
            assert_eq!(x[idx::PID_INTEGRAL], 0.0, "{label}: integral at {t} s");
        }
        // Both runs are within 0.2 % of their rtol 1e-7 / Radau5 answers (sim/rig/table1.toml,
        // tests/rig_checks.rs), so their stroke means may differ by 0.4 % from the solver; at
        // constant speed the PID column's acceleration is zero on average and its tracking
        // offset (≈ 1e-4 rad) shifts spool and sleeve together, so the model adds nothing more.
        // 0.5 % is that bound rounded up.
        for (k, (a, b)) in [
            (pid.torque_cw, pre.torque_cw),
            (pid.torque_ccw, pre.torque_ccw),
        ]
        .iter()
        .enumerate()
        {
            let rel = (b - a) / a;
            println!("{label}: stroke {k}: PID {a:.4} N·m, prescribed {b:.4} N·m ({rel:+.2e})");
            assert!(rel.abs() < 5e-3, "{label}: stroke {k}: {a} vs {b}");
        }
        // and the volume balance still closes as on the PID run (rig_checks.rs: 1e-3)
        assert!(
            pre.balance_error.abs() < 1e-3,
            "{label}: {:e}",
            pre.balance_error
        );
    }
}

/// At a state off the profile's knots the prescribed torque is the column's torque balance:
/// with the PID's own torque put into the balance the PID-driven column acceleration comes out.
#[test]
fn prescribed_torque_is_the_column_balance() {
    for (label, rig, _d) in common::rigs() {
        let case = Case {
            relief: 100e5,
            speed: 10.0 * RPM,
        };
        let pid = rig.system(&rig.model, case).unwrap();
        let mut pre = pid.clone();
        pre.drive = ColumnDrive::Prescribed;
        let t = 1.3; // after the 0.2 s hold and 0.05 s blend: cruising at 10 rpm
        let (a, w) = pid.profile.command(t);
        let mut x = pid.initial_state();
        x[idx::COLUMN_ANGLE] = a;
        x[idx::COLUMN_SPEED] = w;
        x[idx::SLEEVE_ANGLE] = a - 0.05;
        x[idx::SLEEVE_SPEED] = w - 0.02;
        x[idx::PRESSURES + 2] = 40e5;
        let mut dx = vec![0.0; pid.n];
        pid.rhs(&x, t, &mut dx);
        // J α_pid = T_pid − (balance) ⇒ balance = T_pid − J α_pid
        let j = pid.model.column.inertia;
        let balance = pid.driver_torque(&x, t) - j * dx[idx::COLUMN_SPEED];
        let prescribed = pre.driver_torque(&x, t); // the profile cruises here: α_cmd = 0
        assert!(pre.command_acceleration(t).abs() < 1e-6);
        assert!(
            (prescribed - balance).abs() < 1e-9 * balance.abs().max(1.0),
            "{label}: {prescribed} vs {balance}"
        );
        // in a blend the inertia term is J α_cmd (α = speed / blend)
        let tb = 0.2 + 0.025;
        let alpha = pre.command_acceleration(tb);
        let expect = -case.speed / 0.05;
        assert!((alpha - expect).abs() < 1e-6 * expect.abs(), "{alpha}");
    }
}

/// The paper's sine on the tractor, driven by the command: the column follows it, the driver
/// work ∫ T ω closes the energy balance within the 1 % as the PID run does, and the
/// mean torque over a stroke agrees with the PID run's.
#[test]
fn prescribed_tractor_sine_closes_the_energy_balance() {
    let (root, _g) = tractor_common::tree();
    let (model, tractor) = tractor_common::tractor(&root);
    let manoeuvre = Manoeuvre::load(&root.join("sim/manoeuvres/sine_75deg_0p2hz.toml")).unwrap();
    let settings = hydrosteer_sim::vehicle::run::RunOptions::default().solver;
    let mut means = Vec::new();
    for drive in [ColumnDrive::Pid, ColumnDrive::Prescribed] {
        let mut sys = System::tractor(
            model.clone(),
            tractor.tractor_load(&model),
            manoeuvre.clone(),
        )
        .unwrap();
        sys.drive = drive;
        let t_end = sys.duration();
        let times: Vec<f64> = (0..=1000).map(|k| k as f64 * t_end / 1000.0).collect();
        let x0 = sys.initial_state();
        let mut window = (0.0, 0usize);
        let (xs, _) = integrate(&sys, &x0, &sys.breakpoints(), &times, &settings).unwrap();
        for (t, x) in times.iter().zip(&xs) {
            if drive == ColumnDrive::Prescribed {
                let (a, w) = sys.command(*t);
                assert_eq!(x[idx::COLUMN_ANGLE], a, "angle at {t} s");
                assert_eq!(x[idx::COLUMN_SPEED], w, "speed at {t} s");
            }
            // one stroke each way between the sign changes after the reversals (t ≈ 1.6 and
            // 4.1 s, tractor_sine.rs) and the next reversals
            if (1.75..3.6).contains(t) {
                window.0 += sys.driver_torque(x, *t);
                window.1 += 1;
            }
        }
        let balance = energy_balance(&sys, &x0, xs.last().unwrap());
        let rel = balance.relative_error;
        println!(
            "{drive:?}: driver {:.3} J, pump {:.1} J, residual {rel:+.2e}, stroke mean {:.4} N·m",
            balance.driver_J,
            balance.pump_J,
            window.0 / window.1 as f64
        );
        assert!(rel.abs() < 1e-2, "{drive:?}: energy residual {rel:e}");
        assert!(balance.driver_J > 0.0);
        means.push(window.0 / window.1 as f64);
    }
    // Both runs are within 0.03 % of their rtol 1e-5 torque (RunOptions). The window holds
    // about 18 periods of the orbit commutation ripple (±5 % of the torque), which the stiff
    // prescribed column and the 10 Hz PID column sample differently; the unfinished period
    // leaves at most 5 %/(2·18) ≈ 0.14 %. 0.5 % is that bound rounded up.
    let rel = (means[1] - means[0]) / means[0];
    println!("stroke mean torque: prescribed/PID - 1 = {rel:+.2e}");
    assert!(rel.abs() < 5e-3, "stroke means {means:?}");
}

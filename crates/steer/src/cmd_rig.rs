//! `steer rig`: the test-rig matrix in parallel, then rig.csv, one time series per run, plots.
//! Every run finishes before anything is written, so a failure leaves no partial output.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use hydrosteer_plot::{Chart, write_panels};
use hydrosteer_sim::model::NODES;
use hydrosteer_sim::output::write_text_atomic;
use hydrosteer_sim::rig::{Case, Rig, RunResult};
use hydrosteer_sim::study::valve_csv::interpolate;
use hydrosteer_sim::system::idx;
use rayon::prelude::*;

const RPM: f64 = 60.0 / std::f64::consts::TAU;

/// File stem of one run, e.g. `relief_50bar_speed_10rpm`, `relief_50p4bar_speed_0p5rpm`.
pub fn run_name(case: &Case) -> String {
    format!(
        "relief_{}bar_speed_{}rpm",
        name_num(case.relief / 1e5),
        name_num(case.speed * RPM)
    )
}

/// `x` to 3 decimals, trailing zeros dropped (for tables, labels and messages).
fn fmt_num(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `x` to 6 decimals, trailing zeros dropped: a condition in rig.csv, so that conditions a rig
/// file tells apart (as its time-series names do) are told apart there too.
fn condition_num(x: f64) -> String {
    let s = format!("{x:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// `x` for a file name: [`condition_num`] with the decimal point written `p` as in the
/// manoeuvre file names (`50` stays `50`, `50.4` becomes `50p4`).
fn name_num(x: f64) -> String {
    condition_num(x).replace('.', "p")
}

/// Every case gets its own time-series file; conditions closer than the names' 6 decimals
/// would overwrite each other's.
fn check_names_distinct(run_file: &Path, cases: &[Case]) -> Result<(), String> {
    let mut seen = std::collections::BTreeMap::new();
    for c in cases {
        if let Some(other) = seen.insert(run_name(c), c) {
            return Err(format!(
                "{}: runs at {} bar, {} rpm and {} bar, {} rpm would share the time-series file runs/{}.csv: make the relief_pressures differ by at least 0.000001 bar, or the speeds by 0.000001 rpm",
                run_file.display(),
                other.relief / 1e5,
                other.speed * RPM,
                c.relief / 1e5,
                c.speed * RPM,
                run_name(c)
            ));
        }
    }
    Ok(())
}

/// Run all cases of `rig` in parallel with a progress bar.
pub fn run_matrix(rig: &Rig) -> Result<Vec<(RunResult, f64)>, String> {
    let cases = rig.cases();
    let bar = crate::progress::Bar::new(cases.len(), "runs");
    let results: Vec<Result<(RunResult, f64), String>> = cases
        .par_iter()
        .map(|&case| {
            let t0 = Instant::now();
            let r = rig.run(case).map_err(|e| {
                format!(
                    "run at {} bar, {} rpm: {e}",
                    fmt_num(case.relief / 1e5),
                    fmt_num(case.speed * RPM)
                )
            });
            bar.done(format!(
                "{} bar, {} rpm",
                fmt_num(case.relief / 1e5),
                fmt_num(case.speed * RPM)
            ));
            r.map(|r| (r, t0.elapsed().as_secs_f64()))
        })
        .collect();
    bar.clear();
    results.into_iter().collect()
}

/// Time-series CSV of one run.
pub fn time_series_csv(r: &RunResult) -> String {
    let mut s = String::from(
        "time_s,sw_angle_deg,sw_cmd_deg,sw_torque_Nm,valve_angle_deg,sleeve_angle_deg,p_P_bar,p_LS_bar,p_L_bar,p_R_bar,p_LG_bar,p_RG_bar,p_LG2_bar,p_RG2_bar,q_supply_lpm,q_valve_from_P_lpm,q_relief_L_lpm,q_relief_R_lpm,orbit_angle_deg,shift_valve_open\n",
    );
    let p = |x: &[f64], name: &str| {
        x[idx::PRESSURES + NODES.iter().position(|n| *n == name).unwrap()] / 1e5
    };
    for (t, x) in r.times.iter().zip(&r.states) {
        let d = r.system.diagnostics(x, *t);
        let cmd = r.system.profile.command(*t);
        writeln!(
            s,
            "{t:.6},{:.5},{:.5},{:.6},{:.5},{:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.5},{:.4},{:.5}",
            x[idx::COLUMN_ANGLE].to_degrees(),
            cmd.0.to_degrees(),
            d.driver_torque,
            d.valve_angle.to_degrees(),
            x[idx::SLEEVE_ANGLE].to_degrees(),
            p(x, "P"),
            p(x, "LS"),
            p(x, "L"),
            p(x, "R"),
            p(x, "LG"),
            p(x, "RG"),
            p(x, "LG2"),
            p(x, "RG2"),
            d.q_supply * 6e4,
            d.q_valve_from_p * 6e4,
            d.q_relief.0 * 6e4,
            d.q_relief.1 * 6e4,
            d.orbit_angle.to_degrees(),
            d.shift
        )
        .unwrap();
    }
    s
}

/// rig.csv: one row per condition.
pub fn rig_csv(results: &[(RunResult, f64)]) -> String {
    let mut s = String::from(
        "relief_bar,speed_rpm,torque_cw_Nm,torque_ccw_Nm,torque_mean_Nm,q_supply_mean_lpm,p_P_peak_bar,p_LS_peak_bar,p_L_peak_bar,p_R_peak_bar,displacement_cm3_per_rev,volume_balance_error,steps,rhs_evaluations,jacobian_evaluations,wall_time_s\n",
    );
    for (r, wall) in results {
        writeln!(
            s,
            "{},{},{:.5},{:.5},{:.5},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3e},{},{},{},{:.3}",
            condition_num(r.case.relief / 1e5),
            condition_num(r.case.speed * RPM),
            r.torque_cw,
            r.torque_ccw,
            0.5 * (r.torque_cw + r.torque_ccw),
            r.mean_supply_flow * 6e4,
            r.peak[0] / 1e5,
            r.peak[1] / 1e5,
            r.peak[2] / 1e5,
            r.peak[3] / 1e5,
            r.displacement_per_rev * 1e6,
            r.balance_error,
            r.stats.steps,
            r.stats.rhs_evaluations,
            r.stats.jacobian_evaluations,
            wall
        )
        .unwrap();
    }
    s
}

/// The driver torque (N·m) at every sample of every run, in the order of `results`: computed
/// once for all the pictures.
fn driver_torques(results: &[(RunResult, f64)]) -> Vec<Vec<f64>> {
    results
        .iter()
        .map(|(r, _)| {
            r.times
                .iter()
                .zip(&r.states)
                .map(|(t, x)| r.system.diagnostics(x, *t).driver_torque)
                .collect()
        })
        .collect()
}

fn torque_charts(
    results: &[(RunResult, f64)],
    torques: &[Vec<f64>],
    speeds: &[f64],
) -> (Vec<Chart>, Vec<Chart>) {
    let mut by_time = Vec::new();
    let mut by_angle = Vec::new();
    for &speed in speeds {
        let title = format!("{} rpm", fmt_num(speed * RPM));
        let mut ct = Chart::new(title.clone(), "time (s)", "steering-wheel torque (N·m)");
        let mut ca = Chart::new(
            title,
            "steering-wheel angle (deg)",
            "steering-wheel torque (N·m)",
        );
        for ((r, _), tq) in results
            .iter()
            .zip(torques)
            .filter(|((r, _), _)| r.case.speed == speed)
        {
            let label = format!("{} bar", fmt_num(r.case.relief / 1e5));
            let pt = r.times.iter().copied().zip(tq.iter().copied()).collect();
            let pa = r
                .states
                .iter()
                .map(|x| x[idx::COLUMN_ANGLE].to_degrees())
                .zip(tq.iter().copied())
                .collect();
            ct = ct.line(label.clone(), pt);
            ca = ca.line(label, pa);
        }
        by_time.push(ct);
        by_angle.push(ca);
    }
    (by_time, by_angle)
}

/// Per speed, each relief's torque minus the lowest relief's at the same time (linear
/// interpolation on the lowest's samples, none past its end): the torque curves of the reliefs
/// lie on one another in `torque_vs_time.svg`, so their differences get a picture of their own.
/// The lines come in the order (and so the colours) of `torque_vs_time.svg`, the lowest
/// relief's as a dashed zero. A speed with one relief gets no panel.
fn torque_difference_charts(
    results: &[(RunResult, f64)],
    torques: &[Vec<f64>],
    speeds: &[f64],
) -> Vec<Chart> {
    let mut charts = Vec::new();
    for &speed in speeds {
        let runs: Vec<(&RunResult, &[f64])> = results
            .iter()
            .zip(torques)
            .filter(|((r, _), _)| r.case.speed == speed)
            .map(|((r, _), tq)| (r, tq.as_slice()))
            .collect();
        let Some(&(low, base)) = runs
            .iter()
            .min_by(|a, b| a.0.case.relief.total_cmp(&b.0.case.relief))
        else {
            continue;
        };
        let (Some(&t0), Some(&t1)) = (low.times.first(), low.times.last()) else {
            continue;
        };
        if runs.len() < 2 {
            continue;
        }
        let mut c = Chart::new(
            format!(
                "{} rpm: torque minus the {} bar run's",
                fmt_num(speed * RPM),
                fmt_num(low.case.relief / 1e5)
            ),
            "time (s)",
            "torque difference (N·m)",
        );
        for (r, tq) in runs {
            let label = format!("{} bar", fmt_num(r.case.relief / 1e5));
            c = if std::ptr::eq(r, low) {
                c.dashed_line(format!("{label} (reference)"), vec![(t0, 0.0), (t1, 0.0)])
            } else {
                let pts = r
                    .times
                    .iter()
                    .zip(tq)
                    .filter(|(t, _)| (t0..=t1).contains(*t))
                    .map(|(t, q)| (*t, q - interpolate(&low.times, base, *t)))
                    .collect();
                c.line(label, pts)
            };
        }
        charts.push(c);
    }
    charts
}

/// `steer rig RUN --out DIR [--jobs N]`.
pub fn run(run_file: &Path, out: &Path, jobs: Option<usize>) -> Result<(), String> {
    let rig = Rig::load(run_file).map_err(|e| e.to_string())?;
    let cases = rig.cases();
    check_names_distinct(run_file, &cases)?;
    crate::common::pool(jobs, Some(cases.len()))?;
    for w in &rig.model.warnings {
        note!("steer: warning: {w}");
    }
    let t0 = Instant::now();
    let results = run_matrix(&rig)?;
    let wall = t0.elapsed().as_secs_f64();
    // everything computed: now write
    let w = |name: &str, text: &str| {
        write_text_atomic(&out.join(name), text).map_err(|e| e.to_string())
    };
    for (r, _) in &results {
        w(
            &format!("runs/{}.csv", run_name(&r.case)),
            &time_series_csv(r),
        )?;
    }
    let torques = driver_torques(&results);
    let (by_time, by_angle) = torque_charts(&results, &torques, &rig.speeds);
    let cols = by_time.len().min(2);
    write_panels(&out.join("torque_vs_time.svg"), &by_time, cols).map_err(|e| e.to_string())?;
    write_panels(&out.join("torque_vs_angle.svg"), &by_angle, cols).map_err(|e| e.to_string())?;
    write_panels(&out.join("torque_vs_angle.png"), &by_angle, cols).map_err(|e| e.to_string())?;
    let differences = torque_difference_charts(&results, &torques, &rig.speeds);
    let diff_path = out.join("torque_differences.svg");
    if differences.is_empty() {
        // one relief per speed: a picture left from an earlier run into this folder would
        // pass for this one's
        if diff_path.exists() {
            std::fs::remove_file(&diff_path).map_err(|e| {
                format!(
                    "{}: cannot remove the stale picture: {e}",
                    diff_path.display()
                )
            })?;
        }
    } else {
        let cols = differences.len().min(2);
        write_panels(&diff_path, &differences, cols).map_err(|e| e.to_string())?;
    }
    let summary = serde_json::json!({
        "run_file": run_file.display().to_string(),
        "model": rig.model.path.display().to_string(),
        "runs": results.len(),
        "wall_time_s": wall,
        "warnings": rig.model.warnings,
        "torque_definition": "mean PID driver torque over the middle 80 % of each constant-speed stroke; CW first (angle decreasing), reported as magnitudes",
    });
    w(
        "summary.json",
        &serde_json::to_string_pretty(&summary).unwrap(),
    )?;
    w("rig.csv", &rig_csv(&results))?;
    note!(
        "steer: {} runs in {wall:.1} s → {}",
        results.len(),
        out.join("rig.csv").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conditions_keep_the_digits_that_tell_them_apart() {
        // 50 and 50.0004 bar are two runs with two time-series files; rig.csv once wrote
        // both as 50.000
        assert_eq!(condition_num(50.0), "50");
        assert_eq!(condition_num(50.0004), "50.0004");
        assert_eq!(condition_num(0.5), "0.5");
        assert_eq!(name_num(50.0004), "50p0004");
        assert_eq!(name_num(125.0), "125");
    }
}

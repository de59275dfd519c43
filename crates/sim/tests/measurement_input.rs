//! Bad measurement input gets a clear error naming the file, line and column (or an explicit,
//! reported masking), never a silent guess.

mod common;

use std::path::Path;

use hydrosteer_sim::measurement::campaign::Campaign;
use hydrosteer_sim::measurement::channel::Channel;
use hydrosteer_sim::measurement::summary_table;
use hydrosteer_sim::measurement::time_series::{Missing, read_from};

fn err(csv: &str, missing: Missing) -> String {
    read_from(csv.as_bytes(), Path::new("runs/a.csv"), missing)
        .unwrap_err()
        .to_string()
}

const HEAD: &str = "time_s,sw_angle_deg,sw_torque_Nm,p_L_bar\n";

#[test]
fn missing_values_are_errors_or_reported_masks() {
    let csv = format!("{HEAD}0,0,0.1,0\n0.01,0.1,,1\n0.02,0.2,0.3,2\n0.03,0.3,0.3,NaN\n");
    let e = err(&csv, Missing::Error);
    assert!(
        e.contains("runs/a.csv")
            && e.contains("line 3, column 3 (`sw_torque_Nm`)")
            && e.contains("missing"),
        "{e}"
    );
    let ts = read_from(csv.as_bytes(), Path::new("runs/a.csv"), Missing::Mask).unwrap();
    assert_eq!(ts.masked.len(), 2);
    assert_eq!(
        (ts.masked[0].line, ts.masked[0].channel),
        (3, Channel::SwTorque)
    );
    assert_eq!(ts.masked[1].line, 5);
    assert!(ts.get(Channel::SwTorque).unwrap()[1].is_nan());
    // the driving angle can never be masked
    let csv = format!("{HEAD}0,0,0.1,0\n0.01,,0.2,1\n0.02,0.2,0.3,2\n");
    let e = err(&csv, Missing::Mask);
    assert!(
        e.contains("line 3, column 2 (`sw_angle_deg`)") && e.contains("cannot be masked"),
        "{e}"
    );
}

/// With the rig motor's set point logged, the set point drives the model and the measured
/// angle is an output like the torque; the set point, like the angle, cannot be masked, and
/// has no noise to state.
#[test]
fn a_set_point_drives_the_model_and_the_angle_becomes_an_output() {
    let head = "time_s,sw_angle_deg,sw_setpoint_deg\n";
    let csv = format!("{head}0,0,0\n0.01,0.09,0.1\n0.02,0.19,0.2\n");
    let ts = read_from(csv.as_bytes(), Path::new("runs/a.csv"), Missing::Error).unwrap();
    assert_eq!(ts.drive(), Channel::SwSetpoint);
    assert_eq!(ts.outputs(), vec![Channel::SwAngle]);
    let csv = format!("{head}0,0,0\n0.01,0.09,\n0.02,0.19,0.2\n");
    let e = err(&csv, Missing::Mask);
    assert!(
        e.contains("line 3, column 3 (`sw_setpoint_deg`)") && e.contains("cannot be masked"),
        "{e}"
    );
    // a set point in radians beside the angle in degrees, and one that moves faster than a
    // rig turns, are named with the line and the column
    let rows: String = (0..50)
        .map(|k| {
            let a = k as f64 * 0.6;
            format!("{},{a},{}\n", k as f64 * 0.01, a.to_radians())
        })
        .collect();
    let e = err(&format!("{head}{rows}"), Missing::Error);
    assert!(
        e.contains("line 51 (t = 0.49 s)")
            && e.contains("`sw_setpoint_deg`")
            && e.contains("in degrees"),
        "{e}"
    );
    let rows: String = (0..50)
        .map(|k| {
            let a = k as f64 * 0.6;
            format!("{},{a},{}\n", k as f64 * 0.002, a * 100.0)
        })
        .collect();
    let e = err(&format!("{head}{rows}"), Missing::Error);
    assert!(
        e.contains("`sw_setpoint_deg` moves") && e.contains("rpm"),
        "{e}"
    );
    // without it the angle drives, as before
    let ts = read_from(
        format!("{HEAD}0,0,0.1,0\n0.01,0.1,0.2,1\n0.02,0.2,0.3,2\n").as_bytes(),
        Path::new("runs/a.csv"),
        Missing::Error,
    )
    .unwrap();
    assert_eq!(ts.drive(), Channel::SwAngle);
    assert!(!ts.outputs().contains(&Channel::SwAngle));

    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("a.csv"),
        format!("{head}0,0,0\n1,1,1\n2,2,2\n3,3,3\n"),
    )
    .unwrap();
    let rig = common::repo().join("sim/campaigns/short_rig.toml");
    let c = dir.path().join("c.toml");
    std::fs::write(
        &c,
        format!(
            "rig = {:?}\n[noise]\nsw_setpoint_deg = \"0.001 deg\"\n[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 bar\"\n",
            rig.to_string_lossy()
        ),
    )
    .unwrap();
    let e = Campaign::load(&c).map(|_| ()).unwrap_err().to_string();
    assert!(
        e.contains("noise.sw_setpoint_deg") && e.contains("set point"),
        "{e}"
    );
}

#[test]
fn unsorted_and_repeated_times_are_errors_with_the_line() {
    let e = err(
        &format!("{HEAD}0,0,0,0\n0.02,0,0,0\n0.01,0,0,0\n"),
        Missing::Error,
    );
    assert!(e.contains("line 4, column 1 (`time_s`): unsorted"), "{e}");
    let e = err(
        &format!("{HEAD}0,0,0,0\n0.01,0,0,0\n0.01,0,0,0\n"),
        Missing::Error,
    );
    assert!(e.contains("line 4, column 1 (`time_s`): repeated"), "{e}");
    let e = err(
        &format!("{HEAD}0,0,0,0\n,0,0,0\n0.02,0,0,0\n"),
        Missing::Mask,
    );
    assert!(e.contains("line 3") && e.contains("missing time"), "{e}");
}

#[test]
fn unknown_channels_and_wrong_units_are_named() {
    let e = err(
        "time_s,sw_angle_deg,wheel_speed_rpm\n0,0,0\n",
        Missing::Error,
    );
    assert!(
        e.contains("line 1, column 3 (`wheel_speed_rpm`): unknown channel"),
        "{e}"
    );
    assert!(e.contains("sw_torque_Nm"), "lists the known channels: {e}");
    let e = err("time_s,sw_angle_deg,p_L_psi\n0,0,0\n", Missing::Error);
    assert!(
        e.contains("column 3 (`p_L_psi`)") && e.contains("`p_L_bar`"),
        "{e}"
    );
    let e = err("time_s,sw_angle_rad\n0,0\n", Missing::Error);
    assert!(e.contains("`sw_angle_deg`"), "{e}");
    let e = err("time_ms,sw_angle_deg\n0,0\n", Missing::Error);
    assert!(e.contains("`time_s`"), "{e}");
    let e = err("time_s,sw_torque_Nm\n0,0\n1,0\n2,0\n", Missing::Error);
    assert!(e.contains("no `sw_angle_deg` column"), "{e}");
    let e = err(&format!("{HEAD}0,0,abc,0\n"), Missing::Error);
    assert!(
        e.contains("line 2, column 3 (`sw_torque_Nm`): `abc` is not a number"),
        "{e}"
    );
    let e = err(&format!("{HEAD}0,0,0\n"), Missing::Error);
    assert!(e.contains("line 2"), "ragged row: {e}");
}

#[test]
fn line_numbers_count_blank_and_comment_lines() {
    // The csv reader's own count skipped blank lines: it said line 3 for the file's line 6.
    let e = err(
        &format!("{HEAD}0,0,0.1,0\n\n\n# pause\n0.01,0.1,x,1\n"),
        Missing::Error,
    );
    assert!(e.contains("line 6, column 3 (`sw_torque_Nm`)"), "{e}");
    // comment lines before the header: the header's own line
    let e = err(
        "# rig 2, 24 December\n# 10 rpm\ntime_s,sw_angle_deg,wheel_speed_rpm\n0,0,1\n",
        Missing::Error,
    );
    assert!(e.contains("line 3, column 3 (`wheel_speed_rpm`)"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1,100,1.3,1\n\n# again\n1,100,1.3,1\n",
    )
    .unwrap();
    let e = summary_table::read(&p, Missing::Error)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 5") && e.contains("repeats line 2"), "{e}");
}

#[test]
fn summary_tables_and_campaign_files_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1,100,1.3,\n",
    )
    .unwrap();
    let e = summary_table::read(&p, Missing::Error)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("t.csv") && e.contains("line 2, column 4 (`torque_ccw_Nm`): missing"),
        "{e}"
    );
    assert_eq!(
        summary_table::read(&p, Missing::Mask).unwrap().masked.len(),
        1
    );
    std::fs::write(
        &p,
        "speed_rad_s,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1,100,1.3,1\n",
    )
    .unwrap();
    let e = summary_table::read(&p, Missing::Error)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`speed_rpm`"), "{e}");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1,100,1.3,1\n1,100,1.3,1\n",
    )
    .unwrap();
    let e = summary_table::read(&p, Missing::Error)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3") && e.contains("repeats line 2"), "{e}");

    // campaign: wrong unit, unknown key, missing setup, a vehicle run without a tractor
    let rig = common::repo().join("sim/campaigns/short_rig.toml");
    std::fs::write(
        dir.path().join("a.csv"),
        "time_s,sw_angle_deg,sw_torque_Nm\n0,0,0\n1,1,1\n2,2,1\n",
    )
    .unwrap();
    let write = |body: &str| {
        let c = dir.path().join("c.toml");
        std::fs::write(&c, format!("rig = {:?}\n{body}", rig.to_string_lossy())).unwrap();
        Campaign::load(&c).map(|_| ()).unwrap_err().to_string()
    };
    let e = write("[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 psi\"\n");
    assert!(e.contains("run[0].relief") && e.contains("psi"), "{e}");
    let e = write("[[run]]\nname = \"a\"\ncsv = \"a.csv\"\n");
    assert!(e.contains("run[0].relief") && e.contains("missing"), "{e}");
    let e =
        write("[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 bar\"\nspeed = \"1 rpm\"\n");
    assert!(e.contains("c.toml") && e.contains("line"), "{e}");
    let e = write(
        "[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nsetup = \"vehicle\"\nvehicle_speed = \"30 km/h\"\n",
    );
    // a vehicle run is supported, but needs the campaign's tractor (tests/measurement_vehicle.rs)
    assert!(
        e.contains("run[0].setup") && e.contains("needs the campaign's tractor"),
        "{e}"
    );
    let e = write(
        "[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 bar\"\noil_temperature = \"45\"\n",
    );
    assert!(e.contains("oil_temperature") && e.contains("unit"), "{e}");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1,100,1.3,1\n",
    )
    .unwrap();
    let e = write("[[summary]]\ntable = \"t.csv\"\n");
    assert!(e.contains("torque_uncertainty"), "{e}");
    let e = write("[noise]\nsw_torque_Nm = \"0.01 bar\"\n");
    assert!(e.contains("noise.sw_torque_Nm"), "{e}");
    let e = write("");
    assert!(e.contains("no [[run]]"), "{e}");

    // names become output file names: they must stay inside the output folder
    for (name, why) in [
        ("../../escaped", "path separator"),
        ("", "is empty"),
        (".hidden", "starts with a dot"),
        ("a..b", "`..`"),
    ] {
        let e = write(&format!(
            "[[run]]\nname = {name:?}\ncsv = \"a.csv\"\nrelief = \"100 bar\"\n"
        ));
        assert!(e.contains("run[0].name") && e.contains(why), "{name}: {e}");
    }
    // a stated noise of zero would divide every residual by it
    let e = write(
        "[noise]\nsw_torque_Nm = \"0 N·m\"\n[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 bar\"\n",
    );
    assert!(
        e.contains("noise.sw_torque_Nm") && e.contains("above zero"),
        "{e}"
    );
    // summary rows the rig cannot run (short_rig: 90° strokes, 0.05 s blend)
    for (row, expected) in [
        (
            "400,100",
            "speed_rpm 400: a 90° stroke of the rig takes 0.037 s",
        ),
        (
            "50,100000",
            "relief_bar 100000 is outside the rig's 1–400 bar",
        ),
        (
            "0.001,100",
            "speed_rpm 0.001 is outside the rig's 0.010–477 rpm",
        ),
    ] {
        std::fs::write(
            &p,
            format!("speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n{row},1.3,1\n"),
        )
        .unwrap();
        let e = write("[[summary]]\ntable = \"t.csv\"\ntorque_uncertainty = \"0.01 N·m\"\n");
        assert!(
            e.contains("t.csv") && e.contains("line 2") && e.contains(expected),
            "{e}"
        );
    }
}

/// A time series must hold something to compare, and its angle must move like a steering
/// wheel on a rig.
#[test]
fn nothing_to_compare_and_implausible_time_bases_are_errors() {
    let e = err(
        "time_s,sw_angle_deg\n0,0\n0.01,0.1\n0.02,0.2\n",
        Missing::Error,
    );
    assert!(
        e.contains("runs/a.csv") && e.contains("no measured channel besides"),
        "{e}"
    );
    let e = err(
        &format!("{HEAD}0,0,,0\n0.01,0.1,,1\n0.02,0.2,,2\n"),
        Missing::Mask,
    );
    assert!(
        e.contains("column `sw_torque_Nm`: every value is missing"),
        "{e}"
    );
    // a 90° stroke at 10 rpm (60 °/s) sampled at 500 Hz, in seconds, then with the times
    // divided by 1000 (90° within 1.5 ms)
    let rows = |scale: f64| -> String {
        (0..=750)
            .map(|k| format!("{},{},1,0\n", k as f64 * 0.002 * scale, k as f64 * 0.12))
            .collect()
    };
    read_from(
        format!("{HEAD}{}", rows(1.0)).as_bytes(),
        Path::new("runs/a.csv"),
        Missing::Error,
    )
    .unwrap();
    let e = err(&format!("{HEAD}{}", rows(1e-3)), Missing::Error);
    assert!(
        e.contains("moves 90.000° within 0.005 s, at least 3000 rpm")
            && e.contains("are the times in seconds"),
        "{e}"
    );
}

#[test]
fn a_relief_the_models_supply_cannot_reach_is_an_error_before_any_run() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let c = Campaign::load(&repo.join("sim/campaigns/table2.toml")).unwrap();
    let mut model =
        hydrosteer_sim::model::Model::load(&repo.join("sim/models/baseline.toml")).unwrap();
    assert!(c.check_model(&model).is_ok());
    // Table 2 at 100 bar on a supply capped at 90 bar: the rig reliefs never open, and the
    // means would have been of a 90 bar run under the 100 bar row's name
    model.supply.relief.cracking = 90e5;
    let started = std::time::Instant::now();
    for e in [
        c.check_model(&model).unwrap_err().to_string(),
        hydrosteer_sim::measurement::compare::compare(&c, &model)
            .err()
            .unwrap()
            .to_string(),
    ] {
        assert!(
            e.contains("table2.toml")
                && e.contains("row 1")
                && e.contains("100 bar")
                && e.contains("max_pressure (90 bar"),
            "{e}"
        );
    }
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "refused before any run"
    );
}

/// A summary's uncertainty may be a share of each mean ("% of reading"): each row is then
/// weighted by its own torque; a share beyond 50 % or of a zero mean is an error.
#[test]
fn a_relative_torque_uncertainty_weights_each_row_by_its_mean() {
    use hydrosteer_sim::measurement::campaign::TorqueUncertainty;
    use hydrosteer_sim::measurement::residuals::Evaluator;
    let dir = tempfile::tempdir().unwrap();
    let rig = common::repo().join("sim/campaigns/short_rig.toml");
    let table = |rows: &str| {
        std::fs::write(
            dir.path().join("t.csv"),
            format!("speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n{rows}"),
        )
        .unwrap();
    };
    let load = |uncertainty: &str| {
        let c = dir.path().join("c.toml");
        std::fs::write(
            &c,
            format!(
                "rig = {:?}\n[[summary]]\ntable = \"t.csv\"\ntorque_uncertainty = {uncertainty:?}\n",
                rig.to_string_lossy()
            ),
        )
        .unwrap();
        Campaign::load(&c)
    };
    table("10,100,1.5,0.75\n");
    let c = load("2 %").unwrap();
    assert_eq!(
        c.summaries[0].torque_uncertainty,
        TorqueUncertainty::Relative(0.02)
    );
    let ev = Evaluator::new(&c, None, 300);
    // 2 % of 1.5 and of 0.75 N·m, in the residual's order (clockwise first, signed)
    let sigmas: Vec<(f64, f64)> = ev.labels.iter().map(|l| (l.measured, l.sigma)).collect();
    assert_eq!(sigmas.len(), 2);
    for ((measured, sigma), expected) in sigmas.iter().zip([0.03, 0.015]) {
        assert!((sigma - expected).abs() < 1e-15, "{measured}: σ {sigma}");
    }
    assert_eq!(
        load("0.02 N·m").unwrap().summaries[0].torque_uncertainty,
        TorqueUncertainty::Absolute(0.02)
    );
    let e = load("60 %").unwrap_err().to_string();
    assert!(
        e.contains("summary[0].torque_uncertainty") && e.contains("out of bounds"),
        "{e}"
    );
    table("10,100,1.5,0\n");
    let e = load("1 %").unwrap_err().to_string();
    assert!(
        e.contains("summary[0].torque_uncertainty") && e.contains("line 2") && e.contains("N·m"),
        "{e}"
    );
    // the same row with an absolute uncertainty is fine
    assert!(load("0.01 N·m").is_ok());
}

/// A summary's fit criterion is the sum of squares unless "worst row" is asked; anything else
/// is an error that names the key and the two choices.
#[test]
fn a_summary_criterion_is_read_or_refused_by_name() {
    use hydrosteer_sim::measurement::campaign::RowCriterion;
    let dir = tempfile::tempdir().unwrap();
    let rig = common::repo().join("sim/campaigns/short_rig.toml");
    std::fs::write(
        dir.path().join("t.csv"),
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n10,100,1.5,0.75\n",
    )
    .unwrap();
    let load = |criterion: &str| {
        let c = dir.path().join("c.toml");
        std::fs::write(
            &c,
            format!(
                "rig = {:?}\n[[summary]]\ntable = \"t.csv\"\ntorque_uncertainty = \"1 %\"\n{criterion}",
                rig.to_string_lossy()
            ),
        )
        .unwrap();
        Campaign::load(&c)
    };
    let criterion = |text: &str| load(text).unwrap().summaries[0].criterion;
    assert_eq!(criterion(""), RowCriterion::SumOfSquares);
    assert_eq!(
        criterion("criterion = \"sum of squares\"\n"),
        RowCriterion::SumOfSquares
    );
    assert_eq!(
        criterion("criterion = \"worst row\"\n"),
        RowCriterion::WorstRow
    );
    let e = load("criterion = \"minimax\"\n").unwrap_err().to_string();
    assert!(
        e.contains("summary[0].criterion")
            && e.contains("minimax")
            && e.contains("sum of squares")
            && e.contains("worst row"),
        "{e}"
    );
}

/// A solver failure in a campaign names the run (its CSV, or the summary table's line and
/// condition) and the trial model's free parameters, besides the time and the state: a fit's
/// trial values are in no file, and the time alone does not say which of the runs failed.
#[test]
fn a_solver_failure_names_the_run_and_the_trial() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let model = hydrosteer_sim::model::Model::load(&repo.join("sim/models/baseline.toml")).unwrap();
    for (campaign, names) in [
        (
            "sim/campaigns/table2.toml",
            ["table2.csv line ", " rpm, 100 bar, model with "],
        ),
        (
            "sim/campaigns/synthetic/campaign.toml",
            ["run \"", ".csv, model with "],
        ),
    ] {
        let mut c = Campaign::load(&repo.join(campaign)).unwrap();
        // too few steps for any run: every one fails, and the first failure is reported
        c.rig.solver.max_steps = 20;
        let e = hydrosteer_sim::measurement::compare::compare(&c, &model)
            .err()
            .unwrap()
            .to_string();
        assert!(
            e.contains("solver failed at t = ")
                && names.iter().all(|n| e.contains(n))
                && e.contains(&format!(
                    "column_friction.coulomb = {:.6} N·m, column_friction.viscous = {:.6} N·m·s/rad",
                    model.column_friction.coulomb, model.column_friction.viscous
                ))
                && e.contains("state: "),
            "{campaign}: {e}"
        );
    }
}

#[test]
fn a_summary_table_whose_every_torque_is_masked_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("all_masked.csv");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n10,100,,\n20,100,NaN,\n",
    )
    .unwrap();
    let e = summary_table::read(&p, Missing::Mask)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("all_masked.csv") && e.contains("no torque is left to compare"),
        "{e}"
    );
    // one torque left is enough
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n10,100,,\n20,100,NaN,1.2\n",
    )
    .unwrap();
    assert_eq!(
        summary_table::read(&p, Missing::Mask).unwrap().masked.len(),
        3
    );
}

#[test]
fn other_separators_trailing_commas_and_whitespace_lines() {
    for (sep, what) in [(";", "a semicolon"), ("\t", "a tab")] {
        let csv = format!("time_s{sep}sw_angle_deg{sep}sw_torque_Nm\n0{sep}0{sep}0.1\n");
        let e = err(&csv, Missing::Error);
        assert!(
            e.contains("runs/a.csv")
                && e.contains(&format!("separated by {what}"))
                && e.contains("the separator must be a comma"),
            "{e}"
        );
    }
    // a spreadsheet export's trailing comma on every line, and lines of only blanks
    let csv =
        "time_s,sw_angle_deg,sw_torque_Nm,\n0,0,0.1,\n  \t\n0.01,0.1,0.2,\n \n0.02,0.2,0.3,\n";
    let ts = read_from(csv.as_bytes(), Path::new("runs/a.csv"), Missing::Error).unwrap();
    assert_eq!(ts.time.len(), 3);
    assert_eq!(ts.outputs(), vec![Channel::SwTorque]);
    // rows a spreadsheet saved without cells (`,,,`, often many at the end of an export) are
    // skipped like blank lines, and a later error still names the editor's line
    let csv =
        "time_s,sw_angle_deg,sw_torque_Nm\n0,0,0.1\n,,\n0.01,0.1,0.2\n, ,\t\n0.02,0.2,0.3\n,,\n,,";
    let ts = read_from(csv.as_bytes(), Path::new("runs/a.csv"), Missing::Error).unwrap();
    assert_eq!(ts.time.len(), 3);
    let e = err(
        "time_s,sw_angle_deg,sw_torque_Nm\n0,0,0.1\n,,\n,,\n0.01,0.1,x\n0.02,0.2,0.3\n",
        Missing::Error,
    );
    assert!(e.contains("line 5, column 3"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.csv");
    std::fs::write(
        &p,
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n10,100,1.3,1.2\n,,,\n,,,\n",
    )
    .unwrap();
    let table = summary_table::read(&p, Missing::Error).unwrap();
    assert_eq!(table.rows.len(), 1);
    // but a value under the empty header cell is named
    let csv = "time_s,sw_angle_deg,sw_torque_Nm,\n0,0,0.1,\n0.01,0.1,0.2,7\n0.02,0.2,0.3,\n";
    let e = err(csv, Missing::Error);
    assert!(
        e.contains("line 3, column 4") && e.contains("empty header cell"),
        "{e}"
    );
    // an empty header cell elsewhere has no name
    let e = err("time_s,,sw_angle_deg\n0,0,0\n", Missing::Error);
    assert!(e.contains("column 2: the column has no name"), "{e}");
}

#[test]
fn numbers_in_messages_are_written_as_people_write_them() {
    use hydrosteer_sim::units::{Kind, Quantity, si_in};
    let e = si_in(
        &Quantity::Text("-5 rpm".into()),
        Kind::AngularSpeed,
        Path::new("c.toml"),
        "run[0].engine_speed",
        0.0,
        4000.0 * std::f64::consts::TAU / 60.0,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("out of bounds [0, 418.879]"), "{e}");
    // a summary speed of 1000 rpm is 1000 rpm in the message, not 999.9999999999999
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("t.csv"),
        "speed_rpm,relief_bar,torque_cw_Nm,torque_ccw_Nm\n1000,100,1.3,1.2\n",
    )
    .unwrap();
    let c = dir.path().join("c.toml");
    std::fs::write(
        &c,
        format!(
            "rig = {:?}\n[[summary]]\ntable = \"t.csv\"\n",
            common::repo()
                .join("sim/campaigns/short_rig.toml")
                .to_string_lossy()
        ),
    )
    .unwrap();
    let e = Campaign::load(&c).unwrap_err().to_string();
    assert!(e.contains("speed_rpm 1000 is outside"), "{e}");
}

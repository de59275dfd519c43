//! `steer compare | diagnose | fit` end to end on the shipped Table 2 campaign (short-stroke
//! rig copy, to stay quick), and bad input: one message, non-zero exit, no partial output.

mod common;

use std::path::{Path, PathBuf};

use common::{repo, steer};

/// The Table 2 campaign on the short-stroke rig, in a temp dir.
fn table2_campaign(dir: &Path) -> PathBuf {
    std::fs::copy(
        repo().join("sim/campaigns/table2.csv"),
        dir.join("table2.csv"),
    )
    .unwrap();
    let c = dir.join("c.toml");
    std::fs::write(
        &c,
        format!(
            "rig = {:?}\n[[summary]]\ntable = \"table2.csv\"\ntorque_uncertainty = \"0.01 N·m\"\n",
            repo()
                .join("sim/campaigns/short_rig.toml")
                .to_string_lossy()
        ),
    )
    .unwrap();
    c
}

/// `steer fit CAMPAIGN --model MODEL --with spring_asymmetry --out OUT`.
fn fit_spring_asymmetry(campaign: &Path, model: &Path, out: &Path) -> std::process::Output {
    steer(&[
        "fit",
        campaign.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--with",
        "spring_asymmetry",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn compare_and_fit_on_table2_write_their_outputs() {
    if !repo().join("areas/rotary_valve.csv").is_file() {
        panic!("areas/ tables missing: generate them with flowareas (README)");
    }
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let model = repo().join("sim/models/baseline.toml");
    let out = dir.path().join("cmp");
    let o = steer(&[
        "compare",
        c.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("depends on direction"), "{err}");
    for f in ["errors.csv", "summary.json", "summary_rows.csv"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // the summary table is recorded as simulated on the campaign's rig
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let table = &summary["measurement"]["runs"][0];
    assert_eq!(table["summary"], "table2", "{table}");
    assert_eq!(table["rows"], 4, "{table}");
    assert_eq!(table["simulated_as"]["setup"], "rig", "{table}");
    assert!(
        table["simulated_as"]["rig"]
            .as_str()
            .unwrap()
            .ends_with("short_rig.toml"),
        "{table}"
    );
    let out = dir.path().join("fit");
    let o = fit_spring_asymmetry(&c, &model, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // every fitted parameter is reported with its uncertainty or why it has none, never NaN
    let reported: Vec<&str> = err.lines().filter(|l| l.contains(" = ")).collect();
    assert!(!reported.is_empty(), "{err}");
    for l in reported {
        assert!(!l.contains("NaN"), "{l}");
        assert!(l.contains(" ± ") || l.contains("uncertainty"), "{l}");
    }
    // the written model loads (the command reads it back) and has the effect
    let text = std::fs::read_to_string(out.join("model.toml")).unwrap();
    assert!(text.contains("[effects.spring_asymmetry]"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert!(
        json["criteria"]["after"]["weighted_rss"].as_f64().unwrap()
            < json["criteria"]["before"]["weighted_rss"].as_f64().unwrap()
    );
    assert_eq!(json["runs"][0]["simulated_as"]["setup"], "rig", "{json}");
    // the table's criterion (the default here) and its largest row error, which falls
    let table = &json["summaries"][0];
    assert_eq!(table["criterion"], "sum of squares", "{table}");
    let worst = |k: &str| table[k].as_f64().unwrap();
    assert!(
        worst("worst_row_error_after_percent") < worst("worst_row_error_before_percent"),
        "{table}"
    );
    assert!(
        err.contains(
            "table2: fitted for its sum of squared weighted errors; largest relative error of a mean"
        ),
        "{err}"
    );
}

/// The same Table 2 fit on the short-stroke rig with the rows weighed by 1 % of each mean,
/// for the sum of squares and then for the worst row: the second's largest relative error
/// is no larger (with relative σ the largest weighted error is the largest relative one).
#[test]
fn fit_for_the_worst_row_leaves_no_larger_a_worst_row() {
    if !repo().join("areas/rotary_valve.csv").is_file() {
        panic!("areas/ tables missing: generate them with flowareas (README)");
    }
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let text = std::fs::read_to_string(&c)
        .unwrap()
        .replace("\"0.01 N·m\"", "\"1 %\"");
    let model = repo().join("sim/models/baseline.toml");
    let worst = |criterion: &str| {
        let file = dir
            .path()
            .join(format!("{}.toml", criterion.replace(' ', "_")));
        std::fs::write(&file, format!("{text}criterion = {criterion:?}\n")).unwrap();
        let out = dir.path().join(criterion.replace(' ', "_"));
        let o = fit_spring_asymmetry(&file, &model, &out);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
        let table = json["summaries"][0].clone();
        assert_eq!(table["criterion"], criterion, "{table}");
        (
            table["worst_row_error_after_percent"].as_f64().unwrap(),
            err,
        )
    };
    let (squares, _) = worst("sum of squares");
    let (rows, err) = worst("worst row");
    println!("largest relative error: sum of squares {squares:.3} %, worst row {rows:.3} %");
    assert!(rows <= squares, "{rows} against {squares}");
    assert!(
        err.contains("fitted for its largest weighted error (norm 16)"),
        "{err}"
    );
}

#[test]
fn bad_input_is_one_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("a.csv");
    std::fs::write(
        &csv,
        "time_s,sw_angle_deg,sw_torque_Nm\n0,0,0\n0.2,1,0\n0.1,2,0\n",
    )
    .unwrap();
    let c = dir.path().join("c.toml");
    std::fs::write(
        &c,
        format!(
            "rig = {:?}\n[[run]]\nname = \"a\"\ncsv = \"a.csv\"\nrelief = \"100 bar\"\n",
            repo()
                .join("sim/campaigns/short_rig.toml")
                .to_string_lossy()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    for cmd in ["compare", "diagnose"] {
        let o = steer(&[
            cmd,
            c.to_str().unwrap(),
            "--model",
            repo().join("sim/models/baseline.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success());
        assert!(
            err.contains("a.csv") && err.contains("line 4") && err.contains("unsorted"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out.exists());
    }
    let o = steer(&[
        "fit",
        c.to_str().unwrap(),
        "--model",
        "x.toml",
        "--with",
        "no_such_effect",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
}

#[test]
fn diagnose_on_table2_names_spring_asymmetry_and_writes_its_outputs() {
    if !repo().join("areas/rotary_valve.csv").is_file() {
        panic!("areas/ tables missing: generate them with flowareas (README)");
    }
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let model = repo().join("sim/models/baseline.toml");
    let args = |out: &Path, orbit: &str| -> Vec<String> {
        [
            "diagnose",
            c.to_str().unwrap(),
            "--model",
            model.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--search-orbit",
            orbit,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    // an unknown orbit model: one message, non-zero exit, nothing written
    let bad = dir.path().join("bad");
    let a = args(&bad, "chamber");
    let o = steer(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--search-orbit") && err.contains("as-model"),
        "{err}"
    );
    assert!(!bad.exists());
    let out = dir.path().join("diag");
    let a = args(&out, "mean-value");
    let o = steer(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    for f in ["diagnosis.json", "candidates.csv", "model.toml"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    assert_eq!(json["search_orbit_model"], "mean-value");
    assert_eq!(json["named"][0], "spring_asymmetry", "{err}");
    // Mean torques over constant-speed strokes: a backlash acts only where the motion
    // reverses, so these runs cannot show it at any width; a spring asymmetry's
    // direction-dependent step is nothing the baseline's frictions can make
    let sep = |effect: &str| -> serde_json::Value {
        json["separability"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["effect"] == effect)
            .unwrap_or_else(|| panic!("{effect} not in {}", json["separability"]))
            .clone()
    };
    assert_eq!(
        sep("backlash")["hard_to_detect"],
        true,
        "{}",
        json["separability"]
    );
    assert!(
        sep("spring_asymmetry")["absorbed_by_baseline"]
            .as_f64()
            .unwrap()
            < 0.1,
        "{}",
        json["separability"]
    );
    assert_eq!(sep("spring_asymmetry")["hard_to_detect"], false);
    assert!(err.contains("these runs cannot show backlash"), "{err}");
    // the decisions are on the model as given: its χ²/n after the named effect is reported
    let after = json["chi2_per_n"]["with_named_effects"].as_f64().unwrap();
    let before = json["chi2_per_n"]["after_baseline_fit"].as_f64().unwrap();
    assert!(after < 0.5 * before, "χ²/n {before} → {after}");
}

#[test]
fn with_takes_a_comma_separated_list() {
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let out = dir.path().join("out");
    // the second name is wrong: the error names it alone, so the list was split
    let o = steer(&[
        "fit",
        c.to_str().unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--with",
        "spring_asymmetry,no_such_effect",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("unknown effect `no_such_effect`"), "{err}");
    assert!(!out.exists());
}

#[test]
fn too_few_max_points_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let out = dir.path().join("out");
    for (cmd, extra) in [("diagnose", None), ("fit", Some("leakage"))] {
        for n in ["0", "19"] {
            let mut args = vec![
                cmd,
                c.to_str().unwrap(),
                "--model",
                "m.toml",
                "--max-points",
                n,
                "--out",
                out.to_str().unwrap(),
            ];
            if let Some(e) = extra {
                args.extend(["--with", e]);
            }
            let o = steer(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{cmd} --max-points {n}");
            assert!(err.contains("give at least 20"), "{err}");
            assert!(!out.exists());
        }
    }
}

#[test]
fn compare_on_the_shipped_road_campaign_finds_the_direction_dependent_torque() {
    if !repo().join("areas/rotary_valve.csv").is_file() {
        panic!("areas/ tables missing: generate them with flowareas (README)");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("road");
    let o = steer(&[
        "compare",
        repo()
            .join("sim/campaigns/road/campaign.toml")
            .to_str()
            .unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // the hidden spring asymmetry: the symmetric unit's torque is off by direction
    assert!(
        err.contains("sw_torque_Nm: the error depends on direction"),
        "{err}"
    );
    for f in [
        "errors.csv",
        "summary.json",
        "runs/sine_30kmh.csv",
        "plots/sine_30kmh_wheel_angle_deg.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let errors = std::fs::read_to_string(out.join("errors.csv")).unwrap();
    assert!(errors.contains("vehicle speed,30 km/h"), "{errors}");
    // the summary says what the run was simulated as, in the campaign file's units
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let run = &summary["measurement"]["runs"][0];
    assert_eq!(run["run"], "sine_30kmh", "{run}");
    assert_eq!(run["samples"], 2101, "{run}");
    let setup = &run["simulated_as"];
    assert_eq!(setup["setup"], "vehicle", "{setup}");
    assert_eq!(setup["vehicle_speed_km_h"], 30.0, "{setup}");
    assert_eq!(setup["engine_speed_rpm"], 2000.0, "{setup}");
    assert!(
        setup["tractor"].as_str().unwrap().ends_with("tractor.toml"),
        "{setup}"
    );
    // the run measures the road-wheel angle: nothing is assumed about its start
    assert_eq!(summary["measurement"]["warnings"], serde_json::json!([]));
    assert!(!err.contains("warning"), "{err}");
}

/// `steer compare CAMPAIGN --model baseline --out OUT`.
fn compare_baseline(campaign: &Path, out: &Path) -> std::process::Output {
    steer(&[
        "compare",
        campaign.to_str().unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_pressure_error_is_read_as_a_magnitude_and_no_split_rests_on_noise() {
    let dir = tempfile::tempdir().unwrap();
    let o = compare_baseline(
        &repo().join("sim/campaigns/synthetic/campaign.toml"),
        &dir.path().join("syn"),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // clockwise the model's p_R is above the measured one (133.5 vs 129.7 bar): too large, not
    // too small, and anticlockwise the bias is within the noise: no split is claimed
    assert!(
        !err.contains("p_R_bar: the error depends on direction"),
        "{err}"
    );
    assert!(
        err.contains(
            "p_R_bar: the error is larger clockwise: the model's magnitude is too large by"
        ),
        "{err}"
    );
    assert!(
        err.contains("anticlockwise it is within the noise"),
        "{err}"
    );
}

/// The shipped campaign that logs the rig motor's set point (hidden pressure friction, seed 7):
/// `diagnose` names pressure friction alone, and `compare` reports the measured angle as an
/// output, since the set point drives the model.
#[test]
fn on_the_set_point_campaign_the_angle_is_compared_and_pressure_friction_named_alone() {
    let dir = tempfile::tempdir().unwrap();
    let campaign = repo().join("sim/campaigns/setpoint/campaign.toml");
    let out = dir.path().join("cmp");
    let o = compare_baseline(&campaign, &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for run in json["measurement"]["runs"].as_array().unwrap() {
        let channels = run["channels"].as_array().unwrap();
        assert!(channels.contains(&"sw_angle_deg".into()), "{run}");
        assert!(!channels.contains(&"sw_setpoint_deg".into()), "{run}");
        assert_eq!(run["driven_by"], "sw_setpoint_deg", "{run}");
    }
    assert!(
        err.contains("[driver] gains"),
        "warns of the rig loop: {err}"
    );
    let out = dir.path().join("diag");
    let o = steer(&[
        "diagnose",
        campaign.to_str().unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    assert_eq!(
        json["named"],
        serde_json::json!(["pressure_friction"]),
        "{err}"
    );
}

#[test]
fn a_reused_out_keeps_no_earlier_runs_or_plots() {
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let out = dir.path().join("x");
    // an earlier campaign's report, and files of other kinds that must stay
    for f in ["runs", "plots"] {
        std::fs::create_dir_all(out.join(f)).unwrap();
    }
    for f in [
        "runs/r50bar_10rpm.csv",
        "plots/r50bar_10rpm_sw_torque_Nm.svg",
        "plots/notes.txt",
        "runs/keep.svg",
        "mine.csv",
    ] {
        std::fs::write(out.join(f), "old").unwrap();
    }
    let o = compare_baseline(&c, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("runs/r50bar_10rpm.csv").exists());
    assert!(!out.join("plots/r50bar_10rpm_sw_torque_Nm.svg").exists());
    for f in ["plots/notes.txt", "runs/keep.svg", "mine.csv", "errors.csv"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn calibrate_refuses_a_travel_other_than_one_revolution() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(repo().join("sim/rig/table1.toml")).unwrap();
    let model = repo().join("sim/models/baseline.toml");
    let text = text
        .replace("travel = \"360 deg\"", "travel = \"90 deg\"")
        .replace(
            "model = \"../models/baseline.toml\"",
            &format!("model = {:?}", model.to_string_lossy()),
        );
    let rig = dir.path().join("quarter.toml");
    std::fs::write(&rig, text).unwrap();
    let out = dir.path().join("cal");
    let o = steer(&[
        "calibrate",
        rig.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("quarter.toml: key `travel`: 90 deg") && err.contains("one revolution"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn search_orbit_help_and_error_list_the_same_values_and_one_default() {
    let help = steer(&["diagnose", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let o = steer(&[
        "diagnose",
        c.to_str().unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--out",
        dir.path().join("d").to_str().unwrap(),
        "--search-orbit",
        "foo",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    let values = "[possible values: mean-value, chambers, as-model]";
    assert!(err.contains("'foo'") && err.contains(values), "{err}");
    assert!(!err.contains("default"), "{err}");
    assert!(help.contains("[default: mean-value]"), "{help}");
    assert!(help.contains(values), "{help}");
    assert!(!dir.path().join("d").exists());
}

#[test]
fn with_refuses_a_repeated_effect() {
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let out = dir.path().join("out");
    let o = steer(&[
        "fit",
        c.to_str().unwrap(),
        "--model",
        repo().join("sim/models/baseline.toml").to_str().unwrap(),
        "--with",
        "spring_asymmetry,spring_asymmetry",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("effect `spring_asymmetry` is named twice"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn input_errors_name_the_file_and_key_and_are_not_called_calibration() {
    let dir = tempfile::tempdir().unwrap();
    let c = table2_campaign(dir.path());
    let model = repo().join("sim/models/baseline.toml");
    let text = std::fs::read_to_string(&c).unwrap();
    let out = dir.path().join("out");
    let run = |args: Vec<String>| {
        let o = steer(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!o.status.success());
        assert!(!out.exists());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let base = |cmd: &str, campaign: &Path| -> Vec<String> {
        vec![
            cmd.into(),
            campaign.to_string_lossy().into_owned(),
            "--model".into(),
            model.to_string_lossy().into_owned(),
            "--out".into(),
            out.to_string_lossy().into_owned(),
        ]
    };
    let with = |mut v: Vec<String>, effect: &str| {
        v.extend(["--with".to_string(), effect.to_string()]);
        v
    };
    // every item held out
    let held = dir.path().join("held.toml");
    std::fs::write(&held, format!("{text}held_out = true\n")).unwrap();
    for args in [
        with(base("fit", &held), "spring_asymmetry"),
        base("diagnose", &held),
    ] {
        let err = run(args);
        assert!(
            err.contains("held.toml: key `held_out`") && err.contains("held out"),
            "{err}"
        );
        assert!(!err.contains("calibration:"), "{err}");
    }
    // a misspelt effect is no calibration failure
    let err = run(with(base("fit", &c), "spring_asymetry"));
    assert!(err.contains("--with spring_asymetry"), "{err}");
    assert!(!err.contains("calibration:"), "{err}");
    // a misspelt noise channel gets the list of channels
    let noise = dir.path().join("noise.toml");
    std::fs::write(
        &noise,
        text.replacen(
            "[[summary]]",
            "[noise]\nsw_torq_Nm = \"0.01 N·m\"\n[[summary]]",
            1,
        ),
    )
    .unwrap();
    let err = run(base("compare", &noise));
    assert!(
        err.contains("key `noise.sw_torq_Nm`")
            && err.contains("not a channel name")
            && err.contains("sw_torque_Nm, valve_angle_deg"),
        "{err}"
    );
    // a rig file without a Table 2 speed names the file and `speeds`
    let rig_text = std::fs::read_to_string(repo().join("sim/rig/table1.toml"))
        .unwrap()
        .replace(
            "speeds = [\"1 rpm\", \"10 rpm\", \"20 rpm\", \"50 rpm\"]",
            "speeds = [\"10 rpm\", \"20 rpm\", \"50 rpm\"]",
        )
        .replace(
            "model = \"../models/baseline.toml\"",
            &format!("model = {:?}", model.to_string_lossy()),
        );
    let rig = dir.path().join("no1rpm.toml");
    std::fs::write(&rig, rig_text).unwrap();
    let err = run(vec![
        "calibrate".into(),
        rig.to_string_lossy().into_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
    ]);
    assert!(
        err.contains("no1rpm.toml: key `speeds`: no 1 rpm run"),
        "{err}"
    );
    assert!(!err.contains("calibration:"), "{err}");
}

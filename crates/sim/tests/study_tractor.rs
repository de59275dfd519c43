//! The paper's studies on the tractor, end to end: every variant of every shipped sweep
//! (sim/sweeps/*.toml, paper Figs. 13-18 and the geometry study) is run once, through one
//! shared cache, and each sensitivity statement of physics.md section 3 is an assertion on
//! their metrics. A geometry-level slot move is compared with the table-level translation,
//! and a parameter-file edit is followed through to a regenerated table.
//!
//! Statements this model does not reproduce are kept as assertions of the paper's claim in
//! `#[ignore]`d tests (run them with `--ignored`); docs/studies.md gives the measured values.

mod study_common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use hydrosteer_sim::study::compare::table_diff;
use hydrosteer_sim::study::freshness::{ensure_tables_fresh, ensure_tables_fresh_report};
use hydrosteer_sim::study::materialise::{Base, valve_table_of_run};
use hydrosteer_sim::study::metrics::StudyMetrics;
use hydrosteer_sim::study::record::RunRecord;
use hydrosteer_sim::study::runner::{Outcome, run_one};
use hydrosteer_sim::study::simulate::simulate_tractor;
use hydrosteer_sim::study::sweep_file::{Change, OpKind, SweepFile, Variant, parse_target};
use hydrosteer_sim::study::valve_csv::ValveCsv;
use rayon::prelude::*;
use study_common::repo;

struct Studies {
    _cache: tempfile::TempDir,
    /// sweep stem → outcomes in variant order.
    runs: BTreeMap<String, Vec<Outcome>>,
    /// The table-level twin of the geometry study's first variant.
    lt_table_shift: Outcome,
}

fn studies() -> &'static Studies {
    static S: OnceLock<Studies> = OnceLock::new();
    S.get_or_init(|| {
        let cache = tempfile::tempdir().unwrap();
        let dir = repo().join("sim/sweeps");
        let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
            .collect();
        files.sort();
        let mut jobs: Vec<(String, Base, Variant)> = Vec::new();
        let mut sweeps = Vec::new();
        for f in &files {
            let s = SweepFile::load(f).unwrap_or_else(|e| panic!("{e}"));
            let stem = f.file_stem().unwrap().to_string_lossy().to_string();
            for v in s.variants() {
                let base = Base::load(&s.tractor, &s.manoeuvre, s.geometry.as_deref()).unwrap();
                jobs.push((stem.clone(), base, v));
            }
            sweeps.push(s);
        }
        // The table-level twin: L-T by −0.5°, R-T by +0.5° (slot D moved +0.5° on the spool).
        let geo = sweeps.iter().find(|s| s.geometry.is_some()).unwrap();
        let twin = Variant {
            index: 99,
            id: "twin".into(),
            name: "L-T shift = -0.5 deg".into(),
            labels: vec![],
            changes: vec![
                Change { target: parse_target("table.L-T.shift").unwrap(), op: OpKind::Set, value: toml::Value::String("-0.5 deg".into()) },
                Change { target: parse_target("table.R-T.shift").unwrap(), op: OpKind::Set, value: toml::Value::String("0.5 deg".into()) },
            ],
        };
        jobs.push((
            "twin".into(),
            Base::load(&geo.tractor, &geo.manoeuvre, None).unwrap(),
            twin,
        ));
        let t0 = std::time::Instant::now();
        let outs: Vec<(String, Outcome)> = jobs
            .par_iter()
            .with_max_len(1)
            .map(|(stem, base, v)| {
                let o = run_one(base, v, cache.path(), &simulate_tractor)
                    .unwrap_or_else(|e| panic!("{stem} {}: {e}", v.name));
                (stem.clone(), o)
            })
            .collect();
        eprintln!("{} runs in {:.2} s", outs.len(), t0.elapsed().as_secs_f64());
        let mut runs: BTreeMap<String, Vec<Outcome>> = BTreeMap::new();
        let mut twin = None;
        for (stem, o) in outs {
            if stem == "twin" {
                twin = Some(o);
            } else {
                runs.entry(stem).or_default().push(o);
            }
        }
        for (stem, os) in &runs {
            for o in os {
                let m = &o.record.metrics;
                eprintln!(
                    "{stem:<28} {:<34} peak {:.4} N·m, area {:.4} J, step {:.4} N·m, sign change {:.3}° ({:.3}° travel, {:.4} N·m/°), fall {:.4} N·m, return {:.4} N·m",
                    o.record.name, m.peak_torque_Nm, m.loop_area_J_per_cycle, m.reversal_step_Nm,
                    m.sign_change_angle_deg, m.sign_change_travel_deg, m.sign_change_slope_Nm_per_deg,
                    m.fall_from_peak_Nm, m.return_drive_torque_Nm
                );
            }
        }
        Studies { _cache: cache, runs, lt_table_shift: twin.unwrap() }
    })
}

fn sweep(stem: &str) -> Vec<&StudyMetrics> {
    studies().runs[stem]
        .iter()
        .map(|o| &o.record.metrics)
        .collect()
}

/// Baseline and variants ordered by their parameter value (baseline = 1 or 0 inserted).
fn ordered<'a>(m: &[&'a StudyMetrics], order: &[usize]) -> Vec<&'a StudyMetrics> {
    order.iter().map(|&i| m[i]).collect()
}

fn increasing(v: &[f64]) -> bool {
    v.windows(2).all(|w| w[1] > w[0])
}

#[test]
fn softer_spring_lower_torque() {
    // fig13: scale 0.5 (v001), 0.75 (v002), 1 (baseline), 1.5 (v003).
    let m = ordered(&sweep("fig13_spring_stiffness"), &[1, 2, 0, 3]);
    let peaks: Vec<f64> = m.iter().map(|x| x.peak_torque_Nm).collect();
    assert!(increasing(&peaks), "{peaks:?}");
}

/// RMS and max of the difference between each fig13 loop over its own peak and the
/// baseline's over its own, on the same time samples: from the baseline's first reversal
/// (the wheel command is the same in every variant; the detected extreme of the followed
/// angle may fall one 5 ms sample later in a variant, and a start of its own would compare
/// samples 5 ms apart, which adds the torque's change over 5 ms at the reversal steps).
fn shape_differences() -> Vec<(String, f64, f64)> {
    let runs = &studies().runs["fig13_spring_stiffness"];
    let from = hydrosteer_sim::study::metrics::first_reversal(&runs[0].record.series.sw_angle_deg);
    let norm = |r: &RunRecord| -> Vec<f64> {
        r.series.sw_torque_nm[from..]
            .iter()
            .map(|t| t / r.metrics.peak_torque_Nm)
            .collect()
    };
    let b = norm(&runs[0].record);
    runs[1..]
        .iter()
        .map(|o| {
            let v = norm(&o.record);
            let max = b
                .iter()
                .zip(&v)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f64, f64::max);
            let rms = (b.iter().zip(&v).map(|(x, y)| (x - y).powi(2)).sum::<f64>()
                / b.len() as f64)
                .sqrt();
            eprintln!(
                "{}: shape difference max {max:.3}, rms {rms:.3} of the peak",
                o.record.name
            );
            (o.record.name.clone(), rms, max)
        })
        .collect()
}

#[test]
fn stiffer_spring_same_shape() {
    // Same shape, where this model gives it: stiffer (×1.5) and slightly softer (×0.75)
    // loops over their own peaks stay within 10 % rms of the baseline's.
    for (name, rms, _) in shape_differences()
        .iter()
        .filter(|(n, _, _)| !n.ends_with("= 0.5"))
    {
        assert!(*rms < 0.1, "{name}: rms {rms}");
    }
}

#[test]
#[ignore = "not reproduced by this model: the halved spring's loop differs from the baseline's shape by 11.0 % rms (max 24 %); the non-spring torque (column and spool-sleeve friction, viscous, inertia; 0.15 N·m rms) is the same in every variant and is 31 % of the halved spring's peak against 18 % of the baseline's (docs/studies.md)"]
fn halved_spring_same_shape() {
    for (name, rms, _) in shape_differences() {
        assert!(rms < 0.1, "{name}: rms {rms}");
    }
}

#[test]
fn more_column_friction_larger_area_and_step() {
    // fig15: 0.5 (v001), 1, 2 (v002), 4 (v003).
    let m = ordered(&sweep("fig15_column_friction"), &[1, 0, 2, 3]);
    let area: Vec<f64> = m.iter().map(|x| x.loop_area_J_per_cycle).collect();
    let step: Vec<f64> = m.iter().map(|x| x.reversal_step_Nm).collect();
    assert!(increasing(&area), "{area:?}");
    assert!(increasing(&step), "{step:?}");
}

#[test]
fn more_kingpin_friction_earlier_sign_change() {
    // fig16: 0.5 (v001), 1, 2 (v002), 3 (v003). Earlier = after less wheel travel from the
    // reversal. From 2 to 3 the change saturates: "not later", within 0.05° (a third of
    // the wheel's travel in one 5 ms sample there, about 0.14°).
    let m = ordered(&sweep("fig16_kingpin_friction"), &[1, 0, 2, 3]);
    let travel: Vec<f64> = m.iter().map(|x| x.sign_change_travel_deg).collect();
    assert!(travel[0] > travel[1] && travel[1] > travel[2], "{travel:?}");
    assert!(travel[3] <= travel[2] + 0.05, "{travel:?}");
}

#[test]
fn translating_rg_r_lg_l_barely_changes_peak_torque() {
    // Negligible: the ±0.5° translation of the cylinder connections changes the peak torque
    // by less than a quarter of what the same translation of the supply connections P-LG /
    // P-RG does (the "delicate" edges, paper 5.4), and by less than 3 % in all.
    let a = sweep("fig17a_rg_r_lg_l_shift");
    let p = sweep("fig18a_p_lg_p_rg_shift");
    for k in 1..=2 {
        let da = (a[k].peak_torque_Nm / a[0].peak_torque_Nm - 1.0).abs();
        let dp = (p[k].peak_torque_Nm / p[0].peak_torque_Nm - 1.0).abs();
        eprintln!(
            "shift {k}: RG-R/LG-L {:.2} %, P-LG/P-RG {:.2} %",
            100.0 * da,
            100.0 * dp
        );
        assert!(da < 0.03, "{da}");
    }
    let worst_a = (1..=2)
        .map(|k| (a[k].peak_torque_Nm / a[0].peak_torque_Nm - 1.0).abs())
        .fold(0.0, f64::max);
    let worst_p = (1..=2)
        .map(|k| (p[k].peak_torque_Nm / p[0].peak_torque_Nm - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst_a < 0.25 * worst_p, "{worst_a} {worst_p}");
}

#[test]
fn delaying_p_lg_more_torque_on_the_return() {
    // fig18a v001: P-LG / P-RG delayed by 0.5°: the driver turns the wheel back with more torque.
    let m = sweep("fig18a_p_lg_p_rg_shift");
    assert!(
        m[1].return_drive_torque_Nm > m[0].return_drive_torque_Nm,
        "{} {}",
        m[1].return_drive_torque_Nm,
        m[0].return_drive_torque_Nm
    );
}

#[test]
#[ignore = "not reproduced with static LS: the loop area is flat over 0.7–1 (5.790, 5.789, 5.787 J; 1.2: 5.815 J) and the step is smallest at 1; the valve runs past the LS-T edge on the steering branches, so the interval acts only near the reversals, alike on both sides of each (docs/studies.md)"]
fn shorter_ls_t_interval_smaller_area_gentler_reversal() {
    // fig18b: 0.7 (v001), 0.85 (v002), 1, 1.2 (v003).
    let m = ordered(&sweep("fig18b_ls_t_interval"), &[1, 2, 0, 3]);
    let area: Vec<f64> = m.iter().map(|x| x.loop_area_J_per_cycle).collect();
    let step: Vec<f64> = m.iter().map(|x| x.reversal_step_Nm).collect();
    assert!(increasing(&area), "{area:?}");
    assert!(increasing(&step), "{step:?}");
}

#[test]
fn softer_neutral_slope_more_gradual_sign_change() {
    // fig14: 0.1° (baseline), 0.5, 1, 2°. "With a smoother slope of the spring characteristics,
    // the transition of the torque is more gradual" (paper 5.1): the steering-wheel travel over
    // which the torque passes from +10 % to −10 % of its peak around the sign change widens.
    // (The local slope at the zero crossing is not this: from 2° on the neutral ramp is wider
    // than the valve angles of the self-aligning phase, the crossing moves to the start of the
    // return, 3.4° after the reversal instead of 8.3°, and lands on the torque's first fall.)
    let m = sweep("fig14_spring_neutral");
    let width: Vec<f64> = m.iter().map(|x| x.sign_change_width_deg).collect();
    let slope: Vec<f64> = m.iter().map(|x| x.sign_change_slope_Nm_per_deg).collect();
    eprintln!("fig14 sign-change width {width:?} deg, slope at the crossing {slope:?} N·m/deg");
    assert!(increasing(&width), "{width:?}");
}

#[test]
fn advancing_l_t_transition_at_higher_angle() {
    // fig17b: L-T −0.5° (v001, opened later), baseline, +0.5° (v002, opened 0.5° earlier: more
    // overlap with LG-L). The paper reads the transition on the same scale as in 5.3, where
    // more king-pin friction makes the driver "anticipate his effort ... (i.e., for lower
    // steering wheel angle)": earlier after the reversal is a lower angle, so "the torque
    // transition happens for slightly higher wheel steering angle" is a later one, i.e. more
    // travel from the reversal (fig16 asserts the "lower" side the same way).
    let m = sweep("fig17b_r_t_l_t_shift");
    let travel = [m[1], m[0], m[2]].map(|x| x.sign_change_travel_deg);
    eprintln!("fig17b sign-change travel (L-T -0.5, 0, +0.5 deg): {travel:?}");
    assert!(increasing(&travel), "{travel:?}");
}

#[test]
fn wider_p_lg_ls_t_overlap_flat_peak() {
    // fig18a v002: P-LG / P-RG advanced by 0.5° (more overlap with LS-T).
    let m = sweep("fig18a_p_lg_p_rg_shift");
    assert!(
        m[2].fall_from_peak_Nm < m[0].fall_from_peak_Nm,
        "{} {}",
        m[2].fall_from_peak_Nm,
        m[0].fall_from_peak_Nm
    );
}

#[test]
fn geometry_slot_move_matches_the_table_translation() {
    let s = studies();
    let geo = &s.runs["geometry_lt_slot_move"][1];
    let tab = &s.lt_table_shift;
    // The tables: the regenerated L-T curve is the shipped one translated by −0.5°.
    let tg = ValveCsv::read(&valve_table_of_run(&geo.dir).unwrap()).unwrap();
    let shipped = ValveCsv::read(&repo().join("areas/rotary_valve.csv")).unwrap();
    let d = table_diff(&shipped, &tg);
    let lt = d
        .connections
        .iter()
        .find(|c| c.connection == "L-T")
        .unwrap();
    let rt = d
        .connections
        .iter()
        .find(|c| c.connection == "R-T")
        .unwrap();
    eprintln!("geometry vs shipped table: {lt:?}\n{rt:?}");
    assert!((lt.best_shift_deg + 0.5).abs() <= 0.011 && (rt.best_shift_deg - 0.5).abs() <= 0.011);
    for c in d
        .connections
        .iter()
        .filter(|c| c.connection != "L-T" && c.connection != "R-T")
    {
        assert!(c.max_abs_diff_mm2 < 1e-3, "{c:?}");
    }
    // The loops, on the same time samples. The two tables agree to 1e-5 mm², so what is left
    // is the adaptive solver's response to that: the rms difference stays within 0.5 % of the
    // baseline peak and the loop metrics within 0.5 %; the largest single difference, where
    // the torque jumps at a reversal and a slightly earlier or later step shows, is printed.
    let peak = s.runs["geometry_lt_slot_move"][0]
        .record
        .metrics
        .peak_torque_Nm;
    let (a, b) = (
        &geo.record.series.sw_torque_nm,
        &tab.record.series.sw_torque_nm,
    );
    assert_eq!(a.len(), b.len());
    let max = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f64, f64::max)
        / peak;
    let rms =
        (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt() / peak;
    let (mg, mt) = (&geo.record.metrics, &tab.record.metrics);
    eprintln!(
        "geometry vs table: rms |ΔT| {:.3} %, max {:.3} % of the peak; peak {:.4} vs {:.4} N·m, area {:.4} vs {:.4} J, sign change {:.3} vs {:.3}°",
        100.0 * rms,
        100.0 * max,
        mg.peak_torque_Nm,
        mt.peak_torque_Nm,
        mg.loop_area_J_per_cycle,
        mt.loop_area_J_per_cycle,
        mg.sign_change_angle_deg,
        mt.sign_change_angle_deg
    );
    assert!(rms < 0.005, "{rms}");
    for ((n, x), (_, y)) in mg.columns().iter().zip(mt.columns()) {
        if n.contains("peak") || n.contains("area") || n.contains("sign_change_angle") {
            assert!((x - y).abs() <= 0.005 * y.abs(), "{n}: {x} vs {y}");
        }
    }
}

/// The repository's tables, meshes and baseline model copied to `dir` (obj files left out).
fn copy_tree(dir: &Path) -> PathBuf {
    for sub in ["areas", "meshes", "sim/models"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for e in std::fs::read_dir(repo().join(sub)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_file()
                && !name.ends_with(".obj")
                && !name.ends_with(".png")
                && !name.ends_with(".svg")
                && name != "valve.synth.json"
            {
                std::fs::copy(&p, dir.join(sub).join(&name)).unwrap();
            }
        }
    }
    dir.join("sim/models/tractor.toml")
}

#[test]
fn a_parameter_file_edit_regenerates_meshes_and_table() {
    let tmp = tempfile::tempdir().unwrap();
    let tractor = copy_tree(tmp.path());
    // Fresh tree: nothing to do; the meshes are those the parameter file gives, so from now
    // on its edits are followed.
    let r = ensure_tables_fresh_report(&tractor).unwrap();
    assert!(r.regenerated.is_empty() && r.notes.is_empty(), "{r:?}");
    assert!(tmp.path().join("meshes/valve.synth.json").is_file());
    let before = ValveCsv::read(&tmp.path().join("areas/rotary_valve.csv")).unwrap();
    // The user moves slot D by +0.5° in the parameter file.
    let params = tmp.path().join("meshes/reference_valve.toml");
    let text = std::fs::read_to_string(&params).unwrap();
    let edited = text
        .replace("angle_min = \"5.093 deg\"", "angle_min = \"5.593 deg\"")
        .replace("angle_max = \"19.593 deg\"", "angle_max = \"20.093 deg\"");
    assert_ne!(text, edited);
    std::fs::write(&params, edited).unwrap();
    let written = ensure_tables_fresh(&tractor).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().to_string())
        .collect();
    assert!(
        names.contains(&"spool.stl".to_string()) && names.contains(&"rotary_valve.csv".to_string()),
        "{names:?}"
    );
    let after = ValveCsv::read(&tmp.path().join("areas/rotary_valve.csv")).unwrap();
    let d = table_diff(&before, &after);
    let lt = d
        .connections
        .iter()
        .find(|c| c.connection == "L-T")
        .unwrap();
    assert!((lt.best_shift_deg + 0.5).abs() <= 0.011, "{lt:?}");
    // Now fresh: a second call does nothing, and the model loads.
    assert!(ensure_tables_fresh(&tractor).unwrap().is_empty());
    hydrosteer_sim::model::Model::load(&tmp.path().join("sim/models/baseline.toml")).unwrap();
    // A mesh replaced by hand (a new STL dropped in): the table follows it, the parameter
    // file no longer overwrites it.
    let other = tmp.path().join("other");
    std::fs::create_dir_all(&other).unwrap();
    hydrosteer_sim::study::freshness::synthesise_reference_valve(
        &repo().join("meshes/reference_valve.toml"),
        &other,
    )
    .unwrap();
    std::fs::copy(other.join("spool.stl"), tmp.path().join("meshes/spool.stl")).unwrap();
    std::fs::write(
        &params,
        text.replace("z_end = \"58 mm\"", "z_end = \"58.0 mm\""),
    )
    .unwrap();
    let r = ensure_tables_fresh_report(&tractor).unwrap();
    assert!(
        r.regenerated
            .iter()
            .any(|p| p.ends_with("rotary_valve.csv")),
        "{r:?}"
    );
    assert!(
        !r.regenerated.iter().any(|p| p.ends_with("spool.stl")),
        "{r:?}"
    );
    assert!(r.notes.iter().any(|n| n.contains("replaced")), "{r:?}");
    let back = ValveCsv::read(&tmp.path().join("areas/rotary_valve.csv")).unwrap();
    let lt = table_diff(&before, &back)
        .connections
        .into_iter()
        .find(|c| c.connection == "L-T")
        .unwrap();
    assert!(lt.max_abs_diff_mm2 < 1e-3, "{lt:?}");
}

/// A parameter-file edit regenerates the OBJ copies beside the STLs too (an OBJ left from
/// the old parameters gave a table up to 1.5 mm² off the regenerated one), and says that the
/// table's pictures show the old table.
#[test]
fn a_regeneration_keeps_the_obj_copies_and_names_the_stale_pictures() {
    let tmp = tempfile::tempdir().unwrap();
    let tractor = copy_tree(tmp.path());
    for (sub, name) in [
        ("meshes", "spool.obj"),
        ("meshes", "sleeve.obj"),
        ("areas", "rotary_valve.svg"),
        ("areas", "rotary_valve.png"),
    ] {
        std::fs::copy(repo().join(sub).join(name), tmp.path().join(sub).join(name)).unwrap();
    }
    ensure_tables_fresh_report(&tractor).unwrap();
    let params = tmp.path().join("meshes/reference_valve.toml");
    let text = std::fs::read_to_string(&params).unwrap();
    std::fs::write(
        &params,
        text.replace("angle_min = \"5.093 deg\"", "angle_min = \"5.593 deg\"")
            .replace("angle_max = \"19.593 deg\"", "angle_max = \"20.093 deg\""),
    )
    .unwrap();
    let r = ensure_tables_fresh_report(&tractor).unwrap();
    for name in ["spool.stl", "spool.obj", "sleeve.obj", "rotary_valve.csv"] {
        assert!(
            r.regenerated.iter().any(|p| p.ends_with(name)),
            "{name}: {r:?}"
        );
    }
    // the OBJ is the regenerated STL's mesh: the same vertex count
    let stl = std::fs::read(tmp.path().join("meshes/spool.stl")).unwrap();
    let triangles = u32::from_le_bytes(stl[80..84].try_into().unwrap()) as usize;
    let obj = std::fs::read_to_string(tmp.path().join("meshes/spool.obj")).unwrap();
    let faces = obj.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(faces, triangles);
    assert!(
        r.notes.iter().any(|n| n.contains("rotary_valve.svg")
            && n.contains("rotary_valve.png")
            && n.contains("flowareas plot")),
        "{r:?}"
    );
}

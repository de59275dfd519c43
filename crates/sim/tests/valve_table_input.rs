//! A valve table that is wrong in a way the model cannot see from its numbers alone (a column
//! in other units, one named twice, a passage missing, too short an angle range, an angle
//! repeated) is an error naming the file, the column or line, and what to do; until
//! 21 December each of the first four ran and gave torques of the wrong sign or size.

mod common;

use hydrosteer_sim::model::Model;

/// Load the fixture's model after `edit` rewrote the lines of its valve table; the error text.
fn load_with(edit: impl Fn(Vec<String>) -> Vec<String>) -> String {
    let dir = common::fixture();
    let table = dir.path().join("areas/rotary_valve.csv");
    let lines: Vec<String> = std::fs::read_to_string(&table)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    std::fs::write(&table, edit(lines).join("\n") + "\n").unwrap();
    let err = Model::load(&dir.path().join("sim/models/baseline.toml"))
        .map(|_| ())
        .expect_err("the edited table was accepted")
        .to_string();
    assert!(err.contains("rotary_valve.csv"), "file not named: {err}");
    err
}

/// Header with column `from` renamed `to`.
fn rename(lines: Vec<String>, from: &str, to: &str) -> Vec<String> {
    let mut lines = lines;
    let header: Vec<String> = lines[0]
        .split(',')
        .map(|h| {
            if h == from {
                to.to_string()
            } else {
                h.to_string()
            }
        })
        .collect();
    lines[0] = header.join(",");
    lines
}

#[test]
fn the_shipped_layout_loads() {
    let dir = common::fixture();
    let m = Model::load(&dir.path().join("sim/models/baseline.toml")).unwrap();
    assert_eq!(m.valve_table.passages.len(), 9);
}

#[test]
fn a_column_in_other_units_is_named() {
    let err = load_with(|l| rename(l, "P-LG_area_mm2", "P-LG_area_in2"));
    assert!(
        err.contains("`P-LG_area_in2`") && err.contains("not a valve-table column"),
        "{err}"
    );
}

#[test]
fn a_column_named_twice_is_named() {
    let err = load_with(|l| rename(l, "P-RG_area_mm2", "P-LG_area_mm2"));
    assert!(err.contains("`P-LG_area_mm2` appears twice"), "{err}");
}

#[test]
fn a_missing_passage_is_named() {
    // keep angle_deg and the P-LG / P-RG triples only (the first 7 columns)
    let err = load_with(|l| {
        l.iter()
            .map(|r| r.split(',').take(7).collect::<Vec<_>>().join(","))
            .collect()
    });
    assert!(err.contains("no area for LG-L, RG-R, L-T, R-T"), "{err}");
}

#[test]
fn a_range_short_of_the_pin_stop_is_named() {
    // rows up to −0.05° only (the table runs −15..15° in 0.05° steps)
    let err = load_with(|l| l.into_iter().take(1 + 300).collect());
    assert!(
        err.contains("covers -15.00…-0.05°") && err.contains("--range 15"),
        "{err}"
    );
}

#[test]
fn a_repeated_angle_is_named_in_degrees_with_its_line() {
    let err = load_with(|mut l| {
        l[100] = l[99].clone();
        l
    });
    assert!(
        err.contains("line 101: angle_deg -10.1 is not above -10.1 on line 100"),
        "{err}"
    );
}

#[test]
fn lines_after_comments_and_blank_lines_are_counted_as_an_editor_counts_them() {
    // Two lines inserted after the header: the repeated angle of file line 103 follows the one
    // of line 102 (the csv reader alone said 101 and 100, not counting the blank line).
    let err = load_with(|mut l| {
        l[100] = l[99].clone();
        l.insert(1, "# a comment".to_string());
        l.insert(2, String::new());
        l
    });
    assert!(
        err.contains("line 103: angle_deg -10.1 is not above -10.1 on line 102"),
        "{err}"
    );
}

#[test]
fn a_repeated_angle_in_an_orbit_table_is_named_in_degrees_with_its_line() {
    // until 24 December: "abscissa not strictly increasing at data row 11" in radians
    let dir = common::fixture();
    let table = dir.path().join("areas/orbit_60.csv");
    let mut lines: Vec<String> = std::fs::read_to_string(&table)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    lines[10] = lines[9].clone();
    let angle: f64 = lines[9].split(',').next().unwrap().parse().unwrap();
    std::fs::write(&table, lines.join("\n") + "\n").unwrap();
    let err = hydrosteer_sim::orbit_table::OrbitTable::read(&table)
        .map(|_| ())
        .expect_err("the edited table was accepted")
        .to_string();
    let want = format!("line 11: angle_deg {angle} is not above {angle} on line 10");
    assert!(err.contains("orbit_60.csv") && err.contains(&want), "{err}");
}

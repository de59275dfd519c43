//! The generated reference valve's table: mirror symmetry and every timing feature of the
//! issue, asserted on the table computed from the meshes (not from the generator's
//! parameters).

mod valve_common;
use valve_common::*;

const STEP: f64 = 0.05;

struct Fixture {
    angles: Vec<f64>,
    t: hydrosteer_geometry::valve::FlowTable,
}

fn fixture() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    generate(dir.path());
    let d = dir.path();
    let t = table(
        &d.join("spool.stl"),
        &d.join("sleeve.stl"),
        &d.join("valve.manifest.toml"),
    );
    Fixture {
        angles: t.angles_deg.clone(),
        t,
    }
}

fn open(a: f64) -> bool {
    a > 1e-9
}

/// Length of the angular interval where both connections are open, from the samples: n open
/// samples in a row span an interval of (n + 1) steps between the closed neighbours.
fn overlap_width(x: &[f64], y: &[f64]) -> f64 {
    let n = x
        .iter()
        .zip(y)
        .filter(|(a, b)| open(**a) && open(**b))
        .count();
    if n == 0 { 0.0 } else { (n + 1) as f64 * STEP }
}

/// The angle in the sweep where `v` is last open going from 0 toward `dir` (±1), starting
/// open, or first open if it starts closed.
fn transition(angles: &[f64], v: &[f64], dir: f64) -> f64 {
    let zero = angles.iter().position(|a| *a == 0.0).unwrap();
    let idx: Vec<usize> = if dir < 0.0 {
        (0..=zero).rev().collect()
    } else {
        (zero..angles.len()).collect()
    };
    let start = open(v[zero]);
    for w in idx.windows(2) {
        if open(v[w[1]]) != start {
            return if start { angles[w[0]] } else { angles[w[1]] };
        }
    }
    f64::NAN
}

#[test]
fn reference_valve_table_has_the_paper_timing_and_is_mirror_symmetric() {
    let f = fixture();
    let t = &f.t;
    let a = &f.angles;
    assert_eq!(a.len(), 601);
    assert!(t.warnings.is_empty(), "{:?}", t.warnings);
    let col = |n: &str| areas(t, n);
    let (plg, prg, lgl, rgr, lt, rt, lst, lsl, lsr) = (
        col("P-LG"),
        col("P-RG"),
        col("LG-L"),
        col("RG-R"),
        col("L-T"),
        col("R-T"),
        col("LS-T"),
        col("LS-L"),
        col("LS-R"),
    );
    let zero = 300;
    assert_eq!(a[zero], 0.0);
    // Neutral: reactive (LG-L, RG-R open), LS drained, closed centre.
    assert!(open(lgl[zero]) && open(rgr[zero]) && open(lst[zero]));
    for (n, v) in [
        ("P-LG", &plg),
        ("P-RG", &prg),
        ("L-T", &lt),
        ("R-T", &rt),
        ("LS-L", &lsl),
        ("LS-R", &lsr),
    ] {
        assert!(!open(v[zero]), "{n} open at 0°: {}", v[zero]);
    }
    // Steering right (negative): LG-L closes, L-T opens, 0.5° together.
    let lgl_close = transition(a, &lgl, -1.0);
    let lt_open = transition(a, &lt, -1.0);
    println!("LG-L last open at {lgl_close}°, L-T first open at {lt_open}°");
    assert!(
        (overlap_width(&lgl, &lt) - 0.5).abs() <= STEP + 1e-9,
        "{}",
        overlap_width(&lgl, &lt)
    );
    assert!(
        lt_open > lgl_close,
        "L-T must open while LG-L is still open"
    );
    // RG-R widens.
    assert!(rgr[zero - 100] > 2.0 * rgr[zero]);
    // P-LG opens only after LG-L has closed.
    assert!(plg.iter().zip(&lgl).all(|(p, l)| !(open(*p) && open(*l))));
    let plg_open = transition(a, &plg, -1.0);
    assert!(plg_open < lgl_close);
    // P-LG opens while LS-T closes, 1° together.
    let w = overlap_width(&plg, &lst);
    println!(
        "P-LG first open at {plg_open}°, LS-T last open at {}°, overlap {w}°",
        transition(a, &lst, -1.0)
    );
    assert!((w - 1.0).abs() <= STEP + 1e-9, "{w}");
    // LS senses the load (right chambers) when the valve is open; drained at neutral only.
    assert!(open(lsr[0]) && !open(lst[0]) && !open(lsl[0]));
    assert!(open(lsl[600]) && !open(lst[600]) && !open(lsr[600]));
    // Full opening of P-LG in the realistic range.
    assert!((10.0..=30.0).contains(&plg[0]), "{}", plg[0]);
    // Positive angles mirror: same timing by the same tests.
    assert!(prg.iter().zip(&rgr).all(|(p, r)| !(open(*p) && open(*r))));
    assert!((overlap_width(&rgr, &rt) - 0.5).abs() <= STEP + 1e-9);
    assert!((overlap_width(&prg, &lst) - 1.0).abs() <= STEP + 1e-9);
    // Mirror symmetry within 0.5 % of each curve's largest value (and LS-T even).
    for (n, x, y) in [
        ("P-LG/P-RG", &plg, &prg),
        ("LG-L/RG-R", &lgl, &rgr),
        ("L-T/R-T", &lt, &rt),
        ("LS-T/LS-T", &lst, &lst),
        ("LS-R/LS-L", &lsr, &lsl),
    ] {
        let max = x.iter().cloned().fold(0.0, f64::max);
        let err = (0..601)
            .map(|i| (x[i] - y[600 - i]).abs())
            .fold(0.0, f64::max)
            / max;
        println!(
            "mirror {n}: largest difference {:.5} % of {max:.4} mm²",
            err * 100.0
        );
        assert!(err < 5e-3, "{n}: {err}");
    }
    // Perimeters and hydraulic diameters are consistent.
    for row in &t.rows {
        for p in row {
            if p.area > 0.0 {
                assert!(p.perimeter > 0.0);
                assert!((p.hydraulic_diameter() - 4.0 * p.area / p.perimeter).abs() < 1e-15);
            }
        }
    }
}

/// A prototype variant: groove A's closing edge moved by 0.5° (the parameter file edited as a
/// user would) moves LG-L's closing angle by 0.5° and widens its overlap with L-T to 1°, and
/// nothing else changes; so the timing assertions above can fail.
#[test]
fn moving_one_groove_edge_by_half_a_degree_moves_that_timing_only() {
    use hydrosteer_geometry::valve::{self, SynthOptions, ValveParams};
    let text = std::fs::read_to_string(params_path()).unwrap();
    let edited = text.replacen(
        "angle_max = \"-2.593 deg\"",
        "angle_max = \"-2.093 deg\"",
        1,
    );
    assert_ne!(edited, text);
    let dir = tempfile::tempdir().unwrap();
    let p = ValveParams::parse(&params_path(), &edited).unwrap();
    let opts = SynthOptions::default();
    let v = valve::reference_valve(&p, &opts).unwrap();
    valve::write_reference_valve(&v, dir.path(), &opts).unwrap();
    let d = dir.path();
    let t = table(
        &d.join("spool.stl"),
        &d.join("sleeve.stl"),
        &d.join("valve.manifest.toml"),
    );
    let (lgl, lt, plg) = (areas(&t, "LG-L"), areas(&t, "L-T"), areas(&t, "P-LG"));
    let close = transition(&t.angles_deg, &lgl, -1.0);
    assert!(
        (close - -1.95).abs() < 1e-9,
        "LG-L now last open at {close}"
    );
    assert!((overlap_width(&lgl, &lt) - 1.0).abs() <= STEP + 1e-9);
    // P-LG still opens only after LG-L has closed (-2.5° vs -2.0°).
    assert!(plg.iter().zip(&lgl).all(|(p, l)| !(open(*p) && open(*l))));
}

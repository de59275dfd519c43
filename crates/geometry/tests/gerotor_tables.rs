//! The orbit-motor tables from the shipped reference meshes: displacement, chamber cycle,
//! conservation, sealing, ripple, commutation timing, dV/dθ convergence. The meshes are
//! regenerated from `meshes/gerotor_{60,185}.toml` into a temporary folder, then read back
//! like any CAD export.

use hydrosteer_geometry::gerotor::pipeline::GerotorSet;
use hydrosteer_geometry::gerotor::synth::{SynthReport, write_reference};
use hydrosteer_geometry::gerotor::{GerotorParams, OrbitSummary, OrbitTable, ReferenceGerotor};
use hydrosteer_geometry::polygon::signed_area;
use std::f64::consts::TAU;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

struct Motor {
    nominal_cm3: f64,
    params: GerotorParams,
    profile: ReferenceGerotor,
    synth: SynthReport,
    set: GerotorSet,
    table: OrbitTable,
    summary: OrbitSummary,
    _dir: tempfile::TempDir,
}

fn params_path(d: u32) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../meshes/gerotor_{d}.toml"))
}

fn build(d: u32) -> Motor {
    let dir = tempfile::tempdir().unwrap();
    let p = params_path(d);
    let synth = write_reference(&p, dir.path()).unwrap();
    let params = GerotorParams::from_file(&p).unwrap();
    let profile = ReferenceGerotor::new(&params, &p).unwrap();
    let stem = format!("gerotor_{}", params.name);
    let set = GerotorSet::load(
        &dir.path().join(format!("{stem}_rotor.stl")),
        &dir.path().join(format!("{stem}_stator.stl")),
        &dir.path().join(format!("{stem}.manifest.toml")),
    )
    .unwrap();
    let (table, summary) = set.table(3600).unwrap();
    Motor {
        nominal_cm3: d as f64,
        params,
        profile,
        synth,
        set,
        table,
        summary,
        _dir: dir,
    }
}

fn motors() -> &'static [Motor; 2] {
    static M: OnceLock<[Motor; 2]> = OnceLock::new();
    M.get_or_init(|| [build(60), build(185)])
}

#[test]
fn displacement_is_nominal_and_agrees_with_closed_form() {
    for m in motors() {
        let s = &m.summary;
        let err_nominal = (s.displacement_cm3_per_rev - m.nominal_cm3) / m.nominal_cm3;
        // Closed form N(N−1)·b·(A_max − A_min): A from the exact profile, b from the rotor mesh.
        let (lo, hi) = m.profile.chamber_area_extremes();
        let n = m.params.rollers as f64;
        let closed = n * (n - 1.0) * m.set.section.width * (hi - lo) * 1e6;
        let err_closed = (s.displacement_cm3_per_rev - closed) / closed;
        let err_swing = (s.displacement_from_swings_cm3_per_rev - closed) / closed;
        println!(
            "{} cm³/rev: from volumes {:.5}, closed form {:.5} (generator {:.5}), error vs nominal {:.2e}, vs closed form {:.2e}, swings {:.2e}",
            m.nominal_cm3,
            s.displacement_cm3_per_rev,
            closed,
            m.synth.closed_form_displacement * 1e6,
            err_nominal,
            err_closed,
            err_swing
        );
        assert!(err_nominal.abs() < 5e-3, "{err_nominal}");
        assert!(err_closed.abs() < 5e-4, "{err_closed}");
        assert!(err_swing.abs() < 5e-4, "{err_swing}");
    }
}

#[test]
fn chamber_volumes_match_the_exact_profile_at_every_degree() {
    for m in motors() {
        let (lo, hi) = m.profile.chamber_area_extremes();
        let swing = (hi - lo) * m.set.section.width;
        let mut worst: f64 = 0.0;
        for i in (0..3600).step_by(10) {
            let theta = m.table.angles[i];
            for c in 0..m.params.rollers {
                let exact = m.profile.chamber_area(c, theta) * m.set.section.width;
                worst = worst.max((m.table.volume[c][i] - exact).abs() / swing);
            }
        }
        println!(
            "{} cm³/rev: largest |V_mesh − V_exact| / (V_max − V_min) = {worst:.2e}",
            m.nominal_cm3
        );
        assert!(worst < 1e-3, "{worst}");
    }
}

#[test]
fn one_chamber_cycles_every_360_over_n_minus_1_degrees() {
    for m in motors() {
        let n = m.params.rollers;
        let v = &m.table.volume[0];
        let k = v.len();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let period = k / (n - 1); // 60° in steps
        let shifted = |s: usize| {
            (0..k)
                .map(|i| (v[(i + s) % k] - v[i]).abs())
                .fold(0.0, f64::max)
                / (hi - lo)
        };
        assert!(
            shifted(period) < 1e-4,
            "V1(θ+60°) differs from V1(θ) by {}",
            shifted(period)
        );
        assert!(shifted(period / 2) > 0.5, "60° is not the smallest period");
        let maxima = (0..k)
            .filter(|&i| v[i] > v[(i + k - 1) % k] && v[i] >= v[(i + 1) % k])
            .count();
        assert_eq!(
            maxima,
            n - 1,
            "chamber 1 must peak once per 360/(N−1) degrees"
        );
        // Chamber 2 runs the same cycle 360°/(N(N−1)) ahead: V2(θ) = V1(θ + 360°/(N(N−1))),
        // compared by linear interpolation (the shift is not a whole number of steps).
        let h = m.table.step;
        let interp = |t: f64| {
            let x = (t / h).rem_euclid(k as f64);
            let i = x.floor() as usize;
            let f = x - i as f64;
            v[i % k] * (1.0 - f) + v[(i + 1) % k] * f
        };
        let lag = TAU / (n * (n - 1)) as f64;
        let d = (0..k)
            .map(|i| (m.table.volume[1][i] - interp(m.table.angles[i] + lag)).abs())
            .fold(0.0, f64::max)
            / (hi - lo);
        assert!(
            d < 1e-3,
            "chamber 2 is not chamber 1 shifted by 360/(N(N-1)) deg ({d})"
        );
    }
}

#[test]
fn chambers_and_rotor_fill_the_housing_cavity() {
    for m in motors() {
        // Mesh volumes (divergence theorem) against the chamber volumes, every angle.
        assert!(
            m.summary.conservation_error_max < 1e-3,
            "{}",
            m.summary.conservation_error_max
        );
        // Independent: area of cavity − placed rotor by polygon booleans (i_overlay).
        use i_overlay::core::fill_rule::FillRule;
        use i_overlay::core::overlay_rule::OverlayRule;
        use i_overlay::float::single::SingleFloatOverlay;
        let sec = &m.set.section;
        let mm = |p: [f64; 2]| [p[0] * 1e3, p[1] * 1e3];
        let cavity: Vec<[f64; 2]> = sec.stator.iter().map(|&p| mm(p)).collect();
        let mut worst: f64 = 0.0;
        for i in (0..3600).step_by(97) {
            let theta = m.table.angles[i];
            let o = sec.rotor_centre(theta);
            let (s, c) = theta.sin_cos();
            let rotor: Vec<[f64; 2]> = sec
                .rotor
                .iter()
                .map(|x| mm([o[0] + c * x[0] - s * x[1], o[1] + s * x[0] + c * x[1]]))
                .collect();
            let shapes = vec![cavity.clone()].overlay(
                &vec![rotor],
                OverlayRule::Difference,
                FillRule::NonZero,
            );
            let free: f64 = shapes.iter().flatten().map(|c| signed_area(c)).sum::<f64>() * 1e-6;
            let chambers: f64 = (0..sec.n).map(|c| m.table.volume[c][i]).sum::<f64>() / sec.width;
            worst = worst.max(
                ((chambers + sec.rotor_area) - (free + sec.rotor_area)).abs() / sec.cavity_area,
            );
        }
        println!(
            "{} cm³/rev: conservation (mesh volumes) {:.2e}, against polygon booleans {worst:.2e}",
            m.nominal_cm3, m.summary.conservation_error_max
        );
        assert!(worst < 1e-3, "{worst}");
    }
}

#[test]
fn chambers_seal_at_every_angle() {
    for m in motors() {
        println!(
            "{} cm³/rev: smallest gap {:.5} mm, largest sealing-point gap {:.5} mm",
            m.nominal_cm3, m.summary.min_gap_mm, m.summary.max_contact_gap_mm
        );
        // Discretisation: chord sagitta of a 1° roller edge is 0.4 µm, f32 coordinates 4 µm.
        assert!(m.summary.min_gap_mm > -0.005);
        assert!(m.summary.max_contact_gap_mm < 0.005);
    }
}

#[test]
fn ripple_matches_the_exact_profile_and_the_cavity_is_rigid() {
    // The exact filling rate Σ_c max(dA_c/dθ, 0) from the closed-form chamber areas is
    // periodic in 360°/(N(N−1)): one period at 0.01°, central differences.
    let m = &motors()[0];
    let n = m.params.rollers;
    let period = TAU / (n * (n - 1)) as f64;
    let samples = 857;
    let d = 1e-5;
    let fill: Vec<f64> = (0..samples)
        .map(|i| {
            let t = period * i as f64 / samples as f64;
            (0..n)
                .map(|c| {
                    ((m.profile.chamber_area(c, t + d) - m.profile.chamber_area(c, t - d))
                        / (2.0 * d))
                        .max(0.0)
                })
                .sum()
        })
        .collect();
    let mean = fill.iter().sum::<f64>() / fill.len() as f64;
    let (lo, hi) = fill
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let exact = 100.0 * (hi - lo) / mean;
    for m in motors() {
        let s = &m.summary;
        println!(
            "{} cm³/rev: filling ripple {:.3} % (exact profile {exact:.3} %), emptying {:.3} %, through open IN ports {:.3} %, |Σ dV/dθ|/mean {:.1e}",
            m.nominal_cm3,
            s.filling_ripple_percent,
            s.emptying_ripple_percent,
            s.commutated_inlet_ripple_percent,
            s.net_rate_relative
        );
        assert!(
            (s.filling_ripple_percent - exact).abs() < 0.05,
            "{} vs {exact}",
            s.filling_ripple_percent
        );
        assert!((s.emptying_ripple_percent - s.filling_ripple_percent).abs() < 0.05);
        assert!(s.net_rate_relative < 1e-6, "{}", s.net_rate_relative);
    }
}

#[test]
fn commutation_opens_in_while_filling_out_while_emptying_never_both() {
    for m in motors() {
        let s = &m.summary;
        assert_eq!(s.angles_open_in_and_out, 0);
        assert_eq!(s.angles_open_against_flow, 0);
        let full = m.set.commutation.opening_areas();
        let r = m.params.opening_radius;
        let k = m.params.opening_segments as f64;
        let polygon_circle = 0.5 * k * r * r * (TAU / k).sin();
        assert_eq!(full.len(), m.params.rollers);
        for (c, &full_c) in full.iter().enumerate() {
            assert!((full_c - polygon_circle).abs() < 1e-6 * polygon_circle);
            let max_in = m.table.opening[c]
                .iter()
                .map(|o| o.in_area)
                .fold(0.0, f64::max);
            let max_out = m.table.opening[c]
                .iter()
                .map(|o| o.out_area)
                .fold(0.0, f64::max);
            // The ports cover the whole opening at mid-stroke.
            assert!(
                (max_in - full_c).abs() < 1e-4 * full_c,
                "chamber {}: {max_in} vs {}",
                c + 1,
                full_c
            );
            assert!((max_out - full_c).abs() < 1e-4 * full_c);
            let open_in = m.table.opening[c]
                .iter()
                .filter(|o| o.in_area > 0.0)
                .count() as f64
                / 3600.0;
            // IN open over (port angle + opening angle) of every 60°: 27.9° / 60°.
            let expect = (m.params.commutator_port_angle
                + 2.0 * (r / m.params.opening_pitch_radius).asin())
                / (TAU / 6.0);
            assert!(
                (open_in - expect).abs() < 0.01,
                "chamber {}: IN open {open_in} of the time, expected {expect}",
                c + 1
            );
        }
    }
}

/// Largest |dV₁/dθ (mesh table) − dV₁/dθ (exact profile)| relative to max |dV/dθ|.
fn dvdtheta_error(table: &OrbitTable, profile: &ReferenceGerotor) -> f64 {
    let max = table
        .dvdtheta
        .iter()
        .flatten()
        .fold(0.0f64, |a, &x| a.max(x.abs()));
    let d = 1e-5;
    (0..table.angles.len())
        .map(|i| {
            let t = table.angles[i];
            let exact = (profile.chamber_area(0, t + d) - profile.chamber_area(0, t - d))
                / (2.0 * d)
                * table.width;
            (table.dvdtheta[0][i] - exact).abs() / max
        })
        .fold(0.0, f64::max)
}

#[test]
fn dvdtheta_converges_to_the_exact_profile_with_mesh_resolution() {
    // The table's dV/dθ (central differences at 0.1°) against the exact profile's, for the
    // shipped meshes and for meshes of twice the resolution: the error is the polygonal
    // mesh's (kinks as contacts pass vertices), so it must fall as the mesh is refined.
    let m = &motors()[0];
    let shipped = dvdtheta_error(&m.table, &m.profile);
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(params_path(60))
        .unwrap()
        .replace(
            "rotor_segments_per_tooth = 360",
            "rotor_segments_per_tooth = 720",
        )
        .replace("roller_segments = 150", "roller_segments = 300");
    assert!(
        text.contains("= 720") && text.contains("= 300"),
        "shipped parameters changed: update this test"
    );
    let p = dir.path().join("fine.toml");
    std::fs::write(&p, text).unwrap();
    write_reference(&p, dir.path()).unwrap();
    let f = |s: &str| dir.path().join(format!("gerotor_orbit_60{s}"));
    let set = GerotorSet::load(&f("_rotor.stl"), &f("_stator.stl"), &f(".manifest.toml")).unwrap();
    let (fine_table, _) = set.table(3600).unwrap();
    let fine = dvdtheta_error(&fine_table, &m.profile);
    println!(
        "dV/dθ against the exact profile: shipped mesh {shipped:.2e}, twice the resolution {fine:.2e} of max |dV/dθ|"
    );
    assert!(shipped < 5e-4, "{shipped}");
    assert!(fine < 0.5 * shipped, "{fine} vs {shipped}");
}

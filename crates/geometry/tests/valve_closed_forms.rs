//! Closed-form flow areas: a circular sleeve hole over a rectangular spool slot and over a
//! circular spool hole, both through to the bore (so the connection is the window itself),
//! meshed by the generator, sliced and intersected by the tool, against the exact circle
//! geometry. Checked at the shipped resolution (chord error 0.001 mm) within 0.5 %, and the
//! error must fall as the mesh is refined.

use hydrosteer_geometry::polygon::is_convex;
use hydrosteer_geometry::valve::flow_area::{SleeveOpening, SpoolOpening, passages_at};
use hydrosteer_geometry::valve::openings::{openings, reaches_bore};
use hydrosteer_geometry::valve::tube_mesher::{Cut, Depth, Footprint, TubeSpec, tube_mesh};
use std::f64::consts::PI;
use std::path::Path;

const R: f64 = 17.5e-3;
const A: f64 = 1.25e-3; // sleeve hole radius
const THETA: f64 = 1.0;
const Z: f64 = 20e-3;

fn parts(chord: f64, spool_cut: Footprint) -> (Vec<SpoolOpening>, Vec<SleeveOpening>) {
    let spec = |r_in: f64, r_out: f64| TubeSpec {
        r_in,
        r_out,
        z0: 0.0,
        z1: 40e-3,
        r_ref: R,
        chord_error: chord,
        min_meridians: 0,
        rim_spacing: 0.0,
    };
    let sleeve = tube_mesh(
        &spec(R, 22.5e-3),
        &[Cut {
            footprint: Footprint::Circle {
                theta: THETA,
                z: Z,
                radius: A,
            },
            depth: Depth::Through,
        }],
    )
    .unwrap();
    let spool = tube_mesh(
        &spec(11e-3, R - 10e-6),
        &[Cut {
            footprint: spool_cut,
            depth: Depth::Through,
        }],
    )
    .unwrap();
    let (sl, around) = openings(&sleeve, R + 50e-6, R, 0.2e-6, Path::new("sleeve")).unwrap();
    assert_eq!((sl.len(), around), (1, 2));
    let (sp, around) = openings(&spool, R - 50e-6, R, 0.2e-6, Path::new("spool")).unwrap();
    assert_eq!((sp.len(), around), (1, 2));
    let tank = reaches_bore(&spool, &sp, R - 50e-6, R);
    assert_eq!(tank, vec![true]);
    (
        sp.into_iter()
            .map(|opening| SpoolOpening {
                convex: is_convex(&opening.polygon),
                opening,
                to_tank: true,
            })
            .collect(),
        sl.into_iter()
            .map(|opening| SleeveOpening {
                convex: is_convex(&opening.polygon),
                opening,
                port: 0,
            })
            .collect(),
    )
}

/// Area and perimeter of the circle (radius a, centre 0) inside the strip xa ≤ x ≤ xb.
fn circle_in_strip(a: f64, xa: f64, xb: f64) -> (f64, f64) {
    let f = |t: f64| {
        let t = t.clamp(-a, a);
        a * a * (-t / a).acos() + t * (a * a - t * t).sqrt()
    };
    let g = |t: f64| 2.0 * a * (-(t.clamp(-a, a)) / a).acos();
    let chord = |t: f64| {
        if t.abs() < a {
            2.0 * (a * a - t * t).sqrt()
        } else {
            0.0
        }
    };
    let area = f(xb) - f(xa);
    let perim = g(xb) - g(xa)
        + if xb > -a { chord(xb) } else { 0.0 }
        + if xa < a { chord(xa) } else { 0.0 };
    (area, perim)
}

/// Lens of two circles (radii r1, r2, centres d apart): area and perimeter.
fn lens(r1: f64, r2: f64, d: f64) -> (f64, f64) {
    if d >= r1 + r2 {
        return (0.0, 0.0);
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return (PI * r * r, 2.0 * PI * r);
    }
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1)).acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2)).acos();
    let k = ((-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)).sqrt();
    (
        r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * k,
        2.0 * r1 * a1 + 2.0 * r2 * a2,
    )
}

/// Errors over a set of shifts: (largest relative area error, largest relative perimeter
/// error) over the windows of at least a fifth of the hole's area, and the largest area error
/// of any window relative to the hole's full area. (A thin sliver of a circle has a relative
/// error far above the polygon's: its thickness is comparable to the chord error.)
fn errors(
    chord: f64,
    cut: Footprint,
    exact: &dyn Fn(f64) -> (f64, f64),
    shifts: &[f64],
) -> [f64; 3] {
    let (sp, sl) = parts(chord, cut);
    let full = PI * A * A;
    let mut worst = [0.0f64; 3];
    for &s in shifts {
        let phi = s / R;
        let got = passages_at(phi, R, &sp, &sl, 1)
            .get(&(0, 1))
            .copied()
            .unwrap_or_default();
        let (a, p) = exact(s);
        assert!(a > 0.0, "choose shifts with overlap");
        if a >= 0.2 * full {
            worst[0] = worst[0].max(((got.area - a) / a).abs());
            worst[1] = worst[1].max(((got.perimeter - p) / p).abs());
        }
        worst[2] = worst[2].max((got.area - a).abs() / full);
    }
    worst
}

const CHORDS: [f64; 5] = [8e-6, 4e-6, 2e-6, 1e-6, 0.5e-6];
/// The chord error of meshes/reference_valve.toml.
const SHIPPED: f64 = 1e-6;

fn convergence(label: &str, cut: Footprint, exact: &dyn Fn(f64) -> (f64, f64), shifts: &[f64]) {
    let mut all = Vec::new();
    for &c in &CHORDS {
        let e = errors(c, cut, exact, shifts);
        println!(
            "{label}: chord error {:.4} mm: area {:.4} %, perimeter {:.4} % (windows ≥ 20 % of the hole); \
             any window: area error {:.4} % of the hole area",
            c * 1e3,
            e[0] * 100.0,
            e[1] * 100.0,
            e[2] * 100.0
        );
        if c == SHIPPED {
            assert!(
                e.iter().all(|&x| x < 5e-3),
                "{label} at the shipped resolution: {e:?}"
            );
        }
        if let Some(prev) = all.last() {
            let prev: &[f64; 3] = prev;
            assert!(
                (0..3).all(|k| e[k] < prev[k]),
                "{label}: error must fall with refinement: {prev:?} -> {e:?}"
            );
        }
        all.push(e);
    }
    // Halving the chord error four times: an inscribed polygon's error falls ~ linearly.
    let (first, last) = (all[0], all[all.len() - 1]);
    assert!(
        (0..3).all(|k| last[k] < first[k] / 8.0),
        "{first:?} -> {last:?}"
    );
}

#[test]
fn circular_hole_over_rectangular_slot() {
    let w = 2.0e-3; // slot width (arc length), taller than the hole
    let cut = Footprint::Rect {
        theta0: THETA - w / 2.0 / R,
        theta1: THETA + w / 2.0 / R,
        z0: Z - 3e-3,
        z1: Z + 3e-3,
    };
    let exact = |s: f64| circle_in_strip(A, s - w / 2.0, s + w / 2.0);
    convergence(
        "circle over slot",
        cut,
        &exact,
        &[-2.1e-3, -1.7e-3, -0.9e-3, 0.0, 0.4e-3, 1.3e-3, 2.0e-3],
    );
}

#[test]
fn circular_hole_over_circular_hole() {
    let (r2, dz) = (1.0e-3, 0.5e-3);
    let cut = Footprint::Circle {
        theta: THETA,
        z: Z + dz,
        radius: r2,
    };
    let exact = |s: f64| lens(A, r2, (s * s + dz * dz).sqrt());
    convergence(
        "circle over circle",
        cut,
        &exact,
        &[-2.0e-3, -1.2e-3, -0.5e-3, 0.0, 0.8e-3, 1.9e-3],
    );
}

#[test]
fn closed_forms_check_themselves() {
    // Full circle in a wide strip, half circle, and concentric circles.
    let (a, p) = circle_in_strip(1.0, -2.0, 2.0);
    assert!((a - PI).abs() < 1e-12 && (p - 2.0 * PI).abs() < 1e-12);
    let (a, p) = circle_in_strip(1.0, -2.0, 0.0);
    assert!((a - PI / 2.0).abs() < 1e-12 && (p - (PI + 2.0)).abs() < 1e-12);
    let (a, _) = lens(1.0, 1.0, 1e-9);
    assert!((a - PI).abs() < 1e-6);
    assert_eq!(lens(1.0, 1.0, 2.5), (0.0, 0.0));
}

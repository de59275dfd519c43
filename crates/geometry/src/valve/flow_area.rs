//! Flow area and wetted perimeter of every connection at every relative angle.
//!
//! At relative angle φ (spool − sleeve, right-hand rule about the axis) every spool opening is
//! shifted by R·φ in the unrolled plane and intersected with every sleeve opening whose
//! bounding box it meets: exact Sutherland-Hodgman clipping when both are convex (holes,
//! slots), otherwise the general boolean of i_overlay (the only module that names it). For one spool opening
//! and one port, the overlaps with all that port's holes are in parallel: areas and
//! perimeters add.
//!
//! * A spool opening that reaches the bore (tank drilling or slot) connects each port it
//!   overlaps to T directly: A = Σ overlaps.
//! * A spool groove overlapping ports a and b is two orifices in series through the groove:
//!   1/A² = 1/A_a² + 1/A_b² (equal discharge coefficients, incompressible flow, the groove's
//!   own resistance neglected). Its hydraulic diameter is taken as that of the smaller of the
//!   two windows (the one that controls the flow), and its perimeter as 4·A/D_h. A groove
//!   over three or more ports gives every pair this way (an approximation).
//! * Grooves and tank openings of all sectors are in parallel: areas and perimeters add.
//!
//! Limits: the area is the overlap *window* on the interface cylinder; the true minimum
//! section can lie elsewhere (a hole's own cross-section deeper in the wall if it narrows, the
//! groove's cross-section if the groove is shallow, the radial clearance gap, which is
//! ignored: the valve leaks nowhere here).

use super::openings::Opening;
use crate::polygon::{clip_convex, perimeter, signed_area};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::f64::consts::TAU;

/// A spool opening and what it leads to.
#[derive(Debug, Clone)]
pub struct SpoolOpening {
    /// Its polygon at the interface.
    pub opening: Opening,
    /// True if it leads to the bore (tank).
    pub to_tank: bool,
    /// True if its polygon is convex (fast exact clipping instead of the general boolean).
    pub convex: bool,
}

/// A sleeve opening and its port index.
#[derive(Debug, Clone)]
pub struct SleeveOpening {
    /// Its polygon at the interface.
    pub opening: Opening,
    /// Index of its port in the port list.
    pub port: usize,
    /// True if its polygon is convex.
    pub convex: bool,
}

/// Area (m²) and wetted perimeter (m) of one passage.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Passage {
    /// Flow area, m².
    pub area: f64,
    /// Wetted perimeter, m.
    pub perimeter: f64,
}

impl Passage {
    /// Hydraulic diameter 4A/perimeter, 0 where the area is 0.
    pub fn hydraulic_diameter(&self) -> f64 {
        if self.area > 0.0 && self.perimeter > 0.0 {
            4.0 * self.area / self.perimeter
        } else {
            0.0
        }
    }

    fn add(&mut self, o: Passage) {
        self.area += o.area;
        self.perimeter += o.perimeter;
    }
}

/// Overlap of two convex counter-clockwise polygons.
pub fn overlap_convex(a: &[[f64; 2]], b: &[[f64; 2]]) -> Passage {
    let (subject, clip) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    let p = clip_convex(subject, clip);
    if p.len() < 3 {
        return Passage::default();
    }
    Passage {
        area: signed_area(&p).abs(),
        perimeter: perimeter(&p),
    }
}

/// Overlap of two polygons (area, perimeter of the intersection), any shape.
pub fn overlap(a: &[[f64; 2]], b: &[[f64; 2]]) -> Passage {
    let shapes = a.overlay(&b.to_vec(), OverlayRule::Intersect, FillRule::NonZero);
    let mut p = Passage::default();
    for shape in &shapes {
        for contour in shape {
            p.area += signed_area(contour);
            p.perimeter += perimeter(contour);
        }
    }
    p.area = p.area.abs();
    p
}

/// Areas smaller than this fraction of the largest opening are treated as zero (the boolean
/// engine's grid rounding leaves slivers of ~1e-8 of the inputs' size).
const SLIVER: f64 = 1e-9;

/// Series combination of two windows through a groove.
pub fn series(a: Passage, b: Passage) -> Passage {
    if a.area <= 0.0 || b.area <= 0.0 {
        return Passage::default();
    }
    let area = a.area * b.area / (a.area * a.area + b.area * b.area).sqrt();
    let controlling = if a.area <= b.area { a } else { b };
    let dh = controlling.hydraulic_diameter();
    Passage {
        area,
        perimeter: if dh > 0.0 { 4.0 * area / dh } else { 0.0 },
    }
}

/// The passages at one angle: key (port a, port b) with a < b; the tank is index `n_ports`.
pub fn passages_at(
    phi: f64,
    r_unroll: f64,
    spool: &[SpoolOpening],
    sleeve: &[SleeveOpening],
    n_ports: usize,
) -> BTreeMap<(usize, usize), Passage> {
    let period = TAU * r_unroll;
    let scale = sleeve.iter().map(|s| s.opening.area).fold(0.0, f64::max);
    let mut out: BTreeMap<(usize, usize), Passage> = BTreeMap::new();
    let mut per_port = vec![Passage::default(); n_ports];
    for g in spool {
        per_port.iter_mut().for_each(|p| *p = Passage::default());
        let gb = g.opening.bbox;
        for h in sleeve {
            let hb = h.opening.bbox;
            if gb[3] <= hb[1] || hb[3] <= gb[1] {
                continue;
            }
            for k in [-1.0, 0.0, 1.0] {
                let dx = phi * r_unroll + k * period;
                if gb[2] + dx <= hb[0] || hb[2] <= gb[0] + dx {
                    continue;
                }
                let shifted: Vec<[f64; 2]> = g
                    .opening
                    .polygon
                    .iter()
                    .map(|p| [p[0] + dx, p[1]])
                    .collect();
                let o = if g.convex && h.convex {
                    overlap_convex(&shifted, &h.opening.polygon)
                } else {
                    overlap(&shifted, &h.opening.polygon)
                };
                if o.area > SLIVER * scale {
                    per_port[h.port].add(o);
                }
            }
        }
        if g.to_tank {
            for (p, pass) in per_port.iter().enumerate() {
                if pass.area > 0.0 {
                    out.entry((p, n_ports)).or_default().add(*pass);
                }
            }
        } else {
            for a in 0..n_ports {
                for b in a + 1..n_ports {
                    let s = series(per_port[a], per_port[b]);
                    if s.area > 0.0 {
                        out.entry((a, b)).or_default().add(s);
                    }
                }
            }
        }
    }
    out
}

/// The sweep: passages at every angle (radians), in parallel.
pub fn sweep(
    angles: &[f64],
    r_unroll: f64,
    spool: &[SpoolOpening],
    sleeve: &[SleeveOpening],
    n_ports: usize,
) -> Vec<BTreeMap<(usize, usize), Passage>> {
    angles
        .par_iter()
        .map(|&phi| passages_at(phi, r_unroll, spool, sleeve, n_ports))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polygon::is_convex;

    fn square(x0: f64, z0: f64, s: f64) -> Vec<[f64; 2]> {
        vec![[x0, z0], [x0 + s, z0], [x0 + s, z0 + s], [x0, z0 + s]]
    }

    #[test]
    fn overlap_of_two_squares_is_their_common_square() {
        let o = overlap(&square(0.0, 0.0, 2.0), &square(1.0, 1.0, 2.0));
        assert!((o.area - 1.0).abs() < 1e-6, "{o:?}");
        assert!((o.perimeter - 4.0).abs() < 1e-6, "{o:?}");
    }

    #[test]
    fn convex_clipping_agrees_with_the_general_boolean() {
        let circle = |cx: f64, cz: f64, r: f64| -> Vec<[f64; 2]> {
            (0..40)
                .map(|k| {
                    let t = std::f64::consts::TAU * k as f64 / 40.0;
                    [cx + r * t.cos(), cz + r * t.sin()]
                })
                .collect()
        };
        let (a, b) = (circle(0.0, 0.0, 1.0), circle(0.7, 0.3, 0.8));
        assert!(is_convex(&a) && is_convex(&square(0.0, 0.0, 1.0)));
        let (fast, general) = (overlap_convex(&a, &b), overlap(&a, &b));
        assert!(
            (fast.area - general.area).abs() < 1e-7 * general.area,
            "{fast:?} {general:?}"
        );
        assert!((fast.perimeter - general.perimeter).abs() < 1e-7 * general.perimeter);
        let s = overlap_convex(&square(0.0, 0.0, 2.0), &square(1.0, 1.0, 2.0));
        assert!((s.area - 1.0).abs() < 1e-12 && (s.perimeter - 4.0).abs() < 1e-12);
        assert_eq!(
            overlap_convex(&square(0.0, 0.0, 1.0), &square(3.0, 0.0, 1.0)),
            Passage::default()
        );
        let l_shape = vec![
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 1.0],
            [1.0, 1.0],
            [1.0, 2.0],
            [0.0, 2.0],
        ];
        assert!(!is_convex(&l_shape));
    }

    #[test]
    fn series_of_equal_windows_is_one_over_root_two() {
        let a = Passage {
            area: 2.0,
            perimeter: 6.0,
        };
        let s = series(a, a);
        assert!((s.area - 2.0 / 2f64.sqrt()).abs() < 1e-12);
        assert!((s.hydraulic_diameter() - a.hydraulic_diameter()).abs() < 1e-12);
        assert_eq!(series(a, Passage::default()), Passage::default());
    }
}

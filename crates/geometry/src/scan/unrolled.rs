//! SVG picture of the unrolled interface, θ × z: the opening outlines found on the slicing
//! cylinder, and marks where the mesh has holes, ambiguous outlines or self-intersections,
//! so that the user sees what the tool sees.
//!
//! Written directly as SVG (through [`write_atomic`]) rather than as a line chart: the
//! picture needs filled polygons, markers and a fixed aspect ratio (arc length against axial
//! length), which a line chart does not give.

use super::interface_outline::InterfaceOutline;
use crate::error::Result;
use crate::output::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// What a mark on the picture shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkKind {
    /// A hole in the mesh (boundary loop), warning.
    Hole,
    /// A place where the outline cannot be followed, error.
    Ambiguity,
    /// Crossing triangles, error.
    SelfIntersection,
    /// Another defect (non-manifold edge, duplicate), warning.
    Other,
}

/// A marked place on the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Angle, degrees.
    pub theta_deg: f64,
    /// Axial position.
    pub z: f64,
    /// What it is.
    pub kind: MarkKind,
    /// Short label.
    pub label: String,
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Write the picture of `outline` with `marks` to `path` (SVG); `z_range` is the axial
/// extent to show (the part's), `unit` the length unit of z for the axis label.
pub fn write_unrolled_svg(
    path: &Path,
    title: &str,
    outline: &InterfaceOutline,
    marks: &[Mark],
    z_range: (f64, f64),
    unit: &str,
) -> Result<()> {
    let svg = unrolled_svg(title, outline, marks, z_range, unit);
    write_atomic(path, |w| w.write_all(svg.as_bytes()))
}

/// The SVG text of the picture; see [`write_unrolled_svg`].
pub fn unrolled_svg(
    title: &str,
    outline: &InterfaceOutline,
    marks: &[Mark],
    z_range: (f64, f64),
    unit: &str,
) -> String {
    let (z0, z1) = if z_range.1 > z_range.0 {
        z_range
    } else {
        (z_range.0 - 1.0, z_range.0 + 1.0)
    };
    // True aspect: the plot's width is the circumference.
    let circumference = std::f64::consts::TAU * outline.radius.abs().max(1e-12);
    let pw = 1000.0;
    let ph = (pw * (z1 - z0) / circumference).clamp(150.0, 1200.0);
    let (ml, mt, mr, mb) = (70.0, 50.0, 20.0, 60.0);
    let (w, h) = (ml + pw + mr, mt + ph + mb);
    let x = |t: f64| ml + (t + 180.0) / 360.0 * pw;
    let y = |z: f64| mt + ph - (z - z0) / (z1 - z0) * ph;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="DejaVu Sans, sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<defs><clipPath id="plot"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph:.1}"/></clipPath></defs>"#
    );
    let _ = writeln!(
        s,
        r#"<text x="{ml}" y="20" font-size="15">{}</text>"#,
        escape(title)
    );
    let _ = writeln!(
        s,
        r##"<text x="{ml}" y="38" fill="#555">unrolled at r = {:.4} {unit}; blue: openings, orange: islands of material, grey: circumferential edges; red x: error, amber o: warning</text>"##,
        outline.radius
    );
    let _ = writeln!(
        s,
        r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph:.1}" fill="#f4f4f4" stroke="#333"/>"##
    );
    for k in 0..=12 {
        let t = -180.0 + 30.0 * k as f64;
        let _ = writeln!(
            s,
            r##"<line x1="{0:.1}" y1="{mt}" x2="{0:.1}" y2="{1:.1}" stroke="#ddd"/><text x="{0:.1}" y="{2:.1}" text-anchor="middle">{t:.0}</text>"##,
            x(t),
            mt + ph,
            mt + ph + 16.0
        );
    }
    for k in 0..=5 {
        let z = z0 + (z1 - z0) * k as f64 / 5.0;
        let _ = writeln!(
            s,
            r##"<line x1="{ml}" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#ddd"/><text x="{2:.1}" y="{3:.1}" text-anchor="end">{z:.2}</text>"##,
            y(z),
            ml + pw,
            ml - 6.0,
            y(z) + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">θ (deg)</text>"#,
        ml + pw / 2.0,
        h - 15.0
    );
    let _ = writeln!(
        s,
        r#"<text transform="translate(18 {:.1}) rotate(-90)" text-anchor="middle">z ({unit})</text>"#,
        mt + ph / 2.0
    );
    let _ = writeln!(s, r#"<g clip-path="url(#plot)">"#);
    for l in &outline.loops {
        let (fill, stroke) = if !l.closed {
            ("none", "#d00")
        } else if l.wraps {
            ("none", "#777")
        } else if l.area > 0.0 {
            ("#9cc3ff", "#1450a0")
        } else {
            ("#ffd29c", "#b06000")
        };
        // Unwrapped angles may run past ±180: draw the copies one turn away too.
        for shift in [-360.0, 0.0, 360.0] {
            let mut pts = String::new();
            for p in &l.points {
                let _ = write!(pts, "{:.2},{:.2} ", x(p[0] + shift), y(p[1]));
            }
            let tag = if l.closed && !l.wraps {
                "polygon"
            } else {
                "polyline"
            };
            let _ = writeln!(
                s,
                r#"<{tag} points="{pts}" fill="{fill}" fill-opacity="0.8" stroke="{stroke}" stroke-width="1"/>"#
            );
        }
    }
    let _ = writeln!(s, "</g>");
    for m in marks {
        let (cx, cy) = (x(m.theta_deg), y(m.z));
        match m.kind {
            MarkKind::Ambiguity | MarkKind::SelfIntersection => {
                let _ = writeln!(
                    s,
                    r##"<path d="M{:.1},{:.1} l10,10 m0,-10 l-10,10" stroke="#d00" stroke-width="2.5"/>"##,
                    cx - 5.0,
                    cy - 5.0
                );
            }
            MarkKind::Hole | MarkKind::Other => {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{cx:.1}" cy="{cy:.1}" r="6" fill="none" stroke="#e0a000" stroke-width="2"/>"##
                );
            }
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-size="10">{}</text>"#,
            cx + 8.0,
            cy - 6.0,
            escape(&m.label)
        );
    }
    s.push_str("</svg>\n");
    s
}

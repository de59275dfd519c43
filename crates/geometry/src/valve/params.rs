//! The parameter file of the parametric reference valve (`meshes/reference_valve.toml`).
//!
//! Every length and angle is a string with its unit ("17.5 mm", "-12.5 deg"). Features are
//! given for one angular sector and repeated `sectors` times around the circumference;
//! sector k is centred at θ = (k + ½)·360°/sectors, so the mesh seam θ = 0 lies between
//! sectors. Angles of features are local to the sector (−180°/sectors .. +180°/sectors).

use super::units::{parse_angle, parse_length};
use crate::error::{GeometryError, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Raw file layout (strings with units), checked into [`ValveParams`].
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParams {
    valve: RawValve,
    resolution: RawResolution,
    spool: RawSpool,
    sleeve: RawSleeve,
    port: Vec<RawPort>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawValve {
    #[serde(default)]
    description: String,
    sectors: usize,
    interface_radius: String,
    radial_clearance: String,
    #[serde(default = "default_slice_depth")]
    slice_depth: String,
}

fn default_slice_depth() -> String {
    "0.05 mm".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawResolution {
    chord_error: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpool {
    bore_radius: String,
    z_start: String,
    z_end: String,
    #[serde(default)]
    groove: Vec<RawRect>,
    #[serde(default)]
    tank_hole: Vec<RawCircle>,
    #[serde(default)]
    tank_slot: Vec<RawRect>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSleeve {
    outer_radius: String,
    z_start: String,
    z_end: String,
    #[serde(default)]
    hole: Vec<RawCircle>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPort {
    name: String,
    z_min: String,
    z_max: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRect {
    #[serde(default)]
    name: String,
    angle_min: String,
    angle_max: String,
    z_min: String,
    z_max: String,
    #[serde(default)]
    depth: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCircle {
    #[serde(default)]
    port: String,
    angle: String,
    z: String,
    diameter: String,
}

/// A housing groove: port `name` collects the sleeve holes whose centre lies in `z_min..z_max`.
#[derive(Debug, Clone, PartialEq)]
pub struct PortBand {
    /// Port name (P, T, L, R, LG, RG, LS, ...).
    pub name: String,
    /// Band start along the axis, metres.
    pub z_min: f64,
    /// Band end along the axis, metres.
    pub z_max: f64,
}

/// A rectangle in the unrolled plane of one sector (radians, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct RectFeature {
    /// Label for messages.
    pub name: String,
    /// Local start angle, radians.
    pub angle_min: f64,
    /// Local end angle, radians.
    pub angle_max: f64,
    /// Axial start, metres.
    pub z_min: f64,
    /// Axial end, metres.
    pub z_max: f64,
    /// Groove depth below the spool surface, metres (grooves only).
    pub depth: f64,
}

/// A circle in the unrolled plane of one sector; its diameter is arc length at the interface.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleFeature {
    /// Port the hole opens into (sleeve holes), for checking against the bands.
    pub port: String,
    /// Local centre angle, radians.
    pub angle: f64,
    /// Axial centre, metres.
    pub z: f64,
    /// Diameter, metres.
    pub diameter: f64,
}

/// The checked parameters of the reference valve, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ValveParams {
    /// Free text copied to the manifest.
    pub description: String,
    /// Number of identical sectors around the circumference (1..=12).
    pub sectors: usize,
    /// Sleeve bore radius = interface radius, metres.
    pub interface_radius: f64,
    /// Spool radius = interface radius − clearance, metres.
    pub radial_clearance: f64,
    /// How far inside the walls the tool slices (written to the manifest), metres.
    pub slice_depth: f64,
    /// Largest facet-to-surface distance, metres.
    pub chord_error: f64,
    /// Spool bore radius (tank), metres.
    pub spool_bore_radius: f64,
    /// Spool axial extent, metres.
    pub spool_z: (f64, f64),
    /// Sleeve outer radius, metres.
    pub sleeve_outer_radius: f64,
    /// Sleeve axial extent, metres.
    pub sleeve_z: (f64, f64),
    /// Housing grooves.
    pub ports: Vec<PortBand>,
    /// Spool grooves (from the surface, `depth` deep).
    pub grooves: Vec<RectFeature>,
    /// Circular spool holes through to the bore (tank).
    pub tank_holes: Vec<CircleFeature>,
    /// Rectangular spool slots through to the bore (tank).
    pub tank_slots: Vec<RectFeature>,
    /// Circular sleeve holes through the wall.
    pub sleeve_holes: Vec<CircleFeature>,
}

/// A TOML error as one line: "line N: what".
pub(crate) fn toml_message(text: &str, e: &toml::de::Error) -> String {
    match e.span() {
        Some(sp) => {
            let line = text[..sp.start.min(text.len())].matches('\n').count() + 1;
            format!("line {line}: {}", e.message().trim())
        }
        None => e.message().trim().to_string(),
    }
}

impl ValveParams {
    /// Read and check a parameter file.
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| GeometryError::io(path, "reading", e))?;
        Self::parse(path, &text)
    }

    /// Parse and check parameter text; `path` is for messages.
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let cfg = |field: &str, message: String| GeometryError::Config {
            path: PathBuf::from(path),
            field: field.to_string(),
            message,
        };
        let raw: RawParams =
            toml::from_str(text).map_err(|e| cfg("(file)", toml_message(text, &e)))?;
        let len = |field: &str, v: &str| parse_length(v).map_err(|m| cfg(field, m));
        let ang = |field: &str, v: &str| parse_angle(v).map_err(|m| cfg(field, m));
        let rect = |field: String, r: &RawRect, need_depth: bool| -> Result<RectFeature> {
            let depth = match (&r.depth, need_depth) {
                (Some(d), true) => len(&format!("{field}.depth"), d)?,
                (None, true) => return Err(cfg(&field, "a groove needs depth = \"… mm\"".into())),
                (Some(_), false) => {
                    return Err(cfg(
                        &field,
                        "a tank slot goes through to the bore: no depth".into(),
                    ));
                }
                (None, false) => 0.0,
            };
            let f = RectFeature {
                name: r.name.clone(),
                angle_min: ang(&format!("{field}.angle_min"), &r.angle_min)?,
                angle_max: ang(&format!("{field}.angle_max"), &r.angle_max)?,
                z_min: len(&format!("{field}.z_min"), &r.z_min)?,
                z_max: len(&format!("{field}.z_max"), &r.z_max)?,
                depth,
            };
            if f.angle_max <= f.angle_min {
                return Err(cfg(
                    &format!("{field}.angle_max"),
                    format!("{} must exceed angle_min ({})", r.angle_max, r.angle_min),
                ));
            }
            if f.z_max <= f.z_min {
                return Err(cfg(
                    &format!("{field}.z_max"),
                    format!("{} must exceed z_min ({})", r.z_max, r.z_min),
                ));
            }
            Ok(f)
        };
        let circle = |field: String, c: &RawCircle| -> Result<CircleFeature> {
            let f = CircleFeature {
                port: c.port.clone(),
                angle: ang(&format!("{field}.angle"), &c.angle)?,
                z: len(&format!("{field}.z"), &c.z)?,
                diameter: len(&format!("{field}.diameter"), &c.diameter)?,
            };
            if f.diameter <= 0.0 {
                return Err(cfg(&field, "diameter must be positive".into()));
            }
            Ok(f)
        };
        let p = ValveParams {
            description: raw.valve.description.clone(),
            sectors: raw.valve.sectors,
            interface_radius: len("valve.interface_radius", &raw.valve.interface_radius)?,
            radial_clearance: len("valve.radial_clearance", &raw.valve.radial_clearance)?,
            slice_depth: len("valve.slice_depth", &raw.valve.slice_depth)?,
            chord_error: len("resolution.chord_error", &raw.resolution.chord_error)?,
            spool_bore_radius: len("spool.bore_radius", &raw.spool.bore_radius)?,
            spool_z: (
                len("spool.z_start", &raw.spool.z_start)?,
                len("spool.z_end", &raw.spool.z_end)?,
            ),
            sleeve_outer_radius: len("sleeve.outer_radius", &raw.sleeve.outer_radius)?,
            sleeve_z: (
                len("sleeve.z_start", &raw.sleeve.z_start)?,
                len("sleeve.z_end", &raw.sleeve.z_end)?,
            ),
            ports: raw
                .port
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    let band = PortBand {
                        name: b.name.clone(),
                        z_min: len(&format!("port[{i}].z_min"), &b.z_min)?,
                        z_max: len(&format!("port[{i}].z_max"), &b.z_max)?,
                    };
                    // Before the holes are put in bands: an inverted band holds none, and
                    // the hole would be blamed.
                    if band.z_max <= band.z_min {
                        return Err(cfg(
                            &format!("port[{i}].z_max"),
                            format!(
                                "{} must exceed z_min ({}): the band of port {} is inverted",
                                b.z_max, b.z_min, b.name
                            ),
                        ));
                    }
                    Ok(band)
                })
                .collect::<Result<_>>()?,
            grooves: raw
                .spool
                .groove
                .iter()
                .enumerate()
                .map(|(i, r)| rect(format!("spool.groove[{i}]"), r, true))
                .collect::<Result<_>>()?,
            tank_holes: raw
                .spool
                .tank_hole
                .iter()
                .enumerate()
                .map(|(i, c)| circle(format!("spool.tank_hole[{i}]"), c))
                .collect::<Result<_>>()?,
            tank_slots: raw
                .spool
                .tank_slot
                .iter()
                .enumerate()
                .map(|(i, r)| rect(format!("spool.tank_slot[{i}]"), r, false))
                .collect::<Result<_>>()?,
            sleeve_holes: raw
                .sleeve
                .hole
                .iter()
                .enumerate()
                .map(|(i, c)| circle(format!("sleeve.hole[{i}]"), c))
                .collect::<Result<_>>()?,
        };
        for (part, (z0, z1), (raw0, raw1)) in [
            ("spool", p.spool_z, (&raw.spool.z_start, &raw.spool.z_end)),
            (
                "sleeve",
                p.sleeve_z,
                (&raw.sleeve.z_start, &raw.sleeve.z_end),
            ),
        ] {
            if z1 <= z0 {
                return Err(cfg(
                    &format!("{part}.z_end"),
                    format!("{raw1} must exceed {part}.z_start ({raw0}): the part has no length"),
                ));
            }
        }
        if !(1..=12).contains(&p.sectors) {
            return Err(cfg("valve.sectors", "use 1 to 12 sectors".into()));
        }
        if !(p.radial_clearance >= 0.0 && p.radial_clearance < 0.05 * p.interface_radius) {
            return Err(cfg(
                "valve.radial_clearance",
                "must be ≥ 0 and small against the radius".into(),
            ));
        }
        check_chord_error(p.chord_error, p.interface_radius)
            .map_err(|m| cfg("resolution.chord_error", m))?;
        if !(p.spool_bore_radius > 0.0
            && p.spool_bore_radius < p.interface_radius - p.radial_clearance)
        {
            return Err(cfg("spool.bore_radius", "must lie inside the spool".into()));
        }
        if p.sleeve_outer_radius <= p.interface_radius {
            return Err(cfg(
                "sleeve.outer_radius",
                "must exceed the interface radius".into(),
            ));
        }
        for (i, h) in p.sleeve_holes.iter().enumerate() {
            let bands: Vec<&PortBand> = p.ports.iter().filter(|b| b.name == h.port).collect();
            if bands.is_empty() {
                return Err(cfg(
                    &format!("sleeve.hole[{i}].port"),
                    format!("'{}' is not a declared [[port]]", h.port),
                ));
            }
            if !bands.iter().any(|b| h.z >= b.z_min && h.z <= b.z_max) {
                return Err(cfg(
                    &format!("sleeve.hole[{i}].z"),
                    format!("the hole centre is outside every band of port {}", h.port),
                ));
            }
        }
        for (i, g) in p.grooves.iter().enumerate() {
            if g.depth <= 0.0
                || g.depth >= p.interface_radius - p.radial_clearance - p.spool_bore_radius
            {
                return Err(cfg(
                    &format!("spool.groove[{i}].depth"),
                    "must be inside the spool wall".into(),
                ));
            }
        }
        Ok(p)
    }

    /// Spool outer radius, metres.
    pub fn spool_radius(&self) -> f64 {
        self.interface_radius - self.radial_clearance
    }
}

/// Finest chord error the generator accepts, metres (0.1 µm). `flowareas mesh` simplifies the
/// unrolled outlines at 0.2 µm (`SweepOptions::simplify_tol`), so finer facets change no flow
/// area; they only multiply the triangles (the meridians grow as 1/√chord error, the hole
/// polygons too): 0.1 µm is ~3× the shipped meridians, 1e-9 mm would be ~300 000 meridians
/// and a run without end.
pub const MIN_CHORD_ERROR: f64 = 0.1e-6;

/// Whether `chord_error` (metres) is usable on a valve of `interface_radius` (metres):
/// at least [`MIN_CHORD_ERROR`] and below 1 % of the radius. The message says why and what
/// the value would have meant.
pub fn check_chord_error(chord_error: f64, interface_radius: f64) -> Result<(), String> {
    if !(chord_error > 0.0 && chord_error < 0.01 * interface_radius) {
        return Err(format!(
            "{:.3e} mm: must be positive and below 1 % of the interface radius ({:.4} mm)",
            chord_error * 1e3,
            0.01 * interface_radius * 1e3
        ));
    }
    if chord_error < MIN_CHORD_ERROR {
        let meridians = super::tube_mesher::uniform_meridians(interface_radius, chord_error);
        return Err(format!(
            "{:.3e} mm is finer than the smallest allowed, {:.4} mm: it would need {meridians} \
             meridians around the valve (the shipped 0.001 mm needs {}), hence millions of \
             triangles, while `flowareas mesh` simplifies outlines at 0.0002 mm so the finer \
             facets change no flow area. Use at least \"{:.4} mm\" (or --min-triangles for a \
             large benchmark mesh)",
            chord_error * 1e3,
            MIN_CHORD_ERROR * 1e3,
            super::tube_mesher::uniform_meridians(interface_radius, 1e-6),
            MIN_CHORD_ERROR * 1e3,
        ));
    }
    Ok(())
}

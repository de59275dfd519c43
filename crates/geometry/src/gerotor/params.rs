//! Parameters of the reference geroler (a ring of N rollers, an internal gear of N−1 teeth,
//! a port plate with one opening per chamber and a commutator disc that turns with the gear),
//! read from the `[gerotor]` table of a TOML file.
//!
//! Every length, volume and angle is a string with its unit (`"40 mm"`, `"60 cm³"`,
//! `"14 deg"`); unknown keys are errors so that a misspelt key is not silently ignored.
//!
//! | key | meaning | default | bounds |
//! |---|---|---|---|
//! | `name` | stem of the files written (`orbit_60` → `gerotor_orbit_60_rotor.stl` ...) | required | `[A-Za-z0-9_-]+` |
//! | `rollers` | N, rollers (external lobes); the rotor has N−1 teeth | 7 | 3 … 16 |
//! | `pitch_radius` | R, radius of the roller centres | "40 mm" | > 0 |
//! | `roller_radius` | r, radius of a roller | "10 mm" | 0 < r < smallest convex curvature radius of the trochoid |
//! | `eccentricity` | e, distance between rotor and stator axes | "4 mm" | 0 < e < R/N |
//! | `bore_radius` | stator bore between rollers (the rotor tips must clear it) | "38.5 mm" | rotor reach < bore ≤ √(R²−r²) |
//! | `outer_radius` | outside radius of the stator ring, plate and commutator | "60 mm" | > R + r |
//! | `displacement` *or* `width` | target displacement per revolution (the face width is computed from the profile's closed form), or the face width itself | required | > 0 |
//! | `rotor_segments_per_tooth` | polygon edges of the rotor outline per tooth | 360 | ≥ 24 |
//! | `roller_segments` | edges on the exposed arc of each roller | 150 | ≥ 12 |
//! | `bore_segments` | edges on the bore arc between two rollers | 8 | ≥ 1 |
//! | `opening_pitch_radius` | radius of the centres of the port-plate openings (one per chamber, in the valley between two rollers) | "33 mm" | |
//! | `opening_radius` | radius of a port-plate opening (a round hole) | "4 mm" | |
//! | `opening_segments` | polygon edges of an opening | 48 | ≥ 8 |
//! | `commutator_port_angle` | angular width of each of the 2(N−1) commutator ports (annular sectors, IN and OUT alternating) | "14 deg" | < 360°/(2(N−1)) |
//! | `commutator_port_radial_width` | radial width of a commutator port (covers the openings) | "11 mm" | > 2 × opening_radius |
//! | `commutator_port_segments` | edges on each arc of a commutator port | 16 | ≥ 2 |
//! | `plate_thickness` | axial length of the port-plate openings | "5 mm" | > 0 |
//! | `commutator_thickness` | axial length of the commutator ports | "5 mm" | > 0 |

use super::units::{Dimension, parse_quantity};
use crate::error::GeometryError;
use std::path::Path;

/// How the face width is set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WidthSpec {
    /// Target displacement per revolution (m³); the width follows from the closed form.
    Displacement(f64),
    /// Face width (m).
    Width(f64),
}

/// Parameters of the reference geroler, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct GerotorParams {
    /// Stem of the files written.
    pub name: String,
    /// N, number of rollers; the rotor has N−1 teeth.
    pub rollers: usize,
    /// R, radius of the roller centres (m).
    pub pitch_radius: f64,
    /// r, roller radius (m).
    pub roller_radius: f64,
    /// e, eccentricity (m).
    pub eccentricity: f64,
    /// Stator bore between the rollers (m).
    pub bore_radius: f64,
    /// Outside radius of the stator ring, plate and commutator (m).
    pub outer_radius: f64,
    /// Face width or target displacement.
    pub width: WidthSpec,
    /// Rotor outline edges per tooth.
    pub rotor_segments_per_tooth: usize,
    /// Edges on the exposed arc of each roller.
    pub roller_segments: usize,
    /// Edges on each bore arc.
    pub bore_segments: usize,
    /// Radius of the centres of the port-plate openings (m).
    pub opening_pitch_radius: f64,
    /// Radius of each round opening (m).
    pub opening_radius: f64,
    /// Edges of each opening polygon.
    pub opening_segments: usize,
    /// Angular width of each commutator port (rad).
    pub commutator_port_angle: f64,
    /// Radial width of each commutator port (m).
    pub commutator_port_radial_width: f64,
    /// Edges on each arc of a commutator port.
    pub commutator_port_segments: usize,
    /// Axial length of the openings (m).
    pub plate_thickness: f64,
    /// Axial length of the commutator ports (m).
    pub commutator_thickness: f64,
}

const KEYS: &[&str] = &[
    "name",
    "rollers",
    "pitch_radius",
    "roller_radius",
    "eccentricity",
    "bore_radius",
    "outer_radius",
    "displacement",
    "width",
    "rotor_segments_per_tooth",
    "roller_segments",
    "bore_segments",
    "opening_pitch_radius",
    "opening_radius",
    "opening_segments",
    "commutator_port_angle",
    "commutator_port_radial_width",
    "commutator_port_segments",
    "plate_thickness",
    "commutator_thickness",
];

impl GerotorParams {
    /// Read the `[gerotor]` table of a TOML file.
    pub fn from_file(path: &Path) -> Result<Self, GeometryError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| GeometryError::io(path, "reading", e))?;
        Self::from_toml_str(&text, path)
    }

    /// Parse TOML text; `path` is only used in error messages.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, GeometryError> {
        let cfg = |field: &str, message: String| GeometryError::Config {
            path: path.into(),
            field: field.into(),
            message,
        };
        let doc: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| cfg("(syntax)", e.to_string()))?;
        let table = doc
            .get("gerotor")
            .and_then(|v| v.as_table())
            .ok_or_else(|| {
                cfg(
                    "gerotor",
                    "no [gerotor] table: a gerotor parameter file starts with [gerotor]".into(),
                )
            })?;
        for key in table.keys() {
            if !KEYS.contains(&key.as_str()) {
                return Err(cfg(
                    &format!("gerotor.{key}"),
                    format!("unknown key; known keys: {}", KEYS.join(", ")),
                ));
            }
        }
        let get_q =
            |key: &str, dim: Dimension, default: Option<&str>| -> Result<f64, GeometryError> {
                let field = format!("gerotor.{key}");
                match table.get(key) {
                    Some(toml::Value::String(s)) => parse_quantity(s, dim, path, &field),
                    Some(other) => Err(cfg(
                        &field,
                        format!("expected a string with a unit such as \"4 mm\", found {other}"),
                    )),
                    None => match default {
                        Some(d) => parse_quantity(d, dim, path, &field),
                        None => Err(cfg(&field, "missing".into())),
                    },
                }
            };
        let get_n =
            |key: &str, default: usize, min: usize, max: usize| -> Result<usize, GeometryError> {
                let field = format!("gerotor.{key}");
                let n = match table.get(key) {
                    None => return Ok(default),
                    Some(toml::Value::Integer(i)) => *i,
                    Some(other) => {
                        return Err(cfg(&field, format!("expected an integer, found {other}")));
                    }
                };
                if n < min as i64 || n > max as i64 {
                    return Err(cfg(&field, format!("{n} is outside {min} … {max}")));
                }
                Ok(n as usize)
            };
        let name = match table.get("name") {
            Some(toml::Value::String(s))
                if !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') =>
            {
                s.clone()
            }
            Some(other) => {
                return Err(cfg(
                    "gerotor.name",
                    format!("expected a name of letters, digits, '_' or '-', found {other}"),
                ));
            }
            None => {
                return Err(cfg(
                    "gerotor.name",
                    "missing (e.g. name = \"orbit_60\")".into(),
                ));
            }
        };
        let width = match (
            table.contains_key("displacement"),
            table.contains_key("width"),
        ) {
            (true, false) => {
                WidthSpec::Displacement(get_q("displacement", Dimension::Volume, None)?)
            }
            (false, true) => WidthSpec::Width(get_q("width", Dimension::Length, None)?),
            (true, true) => {
                return Err(cfg(
                    "gerotor.width",
                    "give either displacement or width, not both".into(),
                ));
            }
            (false, false) => {
                return Err(cfg(
                    "gerotor.displacement",
                    "missing: give displacement = \"60 cm³\" or width = \"6 mm\"".into(),
                ));
            }
        };
        let p = GerotorParams {
            name,
            rollers: get_n("rollers", 7, 3, 16)?,
            pitch_radius: get_q("pitch_radius", Dimension::Length, Some("40 mm"))?,
            roller_radius: get_q("roller_radius", Dimension::Length, Some("10 mm"))?,
            eccentricity: get_q("eccentricity", Dimension::Length, Some("4 mm"))?,
            bore_radius: get_q("bore_radius", Dimension::Length, Some("38.5 mm"))?,
            outer_radius: get_q("outer_radius", Dimension::Length, Some("60 mm"))?,
            width,
            rotor_segments_per_tooth: get_n("rotor_segments_per_tooth", 360, 24, 100_000)?,
            roller_segments: get_n("roller_segments", 150, 12, 100_000)?,
            bore_segments: get_n("bore_segments", 8, 1, 10_000)?,
            opening_pitch_radius: get_q("opening_pitch_radius", Dimension::Length, Some("33 mm"))?,
            opening_radius: get_q("opening_radius", Dimension::Length, Some("4 mm"))?,
            opening_segments: get_n("opening_segments", 48, 8, 10_000)?,
            commutator_port_angle: get_q(
                "commutator_port_angle",
                Dimension::Angle,
                Some("14 deg"),
            )?,
            commutator_port_radial_width: get_q(
                "commutator_port_radial_width",
                Dimension::Length,
                Some("11 mm"),
            )?,
            commutator_port_segments: get_n("commutator_port_segments", 16, 2, 10_000)?,
            plate_thickness: get_q("plate_thickness", Dimension::Length, Some("5 mm"))?,
            commutator_thickness: get_q("commutator_thickness", Dimension::Length, Some("5 mm"))?,
        };
        p.check_simple_bounds(path)?;
        Ok(p)
    }

    /// Bounds that need no profile computation (the profile checks the rest).
    fn check_simple_bounds(&self, path: &Path) -> Result<(), GeometryError> {
        let cfg = |field: &str, message: String| {
            Err(GeometryError::Config {
                path: path.into(),
                field: format!("gerotor.{field}"),
                message,
            })
        };
        let mm = |x: f64| format!("{:.4} mm", x * 1e3);
        for (k, v) in [
            ("pitch_radius", self.pitch_radius),
            ("roller_radius", self.roller_radius),
            ("eccentricity", self.eccentricity),
            ("bore_radius", self.bore_radius),
            ("outer_radius", self.outer_radius),
            ("opening_radius", self.opening_radius),
            ("opening_pitch_radius", self.opening_pitch_radius),
            ("commutator_port_angle", self.commutator_port_angle),
            (
                "commutator_port_radial_width",
                self.commutator_port_radial_width,
            ),
            ("plate_thickness", self.plate_thickness),
            ("commutator_thickness", self.commutator_thickness),
        ] {
            if v <= 0.0 {
                return cfg(k, "must be positive".into());
            }
        }
        match self.width {
            WidthSpec::Displacement(v) if v <= 0.0 => {
                return cfg("displacement", "must be positive".into());
            }
            WidthSpec::Width(v) if v <= 0.0 => return cfg("width", "must be positive".into()),
            _ => {}
        }
        let n = self.rollers as f64;
        if self.eccentricity * n >= self.pitch_radius {
            return cfg(
                "eccentricity",
                format!(
                    "{} × N = {} reaches the pitch radius {}: the trochoid loops; use e < R/N",
                    mm(self.eccentricity),
                    mm(self.eccentricity * n),
                    mm(self.pitch_radius)
                ),
            );
        }
        if self.roller_radius >= self.pitch_radius * (std::f64::consts::PI / n).sin() {
            return cfg(
                "roller_radius",
                format!(
                    "rollers of {} overlap their neighbours at pitch radius {}",
                    mm(self.roller_radius),
                    mm(self.pitch_radius)
                ),
            );
        }
        let limit = (self.pitch_radius.powi(2) - self.roller_radius.powi(2)).sqrt();
        if self.bore_radius > limit {
            return cfg(
                "bore_radius",
                format!(
                    "{} is beyond √(R²−r²) = {}: the cavity would have pockets behind the rollers",
                    mm(self.bore_radius),
                    mm(limit)
                ),
            );
        }
        if self.outer_radius <= self.pitch_radius + self.roller_radius {
            return cfg(
                "outer_radius",
                format!(
                    "must exceed R + r = {}",
                    mm(self.pitch_radius + self.roller_radius)
                ),
            );
        }
        let pitch = std::f64::consts::PI / (n - 1.0);
        if self.commutator_port_angle >= pitch {
            return cfg(
                "commutator_port_angle",
                format!(
                    "{:.3} deg leaves no land between the IN and OUT ports (pitch {:.3} deg)",
                    self.commutator_port_angle.to_degrees(),
                    pitch.to_degrees()
                ),
            );
        }
        if self.commutator_port_radial_width <= 2.0 * self.opening_radius {
            return cfg(
                "commutator_port_radial_width",
                "must exceed the opening diameter, so that a port covers an opening radially"
                    .into(),
            );
        }
        let half = self.commutator_port_radial_width / 2.0;
        if self.opening_pitch_radius - half <= 0.0
            || self.opening_pitch_radius + half >= self.outer_radius
        {
            return cfg(
                "opening_pitch_radius",
                "the commutator ports around it must lie between the axis and the outer radius"
                    .into(),
            );
        }
        Ok(())
    }
}

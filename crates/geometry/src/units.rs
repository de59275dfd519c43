//! Quantities with units as people write them in parameter files and manifests ("17.5 mm",
//! "60 cm³", "1.5 deg"), parsed to SI at the edge. The one parser for the valve and the
//! gerotor inputs.

use crate::error::GeometryError;
use std::path::Path;

/// A length unit of mesh coordinates or of a configuration value, with its size in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LengthUnit {
    /// The spelling used in files ("mm").
    pub name: &'static str,
    /// Metres per unit.
    pub metres: f64,
}

/// The length units understood, in the order they are suggested in messages.
pub const LENGTH_UNITS: [LengthUnit; 6] = [
    LengthUnit {
        name: "mm",
        metres: 1e-3,
    },
    LengthUnit {
        name: "m",
        metres: 1.0,
    },
    LengthUnit {
        name: "cm",
        metres: 1e-2,
    },
    LengthUnit {
        name: "um",
        metres: 1e-6,
    },
    LengthUnit {
        name: "in",
        metres: 0.0254,
    },
    LengthUnit {
        name: "µm",
        metres: 1e-6,
    },
];

/// Look up a length unit by name ("mm", "m", "cm", "um" or "µm", "in").
pub fn length_unit(name: &str) -> Option<LengthUnit> {
    let name = name.trim().replace('μ', "µ");
    LENGTH_UNITS.iter().copied().find(|u| u.name == name)
}

/// What a configuration value measures, and so which unit words it accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// Length, to metres: `m`, `mm`, `cm`, `µm`/`um`, `in`.
    Length,
    /// Volume, to cubic metres: `m³`, `cm³`, `mm³`, `cc`, `l`/`L` (ASCII `m3`, `cm^3` accepted).
    Volume,
    /// Angle, to radians: `deg`, `°`, `rad`.
    Angle,
    /// Area, to square metres: `m²`, `mm²`, `cm²`.
    Area,
}

impl Dimension {
    fn example(self) -> &'static str {
        match self {
            Dimension::Length => "\"17.5 mm\"",
            Dimension::Volume => "\"60 cm³\"",
            Dimension::Angle => "\"14 deg\"",
            Dimension::Area => "\"2 mm²\"",
        }
    }

    fn accepted(self) -> &'static str {
        match self {
            Dimension::Length => "mm, m, cm, um or in",
            Dimension::Volume => "cm³, mm³, m³, cc or l",
            Dimension::Angle => "deg or rad",
            Dimension::Area => "mm², cm² or m²",
        }
    }

    fn factor(self, unit: &str) -> Option<f64> {
        if self == Dimension::Length {
            return length_unit(unit).map(|u| u.metres);
        }
        let u = unit
            .replace('³', "3")
            .replace('²', "2")
            .replace('^', "")
            .replace(['μ', 'µ'], "u");
        match self {
            Dimension::Length => None,
            Dimension::Volume => match u.as_str() {
                "m3" => Some(1.0),
                "l" | "L" => Some(1e-3),
                "cm3" | "cc" => Some(1e-6),
                "mm3" => Some(1e-9),
                _ => None,
            },
            Dimension::Angle => match u.as_str() {
                "rad" => Some(1.0),
                "deg" | "°" => Some(std::f64::consts::PI / 180.0),
                _ => None,
            },
            Dimension::Area => match u.as_str() {
                "m2" => Some(1.0),
                "cm2" => Some(1e-4),
                "mm2" => Some(1e-6),
                _ => None,
            },
        }
    }
}

/// Parse `"<number> <unit>"` into SI; the message says what is wrong and what to write.
pub fn parse_value(text: &str, dim: Dimension) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    let value: f64 = num.parse().map_err(|_| {
        format!(
            "'{t}' is not a number and a unit: write e.g. {}",
            dim.example()
        )
    })?;
    if !value.is_finite() {
        return Err(format!("'{t}' is not a finite number"));
    }
    if unit.is_empty() {
        return Err(format!(
            "'{t}' has no unit: write a number and a unit, e.g. {}",
            dim.example()
        ));
    }
    let factor = dim.factor(unit).ok_or_else(|| {
        format!(
            "'{t}': unknown unit '{unit}' for a {dim:?} value: use {}",
            dim.accepted()
        )
    })?;
    Ok(value * factor)
}

/// Parse `"<number> <unit>"` into SI. `file` and `field` only go into the error message.
pub fn parse_quantity(
    text: &str,
    dim: Dimension,
    file: &Path,
    field: &str,
) -> Result<f64, GeometryError> {
    parse_value(text, dim).map_err(|message| GeometryError::Config {
        path: file.into(),
        field: field.into(),
        message,
    })
}

/// Parse a length such as "17.5 mm" or "20 um" to metres.
pub fn parse_length(text: &str) -> Result<f64, String> {
    parse_value(text, Dimension::Length)
}

/// Parse an angle such as "1.5 deg", "1.5°" or "0.02 rad" to radians.
pub fn parse_angle(text: &str) -> Result<f64, String> {
    parse_value(text, Dimension::Angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_volumes_angles_areas_parse_to_si() {
        let p = Path::new("x.toml");
        assert_eq!(parse_length("17.5 mm").unwrap(), 17.5e-3);
        assert_eq!(parse_length("2mm").unwrap(), 2e-3);
        assert!((parse_length("20 um").unwrap() - 20e-6).abs() < 1e-18);
        assert!((parse_length("20 µm").unwrap() - 20e-6).abs() < 1e-18);
        assert!((parse_length("1 in").unwrap() - 0.0254).abs() < 1e-18);
        assert!((parse_angle("180 deg").unwrap() - std::f64::consts::PI).abs() < 1e-15);
        assert!((parse_angle("90°").unwrap() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert_eq!(
            parse_quantity("40 mm", Dimension::Length, p, "a").unwrap(),
            0.04
        );
        assert!(
            (parse_quantity("60 cm³", Dimension::Volume, p, "a").unwrap() - 60e-6).abs() < 1e-18
        );
        assert!(
            (parse_quantity("185cm^3", Dimension::Volume, p, "a").unwrap() - 185e-6).abs() < 1e-18
        );
        assert!((parse_quantity("2 mm²", Dimension::Area, p, "a").unwrap() - 2e-6).abs() < 1e-20);
    }

    #[test]
    fn missing_or_wrong_units_name_the_field() {
        let p = Path::new("x.toml");
        let e = parse_quantity("40", Dimension::Length, p, "gerotor.pitch_radius").unwrap_err();
        assert!(e.to_string().contains("gerotor.pitch_radius"), "{e}");
        assert!(e.to_string().contains("no unit"), "{e}");
        let e = parse_quantity("40 bar", Dimension::Length, p, "f").unwrap_err();
        assert!(e.to_string().contains("unknown unit 'bar'"), "{e}");
        assert!(parse_quantity("abc mm", Dimension::Length, p, "f").is_err());
        assert!(parse_angle("3 furlongs").is_err());
    }
}

//! Quantities with units, as people write them in parameter files and manifests
//! (`"40 mm"`, `"60 cm³"`, `"14 deg"`), parsed into SI at the edge.

use crate::error::GeometryError;
use std::path::Path;

/// What a configuration value measures, and so which unit words it accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// Length, to metres: `m`, `mm`, `cm`, `µm`/`um`.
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

    fn factor(self, unit: &str) -> Option<f64> {
        let u = unit
            .replace('³', "3")
            .replace('²', "2")
            .replace('^', "")
            .replace(['μ', 'µ'], "u");
        match self {
            Dimension::Length => match u.as_str() {
                "m" => Some(1.0),
                "cm" => Some(1e-2),
                "mm" => Some(1e-3),
                "um" => Some(1e-6),
                _ => None,
            },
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

/// Parse `"<number> <unit>"` into SI. `file` and `field` only go into the error message.
pub fn parse_quantity(
    text: &str,
    dim: Dimension,
    file: &Path,
    field: &str,
) -> Result<f64, GeometryError> {
    let err = |message: String| GeometryError::Config {
        path: file.into(),
        field: field.into(),
        message,
    };
    let t = text.trim();
    let split = t
        .char_indices()
        .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    if unit.is_empty() {
        return Err(err(format!(
            "'{t}' has no unit: write a number and a unit, e.g. {}",
            dim.example()
        )));
    }
    let value: f64 = num.parse().map_err(|_| {
        err(format!(
            "'{num}' is not a number: write e.g. {}",
            dim.example()
        ))
    })?;
    if !value.is_finite() {
        return Err(err(format!("'{t}' is not a finite number")));
    }
    let factor = dim.factor(unit).ok_or_else(|| {
        err(format!(
            "unknown unit '{unit}' for a {dim:?} value: write e.g. {}",
            dim.example()
        ))
    })?;
    Ok(value * factor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_volumes_angles_parse_to_si() {
        let p = Path::new("x.toml");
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
        assert!(
            (parse_quantity("180 deg", Dimension::Angle, p, "a").unwrap() - std::f64::consts::PI)
                .abs()
                < 1e-15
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
    }
}

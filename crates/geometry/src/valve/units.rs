//! Values with units as people write them in parameter files and manifests ("17.5 mm",
//! "1.5 deg"), parsed to SI at the edge.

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
    LENGTH_UNITS.iter().copied().find(|u| u.name == name.trim())
}

fn split_value(text: &str) -> Option<(f64, &str)> {
    let text = text.trim();
    let end = text
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .unwrap_or(text.len());
    // "1e" followed by a unit like "em" cannot happen with our units; "2 mm" and "2mm" work.
    let (num, unit) = text.split_at(end);
    let value: f64 = num.trim().parse().ok()?;
    value.is_finite().then_some((value, unit.trim()))
}

/// Parse a length such as "17.5 mm" or "20 um" to metres; the message says what is expected.
pub fn parse_length(text: &str) -> Result<f64, String> {
    let (value, unit) = split_value(text).ok_or_else(|| {
        format!("'{text}' is not a length: write a number and a unit, e.g. \"17.5 mm\"")
    })?;
    let u = length_unit(unit).ok_or_else(|| {
        format!("'{text}': unknown length unit '{unit}': use mm, m, cm, um or in")
    })?;
    Ok(value * u.metres)
}

/// Parse an angle such as "1.5 deg", "1.5°" or "0.02 rad" to radians.
pub fn parse_angle(text: &str) -> Result<f64, String> {
    let (value, unit) = split_value(text).ok_or_else(|| {
        format!("'{text}' is not an angle: write a number and a unit, e.g. \"1.5 deg\"")
    })?;
    match unit {
        "deg" | "°" => Ok(value.to_radians()),
        "rad" => Ok(value),
        _ => Err(format!(
            "'{text}': unknown angle unit '{unit}': use deg or rad"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_and_angles_parse_to_si() {
        assert_eq!(parse_length("17.5 mm").unwrap(), 17.5e-3);
        assert_eq!(parse_length("2mm").unwrap(), 2e-3);
        assert!((parse_length("20 um").unwrap() - 20e-6).abs() < 1e-18);
        assert!((parse_angle("180 deg").unwrap() - std::f64::consts::PI).abs() < 1e-15);
        assert!(
            parse_length("17.5")
                .unwrap_err()
                .contains("unknown length unit")
        );
        assert!(parse_length("abc mm").is_err());
        assert!(parse_angle("3 furlongs").is_err());
    }
}

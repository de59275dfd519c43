//! Arithmetic on config values written as `"<number> <unit>"` strings (or bare numbers), as
//! a sweep needs them: add an offset in the same unit, scale by a ratio, negate for the
//! mirrored feature of a symmetric valve. The unit string is kept as written.

use crate::units::normalise_unit;

/// A number and the unit written after it (empty for a bare number).
#[derive(Debug, Clone, PartialEq)]
pub struct QuantityText {
    /// The number.
    pub number: f64,
    /// The unit as written (e.g. `N·m`, `deg`), empty when dimensionless.
    pub unit: String,
}

impl QuantityText {
    /// Parse `"0.15 N·m"`, `"-2.5deg"`, `"1e-3 m³"`, `"0.5"`.
    pub fn parse(text: &str) -> Option<Self> {
        let t = text.trim();
        let mut end = 0;
        let bytes = t.as_bytes();
        // The longest prefix that parses as a number ("1e-3" but not the "m" of "1 m").
        for i in 1..=bytes.len() {
            if t.is_char_boundary(i) && t[..i].parse::<f64>().is_ok() {
                end = i;
            }
        }
        if end == 0 {
            return None;
        }
        Some(QuantityText {
            number: t[..end].parse().ok()?,
            unit: t[end..].trim().to_string(),
        })
    }

    /// From a TOML value: a string with a unit, or a bare number.
    pub fn from_value(v: &toml::Value) -> Option<Self> {
        match v {
            toml::Value::String(s) => Self::parse(s),
            toml::Value::Float(x) => Some(QuantityText {
                number: *x,
                unit: String::new(),
            }),
            toml::Value::Integer(i) => Some(QuantityText {
                number: *i as f64,
                unit: String::new(),
            }),
            _ => None,
        }
    }

    /// Back to a TOML value: a string when there is a unit, a float otherwise.
    pub fn to_value(&self) -> toml::Value {
        if self.unit.is_empty() {
            toml::Value::Float(self.number)
        } else {
            toml::Value::String(self.to_string())
        }
    }

    /// The same quantity with the number negated.
    pub fn negated(&self) -> Self {
        QuantityText {
            number: -self.number,
            unit: self.unit.clone(),
        }
    }

    /// Whether two units are the same after normalisation (`N·m` = `N*m` = `Nm`).
    pub fn same_unit(&self, other: &QuantityText) -> bool {
        normalise_unit(&self.unit) == normalise_unit(&other.unit)
    }

    /// `self + delta`, which must be in the same unit.
    pub fn plus(&self, delta: &QuantityText) -> Result<Self, String> {
        if !self.same_unit(delta) {
            return Err(format!(
                "cannot add \"{delta}\" to \"{self}\": write the offset in the unit of the value (`{}`)",
                self.unit
            ));
        }
        Ok(QuantityText {
            number: self.number + delta.number,
            unit: self.unit.clone(),
        })
    }

    /// `self · factor`, the factor dimensionless.
    pub fn times(&self, factor: &QuantityText) -> Result<Self, String> {
        if !factor.unit.is_empty() {
            return Err(format!("a scale factor is a bare number, not \"{factor}\""));
        }
        Ok(QuantityText {
            number: self.number * factor.number,
            unit: self.unit.clone(),
        })
    }

    /// The value in degrees, for angle units (`deg`, `°`, `rad`).
    pub fn degrees(&self) -> Option<f64> {
        match normalise_unit(&self.unit).as_str() {
            "deg" | "°" | "degree" | "degrees" => Some(self.number),
            "rad" => Some(self.number.to_degrees()),
            _ => None,
        }
    }

    /// The value as a dimensionless ratio (bare number, or `%`).
    pub fn ratio(&self) -> Option<f64> {
        match self.unit.trim() {
            "" => Some(self.number),
            "%" => Some(self.number / 100.0),
            _ => None,
        }
    }
}

impl std::fmt::Display for QuantityText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Rust's shortest round-trip form, so a written value reads back to the same number.
        if self.unit.is_empty() {
            write!(f, "{}", self.number)
        } else {
            write!(f, "{} {}", self.number, self.unit)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_offsets_scales_and_negates() {
        let q = QuantityText::parse("0.15 N·m").unwrap();
        assert_eq!(q.number, 0.15);
        assert_eq!(q.unit, "N·m");
        let e = QuantityText::parse("1e-3 m³").unwrap();
        assert_eq!((e.number, e.unit.as_str()), (1e-3, "m³"));
        let m = QuantityText::parse("1 m").unwrap();
        assert_eq!((m.number, m.unit.as_str()), (1.0, "m"));
        let d = QuantityText::parse("-2.5deg").unwrap();
        assert_eq!(d.degrees(), Some(-2.5));
        assert_eq!(d.negated().to_string(), "2.5 deg");
        let sum = q.plus(&QuantityText::parse("0.05 N·m").unwrap()).unwrap();
        assert!((sum.number - 0.2).abs() < 1e-15);
        assert!(q.plus(&QuantityText::parse("1 bar").unwrap()).is_err());
        let half = q.times(&QuantityText::parse("0.5").unwrap()).unwrap();
        assert_eq!(half.to_string(), "0.075 N·m");
        assert!(q.times(&QuantityText::parse("2 bar").unwrap()).is_err());
        assert_eq!(QuantityText::parse("42 %").unwrap().ratio(), Some(0.42));
        assert!(QuantityText::parse("bar").is_none());
        assert_eq!(
            QuantityText::from_value(&toml::Value::Integer(3))
                .unwrap()
                .to_value(),
            toml::Value::Float(3.0)
        );
    }
}

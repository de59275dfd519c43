//! Units the tractor's files need beyond [`crate::units::Kind`] (mass, force, speed,
//! frequency, cornering stiffness, pump displacement), read from the same [`Quantity`] strings
//! with the same spelling rules ([`normalise_unit`]). Kept here so units.rs stays untouched
//! while the simulator changes; these kinds can move into `Kind` later unchanged.

use std::f64::consts::PI;
use std::path::Path;

use crate::error::SimError;
use crate::units::{Quantity, normalise_unit};

/// Physical kinds of the tractor's files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExtKind {
    /// kg.
    Mass,
    /// N/rad, the cornering stiffness of a tyre or an axle.
    CorneringStiffness,
    /// m/s.
    Speed,
    /// Hz.
    Frequency,
    /// m³/rad, a pump's or motor's displacement.
    Displacement,
}

impl ExtKind {
    fn name(self) -> &'static str {
        match self {
            ExtKind::Mass => "mass",
            ExtKind::CorneringStiffness => "cornering stiffness",
            ExtKind::Speed => "speed",
            ExtKind::Frequency => "frequency",
            ExtKind::Displacement => "displacement",
        }
    }

    fn units(self) -> &'static [(&'static str, f64)] {
        match self {
            ExtKind::Mass => &[("kg", 1.0), ("t", 1e3)],
            ExtKind::CorneringStiffness => &[
                ("N/rad", 1.0),
                ("kN/rad", 1e3),
                ("N/deg", 180.0 / PI),
                ("kN/deg", 180e3 / PI),
            ],
            ExtKind::Speed => &[("m/s", 1.0), ("km/h", 1.0 / 3.6)],
            ExtKind::Frequency => &[("Hz", 1.0)],
            ExtKind::Displacement => &[
                ("cm3/rev", 1e-6 / (2.0 * PI)),
                ("m3/rad", 1.0),
                ("L/rev", 1e-3 / (2.0 * PI)),
            ],
        }
    }
}

/// `"30 km/h"` → (30, "km/h").
fn split(text: &str) -> Option<(f64, &str)> {
    let text = text.trim();
    let mut end = 0;
    let b = text.as_bytes();
    while end < b.len() {
        let ch = b[end];
        let exp = (ch == b'e' || ch == b'E')
            && end > 0
            && b.get(end + 1)
                .is_some_and(|n| n.is_ascii_digit() || *n == b'-' || *n == b'+');
        if ch.is_ascii_digit() || ch == b'.' || ch == b'-' || ch == b'+' || exp {
            end += 1;
        } else {
            break;
        }
    }
    Some((text[..end].parse().ok()?, text[end..].trim()))
}

/// The value in SI units, checked against `lo..=hi`; errors name the file and the key.
pub fn si_ext(
    q: &Quantity,
    kind: ExtKind,
    file: &Path,
    key: &str,
    lo: f64,
    hi: f64,
) -> Result<f64, SimError> {
    let units = kind
        .units()
        .iter()
        .map(|(u, _)| *u)
        .collect::<Vec<_>>()
        .join(", ");
    let text = match q {
        Quantity::Number(x) => {
            return Err(SimError::value(
                file,
                key,
                format!(
                    "missing unit: {x} is a {}; write it as a string with a unit, e.g. \"{x} {}\" (units: {units})",
                    kind.name(),
                    kind.units()[0].0
                ),
            ));
        }
        Quantity::Text(t) => t,
    };
    let (number, unit) = split(text).ok_or_else(|| {
        SimError::value(
            file,
            key,
            format!("\"{text}\" is not \"<number> <unit>\" (e.g. \"30 km/h\")"),
        )
    })?;
    let factor = kind
        .units()
        .iter()
        .find(|(u, _)| *u == normalise_unit(unit))
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            SimError::value(
                file,
                key,
                format!(
                    "unit `{unit}` in \"{text}\" is not a unit of {}; use one of: {units}",
                    kind.name()
                ),
            )
        })?;
    let v = number * factor;
    if !v.is_finite() || v < lo || v > hi {
        return Err(SimError::value(
            file,
            key,
            format!(
                "{text} is out of bounds [{lo:e}, {hi:e}] (SI units, {})",
                kind.name()
            ),
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        let p = Path::new("m.toml");
        let q = |s: &str| Quantity::Text(s.into());
        let v = si_ext(&q("30 km/h"), ExtKind::Speed, p, "k", 0.0, 100.0).unwrap();
        assert!((v - 8.333_333_333).abs() < 1e-8);
        let v = si_ext(&q("8.5 t"), ExtKind::Mass, p, "k", 0.0, 1e5).unwrap();
        assert_eq!(v, 8500.0);
        let v = si_ext(&q("45 cm³/rev"), ExtKind::Displacement, p, "k", 0.0, 1.0).unwrap();
        assert!((v - 45e-6 / (2.0 * PI)).abs() < 1e-15);
        let v = si_ext(
            &q("120 kN/rad"),
            ExtKind::CorneringStiffness,
            p,
            "k",
            0.0,
            1e7,
        )
        .unwrap();
        assert_eq!(v, 120e3);
        let e = si_ext(&q("30 bar"), ExtKind::Speed, p, "vehicle.speed", 0.0, 100.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml") && e.contains("vehicle.speed") && e.contains("km/h"),
            "{e}"
        );
        let e = si_ext(&Quantity::Number(3.0), ExtKind::Frequency, p, "f", 0.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing unit"), "{e}");
        let e = si_ext(&q("300 km/h"), ExtKind::Speed, p, "s", 0.0, 20.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("out of bounds"), "{e}");
    }
}

//! Quantities with units in config files: `"25 cm³"`, `"150 bar"`, `"0.2 N·m"`, `"10 rpm"`.
//!
//! Config values that carry a unit are strings `"<number> <unit>"`; they are parsed at the edge
//! into SI `f64` and checked against the [`Kind`] the key expects, so a wrong or missing unit is
//! an error naming the file and the key.

use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;

use crate::error::SimError;

/// A raw value from a config file: a string with a unit, or a bare number (dimensionless only).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum Quantity {
    /// `"150 bar"`.
    Text(String),
    /// A bare number, accepted only where the quantity is dimensionless.
    Number(f64),
}

/// The physical kind a key expects; each kind lists the units it accepts and their SI factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Pa.
    Pressure,
    /// m³.
    Volume,
    /// m².
    Area,
    /// m.
    Length,
    /// rad.
    Angle,
    /// rad/s.
    AngularSpeed,
    /// m³/s.
    Flow,
    /// N·m.
    Torque,
    /// N·m/rad.
    RotationalStiffness,
    /// N·m·s/rad.
    RotationalDamping,
    /// N·m/(rad·s), the integral gain of a PID on angle.
    IntegralGain,
    /// kg·m².
    Inertia,
    /// m²/s.
    KinematicViscosity,
    /// kg/m³.
    Density,
    /// s.
    Time,
    /// m³/(s·Pa), flow gain of a relief or check valve.
    FlowGain,
    /// Dimensionless (bare number or `%`).
    Ratio,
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
    /// N·m/Pa, a torque that grows with a pressure (pressure-dependent friction).
    TorquePerPressure,
    /// m³/Pa, hydraulic capacitance (fluid stored per unit pressure rise).
    Capacitance,
}

/// Whether some [`Kind`] accepts `unit` (any spelling [`normalise_unit`] accepts), other than
/// the bare number: so that the tail of a label such as `2_spool.stl` is not taken for one. A
/// kind missing from the list only leaves its units' sweep labels as written in metrics.csv.
pub fn is_known_unit(unit: &str) -> bool {
    use Kind::*;
    const ALL: [Kind; 24] = [
        Pressure,
        Volume,
        Area,
        Length,
        Angle,
        AngularSpeed,
        Flow,
        Torque,
        RotationalStiffness,
        RotationalDamping,
        IntegralGain,
        Inertia,
        KinematicViscosity,
        Density,
        Time,
        FlowGain,
        Ratio,
        Mass,
        CorneringStiffness,
        Speed,
        Frequency,
        Displacement,
        TorquePerPressure,
        Capacitance,
    ];
    !unit.trim().is_empty() && ALL.iter().any(|k| k.factor(unit).is_some())
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Pressure => "pressure",
            Kind::Volume => "volume",
            Kind::Area => "area",
            Kind::Length => "length",
            Kind::Angle => "angle",
            Kind::AngularSpeed => "angular speed",
            Kind::Flow => "flow",
            Kind::Torque => "torque",
            Kind::RotationalStiffness => "rotational stiffness",
            Kind::RotationalDamping => "rotational damping",
            Kind::IntegralGain => "integral gain",
            Kind::Inertia => "inertia",
            Kind::KinematicViscosity => "kinematic viscosity",
            Kind::Density => "density",
            Kind::Time => "time",
            Kind::FlowGain => "flow gain",
            Kind::Ratio => "ratio",
            Kind::Mass => "mass",
            Kind::CorneringStiffness => "cornering stiffness",
            Kind::Speed => "speed",
            Kind::Frequency => "frequency",
            Kind::Displacement => "displacement",
            Kind::TorquePerPressure => "torque per pressure",
            Kind::Capacitance => "hydraulic capacitance",
        }
    }

    /// Accepted units (normalised spelling, see [`normalise_unit`]) with their SI factor.
    fn units(self) -> &'static [(&'static str, f64)] {
        const DEG: f64 = PI / 180.0;
        match self {
            Kind::Pressure => &[
                ("Pa", 1.0),
                ("kPa", 1e3),
                ("MPa", 1e6),
                ("GPa", 1e9),
                ("bar", 1e5),
            ],
            Kind::Volume => &[
                ("m3", 1.0),
                ("L", 1e-3),
                ("l", 1e-3),
                ("cm3", 1e-6),
                ("mm3", 1e-9),
            ],
            Kind::Area => &[("m2", 1.0), ("cm2", 1e-4), ("mm2", 1e-6)],
            Kind::Length => &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("um", 1e-6)],
            Kind::Angle => &[("rad", 1.0), ("deg", DEG)],
            Kind::AngularSpeed => &[("rad/s", 1.0), ("deg/s", DEG), ("rpm", 2.0 * PI / 60.0)],
            Kind::Flow => &[
                ("m3/s", 1.0),
                ("L/min", 1e-3 / 60.0),
                ("l/min", 1e-3 / 60.0),
                ("cm3/s", 1e-6),
            ],
            Kind::Torque => &[("N.m", 1.0), ("Nm", 1.0)],
            Kind::RotationalStiffness => &[("N.m/rad", 1.0), ("N.m/deg", 1.0 / DEG)],
            Kind::RotationalDamping => &[("N.m.s/rad", 1.0), ("N.m.s/deg", 1.0 / DEG)],
            Kind::IntegralGain => &[("N.m/(rad.s)", 1.0), ("N.m/(deg.s)", 1.0 / DEG)],
            Kind::Inertia => &[("kg.m2", 1.0), ("kg.cm2", 1e-4)],
            Kind::KinematicViscosity => &[("m2/s", 1.0), ("mm2/s", 1e-6), ("cSt", 1e-6)],
            Kind::Density => &[("kg/m3", 1.0)],
            Kind::Time => &[("s", 1.0), ("ms", 1e-3)],
            Kind::FlowGain => &[
                ("m3/(s.Pa)", 1.0),
                ("L/min/bar", 1e-3 / 60.0 / 1e5),
                ("(L/min)/bar", 1e-3 / 60.0 / 1e5),
                ("cm3/s/bar", 1e-6 / 1e5),
            ],
            Kind::Ratio => &[("", 1.0), ("%", 0.01)],
            Kind::Mass => &[("kg", 1.0), ("t", 1e3)],
            Kind::CorneringStiffness => &[
                ("N/rad", 1.0),
                ("kN/rad", 1e3),
                ("N/deg", 1.0 / DEG),
                ("kN/deg", 1e3 / DEG),
            ],
            Kind::Speed => &[("m/s", 1.0), ("km/h", 1.0 / 3.6)],
            Kind::Frequency => &[("Hz", 1.0)],
            Kind::Displacement => &[
                ("cm3/rev", 1e-6 / (2.0 * PI)),
                ("m3/rad", 1.0),
                ("L/rev", 1e-3 / (2.0 * PI)),
            ],
            Kind::TorquePerPressure => &[("N.m/Pa", 1.0), ("N.m/bar", 1e-5), ("N.m/MPa", 1e-6)],
            Kind::Capacitance => &[
                ("m3/Pa", 1.0),
                ("mm3/bar", 1e-9 / 1e5),
                ("cm3/bar", 1e-6 / 1e5),
                ("L/bar", 1e-3 / 1e5),
            ],
        }
    }

    /// SI factor of `unit` (any spelling [`normalise_unit`] accepts) if it is a unit of this
    /// kind: `Kind::Angle.factor("°") == Some(π/180)`.
    pub fn factor(self, unit: &str) -> Option<f64> {
        let unit = normalise_unit(unit);
        self.units()
            .iter()
            .find(|(u, _)| *u == unit)
            .map(|(_, f)| *f)
    }

    fn examples(self) -> String {
        self.units()
            .iter()
            .filter(|(u, _)| !u.is_empty())
            .map(|(u, _)| *u)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Unit spelling normalised so that `N·m`, `N*m`, `N m` and `N.m`, `cm³` and `cm3`, `°` and `deg`
/// compare equal.
pub fn normalise_unit(unit: &str) -> String {
    let mut out = String::new();
    for c in unit.trim().chars() {
        match c {
            '·' | '*' | '⋅' => out.push('.'),
            ' ' => out.push('.'),
            '³' => out.push('3'),
            '²' => out.push('2'),
            '°' => out.push_str("deg"),
            'µ' | 'μ' => out.push('u'),
            _ => out.push(c),
        }
    }
    out
}

/// Split `"150 bar"` into its number and unit; the unit may be empty.
fn split_number(text: &str) -> Option<(f64, &str)> {
    let text = text.trim();
    let end = text
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '-'
                || c == '+'
                || ((c == 'e' || c == 'E')
                    && text[i + 1..]
                        .chars()
                        .next()
                        .is_some_and(|n| n.is_ascii_digit() || n == '-' || n == '+')))
        })
        .map(|(i, _)| i)
        .unwrap_or(text.len());
    let number: f64 = text[..end].parse().ok()?;
    Some((number, text[end..].trim()))
}

impl Quantity {
    /// The value in SI units, if its unit fits `kind`; the error names `file` and `key`.
    pub fn si(&self, kind: Kind, file: &Path, key: &str) -> Result<f64, SimError> {
        let value = match self {
            Quantity::Number(x) => {
                if kind == Kind::Ratio {
                    *x
                } else {
                    return Err(SimError::value(
                        file,
                        key,
                        format!(
                            "missing unit: {} is a {}; write it as a string with a unit, e.g. \"{} {}\" (units: {})",
                            x,
                            kind.name(),
                            x,
                            kind.units()[0].0,
                            kind.examples()
                        ),
                    ));
                }
            }
            Quantity::Text(text) => {
                let (number, unit) = split_number(text).ok_or_else(|| {
                    SimError::value(
                        file,
                        key,
                        format!("\"{text}\" is not \"<number> <unit>\" (e.g. \"150 bar\")"),
                    )
                })?;
                let unit_n = normalise_unit(unit);
                if unit_n.is_empty() && kind != Kind::Ratio {
                    return Err(SimError::value(
                        file,
                        key,
                        format!(
                            "missing unit in \"{text}\": a {} needs one of {}",
                            kind.name(),
                            kind.examples()
                        ),
                    ));
                }
                let factor = kind
                    .units()
                    .iter()
                    .find(|(u, _)| *u == unit_n)
                    .map(|(_, f)| *f)
                    .ok_or_else(|| {
                        SimError::value(
                            file,
                            key,
                            format!(
                                "unit `{unit}` in \"{text}\" is not a unit of {}; use one of: {}",
                                kind.name(),
                                kind.examples()
                            ),
                        )
                    })?;
                number * factor
            }
        };
        if !value.is_finite() {
            return Err(SimError::value(file, key, "value is not a finite number"));
        }
        Ok(value)
    }
}

/// A speed (m/s) in km/h as people write it: rounded to 9 decimals, so that 30 km/h read as
/// 8.33… m/s comes back as 30, not 30.000000000000004.
pub fn km_h(v: f64) -> f64 {
    (v * 3.6 * 1e9).round() / 1e9
}

/// An angular speed (rad/s) in rpm as people write it, rounded to 9 decimals like [`km_h`]:
/// 2000 rpm read as 209.4… rad/s comes back as 2000, not 1999.9999999999998.
pub fn rpm(w: f64) -> f64 {
    (w * 60.0 / std::f64::consts::TAU * 1e9).round() / 1e9
}

/// `x` with at most 6 significant digits and no trailing zeros: 1.8, 72, 0.0005, 1e-9.
pub fn readable(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return x.to_string();
    }
    let magnitude = x.abs().log10().floor();
    if !(-4.0..=9.0).contains(&magnitude) {
        return format!("{x:e}");
    }
    let decimals = (5.0 - magnitude).max(0.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Read `q` as `kind` and check `lo <= value <= hi` (SI units); the error states the bounds.
pub fn si_in(
    q: &Quantity,
    kind: Kind,
    file: &Path,
    key: &str,
    lo: f64,
    hi: f64,
) -> Result<f64, SimError> {
    let v = q.si(kind, file, key)?;
    if v < lo || v > hi {
        // the bounds in the unit the value was written in: "30 km/h" is not judged against
        // [5e-1, 2e1] m/s
        let written = match q {
            Quantity::Text(t) => split_number(t).and_then(|(_, unit)| {
                let factor = kind.factor(unit)?;
                (!unit.is_empty()).then(|| {
                    format!(
                        "; allowed {} {unit} to {} {unit}",
                        readable(lo / factor),
                        readable(hi / factor)
                    )
                })
            }),
            Quantity::Number(_) => None,
        };
        return Err(SimError::value(
            file,
            key,
            format!(
                "{} is out of bounds [{}, {}] (SI units, {}){}",
                match q {
                    Quantity::Text(t) => t.clone(),
                    Quantity::Number(x) => x.to_string(),
                },
                readable(lo),
                readable(hi),
                kind.name(),
                written.unwrap_or_default()
            ),
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_units_are_told_from_other_tails() {
        for u in ["deg", "°", "N·m", "N m", "cm³", "bar", "L/min", "%", "rpm"] {
            assert!(is_known_unit(u), "{u}");
        }
        for u in ["", " ", "_spool.stl", "x", "deg deg"] {
            assert!(!is_known_unit(u), "{u}");
        }
    }

    #[test]
    fn tractor_units_parse_and_reject() {
        let p = Path::new("m.toml");
        let q = |s: &str| Quantity::Text(s.into());
        let v = si_in(&q("30 km/h"), Kind::Speed, p, "k", 0.0, 100.0).unwrap();
        assert!((v - 8.333_333_333).abs() < 1e-8);
        let v = si_in(&q("8.5 t"), Kind::Mass, p, "k", 0.0, 1e5).unwrap();
        assert_eq!(v, 8500.0);
        let v = si_in(&q("45 cm³/rev"), Kind::Displacement, p, "k", 0.0, 1.0).unwrap();
        assert!((v - 45e-6 / (2.0 * PI)).abs() < 1e-15);
        let v = si_in(&q("120 kN/rad"), Kind::CorneringStiffness, p, "k", 0.0, 1e7).unwrap();
        assert_eq!(v, 120e3);
        let e = si_in(&q("30 bar"), Kind::Speed, p, "vehicle.speed", 0.0, 100.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml") && e.contains("vehicle.speed") && e.contains("km/h"),
            "{e}"
        );
        let e = si_in(&Quantity::Number(3.0), Kind::Frequency, p, "f", 0.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing unit"), "{e}");
        let e = si_in(&q("300 km/h"), Kind::Speed, p, "s", 0.5, 20.0)
            .unwrap_err()
            .to_string();
        // the bounds also in the unit the value was written in
        assert!(
            e.contains("out of bounds") && e.contains("allowed 1.8 km/h to 72 km/h"),
            "{e}"
        );
        let e = si_in(&q("5 bar"), Kind::Pressure, p, "s", 1e6, 2e7)
            .unwrap_err()
            .to_string();
        assert!(e.contains("allowed 10 bar to 200 bar"), "{e}");
    }

    #[test]
    fn bounds_read_as_people_write_numbers() {
        assert_eq!(readable(1.8), "1.8");
        assert_eq!(readable(72.0), "72");
        assert_eq!(readable(0.5 * 3.6), "1.8");
        assert_eq!(readable(20.0 / (1.0 / 3.6)), "72");
        assert_eq!(readable(4000.0), "4000");
        assert_eq!(readable(0.0005), "0.0005");
        assert_eq!(readable(-2.5), "-2.5");
        assert_eq!(readable(1e-9), "1e-9");
        assert_eq!(readable(0.0), "0");
        assert_eq!(readable(1.0 / 3.0), "0.333333");
    }

    fn q(s: &str) -> Quantity {
        Quantity::Text(s.to_string())
    }
    fn p() -> &'static Path {
        Path::new("m.toml")
    }

    #[test]
    fn parses_the_units_of_the_brief() {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-30);
        assert!(close(
            q("25 cm³").si(Kind::Volume, p(), "k").unwrap(),
            25e-6
        ));
        assert!(close(
            q("150 bar").si(Kind::Pressure, p(), "k").unwrap(),
            150e5
        ));
        assert!(close(q("0.2 N·m").si(Kind::Torque, p(), "k").unwrap(), 0.2));
        assert!(close(
            q("10 rpm").si(Kind::AngularSpeed, p(), "k").unwrap(),
            10.0 * 2.0 * PI / 60.0
        ));
        assert!(close(
            q("0.03 kg·m²").si(Kind::Inertia, p(), "k").unwrap(),
            0.03
        ));
        assert!(close(
            q("21 mm²/s")
                .si(Kind::KinematicViscosity, p(), "k")
                .unwrap(),
            21e-6
        ));
        assert!(close(
            q("0.2 N·m/deg")
                .si(Kind::RotationalStiffness, p(), "k")
                .unwrap(),
            0.2 * 180.0 / PI
        ));
        assert!(close(
            q("1.5e-3 s").si(Kind::Time, p(), "k").unwrap(),
            1.5e-3
        ));
        assert!(close(
            q("-15°").si(Kind::Angle, p(), "k").unwrap(),
            -15.0 * PI / 180.0
        ));
        assert!(close(
            Quantity::Number(0.7).si(Kind::Ratio, p(), "k").unwrap(),
            0.7
        ));
    }

    #[test]
    fn wrong_or_missing_unit_names_file_and_key() {
        let e = q("150 N·m")
            .si(Kind::Pressure, p(), "relief.cracking")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.toml") && e.contains("relief.cracking") && e.contains("bar"),
            "{e}"
        );
        let e = Quantity::Number(150.0)
            .si(Kind::Pressure, p(), "x.y")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing unit") && e.contains("x.y"), "{e}");
        let e = q("150")
            .si(Kind::Pressure, p(), "x.y")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing unit"), "{e}");
        let e = q("abc bar")
            .si(Kind::Pressure, p(), "x.y")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not \"<number> <unit>\""), "{e}");
        let e = si_in(&q("-2 cm³"), Kind::Volume, p(), "volumes.P", 0.0, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("out of bounds") && e.contains("volumes.P"),
            "{e}"
        );
    }
}

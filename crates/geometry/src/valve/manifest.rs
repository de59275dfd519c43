//! The valve manifest: what `flowareas mesh` needs to know besides the two meshes.
//!
//! ```toml
//! unit = "mm"                      # unit of the mesh coordinates: mm, m, cm, um, in
//! interface_radius = "17.5 mm"     # sleeve bore (the spool-sleeve interface)
//! slice_depth = "0.05 mm"          # optional: how far inside each wall the parts are sliced
//! [axis]                           # the valve axis, in mesh coordinates (mesh unit)
//! origin = [0.0, 0.0, 0.0]
//! direction = [0.0, 0.0, 1.0]
//! reference = [1.0, 0.0, 0.0]      # optional: direction of θ = 0 (any, if omitted)
//! # or, instead of the [axis] table, before the first table: axis = "fit" (the valve frame
//! # is fitted from the meshes: see `table::flow_table`)
//! # optional, before the first table: the angular zero from a stated feature: the edge
//! # where this connection opens or closes nearest to the meshes' own relative position is
//! # put at `edge` in the table (else the zero is the meshes' relative position)
//! # zero = { connection = "P-LG", edge = "-2.5 deg" }
//! [[port]]                         # one housing groove (band); repeat a name for a port with several
//! name = "P"
//! z_min = "28 mm"                  # axial band measured along the axis from origin
//! z_max = "34 mm"
//! ```
//! The spool bore is the tank, called `T`. A connection between ports a and b is named
//! "a-b" with a declared before b and T last (so P-LG, LG-L, L-T, LS-T).

use super::params::PortBand;
use super::units::{LengthUnit, length_unit, parse_length};
use crate::error::{GeometryError, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The manifest file; `A` is the `axis` entry: a `toml::Value` when reading (interpreted by
/// [`read_axis`], whose messages say what is wrong, where serde's untagged enum only said
/// "did not match any variant"), a [`RawAxisDecl`] when writing.
#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawManifest<A> {
    unit: String,
    interface_radius: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    slice_depth: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    description: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    zero: Option<RawZero>,
    axis: A,
    port: Vec<RawPort>,
}

/// `[axis]` with origin and direction, or `axis = "fit"`.
#[derive(Debug, Deserialize, Serialize)]
#[serde(untagged)]
enum RawAxisDecl {
    Fit(String),
    Declared(RawAxis),
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    origin: [f64; 3],
    direction: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    reference: Option<[f64; 3]>,
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawZero {
    connection: String,
    edge: String,
}

/// The angular zero from a stated feature: the relative angle (as meshed) where
/// `connection` opens or closes nearest to 0 is put at `edge` in the table.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureZero {
    /// Connection name, e.g. "P-LG".
    pub connection: String,
    /// Table angle of that edge, radians.
    pub edge: f64,
}

#[derive(Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPort {
    name: String,
    z_min: String,
    z_max: String,
}

/// The checked manifest (lengths in metres, axis in mesh units).
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// Unit of the mesh coordinates.
    pub unit: LengthUnit,
    /// Interface radius, metres.
    pub interface_radius: f64,
    /// Slicing depth inside each wall, metres (default 0.05 mm).
    pub slice_depth: f64,
    /// Point on the axis, mesh units.
    pub origin: [f64; 3],
    /// Axis direction (unit vector).
    pub direction: [f64; 3],
    /// Direction of θ = 0, perpendicular to the axis (unit vector).
    pub reference: [f64; 3],
    /// Housing grooves (axial bands), in naming order; a port may have several bands.
    pub ports: Vec<PortBand>,
    /// Free text.
    pub description: String,
    /// `axis = "fit"`: the axis is fitted from the meshes (origin, direction and reference
    /// above are then the identity and unused).
    pub fit_axis: bool,
    /// The angular zero from a stated feature (`zero = { connection, edge }`); `None`: the
    /// zero is the meshes' own relative position.
    pub zero: Option<FeatureZero>,
}

/// Name of the tank (the spool bore).
pub const TANK: &str = "T";

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The `axis` entry: `"fit"`, or a table of `origin`, `direction` and optional `reference`,
/// each 3 numbers. `Err((field, message))`.
fn read_axis(v: &toml::Value) -> std::result::Result<(RawAxis, bool), (&'static str, String)> {
    let fit = || RawAxis {
        origin: [0.0; 3],
        direction: [0.0, 0.0, 1.0],
        reference: Some([1.0, 0.0, 0.0]),
    };
    let table = match v {
        toml::Value::String(w) if w == "fit" => return Ok((fit(), true)),
        toml::Value::Table(t) => t,
        other => {
            let what = match other {
                toml::Value::String(w) => format!("'{w}'"),
                o => format!("a {}", o.type_str()),
            };
            return Err((
                "axis",
                format!(
                    "{what}: write axis = \"fit\" (fit the axis from the meshes) or an [axis] \
                     table with origin and direction"
                ),
            ));
        }
    };
    if let Some(k) = table
        .keys()
        .find(|k| !["origin", "direction", "reference"].contains(&k.as_str()))
    {
        return Err((
            "axis",
            format!("unknown key '{k}': [axis] takes origin, direction and reference"),
        ));
    }
    let vec3 =
        |key: &'static str| -> std::result::Result<Option<[f64; 3]>, (&'static str, String)> {
            let field = match key {
                "origin" => "axis.origin",
                "direction" => "axis.direction",
                _ => "axis.reference",
            };
            let Some(value) = table.get(key) else {
                return Ok(None);
            };
            let bad = |what: String| {
                (
                    field,
                    format!(
                        "{what}: write 3 components [x, y, z] in mesh units, e.g. [0.0, 0.0, 1.0]"
                    ),
                )
            };
            let toml::Value::Array(items) = value else {
                return Err(bad(format!("is a {}, not a vector", value.type_str())));
            };
            if items.len() != 3 {
                return Err(bad(format!(
                    "{value} has {} component(s), 3 expected",
                    items.len()
                )));
            }
            let mut out = [0.0; 3];
            for (k, item) in items.iter().enumerate() {
                out[k] = match item {
                    toml::Value::Float(x) => *x,
                    toml::Value::Integer(i) => *i as f64,
                    other => {
                        return Err(bad(format!(
                            "component {} is a {}, not a number",
                            k + 1,
                            other.type_str()
                        )));
                    }
                };
            }
            Ok(Some(out))
        };
    let missing = |field: &'static str| {
        (
            field,
            "missing: an [axis] table needs origin and direction (3 numbers each), or write \
             axis = \"fit\""
                .to_string(),
        )
    };
    let origin = vec3("origin")?.ok_or_else(|| missing("axis.origin"))?;
    let direction = vec3("direction")?.ok_or_else(|| missing("axis.direction"))?;
    let reference = vec3("reference")?;
    Ok((
        RawAxis {
            origin,
            direction,
            reference,
        },
        false,
    ))
}

fn normalized(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

impl Manifest {
    /// Read and check a manifest.
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| GeometryError::io(path, "reading", e))?;
        Self::parse(path, &text)
    }

    /// Parse and check manifest text; `path` is for messages.
    pub fn parse(path: &Path, text: &str) -> Result<Self> {
        let cfg = |field: &str, message: String| GeometryError::Config {
            path: PathBuf::from(path),
            field: field.into(),
            message,
        };
        let raw: RawManifest<toml::Value> = toml::from_str(text)
            .map_err(|e| cfg("(file)", super::params::toml_message(text, &e)))?;
        let unit = length_unit(&raw.unit).ok_or_else(|| {
            cfg(
                "unit",
                format!(
                    "'{}' is not a length unit: use mm, m, cm, um or in",
                    raw.unit
                ),
            )
        })?;
        let len = |field: &str, v: &str| parse_length(v).map_err(|m| cfg(field, m));
        let interface_radius = len("interface_radius", &raw.interface_radius)?;
        if interface_radius <= 0.0 {
            return Err(cfg("interface_radius", "must be positive".into()));
        }
        let slice_depth = match &raw.slice_depth {
            Some(s) => len("slice_depth", s)?,
            None => 0.05e-3,
        };
        if !(slice_depth > 0.0 && slice_depth < 0.2 * interface_radius) {
            return Err(cfg(
                "slice_depth",
                "must be positive and small against the radius".into(),
            ));
        }
        let (axis, fit_axis) = read_axis(&raw.axis).map_err(|(field, m)| cfg(field, m))?;
        let direction = normalized(axis.direction)
            .ok_or_else(|| cfg("axis.direction", "must be a non-zero finite vector".into()))?;
        if axis.origin.iter().any(|c| !c.is_finite()) {
            return Err(cfg("axis.origin", "must be finite".into()));
        }
        let reference = match axis.reference {
            Some(r) if r.iter().all(|&c| c == 0.0) => {
                return Err(cfg(
                    "axis.reference",
                    "is the zero vector [0, 0, 0]: give a direction across the axis that \
                     marks the angular zero (e.g. [1.0, 0.0, 0.0]), or leave reference out"
                        .into(),
                ));
            }
            Some(r) => {
                let along = dot(r, direction);
                let perp = [
                    r[0] - along * direction[0],
                    r[1] - along * direction[1],
                    r[2] - along * direction[2],
                ];
                normalized(perp).ok_or_else(|| {
                    cfg(
                        "axis.reference",
                        "must not be parallel to the axis (nor infinite): give a direction \
                         across it"
                            .into(),
                    )
                })?
            }
            None => {
                // The basis vector least aligned with the axis, made perpendicular.
                let k = (0..3)
                    .min_by(|&a, &b| direction[a].abs().total_cmp(&direction[b].abs()))
                    .unwrap();
                let mut e = [0.0; 3];
                e[k] = 1.0;
                normalized(cross(cross(direction, e), direction)).unwrap()
            }
        };
        let mut ports = Vec::new();
        for (i, p) in raw.port.iter().enumerate() {
            let b = PortBand {
                name: p.name.clone(),
                z_min: len(&format!("port[{i}].z_min"), &p.z_min)?,
                z_max: len(&format!("port[{i}].z_max"), &p.z_max)?,
            };
            if b.name.is_empty() || b.name.contains('-') || b.name == TANK {
                return Err(cfg(
                    &format!("port[{i}].name"),
                    format!(
                        "'{}': a port name must be non-empty, without '-', and not T (T is the spool bore)",
                        b.name
                    ),
                ));
            }
            if b.z_max <= b.z_min {
                return Err(cfg(&format!("port[{i}]"), "z_max must exceed z_min".into()));
            }
            if let Some(q) = ports
                .iter()
                .find(|q: &&PortBand| q.z_min < b.z_max && b.z_min < q.z_max)
            {
                return Err(cfg(
                    &format!("port[{i}]"),
                    format!("the band of '{}' overlaps the band of '{}'", b.name, q.name),
                ));
            }
            ports.push(b);
        }
        if ports.is_empty() {
            return Err(cfg("port", "declare at least one [[port]]".into()));
        }
        let zero = match &raw.zero {
            None => None,
            Some(z) => {
                let edge = super::units::parse_angle(&z.edge).map_err(|m| cfg("zero.edge", m))?;
                let ok = z.connection.split_once('-').is_some_and(|(a, b)| {
                    let known = |n: &str| n == TANK || ports.iter().any(|p| p.name == n);
                    known(a) && known(b) && a != b
                });
                if !ok {
                    return Err(cfg(
                        "zero.connection",
                        format!(
                            "'{}' is not a connection 'A-B' of two declared ports (or T)",
                            z.connection
                        ),
                    ));
                }
                Some(FeatureZero {
                    connection: z.connection.clone(),
                    edge,
                })
            }
        };
        Ok(Manifest {
            unit,
            interface_radius,
            slice_depth,
            origin: axis.origin,
            direction,
            reference,
            ports,
            description: raw.description.unwrap_or_default(),
            fit_axis,
            zero,
        })
    }

    /// Distinct port names in order of first declaration.
    pub fn port_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for b in &self.ports {
            if !names.contains(&b.name) {
                names.push(b.name.clone());
            }
        }
        names
    }

    /// The manifest as TOML text (lengths in mm, axis in mesh units).
    pub fn to_toml(&self) -> String {
        let mm = |m: f64| format!("{} mm", fmt_num(m * 1e3));
        let raw = RawManifest::<RawAxisDecl> {
            unit: self.unit.name.into(),
            interface_radius: mm(self.interface_radius),
            slice_depth: Some(mm(self.slice_depth)),
            description: (!self.description.is_empty()).then(|| self.description.clone()),
            zero: self.zero.as_ref().map(|z| RawZero {
                connection: z.connection.clone(),
                edge: format!("{} deg", fmt_num(z.edge.to_degrees())),
            }),
            axis: if self.fit_axis {
                RawAxisDecl::Fit("fit".into())
            } else {
                RawAxisDecl::Declared(RawAxis {
                    origin: self.origin,
                    direction: self.direction,
                    reference: Some(self.reference),
                })
            },
            port: self
                .ports
                .iter()
                .map(|p| RawPort {
                    name: p.name.clone(),
                    z_min: mm(p.z_min),
                    z_max: mm(p.z_max),
                })
                .collect(),
        };
        let body = toml::to_string(&raw).expect("manifest serialises");
        format!(
            "# Valve manifest for `flowareas mesh`: unit of the mesh coordinates, the valve axis\n\
             # (mesh units), the interface radius and the housing groove (axial band) of each\n\
             # port, measured along the axis from `origin`. The spool bore is the tank T.\n{body}"
        )
    }

    /// Map a point in mesh coordinates to the valve frame, metres: (x, y) across the axis
    /// (x along `reference`), z along it.
    pub fn to_valve_frame(&self) -> impl Fn([f64; 3]) -> [f64; 3] + Sync + '_ {
        let e2 = cross(self.direction, self.reference);
        let s = self.unit.metres;
        move |p: [f64; 3]| {
            let d = [
                p[0] - self.origin[0],
                p[1] - self.origin[1],
                p[2] - self.origin[2],
            ];
            [
                dot(d, self.reference) * s,
                dot(d, e2) * s,
                dot(d, self.direction) * s,
            ]
        }
    }
}

/// A number printed short but exactly enough for a manifest (12 significant digits).
fn fmt_num(x: f64) -> String {
    let s = format!("{:.9}", x);
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" { "0".into() } else { s }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"
unit = "mm"
interface_radius = "17.5 mm"
[axis]
origin = [1.0, 2.0, 3.0]
direction = [0.0, 0.0, 2.0]
[[port]]
name = "P"
z_min = "10 mm"
z_max = "14 mm"
[[port]]
name = "LG"
z_min = "15 mm"
z_max = "19 mm"
"#;

    #[test]
    fn manifest_round_trips_and_maps_to_the_valve_frame() {
        let m = Manifest::parse(Path::new("m.toml"), TEXT).unwrap();
        assert_eq!(m.ports.len(), 2);
        assert_eq!(m.slice_depth, 0.05e-3);
        let back = Manifest::parse(Path::new("m.toml"), &m.to_toml()).unwrap();
        assert_eq!(back.ports, m.ports);
        assert_eq!(back.interface_radius, m.interface_radius);
        let f = m.to_valve_frame();
        let p = f([1.0, 2.0, 13.0]);
        assert!((p[2] - 0.010).abs() < 1e-15 && p[0].abs() < 1e-15 && p[1].abs() < 1e-15);
    }

    #[test]
    fn overlapping_bands_and_bad_units_are_refused() {
        let bad = TEXT.replace("\"15 mm\"", "\"13 mm\"");
        let e = Manifest::parse(Path::new("m.toml"), &bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlaps"), "{e}");
        let bad = TEXT.replace("unit = \"mm\"", "unit = \"furlong\"");
        assert!(Manifest::parse(Path::new("m.toml"), &bad).is_err());
    }

    fn parse_error(text: &str) -> String {
        Manifest::parse(Path::new("m.toml"), text)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_bad_axis_says_what_is_wrong() {
        let e = parse_error(&TEXT.replace("[0.0, 0.0, 2.0]", "[0.0, 1.0]"));
        assert!(
            e.contains("m.toml: axis.direction")
                && e.contains("2 component(s), 3 expected")
                && !e.contains("variant"),
            "{e}"
        );
        let e = parse_error(&TEXT.replace("[0.0, 0.0, 2.0]", "[0.0, \"y\", 1.0]"));
        assert!(e.contains("axis.direction: component 2 is a string"), "{e}");
        let e = parse_error(&TEXT.replace("direction = [0.0, 0.0, 2.0]", ""));
        assert!(e.contains("axis.direction: missing"), "{e}");
        let e = parse_error(&TEXT.replace("direction =", "direction = [0.0, 0.0, 1.0]\nspin ="));
        assert!(e.contains("unknown key 'spin'"), "{e}");
        let zero_reference = TEXT.replace(
            "direction = [0.0, 0.0, 2.0]",
            "direction = [0.0, 0.0, 2.0]\nreference = [0, 0, 0]",
        );
        let e = parse_error(&zero_reference);
        assert!(
            e.contains("axis.reference: is the zero vector") && !e.contains("parallel"),
            "{e}"
        );
        let parallel = zero_reference.replace("[0, 0, 0]", "[0, 0, -3]");
        assert!(parse_error(&parallel).contains("parallel"));
        // Integers are numbers too, and "fit" still reads.
        let ints = TEXT.replace("[1.0, 2.0, 3.0]", "[1, 2, 3]");
        assert_eq!(
            Manifest::parse(Path::new("m.toml"), &ints).unwrap().origin,
            [1.0, 2.0, 3.0]
        );
        let fit = TEXT.replace(
            "[axis]\norigin = [1.0, 2.0, 3.0]\ndirection = [0.0, 0.0, 2.0]\n",
            "axis = \"fit\"\n",
        );
        // `axis = "fit"` must precede the [[port]] tables: it is a top-level key.
        let fit = fit.replacen("axis = \"fit\"\n", "", 1);
        let fit = format!("axis = \"fit\"\n{fit}");
        assert!(Manifest::parse(Path::new("m.toml"), &fit).unwrap().fit_axis);
    }
}

//! The manifest of an orbit motor: what the meshes alone cannot say (unit, tooth counts,
//! where the axes are at gear angle 0, which meshes are the commutation passages).
//!
//! ```toml
//! name = "orbit_60"                 # stem of the table written (orbit_60.csv)
//! unit = "mm"                       # unit of the mesh coordinates: "mm" or "m"
//! teeth_internal = 6                # N − 1, teeth of the rotor (internal gear)
//! teeth_external = 7                # N, lobes (rollers) of the stator
//!
//! [kinematics]
//! stator_axis = ["0 mm", "0 mm"]    # the stator axis (parallel to z) in the mesh frame
//! rotor_axis = ["4 mm", "0 mm"]     # the rotor's own axis as the rotor mesh lies (gear angle 0)
//! first_lobe_angle = "0 deg"        # polar angle of stator lobe 1 about the stator axis
//!
//! [commutation]                     # paths relative to this file
//! plate_openings = "gerotor_orbit_60_openings.stl"        # fixed: one passage per chamber
//! commutator_in = "gerotor_orbit_60_commutator_in.stl"    # turns with the gear: IN ports
//! commutator_out = "gerotor_orbit_60_commutator_out.stl"  # turns with the gear: OUT ports
//!
//! [checks]
//! contact_tolerance = "0.005 mm"    # largest rotor/stator interpenetration accepted
//!
//! [nominal]                         # informational, copied to the metadata, never computed with
//! displacement = "60 cm³"
//! ```
//!
//! The eccentricity is |rotor_axis − stator_axis|; the orbit direction follows from a fixed
//! stator (ψ = ψ₀ − (N−1)·θ). Positive gear angle is counter-clockwise seen from +z.

use super::profile::P2;
use super::units::{Dimension, parse_quantity};
use crate::error::GeometryError;
use std::path::{Path, PathBuf};

/// A parsed and checked gerotor manifest, SI units.
#[derive(Debug, Clone)]
pub struct GerotorManifest {
    /// The manifest file.
    pub path: PathBuf,
    /// Its text, for the metadata.
    pub text: String,
    /// Stem of the table written.
    pub name: String,
    /// Metres per mesh unit.
    pub unit_scale: f64,
    /// The unit word as written.
    pub unit: String,
    /// Teeth of the internal gear (rotor), N − 1.
    pub teeth_internal: usize,
    /// Lobes of the external gear (stator), N.
    pub teeth_external: usize,
    /// Stator axis in the mesh frame (m).
    pub stator_axis: P2,
    /// Rotor axis at gear angle 0 in the mesh frame (m).
    pub rotor_axis: P2,
    /// Polar angle of stator lobe 1 (rad).
    pub first_lobe_angle: f64,
    /// Port-plate openings mesh (resolved path).
    pub plate_openings: PathBuf,
    /// Commutator IN ports mesh (resolved path).
    pub commutator_in: PathBuf,
    /// Commutator OUT ports mesh (resolved path).
    pub commutator_out: PathBuf,
    /// Largest interpenetration accepted (m).
    pub contact_tolerance: f64,
    /// The `[nominal]` table as written.
    pub nominal: toml::Table,
}

impl GerotorManifest {
    /// Read and check a manifest.
    pub fn from_file(path: &Path) -> Result<Self, GeometryError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| GeometryError::io(path, "reading", e))?;
        Self::from_toml_str(&text, path)
    }

    /// Parse manifest text; relative mesh paths are resolved against `path`'s folder.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, GeometryError> {
        let cfg = |field: &str, message: String| GeometryError::Config {
            path: path.into(),
            field: field.into(),
            message,
        };
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            cfg("(syntax)", format!("not a valid TOML manifest: {e}"))
        })?;
        let allowed: &[(&str, &[&str])] = &[
            (
                "",
                &[
                    "name",
                    "unit",
                    "teeth_internal",
                    "teeth_external",
                    "kinematics",
                    "commutation",
                    "checks",
                    "nominal",
                ],
            ),
            (
                "kinematics",
                &["stator_axis", "rotor_axis", "first_lobe_angle"],
            ),
            (
                "commutation",
                &["plate_openings", "commutator_in", "commutator_out"],
            ),
            ("checks", &["contact_tolerance"]),
        ];
        for (section, keys) in allowed {
            let table = if section.is_empty() {
                Some(&doc)
            } else {
                doc.get(*section).and_then(|v| v.as_table())
            };
            if let Some(t) = table {
                for k in t.keys() {
                    if !keys.contains(&k.as_str()) {
                        let field = if section.is_empty() {
                            k.clone()
                        } else {
                            format!("{section}.{k}")
                        };
                        return Err(cfg(
                            &field,
                            format!("unknown key; expected one of {}", keys.join(", ")),
                        ));
                    }
                }
            }
        }
        let section = |name: &str| -> Result<&toml::Table, GeometryError> {
            doc.get(name).and_then(|v| v.as_table()).ok_or_else(|| {
                cfg(
                    name,
                    format!("missing [{name}] table (see docs/gerotor.md)"),
                )
            })
        };
        let string = |t: &toml::Table, key: &str, field: &str| -> Result<String, GeometryError> {
            match t.get(key) {
                Some(toml::Value::String(s)) => Ok(s.clone()),
                Some(other) => Err(cfg(field, format!("expected a string, found {other}"))),
                None => Err(cfg(field, "missing".into())),
            }
        };
        let integer = |key: &str| -> Result<usize, GeometryError> {
            match doc.get(key) {
                Some(toml::Value::Integer(i)) if *i >= 2 && *i <= 64 => Ok(*i as usize),
                Some(other) => Err(cfg(
                    key,
                    format!("expected an integer 2 … 64, found {other}"),
                )),
                None => Err(cfg(key, "missing".into())),
            }
        };
        let name = string(&doc, "name", "name")?;
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(cfg(
                "name",
                format!("'{name}' must be letters, digits, '_' or '-'"),
            ));
        }
        let unit = string(&doc, "unit", "unit")?;
        let unit_scale = match unit.as_str() {
            "mm" => 1e-3,
            "m" => 1.0,
            other => return Err(cfg("unit", format!("'{other}': write \"mm\" or \"m\""))),
        };
        let teeth_internal = integer("teeth_internal")?;
        let teeth_external = integer("teeth_external")?;
        if teeth_external != teeth_internal + 1 {
            return Err(cfg(
                "teeth_external",
                format!(
                    "{teeth_external} lobes with {teeth_internal} rotor teeth: a gerotor has one \
                     lobe more than the rotor has teeth"
                ),
            ));
        }
        let kin = section("kinematics")?;
        let point = |key: &str| -> Result<P2, GeometryError> {
            let field = format!("kinematics.{key}");
            let arr = kin
                .get(key)
                .and_then(|v| v.as_array())
                .filter(|a| a.len() == 2)
                .ok_or_else(|| {
                    cfg(
                        &field,
                        "expected two lengths, e.g. [\"4 mm\", \"0 mm\"]".into(),
                    )
                })?;
            let mut out = [0.0; 2];
            for (i, v) in arr.iter().enumerate() {
                let s = v
                    .as_str()
                    .ok_or_else(|| cfg(&field, format!("expected a length string, found {v}")))?;
                out[i] = parse_quantity(s, Dimension::Length, path, &field)?;
            }
            Ok(out)
        };
        let stator_axis = point("stator_axis")?;
        let rotor_axis = point("rotor_axis")?;
        let first_lobe_angle = parse_quantity(
            &string(kin, "first_lobe_angle", "kinematics.first_lobe_angle")?,
            Dimension::Angle,
            path,
            "kinematics.first_lobe_angle",
        )?;
        let ecc = (rotor_axis[0] - stator_axis[0]).hypot(rotor_axis[1] - stator_axis[1]);
        if ecc <= 0.0 {
            return Err(cfg(
                "kinematics.rotor_axis",
                "equals the stator axis: a gerotor's rotor axis is offset by the eccentricity"
                    .into(),
            ));
        }
        let com = section("commutation")?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let mesh_path = |key: &str| -> Result<PathBuf, GeometryError> {
            Ok(dir.join(string(com, key, &format!("commutation.{key}"))?))
        };
        let contact_tolerance = match doc.get("checks").and_then(|v| v.as_table()) {
            Some(t) => match t.get("contact_tolerance") {
                Some(toml::Value::String(s)) => {
                    let t = parse_quantity(s, Dimension::Length, path, "checks.contact_tolerance")?;
                    // A negative tolerance would demand a gap everywhere, which sealing
                    // contacts never have: every run would fail blaming the kinematics.
                    if !(t >= 0.0 && t.is_finite()) {
                        return Err(cfg(
                            "checks.contact_tolerance",
                            format!(
                                "'{s}': the largest rotor/stator overlap accepted must be a \
                                 length ≥ 0 (default \"0.005 mm\")"
                            ),
                        ));
                    }
                    t
                }
                Some(other) => {
                    return Err(cfg(
                        "checks.contact_tolerance",
                        format!("expected a length string, found {other}"),
                    ));
                }
                None => 5e-6,
            },
            None => 5e-6,
        };
        Ok(GerotorManifest {
            path: path.into(),
            text: text.into(),
            name,
            unit_scale,
            unit,
            teeth_internal,
            teeth_external,
            stator_axis,
            rotor_axis,
            first_lobe_angle,
            plate_openings: mesh_path("plate_openings")?,
            commutator_in: mesh_path("commutator_in")?,
            commutator_out: mesh_path("commutator_out")?,
            contact_tolerance,
            nominal: doc
                .get("nominal")
                .and_then(|v| v.as_table())
                .cloned()
                .unwrap_or_default(),
        })
    }

    /// Eccentricity |rotor_axis − stator_axis| (m).
    pub fn eccentricity(&self) -> f64 {
        (self.rotor_axis[0] - self.stator_axis[0]).hypot(self.rotor_axis[1] - self.stator_axis[1])
    }

    /// The manifest beside a rotor mesh: `X_rotor.stl` → `X.manifest.toml`, otherwise
    /// `manifest.toml` in the rotor's folder.
    pub fn default_path(rotor: &Path) -> PathBuf {
        let dir = rotor.parent().unwrap_or(Path::new(""));
        let stem = rotor.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        match stem.strip_suffix("_rotor") {
            Some(base) if !base.is_empty() => dir.join(format!("{base}.manifest.toml")),
            _ => dir.join("manifest.toml"),
        }
    }
}

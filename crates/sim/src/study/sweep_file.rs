//! Sweep files (`sim/sweeps/*.toml`): a base tractor and manoeuvre, and the parameters to vary.
//!
//! ```toml
//! description = "paper Fig. 15: column friction"
//! tractor = "../models/tractor.toml"           # relative to this file
//! manoeuvre = "../manoeuvres/sine_75deg_0p2hz.toml"
//! geometry = "../../meshes/reference_valve.toml" # only for geometry.* keys
//! combine = "zip"                              # "grid" (default): every combination
//! [fixed]                                      # applied to every variant and the baseline
//! "manoeuvre.duration" = "10 s"
//! [[parameter]]
//! name = "column friction"
//! keys = ["model.column.friction.coulomb", "model.column.friction.breakaway"]
//! op = "scale"                                 # set (default) | add | scale
//! values = [0.5, 2.0, 4.0]                     # or range = { from = 0.5, to = 4, steps = 4 }
//! ```
//!
//! Keys: `tractor.<path>`, `model.<path>` (the tractor's base steering-unit model),
//! `manoeuvre.<path>` and `geometry.<path>` (the reference-valve parameter file) override that
//! TOML document by dotted path ([`super::overrides`]); `table.<CONNECTION>.shift` (angle),
//! `.scale`, `.stretch` (ratios) transform a flow-area curve ([`super::valve_csv`]);
//! `spring.scale`, `spring.stiffness` (ratios) and `spring.neutral_width` (angle) change the
//! leaf spring ([`super::spring_csv`]). `mirror_keys` take the negated value (the mirrored
//! feature of a symmetric valve: LG-L moved by +Δ, RG-R by −Δ); ratios are not negated.
//! Variant 0 is always the baseline: the base files with only `[fixed]` applied.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::quantity_text::QuantityText;
use crate::error::SimError;
use crate::model::read_toml;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    description: Option<String>,
    tractor: String,
    manoeuvre: String,
    geometry: Option<String>,
    combine: Option<String>,
    #[serde(default)]
    fixed: toml::Table,
    #[serde(default)]
    parameter: Vec<RawParameter>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    name: Option<String>,
    keys: Vec<String>,
    #[serde(default)]
    mirror_keys: Vec<String>,
    op: Option<String>,
    values: Option<Vec<toml::Value>>,
    range: Option<RawRange>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRange {
    from: toml::Value,
    to: toml::Value,
    steps: usize,
}

/// Which TOML document a key overrides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Doc {
    /// The tractor file.
    Tractor,
    /// The steering-unit model (the tractor's `base`).
    Model,
    /// The manoeuvre file.
    Manoeuvre,
    /// The reference-valve parameter file.
    Geometry,
}

/// How a flow-area curve is transformed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableKind {
    /// Move along the angle (value: an angle).
    Shift,
    /// Multiply area and perimeter (value: a ratio).
    Scale,
    /// Stretch about neutral (value: a ratio).
    Stretch,
}

/// How the leaf spring is changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpringKind {
    /// Whole characteristic × k.
    Scale,
    /// Slope × k, preload kept.
    Stiffness,
    /// Neutral step spread over ±w (value: an angle).
    NeutralWidth,
}

/// What a key changes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A value of a TOML document.
    Doc {
        /// The document.
        doc: Doc,
        /// Dotted path inside it.
        path: String,
    },
    /// A flow-area curve.
    Table {
        /// Connection, e.g. `LG-L`.
        connection: String,
        /// Transform.
        kind: TableKind,
    },
    /// The leaf spring.
    Spring(SpringKind),
}

impl Target {
    /// The key as a sweep file writes it ([`parse_target`] reads it back).
    pub fn key(&self) -> String {
        match self {
            Target::Doc { doc, path } => {
                let head = match doc {
                    Doc::Tractor => "tractor",
                    Doc::Model => "model",
                    Doc::Manoeuvre => "manoeuvre",
                    Doc::Geometry => "geometry",
                };
                format!("{head}.{path}")
            }
            Target::Table { connection, kind } => {
                let kind = match kind {
                    TableKind::Shift => "shift",
                    TableKind::Scale => "scale",
                    TableKind::Stretch => "stretch",
                };
                format!("table.{connection}.{kind}")
            }
            Target::Spring(kind) => format!(
                "spring.{}",
                match kind {
                    SpringKind::Scale => "scale",
                    SpringKind::Stiffness => "stiffness",
                    SpringKind::NeutralWidth => "neutral_width",
                }
            ),
        }
    }
}

/// How a document value is overridden.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpKind {
    /// Replace.
    Set,
    /// Add an offset in the value's unit.
    Add,
    /// Multiply by a ratio.
    Scale,
}

/// One change of a variant: a target and the number (transforms) or value (documents).
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// What is changed.
    pub target: Target,
    /// How (documents only; transforms ignore it).
    pub op: OpKind,
    /// The value as written (after negation for a mirror key).
    pub value: toml::Value,
}

/// One variant of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// 0 = baseline.
    pub index: usize,
    /// `v000`, `v001`, ...: file names and CSV rows.
    pub id: String,
    /// Readable name, e.g. `column friction = 2`.
    pub name: String,
    /// (parameter name, value as written) for each varied parameter.
    pub labels: Vec<(String, String)>,
    /// The fixed changes, then this variant's.
    pub changes: Vec<Change>,
}

/// A parameter: its name, the keys it sets, and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name in plots and tables.
    pub name: String,
    /// Targets getting the value.
    pub targets: Vec<Target>,
    /// Targets getting the negated value.
    pub mirror_targets: Vec<Target>,
    /// Document override kind.
    pub op: OpKind,
    /// Values in order.
    pub values: Vec<toml::Value>,
}

impl Parameter {
    /// The changes of its value `j`: every key gets it, every mirror key its mirror.
    pub fn changes(&self, j: usize) -> Vec<Change> {
        let v = &self.values[j];
        let direct = self.targets.iter().map(|t| Change {
            target: t.clone(),
            op: self.op,
            value: v.clone(),
        });
        let mirror = self.mirror_targets.iter().map(|t| Change {
            target: t.clone(),
            op: self.op,
            value: mirrored(t, self.op, v),
        });
        direct.chain(mirror).collect()
    }
}

/// A loaded sweep file.
#[derive(Debug, Clone)]
pub struct SweepFile {
    /// The file.
    pub path: PathBuf,
    /// Its bytes' SHA-256 (shards check they come from the same sweep).
    pub sha256: String,
    /// Free text.
    pub description: String,
    /// Tractor file (absolute or relative to the working folder).
    pub tractor: PathBuf,
    /// Manoeuvre file.
    pub manoeuvre: PathBuf,
    /// Reference-valve parameter file, when given.
    pub geometry: Option<PathBuf>,
    /// Grid (every combination) or zip (element-wise).
    pub zip: bool,
    /// Changes applied to every variant.
    pub fixed: Vec<Change>,
    /// Varied parameters.
    pub parameters: Vec<Parameter>,
}

/// Parse a key into its target.
pub fn parse_target(key: &str) -> Result<Target, String> {
    let (head, rest) = key
        .split_once('.')
        .ok_or_else(|| format!("key `{key}` has no namespace (tractor., model., manoeuvre., geometry., table., spring.)"))?;
    let doc = |doc| Target::Doc {
        doc,
        path: rest.to_string(),
    };
    Ok(match head {
        "tractor" => doc(Doc::Tractor),
        "model" => doc(Doc::Model),
        "manoeuvre" => doc(Doc::Manoeuvre),
        "geometry" => doc(Doc::Geometry),
        "table" => {
            let (connection, kind) = rest.rsplit_once('.').ok_or_else(|| {
                format!("key `{key}`: write table.<CONNECTION>.shift, .scale or .stretch")
            })?;
            let kind = match kind {
                "shift" => TableKind::Shift,
                "scale" => TableKind::Scale,
                "stretch" => TableKind::Stretch,
                k => return Err(format!("key `{key}`: `{k}` is not shift, scale or stretch")),
            };
            Target::Table {
                connection: connection.to_string(),
                kind,
            }
        }
        "spring" => Target::Spring(match rest {
            "scale" => SpringKind::Scale,
            "stiffness" => SpringKind::Stiffness,
            "neutral_width" => SpringKind::NeutralWidth,
            k => {
                return Err(format!(
                    "key `{key}`: `{k}` is not scale, stiffness or neutral_width"
                ));
            }
        }),
        h => {
            return Err(format!(
                "key `{key}`: namespace `{h}` is not tractor, model, manoeuvre, geometry, table or spring"
            ));
        }
    })
}

/// Check that `value` suits `target` (angle for shifts and widths, ratio for factors).
fn check_value(target: &Target, op: OpKind, value: &toml::Value) -> Result<(), String> {
    let q = || {
        QuantityText::from_value(value)
            .ok_or_else(|| format!("{value} is not a number with a unit"))
    };
    // a shift or stretch by ±inf gives a finite table (every row the end value): no later
    // check would see it
    if let Some(v) = QuantityText::from_value(value)
        && !v.number.is_finite()
    {
        return Err(format!("{value} is not a finite number"));
    }
    match target {
        Target::Table {
            kind: TableKind::Shift,
            ..
        }
        | Target::Spring(SpringKind::NeutralWidth) => {
            q()?.degrees()
                .ok_or_else(|| format!("{value} must be an angle, e.g. \"0.5 deg\""))?;
        }
        Target::Table { .. } | Target::Spring(_) => {
            q()?.ratio()
                .ok_or_else(|| format!("{value} must be a bare number (a ratio)"))?;
        }
        Target::Doc { .. } => match op {
            OpKind::Set => {}
            OpKind::Add => {
                q()?;
            }
            OpKind::Scale => {
                q()?.ratio()
                    .ok_or_else(|| format!("op = \"scale\" needs a bare number, not {value}"))?;
            }
        },
    }
    Ok(())
}

/// The value for a mirror key: numbers negated, ratios (scale factors) kept.
fn mirrored(target: &Target, op: OpKind, value: &toml::Value) -> toml::Value {
    let is_ratio = matches!(
        target,
        Target::Table {
            kind: TableKind::Scale | TableKind::Stretch,
            ..
        } | Target::Spring(SpringKind::Scale | SpringKind::Stiffness)
    ) || (matches!(target, Target::Doc { .. }) && op == OpKind::Scale);
    if is_ratio {
        return value.clone();
    }
    QuantityText::from_value(value)
        .map(|q| q.negated().to_value())
        .unwrap_or_else(|| value.clone())
}

/// A TOML value as written, for labels.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

impl SweepFile {
    /// Load and check a sweep file; paths in it are relative to its folder.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawSweep = read_toml(path)?;
        let bytes = std::fs::read(path).map_err(|e| SimError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let err = |key: &str, m: String| SimError::value(path, key, m);
        let zip = match raw.combine.as_deref() {
            None | Some("grid") => false,
            Some("zip") => true,
            Some(o) => return Err(err("combine", format!("`{o}` is not \"grid\" or \"zip\""))),
        };
        let mut fixed = Vec::new();
        for (k, v) in &raw.fixed {
            let key = format!("fixed.\"{k}\"");
            let target = parse_target(k).map_err(|m| err(&key, m))?;
            check_value(&target, OpKind::Set, v).map_err(|m| err(&key, m))?;
            fixed.push(Change {
                target,
                op: OpKind::Set,
                value: v.clone(),
            });
        }
        let mut parameters = Vec::new();
        for (i, p) in raw.parameter.iter().enumerate() {
            let key = |s: &str| format!("parameter[{i}].{s}");
            if p.keys.is_empty() {
                return Err(err(&key("keys"), "at least one key is needed".into()));
            }
            let op = match p.op.as_deref() {
                None | Some("set") => OpKind::Set,
                Some("add") => OpKind::Add,
                Some("scale") => OpKind::Scale,
                Some(o) => {
                    return Err(err(
                        &key("op"),
                        format!("`{o}` is not \"set\", \"add\" or \"scale\""),
                    ));
                }
            };
            let targets = p
                .keys
                .iter()
                .map(|k| parse_target(k).map_err(|m| err(&key("keys"), m)))
                .collect::<Result<Vec<_>, _>>()?;
            let mirror_targets = p
                .mirror_keys
                .iter()
                .map(|k| parse_target(k).map_err(|m| err(&key("mirror_keys"), m)))
                .collect::<Result<Vec<_>, _>>()?;
            let values = match (&p.values, &p.range) {
                (Some(v), None) => v.clone(),
                (None, Some(r)) => range_values(r).map_err(|m| err(&key("range"), m))?,
                _ => {
                    return Err(err(
                        &key("values"),
                        "give either values = [...] or range = { from, to, steps }".into(),
                    ));
                }
            };
            if values.is_empty() {
                return Err(err(&key("values"), "no values".into()));
            }
            for (j, v) in values.iter().enumerate() {
                for t in targets.iter().chain(&mirror_targets) {
                    check_value(t, op, v)
                        .map_err(|m| err(&format!("parameter[{i}].values[{j}]"), m))?;
                }
            }
            if raw.geometry.is_none()
                && targets.iter().chain(&mirror_targets).any(|t| {
                    matches!(
                        t,
                        Target::Doc {
                            doc: Doc::Geometry,
                            ..
                        }
                    )
                })
            {
                return Err(err(
                    &key("keys"),
                    "geometry.* keys need `geometry = \"<reference valve parameter file>\"`".into(),
                ));
            }
            let name = p.name.clone().unwrap_or_else(|| p.keys.join(", "));
            // the name heads the parameter's column in metrics.csv and labels the plots
            if let Some(k) = parameters.iter().position(|q: &Parameter| q.name == name) {
                return Err(err(
                    &key("name"),
                    format!(
                        "`{name}` is also the name of parameter[{k}]: give each parameter its own name"
                    ),
                ));
            }
            parameters.push(Parameter {
                name,
                targets,
                mirror_targets,
                op,
                values,
            });
        }
        if zip
            && let Some(n) = parameters.first().map(|p| p.values.len())
            && let Some(p) = parameters.iter().find(|p| p.values.len() != n)
        {
            return Err(err(
                "combine",
                format!(
                    "\"zip\" needs the same number of values in every parameter: `{}` has {}, the first has {n}",
                    p.name,
                    p.values.len()
                ),
            ));
        }
        let resolve = |s: &str| dir.join(s);
        Ok(SweepFile {
            path: path.to_path_buf(),
            sha256: crate::study::record::sha256_hex(&bytes),
            description: raw.description.unwrap_or_default(),
            tractor: resolve(&raw.tractor),
            manoeuvre: resolve(&raw.manoeuvre),
            geometry: raw.geometry.as_deref().map(resolve),
            zip,
            fixed,
            parameters,
        })
    }

    /// The variants: the baseline, then every combination (grid) or every position (zip),
    /// the first parameter varying slowest.
    pub fn variants(&self) -> Vec<Variant> {
        let mut combos: Vec<Vec<usize>> = Vec::new();
        if !self.parameters.is_empty() {
            if self.zip {
                combos = (0..self.parameters[0].values.len())
                    .map(|j| vec![j; self.parameters.len()])
                    .collect();
            } else {
                combos.push(Vec::new());
                for p in &self.parameters {
                    combos = combos
                        .into_iter()
                        .flat_map(|c| {
                            (0..p.values.len()).map(move |j| {
                                let mut c = c.clone();
                                c.push(j);
                                c
                            })
                        })
                        .collect();
                }
            }
        }
        let mut out = vec![Variant {
            index: 0,
            id: "v000".into(),
            name: "baseline".into(),
            labels: Vec::new(),
            changes: self.fixed.clone(),
        }];
        for (k, combo) in combos.iter().enumerate() {
            let mut changes = self.fixed.clone();
            let mut labels = Vec::new();
            for (p, &j) in self.parameters.iter().zip(combo) {
                labels.push((p.name.clone(), value_text(&p.values[j])));
                changes.extend(p.changes(j));
            }
            let name = labels
                .iter()
                .map(|(n, v)| format!("{n} = {v}"))
                .collect::<Vec<_>>()
                .join(", ");
            out.push(Variant {
                index: k + 1,
                id: format!("v{:03}", k + 1),
                name,
                labels,
                changes,
            });
        }
        out
    }
}

fn range_values(r: &RawRange) -> Result<Vec<toml::Value>, String> {
    let a = QuantityText::from_value(&r.from).ok_or("`from` is not a number with a unit")?;
    let b = QuantityText::from_value(&r.to).ok_or("`to` is not a number with a unit")?;
    if !a.same_unit(&b) {
        return Err(format!(
            "`from` ({a}) and `to` ({b}) must have the same unit"
        ));
    }
    if r.steps < 2 {
        return Err("steps must be at least 2 (the two ends)".into());
    }
    Ok((0..r.steps)
        .map(|i| {
            let s = i as f64 / (r.steps - 1) as f64;
            QuantityText {
                number: a.number + s * (b.number - a.number),
                unit: a.unit.clone(),
            }
            .to_value()
        })
        .collect())
}

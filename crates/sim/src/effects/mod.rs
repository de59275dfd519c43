//! Candidate physical effects that a simple model misses (physics.md section 4): each a
//! switchable part of the model with its own parameters, off by default.
//!
//! The rig and tractor right-hand side ([`crate::system::System::rhs`]) calls
//! [`Effects::apply`] once per evaluation with the instantaneous mechanical and hydraulic
//! state and adds what the effects return: torques, extra flows between nodes, a lag of the
//! cardan input, and a scale of each node's pressure rate (extra compliance). Everything is
//! generic over the scalar so the dual-number Jacobian covers the effects with no extra code.
//!
//! Each effect is one file with one struct implementing [`CandidateEffect`] and one line in the
//! `registry!` list below (docs/effects.md, "Adding a new effect"). In a model file an effect
//! is switched on by its table, every parameter a string with its unit:
//! ```toml
//! [effects.spring_asymmetry]
//! offset = "1.7 deg"
//! stiffness_ratio = 0.05
//! ```
//! Parameters left out take their off-equivalent default (zero magnitude).

use std::path::Path;

use crate::error::SimError;
use crate::model::{Model, TANK};
use crate::real::{Real, c};
use crate::units::{Kind, Quantity, si_in};

pub mod backlash;
pub mod compliance;
pub mod flow_torque;
pub mod leakage;
pub mod pressure_friction;
pub mod spring_asymmetry;
pub mod stiction;
pub mod viscous_drag;

/// What an effect may read (SI; angles in rad, pressures in Pa absolute like the nodes).
#[derive(Debug, Clone, Copy)]
pub struct EffectInputs<'a, T> {
    /// Time (s).
    pub t: f64,
    /// Spool minus sleeve angle (rad).
    pub delta: T,
    /// Spool minus sleeve speed (rad/s).
    pub rate: T,
    /// Column (wheel + spool) speed (rad/s).
    pub column_speed: T,
    /// Sleeve angle (rad).
    pub sleeve_angle: T,
    /// Sleeve speed (rad/s).
    pub sleeve_speed: T,
    /// Node pressures in [`crate::model::NODES`] order, tank last (Pa).
    pub p: &'a [T; TANK + 1],
    /// The model (tables, volumes, orifice law, fluid).
    pub model: &'a Model,
}

/// What the effects add to the baseline equations.
#[derive(Debug, Clone, Copy)]
pub struct EffectOutputs<T> {
    /// Torque between spool and sleeve (N·m), same sign convention as the leaf spring: it is
    /// subtracted from the column's balance and added to the sleeve's.
    pub spool_sleeve_torque: T,
    /// Extra resisting torque on the column (N·m), subtracted like the column friction.
    pub column_torque: T,
    /// Extra resisting torque on the sleeve (N·m), subtracted like the sleeve friction.
    pub sleeve_torque: T,
    /// Extra flow into each node (m³/s), tank last; a leak from a to b adds −q at a, +q at b.
    pub flow_into: [T; TANK + 1],
    /// Angle subtracted from the sleeve angle before the cardan (rad): backlash lag.
    pub cardan_lag: T,
    /// Time derivative of [`EffectOutputs::cardan_lag`] (rad/s), so that the orbit chambers
    /// can be fed the gear speed `(ω_sleeve − d lag/dt) / i` consistent with the lagged angle.
    pub cardan_lag_rate: T,
    /// Factor on each node's pressure rate (1 = baseline; < 1 = extra compliance).
    pub pressure_rate_scale: [T; TANK],
}

impl<T: Real> Default for EffectOutputs<T> {
    fn default() -> Self {
        Self {
            spool_sleeve_torque: c(0.0),
            column_torque: c(0.0),
            sleeve_torque: c(0.0),
            flow_into: [c(0.0); TANK + 1],
            cardan_lag: c(0.0),
            cardan_lag_rate: c(0.0),
            pressure_rate_scale: [c(1.0); TANK],
        }
    }
}

/// Static description of one parameter of an effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Name inside the effect (`offset`); the key is `<effect>.<name>`.
    pub name: &'static str,
    /// Display unit, one of the units of `kind` (`"deg"`, `"N·m/bar"`; `""` for a ratio).
    pub unit: &'static str,
    /// Physical kind, for parsing `"0.3 deg"` from a model file.
    pub kind: Kind,
    /// Lower bound (SI).
    pub lower: f64,
    /// Upper bound (SI).
    pub upper: f64,
    /// Typical magnitude (SI), for normalising a fit.
    pub scale: f64,
    /// True for a magnitude a fit adjusts (listed by [`Effects::parameters`]); false for a
    /// shape setting (a smoothing width, a Stribeck speed) that has no effect while the
    /// magnitudes are zero, so a fit started from the baseline could not identify it.
    pub fitted: bool,
    /// One line: what it is.
    pub doc: &'static str,
}

/// One candidate effect: a struct of SI parameters whose [`Default`] is the off-equivalent
/// (present, magnitude zero, contributing exactly nothing).
pub trait CandidateEffect: Default + Clone + std::fmt::Debug + PartialEq {
    /// Registry name (`spring_asymmetry`): the model-file table and the key prefix.
    const NAME: &'static str;
    /// One line for listings.
    const DESCRIPTION: &'static str;
    /// Parameters in a fixed order; [`CandidateEffect::get`] and [`CandidateEffect::set`]
    /// index into it.
    const PARAMETERS: &'static [ParamSpec];
    /// Value (SI) of parameter `index`.
    fn get(&self, index: usize) -> f64;
    /// Set parameter `index` (SI; bounds are checked by the caller).
    fn set(&mut self, index: usize, value: f64);
    /// Add this effect's contribution to `out`.
    fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>);
}

/// Generates [`Effect`] (one variant per effect) and its dispatch. Registering an effect is one
/// line here plus its `pub mod` above.
macro_rules! registry {
    ($($variant:ident($ty:ty)),* $(,)?) => {
        /// A switched-on effect (enum dispatch: [`CandidateEffect::apply`] is generic).
        #[derive(Debug, Clone, PartialEq)]
        pub enum Effect {
            $(
                #[allow(missing_docs)]
                $variant($ty),
            )*
        }

        /// (name, description, parameters) of every registered effect, in registry order.
        const REGISTRY: &[(&str, &str, &[ParamSpec])] =
            &[$((<$ty>::NAME, <$ty>::DESCRIPTION, <$ty>::PARAMETERS)),*];

        impl Effect {
            /// The effect called `name`, at its off-equivalent defaults.
            pub fn off(name: &str) -> Option<Effect> {
                $(if name == <$ty>::NAME {
                    return Some(Effect::$variant(<$ty>::default()));
                })*
                None
            }
            /// Registry name.
            pub fn name(&self) -> &'static str {
                match self { $(Effect::$variant(_) => <$ty>::NAME,)* }
            }
            /// Parameter descriptions.
            pub fn specs(&self) -> &'static [ParamSpec] {
                match self { $(Effect::$variant(_) => <$ty>::PARAMETERS,)* }
            }
            /// Value (SI) of parameter `index` of [`Effect::specs`].
            pub fn get(&self, index: usize) -> f64 {
                match self { $(Effect::$variant(e) => e.get(index),)* }
            }
            fn set_unchecked(&mut self, index: usize, value: f64) {
                match self { $(Effect::$variant(e) => e.set(index, value),)* }
            }
            /// Add this effect's contribution.
            #[inline]
            pub fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
                match self { $(Effect::$variant(e) => e.apply(inputs, out),)* }
            }
        }
    };
}

registry! {
    SpringAsymmetry(spring_asymmetry::SpringAsymmetry),
    PressureFriction(pressure_friction::PressureFriction),
    Stiction(stiction::Stiction),
    ViscousDrag(viscous_drag::ViscousDrag),
    Leakage(leakage::Leakage),
    Compliance(compliance::Compliance),
    Backlash(backlash::Backlash),
    FlowTorque(flow_torque::FlowTorque),
}

fn registry_index(name: &str) -> Option<usize> {
    REGISTRY.iter().position(|(n, _, _)| *n == name)
}

impl Effect {
    /// Set parameter `name` (SI), checking its bounds.
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), String> {
        let specs = self.specs();
        let k = specs.iter().position(|s| s.name == name).ok_or_else(|| {
            format!(
                "effect `{}` has no parameter `{name}`; its parameters are {}",
                self.name(),
                specs.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
            )
        })?;
        let s = &specs[k];
        if !value.is_finite() || value < s.lower || value > s.upper {
            return Err(format!(
                "{}.{name} = {value:e} (SI) is out of bounds [{:e}, {:e}]",
                self.name(),
                s.lower,
                s.upper
            ));
        }
        self.set_unchecked(k, value);
        Ok(())
    }
}

/// One parameter of a switched-on effect, for fitting and reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// `"<effect>.<param>"`, e.g. `"spring_asymmetry.offset"`.
    pub key: String,
    /// Display unit for humans (`"deg"`, `"N·m"`, `"N·m/bar"`; `""` for a ratio).
    pub unit: &'static str,
    /// Value (SI).
    pub value: f64,
    /// Lower bound (SI).
    pub lower: f64,
    /// Upper bound (SI).
    pub upper: f64,
    /// Typical magnitude (SI), for normalising.
    pub scale: f64,
}

/// The switched-on effects of a model (none by default), in registry order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Effects {
    list: Vec<Effect>,
}

impl Effects {
    /// True when no effect is on (the baseline model).
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The switched-on effects.
    pub fn iter(&self) -> impl Iterator<Item = &Effect> {
        self.list.iter()
    }

    /// Add every switched-on effect's contribution to `out`.
    #[inline]
    pub fn apply<T: Real>(&self, inputs: &EffectInputs<T>, out: &mut EffectOutputs<T>) {
        for e in &self.list {
            e.apply(inputs, out);
        }
    }

    /// (name, one-line description) of every registered effect.
    pub fn available() -> Vec<(&'static str, &'static str)> {
        REGISTRY.iter().map(|(n, d, _)| (*n, *d)).collect()
    }

    /// The parameter descriptions of a registered effect.
    pub fn specs_of(name: &str) -> Option<&'static [ParamSpec]> {
        registry_index(name).map(|k| REGISTRY[k].2)
    }

    /// Switch `name` on at its off-equivalent defaults (present, magnitude zero: the model
    /// behaves exactly as the baseline until a parameter is set). Already on: unchanged.
    pub fn switch_on(&mut self, name: &str) -> Result<(), String> {
        if self.is_on(name) {
            return Ok(());
        }
        let effect = Effect::off(name).ok_or_else(|| unknown_effect(name))?;
        self.insert(effect);
        Ok(())
    }

    /// Switch on (or replace) an effect with given parameters.
    pub fn insert(&mut self, effect: Effect) {
        self.list.retain(|e| e.name() != effect.name());
        let rank = |e: &Effect| registry_index(e.name()).unwrap_or(usize::MAX);
        let at = self
            .list
            .iter()
            .position(|e| rank(e) > rank(&effect))
            .unwrap_or(self.list.len());
        self.list.insert(at, effect);
    }

    /// Switch `name` off; true if it was on.
    pub fn switch_off(&mut self, name: &str) -> bool {
        let n = self.list.len();
        self.list.retain(|e| e.name() != name);
        self.list.len() != n
    }

    /// Whether `name` is switched on.
    pub fn is_on(&self, name: &str) -> bool {
        self.list.iter().any(|e| e.name() == name)
    }

    /// The switched-on effect called `name`.
    pub fn get(&self, name: &str) -> Option<&Effect> {
        self.list.iter().find(|e| e.name() == name)
    }

    /// The fitted parameters (magnitudes) of the switched-on effects, in registry order.
    /// Shape settings (e.g. `stiction.stribeck_speed`) are not listed; they can still be set
    /// with [`Effects::set_parameter`] and are written by [`Effects::to_toml`].
    pub fn parameters(&self) -> Vec<Parameter> {
        let mut out = Vec::new();
        for e in &self.list {
            for (k, s) in e.specs().iter().enumerate() {
                if s.fitted {
                    out.push(Parameter {
                        key: format!("{}.{}", e.name(), s.name),
                        unit: s.unit,
                        value: e.get(k),
                        lower: s.lower,
                        upper: s.upper,
                        scale: s.scale,
                    });
                }
            }
        }
        out
    }

    /// Set `"<effect>.<param>"` (SI) of a switched-on effect; bounds are checked.
    pub fn set_parameter(&mut self, key: &str, value_si: f64) -> Result<(), String> {
        let (name, param) = key
            .split_once('.')
            .ok_or_else(|| format!("parameter key `{key}` is not `<effect>.<parameter>`"))?;
        if registry_index(name).is_none() {
            return Err(unknown_effect(name));
        }
        let effect = self
            .list
            .iter_mut()
            .find(|e| e.name() == name)
            .ok_or_else(|| format!("effect `{name}` is not switched on"))?;
        effect.set(param, value_si)
    }

    /// `{ effects = { <name> = { <param> = "<value> <unit>", ... } } }`: serialised, the
    /// `[effects.<name>]` tables of a model file; [`parse_effects`] reads it back (either this
    /// table or its `effects` entry).
    pub fn to_toml(&self) -> toml::Table {
        let mut effects = toml::Table::new();
        for e in &self.list {
            let mut t = toml::Table::new();
            for (k, s) in e.specs().iter().enumerate() {
                let v = e.get(k);
                let factor = s.kind.factor(s.unit).unwrap_or(1.0);
                let shown = v / factor;
                let value = if s.unit.is_empty() {
                    toml::Value::Float(shown)
                } else {
                    // `{:e}`-free shortest round-trip form of the number
                    toml::Value::String(format!("{shown:?} {}", s.unit))
                };
                t.insert(s.name.to_string(), value);
            }
            effects.insert(e.name().to_string(), toml::Value::Table(t));
        }
        let mut out = toml::Table::new();
        out.insert("effects".into(), toml::Value::Table(effects));
        out
    }
}

fn unknown_effect(name: &str) -> String {
    format!(
        "unknown effect `{name}`; the library has {}",
        REGISTRY
            .iter()
            .map(|(n, _, _)| *n)
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Effects from the `[effects]` table of a model file `file` (or from a table whose only key is
/// `effects`, as [`Effects::to_toml`] writes). Each `[effects.<name>]` switches an effect on;
/// each value is `"<number> <unit>"` (a bare number for ratios) within the parameter's bounds.
/// Unknown effects or parameters, wrong units and values out of bounds are errors naming the
/// file and the key `effects.<name>.<param>`.
pub fn parse_effects(table: &toml::Table, file: &Path) -> Result<Effects, SimError> {
    let table = match table.get("effects") {
        Some(toml::Value::Table(inner)) if table.len() == 1 => inner,
        _ => table,
    };
    let mut effects = Effects::default();
    for (name, value) in table {
        let key = format!("effects.{name}");
        let mut effect = Effect::off(name).ok_or_else(|| {
            SimError::value(file, &key, unknown_effect(name) + " (docs/effects.md)")
        })?;
        let params = match value {
            toml::Value::Table(t) => t,
            _ => {
                return Err(SimError::value(
                    file,
                    &key,
                    format!("must be a table `[{key}]` of parameters"),
                ));
            }
        };
        let specs = effect.specs();
        for (param, v) in params {
            let pkey = format!("{key}.{param}");
            let k = specs.iter().position(|s| s.name == param).ok_or_else(|| {
                SimError::value(
                    file,
                    &pkey,
                    format!(
                        "unknown parameter; `{name}` has {}",
                        specs
                            .iter()
                            .map(|s| format!("{} ({})", s.name, unit_hint(s)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
            let s = &specs[k];
            let q = match v {
                toml::Value::String(text) => Quantity::Text(text.clone()),
                toml::Value::Float(x) => Quantity::Number(*x),
                toml::Value::Integer(i) => Quantity::Number(*i as f64),
                _ => {
                    return Err(SimError::value(
                        file,
                        &pkey,
                        format!("must be a string \"<number> {}\"", unit_hint(s)),
                    ));
                }
            };
            let si = si_in(&q, s.kind, file, &pkey, s.lower, s.upper)?;
            effect.set_unchecked(k, si);
        }
        effects.insert(effect);
    }
    Ok(effects)
}

fn unit_hint(s: &ParamSpec) -> &'static str {
    if s.unit.is_empty() { "ratio" } else { s.unit }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_parameter_has_a_unit_of_its_kind_and_sane_bounds() {
        for (name, _, specs) in REGISTRY {
            let off = Effect::off(name).unwrap();
            for (k, s) in specs.iter().enumerate() {
                assert!(
                    s.kind.factor(s.unit).is_some(),
                    "{name}.{}: `{}` is not a unit of {:?}",
                    s.name,
                    s.unit,
                    s.kind
                );
                assert!(s.lower <= s.upper && s.scale > 0.0, "{name}.{}", s.name);
                let v = off.get(k);
                assert!(v >= s.lower && v <= s.upper, "{name}.{} default", s.name);
                if s.fitted {
                    assert_eq!(v, 0.0, "{name}.{}: a magnitude must default to 0", s.name);
                }
            }
        }
    }
}

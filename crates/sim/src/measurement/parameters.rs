//! The free parameters of a fit: the baseline's column friction (Coulomb torque and viscous
//! coefficient, as `steer calibrate` fits them) and the magnitudes of switched-on effects
//! ([`crate::effects::Effects::parameters`]), each with bounds and a typical scale.

use crate::effects::Effects;
use crate::model::Model;

/// Baseline key of the column Coulomb torque (N·m).
pub const COLUMN_COULOMB: &str = "column_friction.coulomb";
/// Baseline key of the column viscous coefficient (N·m·s/rad).
pub const COLUMN_VISCOUS: &str = "column_friction.viscous";

/// One free parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Free {
    /// `column_friction.coulomb` or `<effect>.<param>`.
    pub key: String,
    /// Display unit.
    pub unit: &'static str,
    /// SI per display unit.
    pub factor: f64,
    /// Value in the model (SI).
    pub value: f64,
    /// Lower bound (SI).
    pub lower: f64,
    /// Upper bound (SI).
    pub upper: f64,
    /// Typical magnitude (SI).
    pub scale: f64,
}

/// The baseline's free parameters of `model`.
pub fn baseline(model: &Model) -> Vec<Free> {
    let f = &model.column_friction;
    vec![
        Free {
            key: COLUMN_COULOMB.into(),
            unit: "N·m",
            factor: 1.0,
            value: f.coulomb,
            lower: 0.0,
            upper: 5.0,
            scale: 0.05,
        },
        Free {
            key: COLUMN_VISCOUS.into(),
            unit: "N·m·s/rad",
            factor: 1.0,
            value: f.viscous,
            lower: 0.0,
            upper: 1.0,
            scale: 0.005,
        },
    ]
}

/// The baseline's free parameters of `model`, then those of every effect switched on in it.
pub fn baseline_and_effects(model: &Model) -> Vec<Free> {
    let mut params = baseline(model);
    params.extend(effects(model));
    params
}

/// The fitted parameters of the effects switched on in `model`.
pub fn effects(model: &Model) -> Vec<Free> {
    model
        .effects
        .parameters()
        .into_iter()
        .map(|p| {
            let (name, param) = p.key.split_once('.').unwrap_or((&p.key, ""));
            let factor = Effects::specs_of(name)
                .and_then(|specs| specs.iter().find(|s| s.name == param))
                .and_then(|s| s.kind.factor(s.unit))
                .unwrap_or(1.0);
            Free {
                key: p.key,
                unit: p.unit,
                factor,
                value: p.value,
                lower: p.lower,
                upper: p.upper,
                scale: p.scale,
            }
        })
        .collect()
}

/// `model` with each parameter set to `values` (SI), clamped into its bounds.
pub fn apply(model: &Model, params: &[Free], values: &[f64]) -> Result<Model, String> {
    let mut m = model.clone();
    for (p, &v) in params.iter().zip(values) {
        let v = v.clamp(p.lower, p.upper);
        match p.key.as_str() {
            COLUMN_COULOMB => {
                let excess = m.column_friction.breakaway - m.column_friction.coulomb;
                m.column_friction.coulomb = v;
                m.column_friction.breakaway = v + excess;
            }
            COLUMN_VISCOUS => m.column_friction.viscous = v,
            key => m.effects.set_parameter(key, v)?,
        }
    }
    Ok(m)
}

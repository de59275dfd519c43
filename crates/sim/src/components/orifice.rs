//! Orifice with a Reynolds-dependent discharge coefficient.
//!
//! ```text
//! Q  = Cq · A · sqrt(2|Δp|/ρ) · sign(Δp)
//! Cq = Cq_max · tanh(2 λ / λ_crit),   λ = D_h · sqrt(2|Δp|/ρ) / ν
//! ```
//! Ports: `a`, `b` (pressures); flow `Q` from a to b for Δp = p_a − p_b > 0.
//! At small λ the law tends to the laminar `Q = 4 Cq_max A D_h Δp / (ρ ν λ_crit)`, a finite slope
//! at Δp = 0; this form is evaluated there by its series so dual numbers see no `sqrt(0)`.
//!
//! Parameters: `cq_max` (–, default 0.7, bounds (0, 1]), `lambda_crit` (–, default 1000,
//! bounds > 0); area `A` (m², ≥ 0) and hydraulic diameter `D_h` (m, ≥ 0) come from the tables;
//! density ρ and kinematic viscosity ν from the [`Fluid`] passed to every call, so the model's
//! oil is the one source of both (a change to `Model::fluid` reaches every restrictor).

use crate::components::hydraulic_volume::Fluid;
use crate::real::{Real, c, tanh};

/// Discharge-coefficient law shared by every restrictor of a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orifice {
    /// Asymptotic (turbulent) discharge coefficient (–).
    pub cq_max: f64,
    /// Critical flow number where the law turns turbulent (–).
    pub lambda_crit: f64,
}

impl Orifice {
    /// Flow (m³/s) of oil `fluid` from a to b through area `area` (m²) with hydraulic diameter
    /// `dh` (m).
    #[inline]
    pub fn flow<T: Real>(&self, fluid: &Fluid, area: T, dh: T, dp: T) -> T {
        if area.re() <= 0.0 || dh.re() <= 0.0 {
            return c(0.0);
        }
        let u = dp.abs();
        // k·v is the argument of tanh: 2 λ / λ_crit with v = sqrt(2u/ρ).
        let k = dh * (2.0 / (fluid.viscosity * self.lambda_crit));
        let v2 = u * (2.0 / fluid.density);
        let kv2 = k * k * v2;
        let f = if kv2.re() < 1e-6 {
            // v·tanh(k v) = k v² (1 − (k v)²/3 + …)
            k * v2 * (c::<T>(1.0) - kv2 / 3.0)
        } else {
            let v = v2.sqrt();
            v * tanh(k * v)
        };
        let q = area * f * self.cq_max;
        if dp.re() < 0.0 { -q } else { q }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    const O: Orifice = Orifice {
        cq_max: 0.7,
        lambda_crit: 1000.0,
    };
    const OIL: Fluid = Fluid {
        density: 870.0,
        viscosity: 32e-6,
        bulk_modulus: 1.6e9,
        air_fraction: 0.0,
        polytropic: 1.4,
    };

    #[test]
    fn turbulent_value_by_hand() {
        // A = 10 mm², D_h = 2 mm, Δp = 20 bar: v = sqrt(2·20e5/870) = 67.806 m/s,
        // λ = 2e-3·67.806/32e-6 = 4237.9, tanh(8.4758) = 0.99999991, Cq = 0.69999994,
        // Q = 0.69999994·10e-6·67.8064 = 4.746444e-4 m³/s (28.48 L/min).
        let q: f64 = O.flow(&OIL, 10e-6, 2e-3, 20e5);
        assert!((q - 4.746_444e-4).abs() < 1e-9, "{q}");
    }

    #[test]
    fn laminar_value_by_hand() {
        // A = 0.01 mm², D_h = 0.02 mm, Δp = 1 bar: v = 15.162 m/s, λ = 9.476, tanh(0.018953) =
        // 0.0189507, Q = 0.7·1e-8·15.162·0.0189507 = 2.0113e-9 m³/s; the laminar limit
        // 4·0.7·1e-8·2e-5·1e5/(870·32e-6·1000) = 2.0115e-9.
        let q: f64 = O.flow(&OIL, 1e-8, 2e-5, 1e5);
        assert!((q - 2.0113e-9).abs() < 2e-13, "{q}");
        assert!(O.flow(&OIL, 1e-8, 2e-5, -1e5f64) == -q);
    }

    #[test]
    fn finite_slope_at_zero_and_continuous_across_branch() {
        let d = O.flow(
            &OIL,
            Dual64::from(1e-6),
            Dual64::from(1e-3),
            Dual64::new(0.0, 1.0),
        );
        let laminar = 4.0 * 0.7 * 1e-6 * 1e-3 / (870.0 * 32e-6 * 1000.0);
        assert!(
            d.re == 0.0 && (d.eps - laminar).abs() < 1e-9 * laminar,
            "{}",
            d.eps
        );
        // the series branch ends at (k v)² = 1e-6; both branches agree there.
        let k: f64 = 2.0 * 1e-3 / (32e-6 * 1000.0);
        let dp = 1e-6 / (k * k) * 870.0 / 2.0;
        let a: f64 = O.flow(&OIL, 1e-6, 1e-3, dp * (1.0 - 1e-9));
        let b: f64 = O.flow(&OIL, 1e-6, 1e-3, dp * (1.0 + 1e-9));
        // Δp differs by 2e-9 relative, so Q may too (laminar); no jump beyond that
        assert!((a - b).abs() < 3e-9 * a.abs(), "{a} {b}");
    }
}

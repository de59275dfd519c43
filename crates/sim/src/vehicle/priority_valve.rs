//! Priority valve with a dynamic load-sensing signal: the steering (CF) gets its flow first,
//! the excess goes to the other users (EF).
//!
//! ```text
//! x_eq = s((p_CF − p_LSc − p_spring) / Δp_band + ½)       (0: all to CF, 1: all to EF)
//! dx/dt = (x_eq − x) / τ
//! Q_CF = orifice(A_max (1 − x)) (p_in − p_CF),   Q_EF = orifice(A_max x) (p_in − p_EF)
//! Q_pilot = orifice(A_pilot) (p_CF − p_LSc)            (dynamic LS: pilot flow CF → LS line)
//! ```
//! Ports: `in` (from the pump), `CF` (to the steering unit's P), `EF` (excess flow), `LS`
//! (spring chamber, joined to the steering unit's LS port). State: spool position x (–, 0..1).
//! Parameters: spring `p_spring` (Pa, default 7 bar, 4–10 bar), band (Pa, default 1 bar),
//! maximum opening `A_max` (m², default 40 mm²), pilot orifice `A_pilot` (m², default
//! 0.5 mm² — a 0.8 mm jet; 0 makes the LS signal static), response time τ (s, default 0.005).
//! The pilot flow keeps the LS line warm (filled at CF pressure minus the orifice drop), which
//! is what makes the signal "dynamic": the steering unit's LS-T passage drains it in neutral.

use crate::real::{Real, smooth_step};

/// Priority-valve parameters; flows use the model's orifice law, so only areas are here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PriorityValve {
    /// Spring setting as pressure (Pa).
    pub spring: f64,
    /// Proportional band of the spool (Pa).
    pub band: f64,
    /// Full opening of each metering edge (m²).
    pub max_area: f64,
    /// Pilot (dynamic LS) orifice area (m²).
    pub pilot_area: f64,
    /// Spool response time (s).
    pub time_constant: f64,
}

impl PriorityValve {
    /// Equilibrium spool position for the CF and LS-chamber pressures.
    pub fn equilibrium<T: Real>(&self, p_cf: T, p_ls: T) -> T {
        let x = (p_cf - p_ls - self.spring) / self.band + 0.5;
        // Smooth clamp to [0, 1].
        let w = 0.02;
        x * smooth_step(x, w) - (x - 1.0) * smooth_step(x - 1.0, w)
    }

    /// dx/dt.
    pub fn spool_rate<T: Real>(&self, x: T, p_cf: T, p_ls: T) -> T {
        (self.equilibrium(p_cf, p_ls) - x) / self.time_constant
    }

    /// Opening areas (m²) of the CF and EF edges at spool position x.
    pub fn areas<T: Real>(&self, x: T) -> (T, T) {
        ((-x + 1.0) * self.max_area, x * self.max_area)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spool_balance_by_hand() {
        let v = PriorityValve {
            spring: 7e5,
            band: 1e5,
            max_area: 40e-6,
            pilot_area: 0.5e-6,
            time_constant: 0.005,
        };
        // CF 7 bar above the LS chamber: half open each way; 0.5 bar short: all to CF.
        let x: f64 = v.equilibrium(107e5, 100e5);
        assert!((x - 0.5).abs() < 1e-6);
        let x: f64 = v.equilibrium(106.5e5, 100e5);
        assert!(x.abs() < 1e-6, "{x}");
        let (cf, ef) = v.areas(0.25f64);
        assert!((cf - 30e-6).abs() < 1e-15 && (ef - 10e-6).abs() < 1e-15);
    }
}

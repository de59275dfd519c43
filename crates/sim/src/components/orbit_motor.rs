//! Orbit motor (gerotor): N chambers, each a variable volume with an IN and an OUT
//! commutation restrictor, from `areas/orbit_*.csv`.
//!
//! ```text
//! dp_i/dt = B_eff(p_i)/V_i(φ) · (Q_in,i − Q_out,i − dV_i/dφ · ω)
//! Q_in,i  = orifice(A_in,i(φ),  D_h, p_IN − p_i) + G_leak (p_IN − p_i)
//! Q_out,i = orifice(A_out,i(φ), D_h, p_i − p_OUT) + G_leak (p_i − p_OUT)
//! T_gear  = Σ p_i · dV_i/dφ
//! ```
//! φ is the table's gear angle (IN is the inlet for φ increasing). Ports: IN (LG side), OUT
//! (RG side), the gear shaft (φ, ω; torque T_gear delivered to it). Parameters: the table,
//! the [`Orifice`] law, leakage conductance `G_leak` (m³/(s·Pa), default 1e-13 ≈ 0.006 L/min/bar
//! per chamber and port, ≥ 0: clearance leakage that also keeps a fully trapped chamber finite).

use crate::components::hydraulic_volume::Fluid;
use crate::components::orifice::Orifice;
use crate::orbit_table::{OrbitTable, col};
use crate::real::Real;

/// One orbit set.
#[derive(Debug, Clone)]
pub struct OrbitMotor {
    /// Geometry table.
    pub table: OrbitTable,
    /// Leakage conductance per chamber and port (m³/(s·Pa)).
    pub leakage: f64,
}

/// What a motor returns to the circuit at one instant.
#[derive(Debug, Clone, Copy)]
pub struct OrbitFlows<T> {
    /// Flow drawn from the IN node (m³/s).
    pub from_in: T,
    /// Flow delivered to the OUT node (m³/s).
    pub to_out: T,
    /// Torque on the gear (N·m), positive in the direction of increasing φ.
    pub torque: T,
    /// Fluid stored by compression, Σ (V_i/B_i) dp_i/dt (m³/s), for volume balances.
    pub compression: T,
    /// Σ dV_i/dt (m³/s).
    pub volume_rate: T,
}

impl OrbitMotor {
    /// Number of chambers.
    pub fn chambers(&self) -> usize {
        self.table.chambers
    }

    /// Chamber pressure rates into `dp` and port flows, at gear angle `phi` (rad) and speed
    /// `omega` (rad/s), chamber pressures `p`, port pressures `p_in`, `p_out`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn rates<T: Real>(
        &self,
        orifice: &Orifice,
        fluid: &Fluid,
        phi: T,
        omega: T,
        p: &[T],
        p_in: T,
        p_out: T,
        dp: &mut [T],
    ) -> OrbitFlows<T> {
        let t = &self.table.table;
        let loc = t.locate(phi);
        let zero = T::from(0.0);
        let mut out = OrbitFlows {
            from_in: zero,
            to_out: zero,
            torque: zero,
            compression: zero,
            volume_rate: zero,
        };
        for i in 0..self.table.chambers {
            let b = 6 * i;
            let v = t.at(b + col::VOLUME, &loc);
            let dv = t.at(b + col::DVDTHETA, &loc);
            let a_in = t.at(b + col::IN_AREA, &loc);
            let a_out = t.at(b + col::OUT_AREA, &loc);
            let mut q_in = (p_in - p[i]) * self.leakage;
            if a_in.re() > 0.0 {
                q_in += orifice.flow(fluid, a_in, t.at(b + col::IN_DH, &loc), p_in - p[i]);
            }
            let mut q_out = (p[i] - p_out) * self.leakage;
            if a_out.re() > 0.0 {
                q_out += orifice.flow(fluid, a_out, t.at(b + col::OUT_DH, &loc), p[i] - p_out);
            }
            let vdot = dv * omega;
            let stored = q_in - q_out - vdot;
            dp[i] = fluid.effective_bulk_modulus(p[i], f64::INFINITY) * stored / v;
            out.from_in += q_in;
            out.to_out += q_out;
            out.torque += p[i] * dv;
            out.compression += stored;
            out.volume_rate += vdot;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Table1;

    #[test]
    fn chamber_rates_port_flows_and_torque_by_hand() {
        // three chambers with constant geometry: V = 1 cm³, dV/dφ = (+2, −1, −1) cm³/rad; ports
        // closed except chamber 1's IN (1 mm², D_h 1 mm); leakage 1e-13 m³/(s·Pa).
        let n = 3;
        let dv = [2e-6, -1e-6, -1e-6];
        let mut cols = Vec::new();
        for (i, d) in dv.iter().enumerate() {
            let a_in = if i == 0 { 1e-6 } else { 0.0 };
            for v in [1e-6, *d, a_in, 1e-3, 0.0, 0.0] {
                cols.push(vec![v, v]);
            }
        }
        let table = Table1::new(
            vec![0.0, std::f64::consts::TAU],
            cols,
            Some(std::f64::consts::TAU),
        )
        .unwrap();
        let motor = OrbitMotor {
            table: OrbitTable {
                path: "t.csv".into(),
                chambers: n,
                table,
            },
            leakage: 1e-13,
        };
        let fluid = Fluid {
            density: 870.0,
            viscosity: 32e-6,
            bulk_modulus: 1.6e9,
            air_fraction: 0.0,
            polytropic: 1.4,
        };
        let o = Orifice {
            cq_max: 0.7,
            lambda_crit: 1000.0,
        };
        let p = [90e5, 20e5, 20e5];
        let mut dp = [0.0; 3];
        let r = motor.rates::<f64>(&o, &fluid, 0.3, 0.5, &p, 100e5, 20e5, &mut dp);
        // chamber 1: orifice at 10 bar: v = 47.946 m/s, λ = 1498.3, tanh(2.9966) = 0.995020,
        // Q = 0.7·0.995022·1e-6·47.9463 = 3.33953e-5 m³/s; leak in 1e-13·10e5 = 1e-7, leak out
        // 1e-13·70e5 = 7e-7; dV/dt = 2e-6·0.5 = 1e-6 → net 3.33952e-5 + 1e-7 − 7e-7 − 1e-6 =
        // 3.17953e-5 m³/s; dp/dt = 1.6e9/1e-6 · that = 5.08725e10 Pa/s.
        assert!((dp[0] / 5.087_25e10 - 1.0).abs() < 1e-5, "{}", dp[0]);
        // chambers 2, 3: leak in 1e-13·80e5 = 8e-7, out 0, dV/dt = −5e-7 → 1.3e-6 m³/s
        assert!(
            (dp[1] / (1.6e9 / 1e-6 * 1.3e-6) - 1.0).abs() < 1e-9,
            "{}",
            dp[1]
        );
        // torque Σ p dV/dφ = 90e5·2e-6 − 20e5·1e-6 − 20e5·1e-6 = 14 N·m
        assert!((r.torque - 14.0).abs() < 1e-9, "{}", r.torque);
        assert!((r.volume_rate - 0.0).abs() < 1e-18);
        assert!(
            (r.from_in - (3.33953e-5 + 1e-7 + 2.0 * 8e-7)).abs() < 1e-9,
            "{}",
            r.from_in
        );
        assert!((r.to_out - 7e-7).abs() < 1e-15, "{}", r.to_out);
    }
}

//! Mean-value orbit motor: the gerotor as an ideal displacement machine with laminar leakage
//! across its ports, no chamber states (the reference is [`super::orbit_motor`]).
//!
//! ```text
//! Q_in  = Q_out = D/(2π) · ω + G_eq · (p_IN − p_OUT)
//! T_gear = (p_IN − p_OUT) · D/(2π)
//! D     = Σ_i ∫ max(dV_i/dφ, 0) dφ over one revolution (= ½ Σ_i ∫ |dV_i/dφ| dφ)
//! G_eq  = G_leak · Σ_i (1 − f_i/2),   f_i = fraction of the revolution chamber i is trapped
//! V_IN  = (1/2π) ∫ Σ_i V_i(φ) · [A_in,i(φ) > 0] dφ,   V_OUT likewise with A_out,i
//! ```
//! V_IN and V_OUT, the mean volume of the chambers open to each port, are not states: they
//! add their compliance V/B_eff(p) (rigid walls) to the port's node, and the fluid they store
//! is the "orbit compression" of the volume balance (see [`crate::system`]).
//! Signs as in the chamber model: φ is the table's gear angle, IN (LG side) is the inlet for
//! φ increasing, T_gear is positive in the direction of increasing φ. Ports: IN, OUT, the gear
//! shaft (ω; torque T_gear delivered to it). Parameters, all from the chamber model it stands
//! for ([`MeanOrbitMotor::from_chambers`]): displacement `D` (m³/rev, from the table: 59.997
//! and 184.99 cm³/rev for the shipped sets, > 0), the across-port leakage conductance `G_eq`
//! (m³/(s·Pa), ≥ 0) and the port volumes `V_IN`, `V_OUT` (m³, ≥ 0; 2.61 and 8.03 cm³ each for
//! the shipped 60 and 185 cm³/rev sets).
//!
//! Why the port volumes: the chambers open to a port share its pressure, so in the chamber
//! model they are part of that gallery's compliance (2 cm³ galleries LG2/RG2 see another
//! ≈8 cm³ of the 185 cm³/rev set's chambers). Without them the galleries are several times
//! stiffer than in the chamber model, and those stiff nodes, not the vehicle, then set the
//! solver's step (docs/vehicle.md "Speed").
//!
//! Why `G_eq`: in the chamber model each chamber leaks `G_leak` to each port. A chamber that a
//! port feeds sits at that port's pressure (its commutation area is far larger than the
//! leakage), so one of its two leaks is at zero Δp and the other carries `G_leak · Δp` from IN
//! to OUT (in at IN through the commutation, out by leakage, or the other way round). A
//! chamber trapped between the ports (both areas zero, ≈7 % of the revolution for the shipped
//! tables, at the volume extremes) keeps the pressure of the port it left (its leak time
//! constant V/(2 B G_leak) ≈ 5 s is far longer than the trapping), so it leaks `G_leak · Δp`
//! into one port and nothing from the other: half of a connected chamber's through flow,
//! averaged over the port flows. Hence `G_eq = G_leak Σ (1 − f_i/2)` (6.76 G_leak for the
//! shipped 7-chamber sets).
//!
//! What it leaves out: the compression each chamber carries from port to port at its
//! commutations ((V_max − V_min)·Δp/B per chamber cycle, ≈0.2 % of the flow at 30 bar), the
//! commutation throttling (the chamber pressures lag the ports: the chamber model's orbit
//! loss), the torque and flow ripple (each chamber fills and empties 6 times per gear
//! revolution: 42 commutations per set and revolution), and the trapped chambers' compliance.

use crate::components::orbit_motor::{OrbitFlows, OrbitMotor};
use crate::orbit_table::col;
use crate::real::Real;

/// An orbit set as a displacement machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanOrbitMotor {
    /// Displacement per revolution of the gear (m³).
    pub displacement: f64,
    /// Laminar leakage conductance from IN to OUT (m³/(s·Pa)).
    pub leakage: f64,
    /// Mean volume of the chambers open to the IN port (m³).
    pub volume_in: f64,
    /// Mean volume of the chambers open to the OUT port (m³).
    pub volume_out: f64,
}

impl MeanOrbitMotor {
    /// The mean-value equivalent of a chamber model: its table's displacement, the
    /// across-port leakage of its per-chamber leaks and the chamber volume open to each port
    /// (module doc).
    pub fn from_chambers(motor: &OrbitMotor) -> Self {
        let t = &motor.table;
        let x = t.table.x();
        let span = x[x.len() - 1] - x[0];
        // mean over the revolution of f(row), trapezoid rule on the rows as the displacement
        let mean = |f: &dyn Fn(usize) -> f64| {
            let mut s = 0.0;
            for k in 0..x.len() - 1 {
                s += 0.5 * (f(k) + f(k + 1)) * (x[k + 1] - x[k]);
            }
            s / span
        };
        let (mut through, mut volume_in, mut volume_out) = (0.0, 0.0, 0.0);
        for i in 0..t.chambers {
            let v = t.table.column(6 * i + col::VOLUME);
            let a_in = t.table.column(6 * i + col::IN_AREA);
            let a_out = t.table.column(6 * i + col::OUT_AREA);
            let open = |a: f64| f64::from(u8::from(a > 0.0));
            through += 1.0 - 0.5 * mean(&|k| (1.0 - open(a_in[k])) * (1.0 - open(a_out[k])));
            volume_in += mean(&|k| v[k] * open(a_in[k]));
            volume_out += mean(&|k| v[k] * open(a_out[k]));
        }
        Self {
            displacement: t.displacement(),
            leakage: motor.leakage * through,
            volume_in,
            volume_out,
        }
    }

    /// Port flows and gear torque at table gear speed `omega` (rad/s), port pressures `p_in`,
    /// `p_out`. No stored volume: `compression` and `volume_rate` are zero.
    #[inline]
    pub fn rates<T: Real>(&self, omega: T, p_in: T, p_out: T) -> OrbitFlows<T> {
        let per_rad = self.displacement / std::f64::consts::TAU;
        let dp = p_in - p_out;
        let q = omega * per_rad + dp * self.leakage;
        OrbitFlows {
            from_in: q,
            to_out: q,
            torque: dp * per_rad,
            compression: T::from(0.0),
            volume_rate: T::from(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::orbit_table::OrbitTable;
    use crate::table::Table1;
    use std::f64::consts::{PI, TAU};

    /// Three chambers, V_i = V0 + a sin(φ − 2πi/3) (so dV_i/dφ = a cos(φ − 2πi/3)), IN open
    /// where a chamber fills, OUT where it empties, except for a trapped band of ±`gap` rad
    /// around each volume extreme.
    fn three_chambers(gap: f64) -> OrbitMotor {
        let n_rows = 3601;
        let x: Vec<f64> = (0..n_rows).map(|k| TAU * k as f64 / 3600.0).collect();
        let a = 2e-6;
        let mut cols = Vec::new();
        for i in 0..3 {
            let ph = TAU * i as f64 / 3.0;
            let dv: Vec<f64> = x.iter().map(|p| a * (p - ph).cos()).collect();
            // distance from the nearest extreme, where cos(φ − ph) = 0
            let near = |p: f64| (p - ph).cos().abs() < gap.sin();
            cols.push(x.iter().map(|p| 3e-6 + a * (p - ph).sin()).collect());
            cols.push(dv.clone());
            cols.push(
                x.iter()
                    .zip(&dv)
                    .map(|(p, d)| if *d > 0.0 && !near(*p) { 1e-6 } else { 0.0 })
                    .collect(),
            );
            cols.push(vec![1e-3; n_rows]);
            cols.push(
                x.iter()
                    .zip(&dv)
                    .map(|(p, d)| if *d < 0.0 && !near(*p) { 1e-6 } else { 0.0 })
                    .collect(),
            );
            cols.push(vec![1e-3; n_rows]);
        }
        OrbitMotor {
            table: OrbitTable {
                path: "t.csv".into(),
                chambers: 3,
                table: Table1::new(x, cols, Some(TAU)).unwrap(),
            },
            leakage: 1e-13,
        }
    }

    #[test]
    fn displacement_and_leakage_from_the_chamber_table() {
        // each chamber swings 2a = 4 cm³ per revolution: D = 3 · 4 = 12 cm³/rev
        let m = MeanOrbitMotor::from_chambers(&three_chambers(0.0));
        assert!(
            (m.displacement / 12e-6 - 1.0).abs() < 1e-5,
            "{}",
            m.displacement
        );
        // never trapped: every chamber carries its full leak, G_eq = 3 G
        assert!((m.leakage / 3e-13 - 1.0).abs() < 1e-12, "{}", m.leakage);
        // each chamber is open to IN while it fills, half the turn, at a mean volume V0 = 3 cm³
        // (the sine averages out): V_IN = V_OUT = 3 · 3/2 = 4.5 cm³
        assert!((m.volume_in / 4.5e-6 - 1.0).abs() < 1e-3, "{}", m.volume_in);
        assert!(
            (m.volume_out / 4.5e-6 - 1.0).abs() < 1e-3,
            "{}",
            m.volume_out
        );
        // trapped over ±10° around both extremes (40° of 360° per chamber): f = 1/9,
        // G_eq = 3 G (1 − 1/18), to the table's 0.1° resolution of the band edges; the bands
        // cut ends at V0 ± a symmetrically, so V_IN = 3 V0 (180° − 20°)/360°
        let g = 10f64.to_radians();
        let m = MeanOrbitMotor::from_chambers(&three_chambers(g));
        let want = 3e-13 * (1.0 - 4.0 * g / TAU / 2.0);
        assert!(
            (m.leakage / want - 1.0).abs() < 1e-3,
            "{} {want}",
            m.leakage
        );
        let want = 9e-6 * (PI - 2.0 * g) / TAU;
        assert!(
            (m.volume_in / want - 1.0).abs() < 2e-3,
            "{} {want}",
            m.volume_in
        );
        assert!(
            (m.volume_out / want - 1.0).abs() < 2e-3,
            "{} {want}",
            m.volume_out
        );
    }

    #[test]
    fn flows_torque_and_power_by_hand() {
        let m = MeanOrbitMotor {
            displacement: 60e-6,
            leakage: 7e-13,
            volume_in: 3e-6,
            volume_out: 3e-6,
        };
        // half a revolution per second against 30 bar: Q = 60 cm³/2π · π + 7e-13 · 30e5
        let r = m.rates::<f64>(PI, 50e5, 20e5);
        let q = 30e-6 + 2.1e-6;
        assert!((r.from_in - q).abs() < 1e-18 && (r.to_out - q).abs() < 1e-18);
        // T = 30e5 · 60e-6/2π = 28.6479 N·m
        assert!((r.torque - 28.647_889_756).abs() < 1e-8, "{}", r.torque);
        assert_eq!((r.compression, r.volume_rate), (0.0, 0.0));
        // p_in Q_in − p_out Q_out − T ω = G_eq Δp² ≥ 0: the leak is the only loss
        let loss = 50e5 * r.from_in - 20e5 * r.to_out - r.torque * PI;
        assert!((loss - 7e-13 * 30e5 * 30e5).abs() < 1e-9, "{loss}");
        // reversed: the flow and the torque change sign with ω and Δp
        let r = m.rates::<f64>(-PI, 20e5, 50e5);
        assert!((r.from_in + q).abs() < 1e-18 && (r.torque + 28.647_889_756).abs() < 1e-8);
    }
}

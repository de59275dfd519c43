//! Rotary valve (spool + sleeve) built from `areas/rotary_valve.csv`.
//!
//! ```text
//! Q_k = orifice(A_k(Δθ), D_h,k(Δθ), p_from,k − p_to,k)     for every passage k "from-to"
//! ```
//! with A and D_h linearly interpolated at Δθ = θ_spool − θ_sleeve (held at the table ends).
//! Ports: one hydraulic port per node named in the table (P, T, LS, LG, RG, L, R, and any
//! other the geometry has). Parameters: the table and the [`Orifice`] law (Cq_max, λ_crit).

use crate::components::hydraulic_volume::Fluid;
use crate::components::orifice::Orifice;
use crate::real::Real;
use crate::valve_table::ValveTable;

/// Valve passages resolved to node indices of a circuit.
#[derive(Debug, Clone)]
pub struct RotaryValve {
    /// The table.
    pub table: ValveTable,
    /// (from node, to node) of each passage, in table order.
    pub nodes: Vec<(usize, usize)>,
}

impl RotaryValve {
    /// Resolve passage node names with `index` (None = unknown node → error message).
    pub fn new(table: ValveTable, index: impl Fn(&str) -> Option<usize>) -> Result<Self, String> {
        let mut nodes = Vec::new();
        for p in &table.passages {
            let from = index(&p.from)
                .ok_or_else(|| format!("connection `{}`: unknown node `{}`", p.name, p.from))?;
            let to = index(&p.to)
                .ok_or_else(|| format!("connection `{}`: unknown node `{}`", p.name, p.to))?;
            nodes.push((from, to));
        }
        Ok(Self { table, nodes })
    }

    /// Add every passage flow to `q_in` (net inflow per node) at relative angle `delta` (rad).
    #[inline]
    pub fn add_flows<T: Real>(
        &self,
        orifice: &Orifice,
        fluid: &Fluid,
        delta: T,
        p: &[T],
        q_in: &mut [T],
    ) {
        let loc = self.table.table.locate(delta);
        for (pass, &(a, b)) in self.table.passages.iter().zip(&self.nodes) {
            let area = self.table.table.at(pass.area_col, &loc);
            if area.re() <= 0.0 {
                continue;
            }
            let dh = self.table.table.at(pass.dh_col, &loc);
            let q = orifice.flow(fluid, area, dh, p[a] - p[b]);
            q_in[a] -= q;
            q_in[b] += q;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Table1;
    use crate::valve_table::Passage;

    #[test]
    fn one_passage_by_hand() {
        // P-LG: area 0 at 0°, 10 mm² at −10° (linear), D_h 2 mm; at −5°: 5 mm².
        let table = Table1::new(
            vec![-10f64.to_radians(), 0.0, 10f64.to_radians()],
            vec![vec![10e-6, 0.0, 0.0], vec![2e-3, 2e-3, 2e-3]],
            None,
        )
        .unwrap();
        let vt = ValveTable {
            path: "t.csv".into(),
            table,
            passages: vec![Passage {
                name: "P-LG".into(),
                from: "P".into(),
                to: "LG".into(),
                area_col: 0,
                dh_col: 1,
            }],
        };
        let v = RotaryValve::new(vt, |n| ["P", "LG"].iter().position(|x| *x == n)).unwrap();
        let o = Orifice {
            cq_max: 0.7,
            lambda_crit: 1000.0,
        };
        let oil = Fluid {
            density: 870.0,
            viscosity: 32e-6,
            bulk_modulus: 1.6e9,
            air_fraction: 0.0,
            polytropic: 1.4,
        };
        let mut q = [0.0, 0.0];
        v.add_flows(&o, &oil, -5f64.to_radians(), &[20e5, 0.0], &mut q);
        // half of the 10 mm² case in the orifice test: 2.373222e-4 m³/s
        assert!((q[1] - 2.373_222e-4).abs() < 1e-9 && q[0] == -q[1], "{q:?}");
        let mut q = [0.0, 0.0];
        v.add_flows(&o, &oil, 5f64.to_radians(), &[20e5, 0.0], &mut q);
        assert_eq!(q, [0.0, 0.0]);
    }
}

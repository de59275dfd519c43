//! The steering unit on the test rig (paper Fig. 9) as one ODE system `dx/dt = f(x, t)`,
//! written once, generic over the scalar so dual numbers give exact Jacobian-vector products.
//!
//! Circuit: supply (flow source, LS bypass, relief) → P; rotary valve passages between P, T,
//! LS, LG, RG, L, R (whatever the table has); orbit sets between LG and RG (the one behind the
//! shift valve between its galleries LG2/RG2); rig relief valves L→T and R→T; check valves
//! T→L, T→R, T→P. Mechanics: wheel+column+spool inertia driven by the PID actuator; leaf spring,
//! pin stop and spool–sleeve friction between spool and sleeve; sleeve inertia driven through
//! the cardan by the orbit gear torque.

use num_dual::{Dual64, DualSVec64, DualStruct};

use crate::components::pressure_valve::PressureValve;
use crate::components::rotary_valve::RotaryValve;
use crate::effects::{EffectInputs, EffectOutputs};
use crate::model::{Model, NODES, TANK, node_index};
use crate::profile::Profile;
use crate::real::{Real, c};

/// Dual lanes per Jacobian pass (measured fastest of 8, 14 and 27 for the 27 dynamic states).
const LANES: usize = 14;

/// Indices into the state vector.
pub mod idx {
    /// Column (wheel + spool) angle (rad).
    pub const COLUMN_ANGLE: usize = 0;
    /// Column speed (rad/s).
    pub const COLUMN_SPEED: usize = 1;
    /// PID integral of the angle error (rad·s).
    pub const PID_INTEGRAL: usize = 2;
    /// Sleeve angle (rad).
    pub const SLEEVE_ANGLE: usize = 3;
    /// Sleeve speed (rad/s).
    pub const SLEEVE_SPEED: usize = 4;
    /// First node pressure (Pa), nodes in [`crate::model::NODES`] order.
    pub const PRESSURES: usize = 5;
}

/// Load of the rig: relief valves from L and from R to tank.
#[derive(Debug, Clone, Copy)]
pub struct RigLoad {
    /// Relief L→T.
    pub relief_l: PressureValve,
    /// Relief R→T.
    pub relief_r: PressureValve,
}

/// The assembled ODE system.
#[derive(Debug, Clone)]
pub struct System {
    /// The model.
    pub model: Model,
    /// Valve passages resolved to nodes.
    pub valve: RotaryValve,
    /// Rig load.
    pub load: RigLoad,
    /// Wheel command.
    pub profile: Profile,
    /// +1 or −1: table gear angle = sign × cardan gear angle, chosen so that the orbit driven
    /// by the valve side that opens P-LG turns the sleeve after the spool (negative feedback).
    pub gear_sign: f64,
    /// First state index of each orbit set's chambers.
    pub chamber_start: Vec<usize>,
    /// Index of the quadrature ∫ net flow into tank (m³).
    pub q_tank: usize,
    /// Index of ∫ fluid stored by compression in the orbit chambers (m³).
    pub q_chamber_compression: usize,
    /// Index of ∫ flow out of the orbit sets through their OUT (RG-side) ports (m³).
    pub q_orbit_out: usize,
    /// Index of ∫ Σ dV/dt of the chambers (m³).
    pub q_chamber_volume: usize,
    /// Number of states.
    pub n: usize,
}

/// Instantaneous named values for output and checks (SI).
#[derive(Debug, Clone, Copy, Default)]
pub struct Diagnostics {
    /// Driver torque from the PID (N·m).
    pub driver_torque: f64,
    /// Spool − sleeve (rad).
    pub valve_angle: f64,
    /// Supply flow delivered into P after the bypass and relief (m³/s).
    pub q_supply: f64,
    /// Flow leaving P through valve passages (m³/s).
    pub q_valve_from_p: f64,
    /// Relief flows L→T and R→T (m³/s).
    pub q_relief: (f64, f64),
    /// Orbit gear angle in the table's convention (rad).
    pub orbit_angle: f64,
    /// Shift-valve connected fraction.
    pub shift: f64,
}

impl System {
    /// Assemble a system from a model, a load and a command.
    pub fn new(
        model: Model,
        load: RigLoad,
        profile: Profile,
    ) -> Result<Self, crate::error::SimError> {
        let valve = RotaryValve::new(model.valve_table.clone(), node_index).map_err(|m| {
            crate::error::SimError::Table {
                path: model.valve_table.path.clone(),
                message: format!("{m}; nodes are T, {}", NODES.join(", ")),
            }
        })?;
        let plg = |deg: f64| {
            model
                .valve_table
                .area_at("P-LG", deg.to_radians())
                .unwrap_or(0.0)
        };
        let gear_sign = if plg(8.0) > plg(-8.0) { 1.0 } else { -1.0 };
        let mut n = idx::PRESSURES + NODES.len();
        let mut chamber_start = Vec::new();
        for o in &model.orbits {
            chamber_start.push(n);
            n += o.motor.chambers();
        }
        Ok(Self {
            model,
            valve,
            load,
            profile,
            gear_sign,
            chamber_start,
            q_tank: n,
            q_chamber_compression: n + 1,
            q_orbit_out: n + 2,
            q_chamber_volume: n + 3,
            n: n + 4,
        })
    }

    /// Initial state: at rest, centred, P at the supply stand-by pressure, the rest at tank.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![self.model.tank.pressure; self.n];
        x[..idx::PRESSURES].fill(0.0);
        x[idx::PRESSURES] = self.model.supply.bypass.cracking + self.model.tank.pressure;
        for q in [
            self.q_tank,
            self.q_chamber_compression,
            self.q_orbit_out,
            self.q_chamber_volume,
        ] {
            x[q] = 0.0;
        }
        x
    }

    /// Names of the states, for error messages and dumps.
    pub fn state_names(&self) -> Vec<String> {
        let mut names: Vec<String> = [
            "column_angle_rad",
            "column_speed_rad_s",
            "pid_integral_rad_s",
            "sleeve_angle_rad",
            "sleeve_speed_rad_s",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        names.extend(NODES.iter().map(|n| format!("p_{n}_Pa")));
        for o in &self.model.orbits {
            names.extend((1..=o.motor.chambers()).map(|i| format!("p_{}_chamber{i}_Pa", o.name)));
        }
        names.extend(
            [
                "V_to_tank_m3",
                "V_compression_m3",
                "V_orbit_out_m3",
                "V_chamber_change_m3",
            ]
            .iter()
            .map(|s| s.to_string()),
        );
        names
    }

    /// Right-hand side in any scalar.
    pub fn rhs<T: Real>(&self, x: &[T], t: f64, dx: &mut [T]) {
        let mut mech = [c::<T>(0.0); idx::PRESSURES];
        mech.copy_from_slice(&x[..idx::PRESSURES]);
        self.rhs_with(&mech, x, t, dx);
    }

    /// [`System::rhs`] with the mechanical states (the first [`idx::PRESSURES`]) taken from
    /// `mech` and the rest from `x` (so the solver coordinates need no copy of the state).
    fn rhs_with<T: Real>(&self, mech: &[T; idx::PRESSURES], x: &[T], t: f64, dx: &mut [T]) {
        let m = &self.model;
        let cmd = self.profile.command(t);
        let th_c = mech[idx::COLUMN_ANGLE];
        let w_c = mech[idx::COLUMN_SPEED];
        let th_s = mech[idx::SLEEVE_ANGLE];
        let w_s = mech[idx::SLEEVE_SPEED];
        let delta = th_c - th_s;
        let rate = w_c - w_s;

        // mechanics
        let t_drv = m.driver.torque(cmd, th_c, w_c, mech[idx::PID_INTEGRAL]);
        let t_spring = m.spring.torque(delta);
        let t_pin = m.pin.torque(delta, rate);
        let t_ss = m.spool_sleeve_friction.torque(rate);
        let t_col = m.column_friction.torque(w_c);
        let t_slv = m.sleeve_friction.torque(w_s);

        let mut p = [c::<T>(0.0); TANK + 1];
        p[..TANK].copy_from_slice(&x[idx::PRESSURES..idx::PRESSURES + TANK]);
        p[TANK] = c(m.tank.pressure);
        let mut fx = EffectOutputs::default();
        if !m.effects.is_empty() {
            let inputs = EffectInputs {
                t,
                delta,
                rate,
                column_speed: w_c,
                sleeve_angle: th_s,
                sleeve_speed: w_s,
                p: &p,
                model: m,
            };
            m.effects.apply(&inputs, &mut fx);
        }

        let phi = m.cardan.gear_angle(th_s - fx.cardan_lag);
        let ratio = m.cardan.ratio(phi);
        let w_gear = w_s / ratio;
        let phi_tab = phi * self.gear_sign;
        let w_tab = w_gear * self.gear_sign;

        // hydraulics
        let mut q = fx.flow_into;
        self.valve.add_flows(&m.orifice, delta, &p, &mut q);
        let (n_p, n_ls, n_lg, n_rg, n_l, n_r, n_lg2, n_rg2) = (0, 1, 2, 3, 4, 5, 6, 7);
        let (into_p, spill) = m.supply.flows(p[n_p], p[n_ls], m.tank.pressure);
        q[n_p] += into_p;
        q[TANK] += spill;
        let s = m.shift_valve.connected(p[n_p]);
        let a_open = s * m.shift_valve.area;
        let a_short = (-s + 1.0) * m.shift_valve.area;
        let dh = c::<T>(m.shift_valve.dh);
        for (a, b, area) in [
            (n_lg, n_lg2, a_open),
            (n_rg, n_rg2, a_open),
            (n_lg2, n_rg2, a_short),
        ] {
            let f = m.orifice.flow(area, dh, p[a] - p[b]);
            q[a] -= f;
            q[b] += f;
        }
        for node in [n_l, n_r, n_p] {
            let f = m.check_valve.flow(p[TANK] - p[node]);
            q[TANK] -= f;
            q[node] += f;
        }
        for (node, relief) in [(n_l, &self.load.relief_l), (n_r, &self.load.relief_r)] {
            let f = relief.flow(p[node] - p[TANK]);
            q[node] -= f;
            q[TANK] += f;
        }
        let mut t_gear = c::<T>(0.0);
        let mut compression = c::<T>(0.0);
        let mut orbit_out = c::<T>(0.0);
        let mut volume_rate = c::<T>(0.0);
        for (set, &start) in m.orbits.iter().zip(&self.chamber_start) {
            let (i_in, i_out) = if set.behind_shift_valve {
                (n_lg2, n_rg2)
            } else {
                (n_lg, n_rg)
            };
            let nc = set.motor.chambers();
            let r = set.motor.rates(
                &m.orifice,
                &m.fluid,
                phi_tab,
                w_tab,
                &x[start..start + nc],
                p[i_in],
                p[i_out],
                &mut dx[start..start + nc],
            );
            q[i_in] -= r.from_in;
            q[i_out] += r.to_out;
            t_gear += r.torque;
            compression += r.compression;
            orbit_out += r.to_out;
            volume_rate += r.volume_rate;
        }
        // gear torque in the cardan's direction, carried to the sleeve
        let t_orbit_sleeve = t_gear * self.gear_sign / ratio;

        dx[idx::COLUMN_ANGLE] = w_c;
        dx[idx::COLUMN_SPEED] = m.column.acceleration(
            t_drv - t_spring - t_pin - t_ss - t_col - fx.spool_sleeve_torque - fx.column_torque,
        );
        dx[idx::PID_INTEGRAL] = -th_c + cmd.0;
        dx[idx::SLEEVE_ANGLE] = w_s;
        dx[idx::SLEEVE_SPEED] = m.sleeve.acceleration(
            t_spring + t_pin + t_ss + fx.spool_sleeve_torque - t_slv - fx.sleeve_torque
                + t_orbit_sleeve,
        );
        for k in 0..TANK {
            dx[idx::PRESSURES + k] =
                m.volumes[k].pressure_rate(&m.fluid, p[k], q[k]) * fx.pressure_rate_scale[k];
        }
        dx[self.q_tank] = q[TANK];
        dx[self.q_chamber_compression] = compression;
        dx[self.q_orbit_out] = orbit_out;
        dx[self.q_chamber_volume] = volume_rate;
    }

    /// f(x, t) in f64.
    pub fn rhs_f64(&self, x: &[f64], t: f64, dx: &mut [f64]) {
        self.rhs(x, t, dx);
    }

    /// J(x, t)·v, exact, by one forward-mode dual evaluation.
    pub fn jac_mul(&self, x: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        let xd: Vec<Dual64> = x.iter().zip(v).map(|(&a, &b)| Dual64::new(a, b)).collect();
        let mut out = vec![Dual64::from(0.0); x.len()];
        self.rhs(&xd, t, &mut out);
        for (o, d) in jv.iter_mut().zip(&out) {
            *o = d.eps;
        }
    }

    /// Dense Jacobian (row-major, n × n) of [`System::rhs`] by forward-mode vector duals.
    pub fn jacobian(&self, x: &[f64], t: f64, jac: &mut [f64]) {
        self.dense_jacobian(x, jac, |xd, out| self.rhs(xd, t, out));
    }

    /// J·v of [`System::solver_rhs`], exact, by one forward-mode dual evaluation.
    pub fn solver_jac_mul(&self, y: &[f64], t: f64, v: &[f64], jv: &mut [f64]) {
        let yd: Vec<Dual64> = y.iter().zip(v).map(|(&a, &b)| Dual64::new(a, b)).collect();
        let mut out = vec![Dual64::from(0.0); y.len()];
        self.solver_rhs(&yd, t, &mut out);
        for (o, d) in jv.iter_mut().zip(&out) {
            *o = d.eps;
        }
    }

    /// Nominal magnitude of each solver coordinate ([`System::to_solver`]): the solver's
    /// absolute tolerance is rtol × atol_factor × nominal.
    pub fn solver_nominal(&self) -> Vec<f64> {
        // Tracking error and deflection: 1e-2 rad (atol 1e-5 rad at rtol 1e-3, 1e-3 N·m of
        // driver torque through k_p = 120 N·m/rad); speeds 1 rad/s (the derivative gain and
        // the friction laws see them directly; 10 rad/s made the 50 rpm torque 0.9 % off);
        // PID integral 1e-2 rad·s; pressures 10 bar (100 bar on the chamber pressures saved
        // 6 % of the steps but moved the 50 rpm torque by 0.45 % instead of 0.03 %; 10⁴ bar on the
        // nodes broke the volume balance); integrated volumes 100 cm³ (they feed nothing
        // and barely steer the step).
        let mut s = vec![1e6; self.n];
        s[idx::COLUMN_ANGLE] = 1e-2;
        s[idx::COLUMN_SPEED] = 1.0;
        s[idx::PID_INTEGRAL] = 1e-2;
        s[idx::SLEEVE_ANGLE] = 1e-2;
        s[idx::SLEEVE_SPEED] = 1.0;
        for q in [
            self.q_tank,
            self.q_chamber_compression,
            self.q_orbit_out,
            self.q_chamber_volume,
        ] {
            s[q] = 1e-4;
        }
        s
    }

    /// Dense Jacobian (row-major) of [`System::solver_rhs`].
    pub fn solver_jacobian(&self, y: &[f64], t: f64, jac: &mut [f64]) {
        self.dense_jacobian(y, jac, |yd, out| self.solver_rhs(yd, t, out));
    }

    /// Dense Jacobian of `f` by forward-mode vector duals, `LANES` columns per pass; the
    /// quadrature columns are known zero (nothing depends on an integrated volume).
    fn dense_jacobian<F>(&self, x: &[f64], jac: &mut [f64], f: F)
    where
        F: Fn(&[DualSVec64<LANES>], &mut [DualSVec64<LANES>]),
    {
        let n = self.n;
        jac.fill(0.0);
        let active = self.q_tank; // states below are the dynamic ones
        let mut xd: Vec<DualSVec64<LANES>> = x.iter().map(|&v| DualSVec64::from(v)).collect();
        let mut out = vec![DualSVec64::<LANES>::from(0.0); n];
        let mut first = 0;
        while first < active {
            let last = (first + LANES).min(active);
            for (j, xj) in xd.iter_mut().enumerate() {
                *xj = if (first..last).contains(&j) {
                    DualSVec64::from(x[j]).derivative(j - first)
                } else {
                    DualSVec64::from(x[j])
                };
            }
            f(&xd, &mut out);
            for (i, o) in out.iter().enumerate() {
                if let Some(e) = o.eps.0.as_ref() {
                    for j in first..last {
                        jac[i * n + j] = e[j - first];
                    }
                }
            }
            first = last;
        }
        let _ = out[0].re();
    }

    /// The coordinates the stiff solver integrates in, y, from the physical state x at time t.
    ///
    /// The column angle is replaced by its tracking error θ_c − θ_cmd(t), the sleeve angle
    /// and speed by the spool–sleeve deflection θ_c − θ_s and its rate; every other state is
    /// unchanged. The map is linear and exact. Why: the driver torque is k_p times the
    /// tracking error and the valve areas are read at the deflection, both small differences
    /// of angles that grow to 2π over a stroke, and the solver's relative tolerance applied to
    /// the whole angle allowed errors of rtol·2π in them (at rtol 1e-3, 0.6 % of the torque).
    pub fn to_solver(&self, t: f64, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(x);
        y[idx::COLUMN_ANGLE] = x[idx::COLUMN_ANGLE] - self.profile.command(t).0;
        y[idx::SLEEVE_ANGLE] = x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE];
        y[idx::SLEEVE_SPEED] = x[idx::COLUMN_SPEED] - x[idx::SLEEVE_SPEED];
    }

    /// The physical state x from solver coordinates y (inverse of [`System::to_solver`]).
    pub fn to_physical<T: Real>(&self, t: f64, y: &[T], x: &mut [T]) {
        x.copy_from_slice(y);
        x[idx::COLUMN_ANGLE] = y[idx::COLUMN_ANGLE] + self.profile.command(t).0;
        x[idx::SLEEVE_ANGLE] = x[idx::COLUMN_ANGLE] - y[idx::SLEEVE_ANGLE];
        x[idx::SLEEVE_SPEED] = x[idx::COLUMN_SPEED] - y[idx::SLEEVE_SPEED];
    }

    /// dy/dt in the solver coordinates of [`System::to_solver`].
    pub fn solver_rhs<T: Real>(&self, y: &[T], t: f64, dy: &mut [T]) {
        let mut mech = [c::<T>(0.0); idx::PRESSURES];
        self.to_physical(t, &y[..idx::PRESSURES], &mut mech);
        self.rhs_with(&mech, y, t, dy);
        let (w_c, a_c) = (dy[idx::COLUMN_ANGLE], dy[idx::COLUMN_SPEED]);
        dy[idx::COLUMN_ANGLE] = w_c - self.profile.command(t).1;
        dy[idx::SLEEVE_ANGLE] = w_c - dy[idx::SLEEVE_ANGLE];
        dy[idx::SLEEVE_SPEED] = a_c - dy[idx::SLEEVE_SPEED];
    }

    /// Named instantaneous values at state x, time t.
    pub fn diagnostics(&self, x: &[f64], t: f64) -> Diagnostics {
        let m = &self.model;
        let cmd = self.profile.command(t);
        let delta = x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE];
        let mut p = [0.0; TANK + 1];
        p[..TANK].copy_from_slice(&x[idx::PRESSURES..idx::PRESSURES + TANK]);
        p[TANK] = m.tank.pressure;
        let (into_p, _) = m.supply.flows(p[0], p[1], m.tank.pressure);
        let mut q_valve_from_p = 0.0;
        let loc = self.valve.table.table.locate(delta);
        for (pass, &(a, b)) in self.valve.table.passages.iter().zip(&self.valve.nodes) {
            if a == 0 || b == 0 {
                let area = self.valve.table.table.at(pass.area_col, &loc);
                let dh = self.valve.table.table.at(pass.dh_col, &loc);
                let f = m.orifice.flow(area, dh, p[a] - p[b]);
                q_valve_from_p += if a == 0 { f } else { -f };
            }
        }
        Diagnostics {
            driver_torque: m.driver.torque(
                cmd,
                x[idx::COLUMN_ANGLE],
                x[idx::COLUMN_SPEED],
                x[idx::PID_INTEGRAL],
            ),
            valve_angle: delta,
            q_supply: into_p,
            q_valve_from_p,
            q_relief: (
                self.load.relief_l.flow(p[4] - p[TANK]),
                self.load.relief_r.flow(p[5] - p[TANK]),
            ),
            orbit_angle: m.cardan.gear_angle(x[idx::SLEEVE_ANGLE]) * self.gear_sign,
            shift: m.shift_valve.connected(p[0]),
        }
    }

    /// Fluid stored by compression in the fixed node volumes between pressures `p0` and `p1`
    /// (m³), ∫ V/B_eff(p) dp by Simpson's rule (200 panels), for volume balances.
    pub fn node_storage(&self, p0: &[f64], p1: &[f64]) -> f64 {
        let mut total = 0.0;
        for k in 0..TANK {
            let (a, b) = (p0[k], p1[k]);
            let n = 200;
            let h = (b - a) / n as f64;
            let f = |p: f64| self.model.volumes[k].capacitance(&self.model.fluid, p);
            let mut s = f(a) + f(b);
            for i in 1..n {
                s += f(a + h * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            total += s * h / 3.0;
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::{Case, Rig};

    /// The shipped rig on the analytic stand-in tables, in a temp tree.
    fn rig() -> (Rig, tempfile::TempDir) {
        let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let dir = tempfile::tempdir().unwrap();
        crate::synthetic::write_all(&dir.path().join("areas")).unwrap();
        for sub in ["sim/models", "sim/rig"] {
            std::fs::create_dir_all(dir.path().join(sub)).unwrap();
            for e in std::fs::read_dir(repo.join(sub)).unwrap() {
                let e = e.unwrap();
                std::fs::copy(e.path(), dir.path().join(sub).join(e.file_name())).unwrap();
            }
        }
        (
            Rig::load(&dir.path().join("sim/rig/table1.toml")).unwrap(),
            dir,
        )
    }

    #[test]
    fn solver_coordinates_are_the_same_equations() {
        let (rig, _dir) = rig();
        let sys = rig
            .system(
                &rig.model,
                Case {
                    relief: 100e5,
                    speed: 0.5,
                },
            )
            .unwrap();
        // a state mid-stroke, off the command, with a deflection
        let t = 1.3;
        let mut x = sys.initial_state();
        let cmd = sys.profile.command(t);
        x[idx::COLUMN_ANGLE] = cmd.0 - 0.01;
        x[idx::COLUMN_SPEED] = cmd.1 + 0.02;
        x[idx::PID_INTEGRAL] = 1e-3;
        x[idx::SLEEVE_ANGLE] = cmd.0 - 0.06;
        x[idx::SLEEVE_SPEED] = cmd.1 - 0.03;
        x[idx::PRESSURES + 2] = 40e5;
        // round trip: by hand, y = (θ_c − θ_cmd, ω_c, I, θ_c − θ_s, ω_c − ω_s, p…)
        let mut y = vec![0.0; sys.n];
        sys.to_solver(t, &x, &mut y);
        assert!((y[idx::COLUMN_ANGLE] + 0.01).abs() < 1e-12);
        assert!((y[idx::SLEEVE_ANGLE] - 0.05).abs() < 1e-12);
        assert!((y[idx::SLEEVE_SPEED] - 0.05).abs() < 1e-12);
        let mut back = vec![0.0; sys.n];
        sys.to_physical(t, &y, &mut back);
        for (a, b) in x.iter().zip(&back) {
            assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} {b}");
        }
        // dy/dt is the chain rule of dx/dt
        let (mut dx, mut dy) = (vec![0.0; sys.n], vec![0.0; sys.n]);
        sys.rhs(&x, t, &mut dx);
        sys.solver_rhs(&y, t, &mut dy);
        assert!((dy[idx::COLUMN_ANGLE] - (dx[idx::COLUMN_ANGLE] - cmd.1)).abs() < 1e-9);
        assert!(
            (dy[idx::SLEEVE_ANGLE] - (dx[idx::COLUMN_ANGLE] - dx[idx::SLEEVE_ANGLE])).abs() < 1e-9
        );
        assert!(
            (dy[idx::SLEEVE_SPEED] - (dx[idx::COLUMN_SPEED] - dx[idx::SLEEVE_SPEED])).abs() < 1e-6
        );
        for k in [
            idx::COLUMN_SPEED,
            idx::PID_INTEGRAL,
            idx::PRESSURES + 2,
            sys.q_tank,
        ] {
            assert!(
                (dy[k] - dx[k]).abs() <= 1e-9 * dx[k].abs().max(1e-9),
                "state {k}"
            );
        }
        // the dense Jacobian in solver coordinates against J·v by single duals, column by column
        let mut jac = vec![0.0; sys.n * sys.n];
        sys.solver_jacobian(&y, t, &mut jac);
        let mut v = vec![0.0; sys.n];
        let mut jv = vec![0.0; sys.n];
        for j in [
            idx::COLUMN_ANGLE,
            idx::SLEEVE_ANGLE,
            idx::SLEEVE_SPEED,
            idx::PRESSURES + 2,
        ] {
            v.fill(0.0);
            v[j] = 1.0;
            sys.solver_jac_mul(&y, t, &v, &mut jv);
            for i in 0..sys.n {
                let a = jac[i * sys.n + j];
                assert!(
                    (a - jv[i]).abs() <= 1e-9 * a.abs().max(1e-6),
                    "J[{i}][{j}] {a} {}",
                    jv[i]
                );
            }
        }
    }
}

//! The tractor as the load of the steering unit: supply (LS pump → pump line → priority valve
//! → P), the cylinder pair on the Ackermann linkage (L and R nodes), king-pin friction, end
//! stops and the single-track vehicle. One function, [`TractorLoad::rates`], gives the load's
//! state derivatives and the flows and volumes the system's hydraulic nodes need.
//!
//! ```text
//! states: q = δ_L, q̇, β, r, ε (pump fraction), x_pv (priority spool), p_pump (pump line)
//! V_L = V_head,2(x₂) + V_rod,1(x₁)        V_R = V_head,1(x₁) + V_rod,2(x₂)
//! dV_L/dt = (A_h x₂′ − A_r x₁′) q̇          dV_R/dt = (A_h x₁′ − A_r x₂′) q̇      (x′ = dx/dq)
//! F₁ = p_R A_h − p_L A_r,  F₂ = p_L A_h − p_R A_r                       (cylinder forces)
//! J(q) q̈ + ½ J′(q) q̇² = F₁x₁′ + F₂x₂′ + (M_L + S_L − T_kp(δ̇_L)) + (M_R + S_R − T_kp(δ̇_R)) ρ
//! J(q) = J_k (1 + ρ²),  ρ = dδ_R/dq,  δ̇_R = ρ q̇
//! δ = (δ_L + δ_R)/2 → single track (β̇, ṙ, F_yf) → M_L, M_R (aligning moment at each wheel)
//! dε/dt = pump law;  dx_pv/dt = priority law
//! C_pl dp_pump/dt = Q_pump − Q_CF − Q_EF,   Q_CF = orifice((1−x_pv)A, p_pump − p_P)
//! Q_EF = series(orifice(x_pv A), orifice(A_user)) to tank
//! Q_pilot = orifice(A_pilot · s(p_P − p_LS), p_P − p_LS),  s = smooth step over 0.2 bar (check)
//! ```
//! (S = end-stop torque, T_kp = king-pin friction, J′ by a central difference of ρ(q): the
//! ½J′q̇² term is what makes the work of the cylinders equal the change of kinetic energy.)
//!
//! Signs: q, δ_L, δ_R > 0 turn left; the L line (steer left) feeds the head of cylinder 2
//! (right knuckle) and the rod side of cylinder 1 (left knuckle). All flows are positive *into*
//! the named system node: `q_into_l = −dV_L/dt` (the chambers grow when the wheels turn left,
//! so a left turn draws oil from L). The cylinder chambers are part of the L and R nodes: their
//! capacitance is V_hose/B(p, wall) + V_L/B(p, rigid), see [`node_pressure_rate`].

use crate::components::friction::Friction;
use crate::components::hydraulic_volume::{Fluid, HydraulicVolume};
use crate::components::orifice::Orifice;
use crate::real::{Real, c, smooth_step};
use crate::vehicle::ackermann::AckermannLinkage;
use crate::vehicle::cylinder::Cylinder;
use crate::vehicle::end_stop::EndStop;
use crate::vehicle::ls_pump::LoadSensingPump;
use crate::vehicle::priority_valve::PriorityValve;
use crate::vehicle::single_track::SingleTrack;

/// Indices into the load's slice of the state vector.
pub mod lidx {
    /// Left wheel angle q = δ_L (rad).
    pub const WHEEL_ANGLE: usize = 0;
    /// dq/dt (rad/s).
    pub const WHEEL_RATE: usize = 1;
    /// Side slip at the centre of mass β (rad).
    pub const SIDE_SLIP: usize = 2;
    /// Yaw rate r (rad/s).
    pub const YAW_RATE: usize = 3;
    /// Pump displacement fraction ε (–).
    pub const PUMP_FRACTION: usize = 4;
    /// Priority-valve spool position (–, 0: all to CF).
    pub const PRIORITY_SPOOL: usize = 5;
    /// Pump-line pressure between pump and priority valve (Pa).
    pub const PUMP_LINE_PRESSURE: usize = 6;
    /// Number of load states.
    pub const N: usize = 7;
}

/// The supply's lines and passages besides the pump and the priority spool itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupplyLines {
    /// Pump-line node (pump outlet to priority-valve inlet).
    pub pump_line: HydraulicVolume,
    /// Hydraulic diameter of the priority valve's CF and EF edges (m).
    pub edge_dh: f64,
    /// Opening of the other users' valve downstream of EF (m²; 0 = idle closed-centre users).
    pub excess_user_area: f64,
    /// Volume of the LS hose from the steering unit to the priority valve (m³), to be added to
    /// the system's LS node.
    pub ls_line_volume: f64,
}

/// The whole tractor load.
#[derive(Debug, Clone, PartialEq)]
pub struct TractorLoad {
    /// Cylinder geometry (both cylinders alike).
    pub cylinder: Cylinder,
    /// Linkage geometry.
    pub linkage: AckermannLinkage,
    /// Vehicle and tyres.
    pub vehicle: SingleTrack,
    /// Friction at each king pin (same law both sides).
    pub kingpin_friction: Friction,
    /// End stop on the inner wheel at the maximum angle.
    pub end_stop: EndStop,
    /// Pump.
    pub pump: LoadSensingPump,
    /// Priority valve.
    pub priority: PriorityValve,
    /// Supply lines.
    pub lines: SupplyLines,
    /// Orifice law (from the steering-unit model).
    pub orifice: Orifice,
    /// Oil (from the steering-unit model).
    pub fluid: Fluid,
    /// Cylinder-line relief (shock) valves, one from L and one from R to tank, alike
    /// (`[line_relief]` of the tractor file; None: no line relief). Q = G·sp(p_line − p_T −
    /// p_crack) ([`crate::components::pressure_valve`]), added to the L, R and tank node flows
    /// in `System::rhs`, its Δp·Q counted with the orifice losses.
    pub line_relief: Option<crate::components::pressure_valve::PressureValve>,
}

/// Pressures at the system's nodes that the load connects to (gauge, Pa), and any extra
/// generalised torque on q (N·m; zero in the system, a hold in tests).
#[derive(Debug, Clone, Copy)]
pub struct LoadPorts<T> {
    /// L line.
    pub p_l: T,
    /// R line.
    pub p_r: T,
    /// Steering unit's P port (priority valve CF).
    pub p_p: T,
    /// Steering unit's LS port (priority-valve spring chamber and pump LS signal).
    pub p_ls: T,
    /// Tank.
    pub p_tank: f64,
    /// Extra torque on q (N·m).
    pub external_torque: T,
}

/// What the manoeuvre prescribes at this instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Forward speed (m/s, ≥ 0.5).
    pub forward_speed: f64,
    /// Engine speed (rad/s; 0 = supply off).
    pub engine_speed: f64,
}

/// Flows, volumes and powers of the load at one instant. Flows are positive into the named
/// system node (m³/s); powers in W.
#[derive(Debug, Clone, Copy)]
pub struct LoadFlows<T> {
    /// Into L from the cylinder chambers on L (= −dV_L/dt).
    pub q_into_l: T,
    /// Into R from the cylinder chambers on R (= −dV_R/dt).
    pub q_into_r: T,
    /// Chamber volume on L (m³): head of cylinder 2 + rod side of cylinder 1.
    pub l_volume: T,
    /// Chamber volume on R (m³): head of cylinder 1 + rod side of cylinder 2.
    pub r_volume: T,
    /// dV_L/dt (m³/s).
    pub dvdt_l: T,
    /// dV_R/dt (m³/s).
    pub dvdt_r: T,
    /// Into P: priority CF flow minus the pilot flow.
    pub q_into_p: T,
    /// Into LS: the priority valve's pilot (dynamic LS) flow.
    pub q_into_ls: T,
    /// Pump delivery (m³/s).
    pub q_pump: T,
    /// CF flow out of the pump line (m³/s).
    pub q_cf: T,
    /// Excess flow to the other users (m³/s), ending in tank.
    pub q_excess: T,
    /// Power dissipated by both king-pin frictions (W, ≥ 0).
    pub kingpin_friction_power: T,
    /// Power the linkage delivers to the tyres against the aligning moments (W).
    pub tyre_power: T,
    /// Power into the end stops (W).
    pub stop_power: T,
    /// Right wheel angle (rad).
    pub delta_right: T,
    /// Mean (single-track) steer angle (rad).
    pub delta_mean: T,
    /// Cylinder positions from retracted (m): [cylinder 1, cylinder 2].
    pub cylinder_position: [T; 2],
    /// Lateral acceleration (m/s²).
    pub lateral_accel: T,
    /// Aligning moments at the left and right king pins (N·m).
    pub aligning_moment: [T; 2],
    /// Effective inertia on q (kg·m²).
    pub inertia: T,
}

/// Indices of the system's nodes the load connects to (in the system's flow array).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LoadNodes {
    /// P (priority CF).
    pub p: usize,
    /// LS.
    pub ls: usize,
    /// L line.
    pub l: usize,
    /// R line.
    pub r: usize,
    /// Tank (net inflow, for the volume balance).
    pub tank: usize,
}

impl<T: Real> LoadFlows<T> {
    /// Add the load's flows to the system's net node inflows `q`: CF minus pilot into P, the
    /// pilot into LS, the chambers' −dV/dt into L and R, the excess flow into tank. The pump
    /// itself is a source from outside the circuit (like the rig's flow source): its delivery
    /// is `q_pump`. L and R then need [`node_pressure_rate`] with `l_volume` / `r_volume`.
    pub fn add_to(&self, nodes: &LoadNodes, q: &mut [T]) {
        q[nodes.p] += self.q_into_p;
        q[nodes.ls] += self.q_into_ls;
        q[nodes.l] += self.q_into_l;
        q[nodes.r] += self.q_into_r;
        q[nodes.tank] += self.q_excess;
    }
}

/// Pressure rate (Pa/s) of an L or R node made of a hose (`hose`, with its wall modulus) and
/// rigid cylinder chambers of volume `chamber_volume`, for net inflow `q_in` including the
/// load's `q_into_*` (which carries −dV/dt).
pub fn node_pressure_rate<T: Real>(
    fluid: &Fluid,
    hose: &HydraulicVolume,
    chamber_volume: T,
    p: T,
    q_in: T,
) -> T {
    let cap = (fluid.effective_bulk_modulus(p, hose.wall_modulus)).recip() * hose.volume
        + chamber_volume / fluid.effective_bulk_modulus(p, f64::INFINITY);
    q_in / cap
}

/// Pressure over which the pilot's check valve opens (Pa).
const PILOT_CHECK_WIDTH: f64 = 0.2e5;

/// Central-difference step for J′(q) (rad).
const DQ: f64 = 1e-5;

impl TractorLoad {
    /// Names of the load states (unit in the name).
    pub fn state_names() -> [&'static str; lidx::N] {
        [
            "wheel_left_rad",
            "wheel_left_rate_rad_s",
            "side_slip_rad",
            "yaw_rate_rad_s",
            "pump_fraction",
            "priority_spool",
            "p_pump_line_Pa",
        ]
    }

    /// Initial state: wheels straight, vehicle straight, pump at stand-by, priority spool
    /// towards CF, pump line at `p_standby` (Pa).
    pub fn initial_state(&self, p_standby: f64) -> [f64; lidx::N] {
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, p_standby]
    }

    /// Chamber volumes (V_L, V_R) at wheel angle q (m³).
    pub fn chamber_volumes<T: Real>(&self, q: T) -> (T, T) {
        let s = self.linkage.state(q);
        let [x1, x2] = s.cylinder_position;
        (
            self.cylinder.head_volume(x2) + self.cylinder.rod_volume(x1),
            self.cylinder.head_volume(x1) + self.cylinder.rod_volume(x2),
        )
    }

    /// Load rates: writes dx_load (length [`lidx::N`]) and returns the node flows.
    pub fn rates<T: Real>(
        &self,
        x: &[T],
        ports: &LoadPorts<T>,
        drive: &Drive,
        dx: &mut [T],
    ) -> LoadFlows<T> {
        let q = x[lidx::WHEEL_ANGLE];
        let w = x[lidx::WHEEL_RATE];
        let beta = x[lidx::SIDE_SLIP];
        let r = x[lidx::YAW_RATE];
        let eps = x[lidx::PUMP_FRACTION];
        let xpv = x[lidx::PRIORITY_SPOOL];
        let p_pl = x[lidx::PUMP_LINE_PRESSURE];

        // linkage and cylinders
        let s = self.linkage.state(q);
        let cy = &self.cylinder;
        let (a_h, a_r) = (cy.head_area(), cy.rod_area());
        let [x1, x2] = s.cylinder_position;
        let [l1, l2] = s.cylinder_lever;
        let l_volume = cy.head_volume(x2) + cy.rod_volume(x1);
        let r_volume = cy.head_volume(x1) + cy.rod_volume(x2);
        let dvdt_l = (l2 * a_h - l1 * a_r) * w;
        let dvdt_r = (l1 * a_h - l2 * a_r) * w;
        let f1 = cy.force(ports.p_r, ports.p_l);
        let f2 = cy.force(ports.p_l, ports.p_r);
        let t_cyl = f1 * l1 + f2 * l2;

        // vehicle and aligning moments
        let rho = s.ratio_right;
        let w_r = w * rho;
        let delta_mean = AckermannLinkage::mean_angle(&s);
        let v = drive.forward_speed.max(0.5);
        let st = self.vehicle.rates(beta, r, delta_mean, v);
        let m_l = self.vehicle.aligning_moment(st.front_force, q);
        let m_r = self.vehicle.aligning_moment(st.front_force, s.delta_right);
        let f_l = self.kingpin_friction.torque(w);
        let f_r = self.kingpin_friction.torque(w_r);
        let s_l = self.end_stop.torque(q, w, 1.0);
        let s_r = self.end_stop.torque(s.delta_right, w_r, -1.0);

        // J′ from ρ(q ± h): J = J_k (1 + ρ²) → J′ = 2 J_k ρ ρ′.
        let rho_p = self.linkage.state(q + DQ).ratio_right;
        let rho_m = self.linkage.state(q - DQ).ratio_right;
        let dj = rho * (rho_p - rho_m) * (self.linkage.knuckle_inertia / DQ);
        let torque = t_cyl + (m_l + s_l - f_l) + (m_r + s_r - f_r) * rho + ports.external_torque;
        dx[lidx::WHEEL_ANGLE] = w;
        dx[lidx::WHEEL_RATE] = (torque - dj * w * w * 0.5) / s.inertia;
        dx[lidx::SIDE_SLIP] = st.beta_dot;
        dx[lidx::YAW_RATE] = st.yaw_accel;

        // supply
        let q_pump = self.pump.flow(eps, drive.engine_speed, p_pl - ports.p_tank);
        dx[lidx::PUMP_FRACTION] = self.pump.fraction_rate(eps, p_pl, ports.p_ls);
        dx[lidx::PRIORITY_SPOOL] = self.priority.spool_rate(xpv, ports.p_p, ports.p_ls);
        let (a_cf, a_ef) = self.priority.areas(xpv);
        let dh = c::<T>(self.lines.edge_dh);
        let q_cf = self.orifice.flow(&self.fluid, a_cf, dh, p_pl - ports.p_p);
        let q_excess = self.excess_flow(a_ef, p_pl - ports.p_tank);
        let pilot_dh = (4.0 * self.priority.pilot_area / std::f64::consts::PI).sqrt();
        // The pilot line has a check valve (CF → LS only, smoothed over 0.2 bar). Without it,
        // in emergency steering the working line's pressure, sensed through LS-L / LS-R, flowed
        // back through the pilot into P and the small orbit set pumped most of its oil round
        // R → LS → P → LG → RG → R instead of into the cylinder (8 of 10 cm³/s at 2.4 bar).
        let dp_pilot = ports.p_p - ports.p_ls;
        let q_pilot = self.orifice.flow(
            &self.fluid,
            smooth_step(dp_pilot, PILOT_CHECK_WIDTH) * self.priority.pilot_area,
            c::<T>(pilot_dh),
            dp_pilot,
        );
        dx[lidx::PUMP_LINE_PRESSURE] =
            self.lines
                .pump_line
                .pressure_rate(&self.fluid, p_pl, q_pump - q_cf - q_excess);

        LoadFlows {
            q_into_l: -dvdt_l,
            q_into_r: -dvdt_r,
            l_volume,
            r_volume,
            dvdt_l,
            dvdt_r,
            q_into_p: q_cf - q_pilot,
            q_into_ls: q_pilot,
            q_pump,
            q_cf,
            q_excess,
            kingpin_friction_power: f_l * w + f_r * w_r,
            tyre_power: -(m_l * w + m_r * w_r),
            stop_power: -(s_l * w + s_r * w_r),
            delta_right: s.delta_right,
            delta_mean,
            cylinder_position: [x1, x2],
            lateral_accel: st.lateral_accel,
            aligning_moment: [m_l, m_r],
            inertia: s.inertia,
        }
    }

    /// Flow through the EF edge (area `a_ef`) in series with the other users' valve, for the
    /// pressure drop `dp` from the pump line to tank. Two orifices of the same law in series:
    /// the turbulent combination A = A₁A₂/√(A₁² + A₂²), which is exact when both are turbulent
    /// and keeps the flow zero when either is shut.
    fn excess_flow<T: Real>(&self, a_ef: T, dp: T) -> T {
        let a_u = self.lines.excess_user_area;
        if a_u <= 0.0 {
            return c(0.0);
        }
        let a = a_ef * a_u / (a_ef * a_ef + a_u * a_u).sqrt();
        self.orifice
            .flow(&self.fluid, a, c::<T>(self.lines.edge_dh), dp)
    }

    /// Kinetic energy of the linkage (J) at q, q̇.
    pub fn kinetic_energy(&self, q: f64, w: f64) -> f64 {
        0.5 * self.linkage.state(q).inertia * w * w
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The tractor of tractor.toml, written out for tests that must not depend on files.
    pub(crate) fn tractor() -> TractorLoad {
        TractorLoad {
            cylinder: Cylinder {
                bore: 0.056,
                rod: 0.028,
                stroke: 0.25,
                dead_volume: 20e-6,
            },
            linkage: AckermannLinkage {
                kingpin_spacing: 1.8,
                arm_length: 0.2,
                ackermann_angle: (0.9f64 / 2.8).atan(),
                cylinder_arm: 0.19,
                cylinder_length_mid: 0.5,
                cylinder_length_min: 0.375,
                knuckle_inertia: 40.0,
            },
            vehicle: SingleTrack {
                mass: 8500.0,
                yaw_inertia: 15_000.0,
                lf: 2.8 * 0.58,
                lr: 2.8 * 0.42,
                cf: 2.0 * 120e3,
                cr: 2.0 * 160e3,
                pneumatic_trail: 0.06,
                caster_trail: 0.8 * 6f64.to_radians().tan(),
                kingpin_inclination: 7f64.to_radians(),
                scrub_offset: 0.1,
            },
            kingpin_friction: Friction {
                breakaway: 150.0,
                coulomb: 120.0,
                viscous: 50.0,
                stribeck_speed: 0.05,
                coulomb_speed: 0.005,
            },
            end_stop: EndStop {
                max_angle: 55f64.to_radians(),
                stiffness: 1e6,
                damping: 1e4,
                width: 0.1f64.to_radians(),
            },
            pump: LoadSensingPump {
                max_displacement: 45.0 * (1e-6 / std::f64::consts::TAU),
                drive_ratio: 1.0,
                margin: 20e5,
                band: 2e5,
                cutoff: 190e5,
                time_constant: 0.03,
                leakage: 0.0,
            },
            priority: PriorityValve {
                spring: 7e5,
                band: 1e5,
                max_area: 40e-6,
                pilot_area: 0.5e-6,
                time_constant: 0.005,
            },
            lines: SupplyLines {
                pump_line: HydraulicVolume {
                    volume: 100e-6,
                    wall_modulus: 0.7e9,
                },
                edge_dh: 2e-3,
                excess_user_area: 0.0,
                ls_line_volume: 10e-6,
            },
            orifice: Orifice {
                cq_max: 0.7,
                lambda_crit: 1000.0,
            },
            fluid: Fluid {
                density: 870.0,
                viscosity: 32e-6,
                bulk_modulus: 1.6e9,
                air_fraction: 0.0,
                polytropic: 1.4,
            },
            // tractor.toml [line_relief]: 230 bar, 4 L/min/bar, 0.2 bar
            line_relief: Some(crate::components::pressure_valve::PressureValve {
                cracking: 230e5,
                gain: 4e-3 / 60.0 / 1e5,
                width: 0.2e5,
            }),
        }
    }

    fn ports(p_l: f64, p_r: f64) -> LoadPorts<f64> {
        LoadPorts {
            p_l,
            p_r,
            p_p: 30e5,
            p_ls: 0.0,
            p_tank: 0.0,
            external_torque: 0.0,
        }
    }

    const DRIVE: Drive = Drive {
        forward_speed: 30.0 / 3.6,
        engine_speed: 2000.0 * std::f64::consts::PI / 30.0,
    };

    /// Classic RK4 over the mechanical and vehicle states only (0..4): the supply states are
    /// stiff and are left to the project's solver; `hold` adds a torque on q.
    fn rk4(
        load: &TractorLoad,
        x: &mut [f64; lidx::N],
        p: LoadPorts<f64>,
        hold: &dyn Fn(&[f64]) -> f64,
        dt: f64,
        steps: usize,
        mut each: impl FnMut(&[f64], &LoadFlows<f64>),
    ) {
        let f = |x: &[f64], dx: &mut [f64; lidx::N]| {
            let mut pp = p;
            pp.external_torque = hold(x);
            load.rates(x, &pp, &DRIVE, dx)
        };
        for _ in 0..steps {
            let mut k = [[0.0; lidx::N]; 4];
            let fl = f(x, &mut k[0]);
            each(x, &fl);
            for stage in 1..4 {
                let h = if stage == 3 { dt } else { dt / 2.0 };
                let mut y = *x;
                for i in 0..4 {
                    y[i] += h * k[stage - 1][i];
                }
                let (a, b) = k.split_at_mut(stage);
                let _ = a;
                f(&y, &mut b[0]);
            }
            for i in 0..4 {
                x[i] += dt / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
            }
        }
    }

    #[test]
    fn fixed_pressures_accelerate_as_force_times_lever_over_inertia() {
        let load = tractor();
        // At rest, straight: no friction, no aligning moment; ρ = 1, x₂′ = −x₁′ = r_cyl cos γ.
        // 100 bar on L: F₁ = −p A_r, F₂ = p A_h → Σ F x′ = p r_cyl cos γ (A_h + A_r)
        // = 1e7 · 0.19 · 0.952029 · 4.310265e-3 = 7796.64 N·m (cos γ = 2.8/√8.65); J = 2 · 40
        // → 97.458 rad/s².
        let mut dx = [0.0; lidx::N];
        let x = load.initial_state(20e5);
        let fl = load.rates(&x, &ports(100e5, 0.0), &DRIVE, &mut dx);
        let g = (0.9f64 / 2.8).atan();
        let expected =
            1e7 * 0.19 * g.cos() * (load.cylinder.head_area() + load.cylinder.rod_area()) / 80.0;
        assert!(
            (dx[lidx::WHEEL_RATE] / expected - 1.0).abs() < 1e-9,
            "{}",
            dx[1]
        );
        assert!((expected - 97.458).abs() < 1e-3, "{expected}");
        // Turning left draws from L: at q̇ = 1 rad/s, dV_L/dt = r_cyl cos γ (A_h + A_r).
        let mut moving = x;
        moving[lidx::WHEEL_RATE] = 1.0;
        let fm = load.rates(&moving, &ports(100e5, 0.0), &DRIVE, &mut dx);
        let dv = 0.19 * g.cos() * (load.cylinder.head_area() + load.cylinder.rod_area());
        assert!((fm.dvdt_l - dv).abs() < 1e-12 && (fm.q_into_l + dv).abs() < 1e-12);
        assert!((fm.dvdt_r + dv).abs() < 1e-12, "{}", fm.dvdt_r);
        // Volumes at centre: both lines hold A_h x_mid + A_r (s − x_mid) + 2 V_dead.
        let mid = 0.5 - 0.375;
        let v = load.cylinder.head_area() * mid + load.cylinder.rod_area() * (0.25 - mid) + 40e-6;
        assert!((fl.l_volume - v).abs() < 1e-12 && (fl.r_volume - v).abs() < 1e-12);
    }

    #[test]
    fn steady_circle_yaw_rate_matches_the_closed_form() {
        let load = tractor();
        // Hold the left wheel near 2.5° with a stiff spring and integrate 6 s at 30 km/h.
        let q0 = 2.5f64.to_radians();
        let hold = |x: &[f64]| -2e5 * (x[0] - q0) - 5e3 * x[1];
        let mut x = load.initial_state(20e5);
        x[0] = q0;
        let mut last = None;
        rk4(
            &load,
            &mut x,
            ports(0.0, 0.0),
            &hold,
            5e-4,
            12_000,
            |_, f| last = Some(f.delta_mean),
        );
        let delta = last.unwrap();
        let expected = load.vehicle.steady_yaw_rate(delta, DRIVE.forward_speed);
        let r = x[lidx::YAW_RATE];
        assert!((r / expected - 1.0).abs() < 5e-3, "{r} {expected}");
        // The issue's check: within 2 % of the kinematic v tan δ / L (understeer is small).
        let kinematic = DRIVE.forward_speed * delta.tan() / load.vehicle.wheelbase();
        assert!((r / kinematic - 1.0).abs() < 0.02, "{r} {kinematic}");
    }

    #[test]
    fn cylinder_work_equals_kinetic_energy_friction_and_tyre_work() {
        let load = tractor();
        // 40 bar on L, 5 bar on R, from rest. Over 0.08 s the swing is mostly kinetic energy;
        // over 0.25 s the wheels have settled where the aligning moment (the vehicle now
        // turning) balances the cylinders, and the work has gone into the tyres and friction.
        for (steps, shares) in [(8_000, [0.3, 0.02, 0.002]), (25_000, [0.0, 0.05, 0.5])] {
            let mut x = load.initial_state(20e5);
            let (p_l, p_r) = (40e5, 5e5);
            let dt = 1e-5;
            let mut w = [0.0; 4]; // cylinders, friction, tyres, stops (J)
            let power = |f: &LoadFlows<f64>| {
                [
                    p_l * f.dvdt_l + p_r * f.dvdt_r,
                    f.kingpin_friction_power,
                    f.tyre_power,
                    f.stop_power,
                ]
            };
            // Trapezoid over the RK4 steps of the sampled powers.
            let mut prev: Option<[f64; 4]> = None;
            rk4(
                &load,
                &mut x,
                ports(p_l, p_r),
                &|_| 0.0,
                dt,
                steps,
                |_, f| {
                    let now = power(f);
                    if let Some(p) = prev {
                        for i in 0..4 {
                            w[i] += 0.5 * dt * (p[i] + now[i]);
                        }
                    }
                    prev = Some(now);
                },
            );
            let mut dx = [0.0; lidx::N];
            let now = power(&load.rates(&x, &ports(p_l, p_r), &DRIVE, &mut dx));
            let p = prev.unwrap();
            for i in 0..4 {
                w[i] += 0.5 * dt * (p[i] + now[i]);
            }
            let ke = load.kinetic_energy(x[0], x[1]);
            let q_deg = x[0].to_degrees();
            assert!(q_deg > 3.0 && q_deg < 50.0, "{q_deg}");
            // Each term matters in its case, so the balance tests all of them.
            assert!(ke > shares[0] * w[0], "{ke} {w:?}");
            assert!(w[1] > shares[1] * w[0] && w[2] > shares[2] * w[0], "{w:?}");
            let out = ke + w[1] + w[2] + w[3];
            // Exact up to RK4 and trapezoid error (measured 6e-9): without the ½J′q̇² term the
            // fast swing misses by 1.5 %.
            assert!(
                (out / w[0] - 1.0).abs() < 1e-6,
                "{steps}: in {} out {out}: ke {ke} {w:?}",
                w[0]
            );
        }
    }

    #[test]
    fn mirror_symmetric_so_the_cylinders_keep_the_loop_point_symmetric() {
        // Mirror the state (q, q̇, β, r → their negatives, δ_R ↔ −δ_L) and swap the lines: the
        // cross-connected differential pair makes every rate and flow mirror exactly, so any
        // asymmetry of the loop comes from the steering unit, not from the cylinders.
        let load = tractor();
        let mut dx = [0.0; lidx::N];
        let mut dm = [0.0; lidx::N];
        for q_deg in [5.0f64, 20.0, 35.0] {
            let q = q_deg.to_radians();
            let x = [q, 0.3, 0.02, 0.15, 0.4, 0.5, 120e5];
            let f = load.rates(&x, &ports(80e5, 15e5), &DRIVE, &mut dx);
            // The mirror image: left wheel at −δ_R(q), rate −δ̇_R.
            let qm = -f.delta_right;
            let wm = -0.3 * load.linkage.state(q).ratio_right;
            let xm = [qm, wm, -0.02, -0.15, 0.4, 0.5, 120e5];
            let g = load.rates(&xm, &ports(15e5, 80e5), &DRIVE, &mut dm);
            assert!(
                (g.delta_right + q).abs() < 1e-9,
                "{q_deg}: {}",
                g.delta_right
            );
            let rel = |a: f64, b: f64| (a - b).abs() <= 1e-7 * a.abs().max(b.abs()).max(1e-12);
            assert!(
                rel(f.q_into_l, g.q_into_r) && rel(f.q_into_r, g.q_into_l),
                "{q_deg}"
            );
            assert!(
                rel(f.l_volume, g.r_volume) && rel(f.r_volume, g.l_volume),
                "{q_deg}"
            );
            assert!(rel(dx[2], -dm[2]) && rel(dx[3], -dm[3]), "{q_deg}");
            // Power into the cylinders and the tyres is the same on both sides.
            assert!(rel(
                80e5 * f.dvdt_l + 15e5 * f.dvdt_r,
                15e5 * g.dvdt_l + 80e5 * g.dvdt_r
            ));
            assert!(
                rel(f.tyre_power, g.tyre_power)
                    && rel(f.kingpin_friction_power, g.kingpin_friction_power)
            );
        }
    }

    #[test]
    fn finite_and_stopped_beyond_the_locks() {
        // A stiff solver's trial steps can go past the stops: everything must stay finite, and
        // past the inner wheel's stop the stop torque must push back hard.
        let load = tractor();
        let mut dx = [0.0; lidx::N];
        for i in 0..=280 {
            let q = (-70.0 + 0.5 * i as f64).to_radians();
            let x = [q, 0.5, 0.05, 0.3, 0.5, 0.5, 150e5];
            let f = load.rates(&x, &ports(100e5, 0.0), &DRIVE, &mut dx);
            assert!(
                dx.iter().all(|v| v.is_finite()),
                "{}: {dx:?}",
                q.to_degrees()
            );
            assert!(f.l_volume.is_finite() && f.q_into_l.is_finite() && f.stop_power.is_finite());
        }
        // 1° past the left stop at rest, no pressure: the stop dominates (≈ −17 kN·m/80 kg·m²).
        let x = [56f64.to_radians(), 0.0, 0.0, 0.0, 0.5, 0.5, 150e5];
        load.rates(&x, &ports(0.0, 0.0), &DRIVE, &mut dx);
        assert!(dx[lidx::WHEEL_RATE] < -100.0, "{}", dx[lidx::WHEEL_RATE]);
    }

    #[test]
    fn dual_derivatives_match_finite_differences() {
        use num_dual::Dual64;
        // The system's Jacobian comes from dual numbers: check ∂(dx)/∂x_j and ∂/∂p_L against
        // central differences at a state away from every switch.
        let load = tractor();
        let x0 = [0.3, 0.2, 0.01, 0.1, 0.4, 0.5, 120e5];
        let pr = [60e5, 10e5, 105e5, 98e5]; // p_L, p_R, p_P, p_LS
        let eval = |x: &[f64], pr: &[f64; 4]| {
            let mut dx = [0.0; lidx::N];
            let ports = LoadPorts {
                p_l: pr[0],
                p_r: pr[1],
                p_p: pr[2],
                p_ls: pr[3],
                p_tank: 0.0,
                external_torque: 0.0,
            };
            let f = load.rates(x, &ports, &DRIVE, &mut dx);
            (dx, f.q_into_p, f.q_into_l)
        };
        for j in 0..lidx::N + 4 {
            let xd: Vec<Dual64> = (0..lidx::N)
                .map(|i| Dual64::new(x0[i], if i == j { 1.0 } else { 0.0 }))
                .collect();
            let pd: Vec<Dual64> = (0..4)
                .map(|i| Dual64::new(pr[i], if lidx::N + i == j { 1.0 } else { 0.0 }))
                .collect();
            let ports = LoadPorts {
                p_l: pd[0],
                p_r: pd[1],
                p_p: pd[2],
                p_ls: pd[3],
                p_tank: 0.0,
                external_torque: Dual64::from(0.0),
            };
            let mut dxd = [Dual64::from(0.0); lidx::N];
            let fd = load.rates(&xd, &ports, &DRIVE, &mut dxd);
            let h = if j == 6 || j >= lidx::N { 1.0 } else { 1e-6 };
            let (mut xp, mut xm, mut pp, mut pm) = (x0, x0, pr, pr);
            if j < lidx::N {
                xp[j] += h;
                xm[j] -= h;
            } else {
                pp[j - lidx::N] += h;
                pm[j - lidx::N] -= h;
            }
            let (a, qa, la) = eval(&xp, &pp);
            let (b, qb, lb) = eval(&xm, &pm);
            for i in 0..lidx::N {
                let num = (a[i] - b[i]) / (2.0 * h);
                let scale = num
                    .abs()
                    .max(dxd[i].eps.abs())
                    .max(1e-9 * a[i].abs().max(1.0));
                assert!(
                    (dxd[i].eps - num).abs() < 1e-4 * scale,
                    "d{i}/d{j}: {} {num}",
                    dxd[i].eps
                );
            }
            for (d, n) in [
                (fd.q_into_p.eps, (qa - qb) / (2.0 * h)),
                (fd.q_into_l.eps, (la - lb) / (2.0 * h)),
            ] {
                assert!(
                    (d - n).abs() <= 1e-4 * n.abs().max(d.abs()).max(1e-15),
                    "{j}: {d} {n}"
                );
            }
        }
    }

    #[test]
    fn supply_settles_to_margin_and_spring_with_volume_balance() {
        let mut load = tractor();
        // with a real pump's case leakage (off in tractor.toml), 0.015 L/min/bar
        load.pump.leakage = 0.015e-3 / 60.0 / 1e5;
        // P node (20 cm³) fed by CF, drained through a 4 mm² "open steering unit" to a load at
        // 100 bar that LS senses. Integrate the supply states with small explicit steps.
        let p_load = 100e5;
        let p_node = HydraulicVolume {
            volume: 20e-6,
            wall_modulus: 0.7e9,
        };
        let (a_load, dh_load) = (8e-6, 2e-3);
        let mut x = load.initial_state(125e5);
        let mut p_p = 107e5;
        let dt = 1e-6;
        let mut dx = [0.0; lidx::N];
        let mut fl = None;
        let (mut delivered, mut taken, mut start) = (0.0, 0.0, (0.0, 0.0));
        for step in 0..400_000 {
            let pr = LoadPorts {
                p_l: 0.0,
                p_r: 0.0,
                p_p,
                p_ls: p_load,
                p_tank: 0.0,
                external_torque: 0.0,
            };
            let f = load.rates(&x, &pr, &DRIVE, &mut dx);
            let q_load = load
                .orifice
                .flow(&load.fluid, a_load, dh_load, p_p - p_load);
            let dp = p_node.pressure_rate(&load.fluid, p_p, f.q_into_p - q_load);
            for i in 4..lidx::N {
                x[i] += dt * dx[i];
            }
            p_p += dt * dp;
            if step == 300_000 {
                start = (x[6], p_p);
            }
            if step >= 300_000 {
                delivered += dt * f.q_pump;
                taken += dt * (q_load + f.q_into_ls);
            }
            fl = Some((f, q_load));
        }
        let (f, q_load) = fl.unwrap();
        let (eps, xpv, p_pl) = (x[4], x[5], x[6]);
        // Steady state: the proportional laws hold exactly in their linear ranges.
        assert!(
            eps > 0.05 && eps < 0.95 && xpv > 0.05 && xpv < 0.95,
            "{eps} {xpv}"
        );
        let margin = load.pump.margin - load.pump.band * (eps - 0.5);
        assert!(
            ((p_pl - p_load) - margin).abs() < 0.02e5,
            "{} {margin}",
            p_pl - p_load
        );
        let spring = load.priority.spring + load.priority.band * (xpv - 0.5);
        assert!(
            ((p_p - p_load) - spring).abs() < 0.02e5,
            "{} {spring}",
            p_p - p_load
        );
        // Volume balance over the last 0.1 s (the pump still swings by ±1 %): delivered =
        // taken by the load and the pilot + stored by compression in the pump line and P.
        assert!(f.q_into_ls > 0.0 && f.q_cf > q_load);
        let b = 1.0 / (1.0 / 1.6e9 + 1.0 / 0.7e9);
        let stored = (100e-6 * (p_pl - start.0) + 20e-6 * (p_p - start.1)) / b;
        let rel = (delivered - taken - stored) / delivered;
        assert!(rel.abs() < 1e-3, "{delivered} {taken} {stored}");
        // The node flows: what leaves the pump line reaches P, LS and tank.
        let mut q = [0.0; 5];
        let nodes = LoadNodes {
            p: 0,
            ls: 1,
            l: 2,
            r: 3,
            tank: 4,
        };
        f.add_to(&nodes, &mut q);
        assert!((q[0] + q[1] + q[4] - (f.q_cf + f.q_excess)).abs() < 1e-15 && q[2] == 0.0);
        // Supply off: no delivery, only the case leakage draining the line.
        let off = Drive {
            engine_speed: 0.0,
            ..DRIVE
        };
        let pr = ports(0.0, 0.0);
        let f = load.rates(&x, &pr, &off, &mut dx);
        assert!(f.q_pump < 0.0);
        assert_eq!(f.q_pump, -load.pump.leakage * p_pl);
    }
}

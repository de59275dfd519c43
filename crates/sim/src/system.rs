//! The steering unit on the test rig (paper Fig. 9) as one ODE system `dx/dt = f(x, t)`,
//! written once, generic over the scalar so dual numbers give exact Jacobian-vector products.
//!
//! Circuit: supply (flow source, LS bypass, relief) → P; rotary valve passages between P, T,
//! LS, LG, RG, L, R (whatever the table has); orbit sets between LG and RG (the one behind the
//! shift valve between its galleries LG2/RG2); rig relief valves L→T and R→T; check valves
//! T→L, T→R, T→P. Mechanics: wheel+column+spool inertia driven by the PID actuator; leaf spring,
//! pin stop and spool–sleeve friction between spool and sleeve; sleeve inertia driven through
//! the cardan by the orbit gear torque. An orbit set is either its chambers (a pressure state
//! each, the default) or a mean-value displacement machine without states
//! ([`crate::model::OrbitModel`]); both feed the same orbit quadratures.
//!
//! On the tractor ([`Load::Tractor`], docs/vehicle.md) the rig's flow source and reliefs are
//! replaced by [`crate::vehicle::load::TractorLoad`]: LS pump and priority valve into P and LS,
//! the cylinder chambers as part of the L and R nodes, the linkage and the vehicle. Its 7
//! states follow the orbit chambers; after the rig's 4 quadratures come the tractor's
//! ([`tq`]) for the volume and energy balances.

use num_dual::{Dual64, DualSVec64, DualStruct};

use crate::components::hydraulic_volume::HydraulicVolume;
use crate::components::orbit_mean::MeanOrbitMotor;
use crate::components::pressure_valve::PressureValve;
use crate::components::rotary_valve::RotaryValve;
use crate::effects::{EffectInputs, EffectOutputs};
use crate::model::{Model, NODES, OrbitModel, TANK, node_index};
use crate::profile::Profile;
use crate::real::{Real, c};
use crate::vehicle::load::{
    Drive, LoadFlows, LoadNodes, LoadPorts, TractorLoad, lidx, node_pressure_rate,
};
use crate::vehicle::manoeuvre::Manoeuvre;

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

/// The tractor as the load: the components, what the manoeuvre prescribes, and the manoeuvre
/// (the wheel command).
#[derive(Debug, Clone)]
pub struct TractorSetup {
    /// Supply, cylinders, linkage, vehicle.
    pub load: TractorLoad,
    /// Forward and engine speed (engine 0 with the supply off).
    pub drive: Drive,
    /// The steering-wheel command.
    pub manoeuvre: Manoeuvre,
}

/// How the steering column (wheel + spool) is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnDrive {
    /// The PID actuator ([`crate::components::steering_wheel_actuator`]) chases the command;
    /// the column angle, speed and PID integral are integrated and the driver torque is the
    /// PID's output.
    #[default]
    Pid,
    /// The column angle and rate are the command ([`System::command`]) exactly, as when a
    /// measured steering-wheel angle drives the model. The column states are not integrated
    /// (their solver coordinates stay 0, so the state layout and names are those of `Pid`) and
    /// the driver torque is what the actuator must apply, the column's torque balance
    ///
    /// ```text
    /// T_driver = J_c·α_cmd + T_spring + T_pin + T_spool–sleeve + T_column friction
    ///            + effects' spool–sleeve and column torques
    /// ```
    ///
    /// α_cmd is the backward difference of the commanded rate over [`PRESCRIBED_ACCEL_STEP`]:
    /// exact (to rounding) inside a constant-acceleration piece; at a knot, where the
    /// acceleration jumps, it is the acceleration of the piece that ends there (the solver
    /// stops at every knot, and a step that ends at a knot belongs to that piece).
    Prescribed,
}

/// Time step (s) of the backward difference giving the commanded acceleration under
/// [`ColumnDrive::Prescribed`]: rounding error ≈ 2e-16·|ω|·t_end/h ≈ 1e-8 rad/s² at 20 s.
pub const PRESCRIBED_ACCEL_STEP: f64 = 1e-6;

/// What the steering unit works against.
#[derive(Debug, Clone)]
pub enum Load {
    /// The test rig: flow source into P, reliefs from L and R.
    Rig(RigLoad),
    /// The tractor: LS supply, cylinders, linkage, vehicle (boxed: it is large).
    Tractor(Box<TractorSetup>),
}

impl From<RigLoad> for Load {
    fn from(l: RigLoad) -> Self {
        Load::Rig(l)
    }
}

/// Offsets of the tractor's quadratures from [`System::tractor_quadratures`]: volumes (m³) and
/// energies (J), each the integral of the named flow or power. Pressures are gauge (the tank's
/// gauge pressure carries the energy of the flow into tank).
pub mod tq {
    /// ∫ pump delivery (m³).
    pub const PUMP_VOLUME: usize = 0;
    /// ∫ p_pump · q_pump: hydraulic energy the pump delivers (J).
    pub const PUMP_ENERGY: usize = 1;
    /// ∫ T_driver · ω_column: the driver's work (J).
    pub const DRIVER_ENERGY: usize = 2;
    /// ∫ Σ Δp·Q over every orifice outside the orbit sets: valve passages, shift valve,
    /// check valves, priority CF/EF edges and pilot, cylinder-line reliefs (J).
    pub const ORIFICE_LOSS: usize = 3;
    /// ∫ (p_in Q_in − p_out Q_out − T_gear ω_gear) of the orbit sets: commutation losses and
    /// chamber compression (J).
    pub const ORBIT_LOSS: usize = 4;
    /// ∫ friction power: column, sleeve, spool–sleeve, king pins (J).
    pub const FRICTION_LOSS: usize = 5;
    /// ∫ power into the leaf spring, the pin stop and the end stops (J).
    pub const ELASTIC_WORK: usize = 6;
    /// ∫ work of the linkage against the aligning moments (J).
    pub const TYRE_WORK: usize = 7;
    /// ∫ Σ p · (net inflow) of the node volumes and the pump line: compression energy (J).
    pub const COMPRESSION_ENERGY: usize = 8;
    /// ∫ p_tank · (net flow into tank) (J).
    pub const TANK_ENERGY: usize = 9;
    /// ∫ net inflow stored by compression in the L and R nodes (hose + moving chambers, m³):
    /// path dependent, so integrated rather than taken from the end pressures.
    pub const LR_STORAGE: usize = 10;
    /// ∫ (dV_L/dt + dV_R/dt): oil taken by the cylinder chambers (m³).
    pub const CYLINDER_VOLUME: usize = 11;
    /// ∫ (|dV_L/dt| + |dV_R/dt|)/2: oil moved through the cylinders either way (m³).
    pub const CYLINDER_THROUGHPUT: usize = 12;
    /// Number of tractor quadratures.
    pub const N: usize = 13;
}

/// The assembled ODE system.
#[derive(Debug, Clone)]
pub struct System {
    /// The model.
    pub model: Model,
    /// Valve passages resolved to nodes.
    pub valve: RotaryValve,
    /// The load (rig or tractor).
    pub load: Load,
    /// Wheel command of the rig. On the tractor the manoeuvre in [`Load::Tractor`] commands
    /// the wheel and this is [`Profile::still`] over the manoeuvre's duration.
    pub profile: Profile,
    /// How the column is driven (default [`ColumnDrive::Pid`]).
    pub drive: ColumnDrive,
    /// +1 or −1: table gear angle = sign × cardan gear angle, chosen so that the orbit driven
    /// by the valve side that opens P-LG turns the sleeve after the spool (negative feedback).
    pub gear_sign: f64,
    /// First state index of each orbit set's chambers (the next set's start for a set of
    /// [`OrbitModel::MeanValue`], which has none).
    pub chamber_start: Vec<usize>,
    /// Per orbit set: the mean-value motor if the set is modelled so
    /// ([`crate::model::OrbitSet::model`]), else `None` (its chambers are states).
    pub mean_orbits: Vec<Option<MeanOrbitMotor>>,
    /// Per node ([`NODES`] order): the mean chamber volume of the mean-value orbit sets open
    /// to it (m³), whose compliance adds to the node's; 0 with chamber models.
    pub orbit_port_volume: [f64; TANK],
    /// Index of the quadrature ∫ net flow into tank (m³).
    pub q_tank: usize,
    /// Index of ∫ fluid stored by compression in the orbit chambers (m³).
    pub q_chamber_compression: usize,
    /// Index of ∫ flow out of the orbit sets through their OUT (RG-side) ports (m³).
    pub q_orbit_out: usize,
    /// Index of ∫ Σ dV/dt of the chambers (m³).
    pub q_chamber_volume: usize,
    /// First of the tractor's [`lidx::N`] load states (= `q_tank` on the rig: none).
    pub load_start: usize,
    /// First of the tractor's [`tq::N`] quadratures (= `n` on the rig: none).
    pub tractor_quadratures: usize,
    /// Number of states.
    pub n: usize,
}

/// Instantaneous named values for output and checks (SI).
#[derive(Debug, Clone, Copy, Default)]
pub struct Diagnostics {
    /// Driver torque (N·m): the PID's output, or under [`ColumnDrive::Prescribed`] the torque
    /// the actuator must apply to move the column as commanded.
    pub driver_torque: f64,
    /// Spool − sleeve (rad).
    pub valve_angle: f64,
    /// Supply flow delivered into P after the bypass and relief (m³/s); on the tractor, the
    /// priority valve's CF flow minus its pilot.
    pub q_supply: f64,
    /// Flow leaving P through valve passages (m³/s).
    pub q_valve_from_p: f64,
    /// Relief flows L→T and R→T (m³/s): the rig's reliefs, or the tractor's line reliefs.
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
        load: impl Into<Load>,
        profile: Profile,
    ) -> Result<Self, crate::error::SimError> {
        let load = load.into();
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
            n += o.chambers();
        }
        let mean_orbits: Vec<Option<MeanOrbitMotor>> = model
            .orbits
            .iter()
            .map(|o| (o.model == OrbitModel::MeanValue).then(|| o.mean_value()))
            .collect();
        let mut orbit_port_volume = [0.0; TANK];
        for (o, mv) in model.orbits.iter().zip(&mean_orbits) {
            if let Some(mv) = mv {
                let (i_in, i_out) = if o.behind_shift_valve { (6, 7) } else { (2, 3) };
                orbit_port_volume[i_in] += mv.volume_in;
                orbit_port_volume[i_out] += mv.volume_out;
            }
        }
        let load_start = n;
        let extra = match &load {
            Load::Rig(_) => 0,
            Load::Tractor(_) => tq::N,
        };
        if matches!(load, Load::Tractor(_)) {
            n += lidx::N;
        }
        Ok(Self {
            model,
            valve,
            load,
            profile,
            drive: ColumnDrive::Pid,
            gear_sign,
            chamber_start,
            mean_orbits,
            orbit_port_volume,
            q_tank: n,
            q_chamber_compression: n + 1,
            q_orbit_out: n + 2,
            q_chamber_volume: n + 3,
            load_start,
            tractor_quadratures: n + 4,
            n: n + 4 + extra,
        })
    }

    /// The steering unit `model` on the tractor `load`, driven by `manoeuvre`.
    pub fn tractor(
        model: Model,
        load: TractorLoad,
        manoeuvre: Manoeuvre,
    ) -> Result<Self, crate::error::SimError> {
        let drive = Drive {
            forward_speed: manoeuvre.speed,
            engine_speed: if manoeuvre.supply_off {
                0.0
            } else {
                manoeuvre.engine_speed
            },
        };
        let profile = Profile::still(manoeuvre.duration);
        System::new(
            model,
            Load::Tractor(Box::new(TractorSetup {
                load,
                drive,
                manoeuvre,
            })),
            profile,
        )
    }

    /// The tractor setup, if the load is the tractor.
    pub fn tractor_setup(&self) -> Option<&TractorSetup> {
        match &self.load {
            Load::Tractor(t) => Some(t),
            Load::Rig(_) => None,
        }
    }

    /// Commanded steering-wheel (angle rad, rate rad/s) at time t: the rig's profile or the
    /// tractor's manoeuvre.
    pub fn command(&self, t: f64) -> (f64, f64) {
        match &self.load {
            Load::Rig(_) => self.profile.command(t),
            Load::Tractor(tr) => tr.manoeuvre.command(t),
        }
    }

    /// Commanded steering-wheel acceleration (rad/s²) at time t, the backward difference of
    /// the commanded rate over [`PRESCRIBED_ACCEL_STEP`] (see [`ColumnDrive::Prescribed`]).
    pub fn command_acceleration(&self, t: f64) -> f64 {
        let h = PRESCRIBED_ACCEL_STEP;
        (self.command(t).1 - self.command(t - h).1) / h
    }

    /// Driver torque at state x, time t (N·m): the PID's output, or under
    /// [`ColumnDrive::Prescribed`] the column's torque balance (one right-hand side).
    pub fn driver_torque(&self, x: &[f64], t: f64) -> f64 {
        match self.drive {
            ColumnDrive::Pid => self.model.driver.torque(
                self.command(t),
                x[idx::COLUMN_ANGLE],
                x[idx::COLUMN_SPEED],
                x[idx::PID_INTEGRAL],
            ),
            ColumnDrive::Prescribed => {
                let mut mech = [0.0; idx::PRESSURES];
                mech.copy_from_slice(&x[..idx::PRESSURES]);
                let mut dx = vec![0.0; self.n];
                self.rhs_with(&mech, x, t, &mut dx)
            }
        }
    }

    /// Times the solver must stop at (input kinks), ending at the end of the run.
    pub fn breakpoints(&self) -> Vec<f64> {
        match &self.load {
            Load::Rig(_) => self.profile.breakpoints(),
            Load::Tractor(tr) => tr.manoeuvre.breakpoints(),
        }
    }

    /// Duration of the run (s).
    pub fn duration(&self) -> f64 {
        match &self.load {
            Load::Rig(_) => self.profile.duration(),
            Load::Tractor(tr) => tr.manoeuvre.duration,
        }
    }

    /// The LS node with the tractor's LS line added to the steering unit's LS volume.
    fn ls_volume(&self, tr: &TractorSetup) -> HydraulicVolume {
        let v = self.model.volumes[1];
        HydraulicVolume {
            volume: v.volume + tr.load.lines.ls_line_volume,
            ..v
        }
    }

    /// The tractor load's flows, volumes and powers at state x (None on the rig).
    pub fn tractor_flows(&self, x: &[f64]) -> Option<LoadFlows<f64>> {
        let tr = self.tractor_setup()?;
        let p = &x[idx::PRESSURES..idx::PRESSURES + TANK];
        let ports = LoadPorts {
            p_l: p[4],
            p_r: p[5],
            p_p: p[0],
            p_ls: p[1],
            p_tank: self.model.tank.pressure,
            external_torque: 0.0,
        };
        let mut dx = [0.0; lidx::N];
        let s = self.load_start;
        Some(
            tr.load
                .rates(&x[s..s + lidx::N], &ports, &tr.drive, &mut dx),
        )
    }

    /// Kinetic energy of column, sleeve and linkage at state x (J).
    pub fn kinetic_energy(&self, x: &[f64]) -> f64 {
        let m = &self.model;
        let mut e = 0.5 * m.column.inertia * x[idx::COLUMN_SPEED].powi(2)
            + 0.5 * m.sleeve.inertia * x[idx::SLEEVE_SPEED].powi(2);
        if let Some(tr) = self.tractor_setup() {
            let s = self.load_start;
            e += tr
                .load
                .kinetic_energy(x[s + lidx::WHEEL_ANGLE], x[s + lidx::WHEEL_RATE]);
        }
        e
    }

    /// Initial state: at rest, centred, P at the supply stand-by pressure, the rest at tank.
    pub fn initial_state(&self) -> Vec<f64> {
        let mut x = vec![self.model.tank.pressure; self.n];
        x[..idx::PRESSURES].fill(0.0);
        let p_t = self.model.tank.pressure;
        x[idx::PRESSURES] = self.model.supply.bypass.cracking + p_t;
        if self.drive == ColumnDrive::Prescribed {
            let (a, w) = self.command(0.0);
            x[idx::COLUMN_ANGLE] = a;
            x[idx::COLUMN_SPEED] = w;
            x[idx::SLEEVE_ANGLE] = a;
            x[idx::SLEEVE_SPEED] = w;
        }
        for q in [
            self.q_tank,
            self.q_chamber_compression,
            self.q_orbit_out,
            self.q_chamber_volume,
        ] {
            x[q] = 0.0;
        }
        if let Some(tr) = self.tractor_setup() {
            // stand-by: the pump line at the margin above a drained LS, P at the priority
            // spring above it; everything at tank with the supply off
            let on = tr.drive.engine_speed > 0.0;
            let p_pump = if on { tr.load.pump.margin + p_t } else { p_t };
            x[idx::PRESSURES] = if on {
                tr.load.priority.spring + p_t
            } else {
                p_t
            };
            let s = self.load_start;
            x[s..s + lidx::N].copy_from_slice(&tr.load.initial_state(p_pump));
            x[self.tractor_quadratures..].fill(0.0);
        }
        // the valve starts where it settles, not at δ = 0: with a spring whose zero is offset
        // (the spring asymmetry effect) δ = 0 is up to 0.5 N·m of preload plus k·θ₀ away from
        // it, and the start would be a transient of its own (on the tractor, the driver's PID
        // pulling the wheel to −0.85 N·m within 0.1 s with a 1.9° offset)
        x[idx::SLEEVE_ANGLE] -= self.centring_neutral(&x);
        x
    }

    /// The valve deflection δ = spool − sleeve at which the spool–sleeve torques at rest
    /// balance (leaf spring, pin stop and effects, every speed zero, the pressures of `x`):
    /// where a valve left alone settles. Exactly 0 when they vanish at δ = 0 (the model's own
    /// spring table, every effect off); otherwise found by bisection within the pin stop's
    /// travel (twice the free travel, into the contact), and 0 if they do not change sign
    /// there.
    pub fn centring_neutral(&self, x: &[f64]) -> f64 {
        let m = &self.model;
        let mut p = [0.0; TANK + 1];
        p[..TANK].copy_from_slice(&x[idx::PRESSURES..idx::PRESSURES + TANK]);
        p[TANK] = m.tank.pressure;
        let torque = |delta: f64| {
            let mut fx = EffectOutputs::default();
            if !m.effects.is_empty() {
                let inputs = EffectInputs {
                    t: 0.0,
                    delta,
                    rate: 0.0,
                    column_speed: 0.0,
                    sleeve_angle: x[idx::SLEEVE_ANGLE],
                    sleeve_speed: 0.0,
                    p: &p,
                    model: m,
                };
                m.effects.apply(&inputs, &mut fx);
            }
            m.spring.torque(delta) + m.pin.torque(delta, 0.0) + fx.spool_sleeve_torque
        };
        let t0 = torque(0.0);
        if t0 == 0.0 {
            return 0.0;
        }
        // the torque rises with δ; bracket the zero on the side it lies, into the pin's contact
        let reach = 2.0 * m.pin.max_angle;
        let (mut lo, mut hi) = if t0 > 0.0 {
            (-reach, 0.0)
        } else {
            (0.0, reach)
        };
        if torque(lo) > 0.0 || torque(hi) < 0.0 {
            return 0.0;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if torque(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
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
            names.extend((1..=o.chambers()).map(|i| format!("p_{}_chamber{i}_Pa", o.name)));
        }
        if self.tractor_setup().is_some() {
            names.extend(TractorLoad::state_names().iter().map(|s| s.to_string()));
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
        if self.tractor_setup().is_some() {
            names.extend(
                [
                    "V_pump_m3",
                    "E_pump_J",
                    "E_driver_J",
                    "E_orifice_loss_J",
                    "E_orbit_loss_J",
                    "E_friction_loss_J",
                    "E_elastic_J",
                    "E_tyre_J",
                    "E_compression_J",
                    "E_tank_J",
                    "V_LR_storage_m3",
                    "V_cylinders_m3",
                    "V_cylinder_throughput_m3",
                ]
                .iter()
                .map(|s| s.to_string()),
            );
        }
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
    /// Returns the driver torque.
    fn rhs_with<T: Real>(&self, mech: &[T; idx::PRESSURES], x: &[T], t: f64, dx: &mut [T]) -> T {
        let m = &self.model;
        let cmd = self.command(t);
        let prescribed = self.drive == ColumnDrive::Prescribed;
        let (th_c, w_c) = if prescribed {
            (c::<T>(cmd.0), c::<T>(cmd.1))
        } else {
            (mech[idx::COLUMN_ANGLE], mech[idx::COLUMN_SPEED])
        };
        let th_s = mech[idx::SLEEVE_ANGLE];
        let w_s = mech[idx::SLEEVE_SPEED];
        let delta = th_c - th_s;
        let rate = w_c - w_s;

        // mechanics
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
        let w_gear = (w_s - fx.cardan_lag_rate) / ratio;
        let phi_tab = phi * self.gear_sign;
        let w_tab = w_gear * self.gear_sign;

        // hydraulics
        let tractor = self.tractor_setup();
        let mut q = fx.flow_into;
        let q_before_valve = q;
        self.valve
            .add_flows(&m.orifice, &m.fluid, delta, &p, &mut q);
        // orifice losses (tractor energy balance): a set of branches that conserves flow
        // dissipates −Σ p_k ΔQ_k over the nodes it changes
        let mut orifice_loss = c::<T>(0.0);
        if tractor.is_some() {
            for k in 0..=TANK {
                orifice_loss -= p[k] * (q[k] - q_before_valve[k]);
            }
        }
        let (n_p, n_ls, n_lg, n_rg, n_l, n_r, n_lg2, n_rg2) = (0, 1, 2, 3, 4, 5, 6, 7);
        if tractor.is_none() {
            let (into_p, spill) = m.supply.flows(p[n_p], p[n_ls], m.tank.pressure);
            q[n_p] += into_p;
            q[TANK] += spill;
        }
        let s = m.shift_valve.connected(p[n_p]);
        let a_open = s * m.shift_valve.area;
        let a_short = (-s + 1.0) * m.shift_valve.area;
        let dh = c::<T>(m.shift_valve.dh);
        for (a, b, area) in [
            (n_lg, n_lg2, a_open),
            (n_rg, n_rg2, a_open),
            (n_lg2, n_rg2, a_short),
        ] {
            let f = m.orifice.flow(&m.fluid, area, dh, p[a] - p[b]);
            q[a] -= f;
            q[b] += f;
            orifice_loss += f * (p[a] - p[b]);
        }
        for node in [n_l, n_r, n_p] {
            let f = m.check_valve.flow(p[TANK] - p[node]);
            q[TANK] -= f;
            q[node] += f;
            orifice_loss += f * (p[TANK] - p[node]);
        }
        if let Load::Rig(rig) = &self.load {
            for (node, relief) in [(n_l, &rig.relief_l), (n_r, &rig.relief_r)] {
                let f = relief.flow(p[node] - p[TANK]);
                q[node] -= f;
                q[TANK] += f;
            }
        }
        if let Some(relief) = tractor.and_then(|tr| tr.load.line_relief.as_ref()) {
            // the tractor's cylinder-line shock valves, L → T and R → T
            for node in [n_l, n_r] {
                let f = relief.flow(p[node] - p[TANK]);
                q[node] -= f;
                q[TANK] += f;
                orifice_loss += f * (p[node] - p[TANK]);
            }
        }
        let mut t_gear = c::<T>(0.0);
        let mut compression = c::<T>(0.0);
        let mut orbit_out = c::<T>(0.0);
        let mut volume_rate = c::<T>(0.0);
        let mut orbit_hydraulic_power = c::<T>(0.0);
        for ((set, &start), mean) in m
            .orbits
            .iter()
            .zip(&self.chamber_start)
            .zip(&self.mean_orbits)
        {
            let (i_in, i_out) = if set.behind_shift_valve {
                (n_lg2, n_rg2)
            } else {
                (n_lg, n_rg)
            };
            let r = match mean {
                Some(mv) => mv.rates(w_tab, p[i_in], p[i_out]),
                None => {
                    let nc = set.motor.chambers();
                    set.motor.rates(
                        &m.orifice,
                        &m.fluid,
                        phi_tab,
                        w_tab,
                        &x[start..start + nc],
                        p[i_in],
                        p[i_out],
                        &mut dx[start..start + nc],
                    )
                }
            };
            q[i_in] -= r.from_in;
            q[i_out] += r.to_out;
            orbit_hydraulic_power += p[i_in] * r.from_in - p[i_out] * r.to_out;
            t_gear += r.torque;
            compression += r.compression;
            orbit_out += r.to_out;
            volume_rate += r.volume_rate;
        }
        // gear torque in the cardan's direction, carried to the sleeve
        let t_orbit_sleeve = t_gear * self.gear_sign / ratio;

        dx[idx::COLUMN_ANGLE] = w_c;
        let t_drv = if prescribed {
            // the torque that moves the column as commanded (ColumnDrive::Prescribed)
            let accel = self.command_acceleration(t);
            dx[idx::COLUMN_SPEED] = c(accel);
            dx[idx::PID_INTEGRAL] = c(0.0);
            t_spring
                + t_pin
                + t_ss
                + t_col
                + fx.spool_sleeve_torque
                + fx.column_torque
                + m.column.inertia * accel
        } else {
            let t_drv = m.driver.torque(cmd, th_c, w_c, mech[idx::PID_INTEGRAL]);
            dx[idx::COLUMN_SPEED] = m.column.acceleration(
                t_drv - t_spring - t_pin - t_ss - t_col - fx.spool_sleeve_torque - fx.column_torque,
            );
            dx[idx::PID_INTEGRAL] = -th_c + cmd.0;
            t_drv
        };
        dx[idx::SLEEVE_ANGLE] = w_s;
        dx[idx::SLEEVE_SPEED] = m.sleeve.acceleration(
            t_spring + t_pin + t_ss + fx.spool_sleeve_torque - t_slv - fx.sleeve_torque
                + t_orbit_sleeve,
        );
        let Some(tr) = tractor else {
            for k in 0..TANK {
                dx[idx::PRESSURES + k] = if self.orbit_port_volume[k] > 0.0 {
                    let (rate, c_ports) = self.with_orbit_ports(k, p[k], q[k]);
                    let rate = rate * fx.pressure_rate_scale[k];
                    compression += c_ports * rate;
                    rate
                } else {
                    m.volumes[k].pressure_rate(&m.fluid, p[k], q[k]) * fx.pressure_rate_scale[k]
                };
            }
            dx[self.q_tank] = q[TANK];
            dx[self.q_chamber_compression] = compression;
            dx[self.q_orbit_out] = orbit_out;
            dx[self.q_chamber_volume] = volume_rate;
            return t_drv;
        };

        // the tractor: supply into P and LS, cylinder chambers on L and R, excess to tank
        let ls = self.load_start;
        let ports = LoadPorts {
            p_l: p[n_l],
            p_r: p[n_r],
            p_p: p[n_p],
            p_ls: p[n_ls],
            p_tank: m.tank.pressure,
            external_torque: c::<T>(0.0),
        };
        let fl = tr.load.rates(
            &x[ls..ls + lidx::N],
            &ports,
            &tr.drive,
            &mut dx[ls..ls + lidx::N],
        );
        fl.add_to(
            &LoadNodes {
                p: n_p,
                ls: n_ls,
                l: n_l,
                r: n_r,
                tank: TANK,
            },
            &mut q,
        );
        let ls_volume = self.ls_volume(tr);
        let mut compression_power = c::<T>(0.0);
        for k in 0..TANK {
            let rate = if k == n_l || k == n_r {
                let v = if k == n_l { fl.l_volume } else { fl.r_volume };
                node_pressure_rate(&m.fluid, &m.volumes[k], v, p[k], q[k])
            } else if k == n_ls {
                ls_volume.pressure_rate(&m.fluid, p[k], q[k])
            } else if self.orbit_port_volume[k] > 0.0 {
                let (rate, c_ports) = self.with_orbit_ports(k, p[k], q[k]);
                compression += c_ports * rate * fx.pressure_rate_scale[k];
                rate
            } else {
                m.volumes[k].pressure_rate(&m.fluid, p[k], q[k])
            };
            dx[idx::PRESSURES + k] = rate * fx.pressure_rate_scale[k];
            compression_power += p[k] * q[k];
        }
        let p_pl = x[ls + lidx::PUMP_LINE_PRESSURE];
        compression_power += p_pl * (fl.q_pump - fl.q_cf - fl.q_excess);
        orifice_loss += fl.q_cf * (p_pl - p[n_p])
            + fl.q_into_ls * (p[n_p] - p[n_ls])
            + fl.q_excess * (p_pl - p[TANK]);
        dx[self.q_tank] = q[TANK];
        dx[self.q_chamber_compression] = compression;
        dx[self.q_orbit_out] = orbit_out;
        dx[self.q_chamber_volume] = volume_rate;
        let e = self.tractor_quadratures;
        dx[e + tq::PUMP_VOLUME] = fl.q_pump;
        dx[e + tq::PUMP_ENERGY] = fl.q_pump * p_pl;
        dx[e + tq::DRIVER_ENERGY] = t_drv * w_c;
        dx[e + tq::ORIFICE_LOSS] = orifice_loss;
        dx[e + tq::ORBIT_LOSS] = orbit_hydraulic_power - t_gear * w_tab;
        dx[e + tq::FRICTION_LOSS] =
            t_col * w_c + t_slv * w_s + t_ss * rate + fl.kingpin_friction_power;
        dx[e + tq::ELASTIC_WORK] = (t_spring + t_pin) * rate + fl.stop_power;
        dx[e + tq::TYRE_WORK] = fl.tyre_power;
        dx[e + tq::COMPRESSION_ENERGY] = compression_power;
        dx[e + tq::TANK_ENERGY] = q[TANK] * m.tank.pressure;
        dx[e + tq::LR_STORAGE] = q[n_l] + q[n_r];
        dx[e + tq::CYLINDER_VOLUME] = fl.dvdt_l + fl.dvdt_r;
        dx[e + tq::CYLINDER_THROUGHPUT] = (fl.dvdt_l.abs() + fl.dvdt_r.abs()) * 0.5;
        t_drv
    }

    /// Pressure rate of node `k` whose compliance includes the mean-value orbit chambers open
    /// to it ([`System::orbit_port_volume`]), for a net inflow `q`, and those chambers'
    /// capacitance (m³/Pa; the flow they store is capacitance × dp/dt):
    ///
    /// ```text
    /// dp/dt = q / (V_node/B_eff(p, wall) + V_ports/B_eff(p, rigid))
    /// ```
    #[inline]
    fn with_orbit_ports<T: Real>(&self, k: usize, p: T, q: T) -> (T, T) {
        let m = &self.model;
        let c_node = m
            .fluid
            .effective_bulk_modulus(p, m.volumes[k].wall_modulus)
            .recip()
            * m.volumes[k].volume;
        let c_ports =
            m.fluid.effective_bulk_modulus(p, f64::INFINITY).recip() * self.orbit_port_volume[k];
        (q / (c_node + c_ports), c_ports)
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
        if self.tractor_setup().is_some() {
            // wheel angle 1e-2 rad (0.6°, 1/100 of the travel), its rate 0.1 rad/s, side slip
            // 1e-3 rad, yaw rate 1e-2 rad/s, priority spool fraction 1e-2, the pump's
            // displacement fraction by its full stroke (1: at 1e-2 it carried 1–2e-3 of
            // numerical jitter and set the step; at 1 the sine takes 23 % fewer steps (chamber
            // orbits; 55 % with mean-value orbits) with peaks and loop area within 0.01 % and
            // the periodic loop's point symmetry 0.35 % against 0.44 %), pump line 10 bar like
            // the nodes; volumes 100 cm³, energies 100 J (they feed nothing).
            let l = self.load_start;
            s[l + lidx::WHEEL_ANGLE] = 1e-2;
            s[l + lidx::WHEEL_RATE] = 0.1;
            s[l + lidx::SIDE_SLIP] = 1e-3;
            s[l + lidx::YAW_RATE] = 1e-2;
            s[l + lidx::PUMP_FRACTION] = 1.0;
            s[l + lidx::PRIORITY_SPOOL] = 1e-2;
            s[l + lidx::PUMP_LINE_PRESSURE] = 1e6;
            for k in 0..tq::N {
                s[self.tractor_quadratures + k] = if matches!(
                    k,
                    tq::PUMP_VOLUME
                        | tq::LR_STORAGE
                        | tq::CYLINDER_VOLUME
                        | tq::CYLINDER_THROUGHPUT
                ) {
                    1e-4
                } else {
                    100.0
                };
            }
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
        if self.drive == ColumnDrive::Prescribed {
            // the column is the command: its coordinates are 0 and stay 0
            let cmd = self.command(t);
            y[idx::COLUMN_ANGLE] = 0.0;
            y[idx::COLUMN_SPEED] = 0.0;
            y[idx::SLEEVE_ANGLE] = cmd.0 - x[idx::SLEEVE_ANGLE];
            y[idx::SLEEVE_SPEED] = cmd.1 - x[idx::SLEEVE_SPEED];
            return;
        }
        y[idx::COLUMN_ANGLE] = x[idx::COLUMN_ANGLE] - self.command(t).0;
        y[idx::SLEEVE_ANGLE] = x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE];
        y[idx::SLEEVE_SPEED] = x[idx::COLUMN_SPEED] - x[idx::SLEEVE_SPEED];
    }

    /// The physical state x from solver coordinates y (inverse of [`System::to_solver`]).
    pub fn to_physical<T: Real>(&self, t: f64, y: &[T], x: &mut [T]) {
        x.copy_from_slice(y);
        if self.drive == ColumnDrive::Prescribed {
            let cmd = self.command(t);
            x[idx::COLUMN_ANGLE] = c(cmd.0);
            x[idx::COLUMN_SPEED] = c(cmd.1);
        } else {
            x[idx::COLUMN_ANGLE] = y[idx::COLUMN_ANGLE] + self.command(t).0;
        }
        x[idx::SLEEVE_ANGLE] = x[idx::COLUMN_ANGLE] - y[idx::SLEEVE_ANGLE];
        x[idx::SLEEVE_SPEED] = x[idx::COLUMN_SPEED] - y[idx::SLEEVE_SPEED];
    }

    /// dy/dt in the solver coordinates of [`System::to_solver`].
    pub fn solver_rhs<T: Real>(&self, y: &[T], t: f64, dy: &mut [T]) {
        let mut mech = [c::<T>(0.0); idx::PRESSURES];
        self.to_physical(t, &y[..idx::PRESSURES], &mut mech);
        self.rhs_with(&mech, y, t, dy);
        let (w_c, a_c) = (dy[idx::COLUMN_ANGLE], dy[idx::COLUMN_SPEED]);
        dy[idx::COLUMN_ANGLE] = w_c - self.command(t).1;
        dy[idx::SLEEVE_ANGLE] = w_c - dy[idx::SLEEVE_ANGLE];
        dy[idx::SLEEVE_SPEED] = a_c - dy[idx::SLEEVE_SPEED];
        if self.drive == ColumnDrive::Prescribed {
            dy[idx::COLUMN_SPEED] = c(0.0);
        }
    }

    /// Named instantaneous values at state x, time t.
    pub fn diagnostics(&self, x: &[f64], t: f64) -> Diagnostics {
        let m = &self.model;
        let delta = x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE];
        let mut p = [0.0; TANK + 1];
        p[..TANK].copy_from_slice(&x[idx::PRESSURES..idx::PRESSURES + TANK]);
        p[TANK] = m.tank.pressure;
        let into_p = match self.tractor_flows(x) {
            Some(fl) => fl.q_into_p,
            None => m.supply.flows(p[0], p[1], m.tank.pressure).0,
        };
        let mut q_valve_from_p = 0.0;
        let loc = self.valve.table.table.locate(delta);
        for (pass, &(a, b)) in self.valve.table.passages.iter().zip(&self.valve.nodes) {
            if a == 0 || b == 0 {
                let area = self.valve.table.table.at(pass.area_col, &loc);
                let dh = self.valve.table.table.at(pass.dh_col, &loc);
                let f = m.orifice.flow(&m.fluid, area, dh, p[a] - p[b]);
                q_valve_from_p += if a == 0 { f } else { -f };
            }
        }
        Diagnostics {
            driver_torque: self.driver_torque(x, t),
            valve_angle: delta,
            q_supply: into_p,
            q_valve_from_p,
            q_relief: match &self.load {
                Load::Rig(rig) => (
                    rig.relief_l.flow(p[4] - p[TANK]),
                    rig.relief_r.flow(p[5] - p[TANK]),
                ),
                Load::Tractor(tr) => match &tr.load.line_relief {
                    Some(r) => (r.flow(p[4] - p[TANK]), r.flow(p[5] - p[TANK])),
                    None => (0.0, 0.0),
                },
            },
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

    /// The rig's start is where the valve settles: δ = 0 exactly for the model's own spring
    /// (no change to any run without effects), the spring's zero θ₀ with the spring asymmetry's
    /// offset (T_spring(δ − θ₀)(1 + r·tanh((δ − θ₀)/ε)) vanishes only there), on either side.
    #[test]
    fn the_rig_starts_where_the_valve_settles() {
        let (rig, _dir) = rig();
        let case = Case {
            relief: 100e5,
            speed: 0.5,
        };
        let sys = rig.system(&rig.model, case).unwrap();
        let x = sys.initial_state();
        assert_eq!(sys.centring_neutral(&x), 0.0);
        assert_eq!(x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE], 0.0);
        for offset_deg in [1.7, -3.2] {
            let mut m = rig.model.clone();
            m.effects.switch_on("spring_asymmetry").unwrap();
            m.effects
                .set_parameter("spring_asymmetry.offset", f64::to_radians(offset_deg))
                .unwrap();
            m.effects
                .set_parameter("spring_asymmetry.stiffness_ratio", 0.2)
                .unwrap();
            let sys = rig.system(&m, case).unwrap();
            let x = sys.initial_state();
            let delta = x[idx::COLUMN_ANGLE] - x[idx::SLEEVE_ANGLE];
            assert!(
                (delta - offset_deg.to_radians()).abs() < 1e-12,
                "start at δ = {}°, spring zero at {offset_deg}°",
                delta.to_degrees()
            );
            // and it is at rest there: no spool–sleeve torque to move the sleeve
            let mut dx = vec![0.0; sys.n];
            sys.rhs_f64(&x, 0.0, &mut dx);
            assert!(
                dx[idx::SLEEVE_SPEED].abs() < 1e-6,
                "{}",
                dx[idx::SLEEVE_SPEED]
            );
        }
    }
}

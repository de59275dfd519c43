//! Model files (`sim/models/*.toml`): the steering unit's parameters, every value with its
//! unit, and the tables it is built from (paths relative to the model file).
//!
//! Parsing is in two steps: serde reads raw strings (unknown keys are errors with line and
//! column), then [`Model::load`] converts each value to SI, checks its unit and bounds, reads
//! the tables and checks they are not stale.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::components::cardan::Cardan;
use crate::components::friction::Friction;
use crate::components::hydraulic_volume::{Fluid, HydraulicVolume};
use crate::components::leaf_spring::LeafSpring;
use crate::components::orbit_mean::MeanOrbitMotor;
use crate::components::orbit_motor::OrbitMotor;
use crate::components::orifice::Orifice;
use crate::components::pin_stop::PinStop;
use crate::components::pressure_valve::PressureValve;
use crate::components::rotary_inertia::RotaryInertia;
use crate::components::shift_valve::ShiftValve;
use crate::components::steering_wheel_actuator::SteeringWheelActuator;
use crate::components::supply::Supply;
use crate::components::tank::Tank;
use crate::error::SimError;
use crate::orbit_table::OrbitTable;
use crate::staleness::{Freshness, check_table};
use crate::units::{Kind, Quantity, si_in};
use crate::valve_table::ValveTable;

/// Read and parse a TOML file into `T`, naming the file in every error.
pub fn read_toml<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    toml::from_str(&text).map_err(|e| {
        let message = match e.span() {
            Some(span) => {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                format!("line {line}, column {column}: {}", e.message().trim_end())
            }
            None => e.message().trim_end().to_string(),
        };
        SimError::Toml {
            path: path.to_path_buf(),
            message,
        }
    })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    description: Option<String>,
    oil: RawOil,
    orifice: RawOrifice,
    valve: RawValve,
    column: RawBody,
    sleeve: RawBody,
    cardan: RawCardan,
    orbit: BTreeMap<String, RawOrbit>,
    shift_valve: RawShiftValve,
    volumes: BTreeMap<String, RawVolume>,
    check_valves: RawPressureValve,
    supply: RawSupply,
    driver: RawDriver,
    tank: RawTank,
    /// `[effects.<name>]` tables (crate::effects); absent = the baseline.
    effects: Option<toml::Table>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOil {
    density: Quantity,
    viscosity: Quantity,
    bulk_modulus: Quantity,
    air_fraction: Quantity,
    polytropic: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrifice {
    cq_max: Quantity,
    lambda_crit: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawValve {
    table: String,
    spring: String,
    pin_stop: Quantity,
    pin_stiffness: Quantity,
    pin_damping: Quantity,
    friction: RawFriction,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    inertia: Quantity,
    friction: RawFriction,
}

/// Friction parameters as written in a model file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFriction {
    breakaway: Quantity,
    coulomb: Quantity,
    viscous: Quantity,
    stribeck_speed: Quantity,
    coulomb_speed: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCardan {
    angle: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOrbit {
    table: String,
    leakage: Quantity,
    behind_shift_valve: bool,
    /// `"chambers"` (default) or `"mean-value"` ([`OrbitModel`]).
    model: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawShiftValve {
    setting: Quantity,
    width: Quantity,
    area: Quantity,
    hydraulic_diameter: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVolume {
    volume: Quantity,
    wall_modulus: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPressureValve {
    cracking: Quantity,
    gain: Quantity,
    width: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSupply {
    flow: Quantity,
    margin: Quantity,
    max_pressure: Quantity,
    gain: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDriver {
    kp: Quantity,
    ki: Quantity,
    kd: Quantity,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTank {
    pressure: Quantity,
}

/// Hydraulic nodes of the steering unit (tank excluded: it is a fixed pressure).
pub const NODES: [&str; 8] = ["P", "LS", "LG", "RG", "L", "R", "LG2", "RG2"];
/// Index of the tank in pressure arrays (after the [`NODES`]).
pub const TANK: usize = NODES.len();

/// Node index of a name (tank included as `T`).
pub fn node_index(name: &str) -> Option<usize> {
    if name == "T" {
        return Some(TANK);
    }
    NODES.iter().position(|n| *n == name)
}

/// How an orbit set is modelled (`[orbit.<name>] model = "..."`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrbitModel {
    /// `"chambers"`: every chamber a pressure state with its commutation restrictors
    /// ([`OrbitMotor`]); the reference, with the torque and flow ripple.
    #[default]
    Chambers,
    /// `"mean-value"`: an ideal displacement machine with the equivalent across-port leakage
    /// ([`MeanOrbitMotor`]), no chamber states; for manoeuvres, where the commutation
    /// transients set the solver's step.
    MeanValue,
}

impl OrbitModel {
    /// The value as written in a model file.
    pub fn name(self) -> &'static str {
        match self {
            OrbitModel::Chambers => "chambers",
            OrbitModel::MeanValue => "mean-value",
        }
    }

    /// Parse a model-file or command-line value.
    pub fn parse(text: &str) -> Result<Self, String> {
        match text.trim() {
            "chambers" => Ok(OrbitModel::Chambers),
            "mean-value" => Ok(OrbitModel::MeanValue),
            other => Err(format!(
                "unknown orbit model \"{other}\": use \"chambers\" (default: a pressure state per \
                 chamber, commutation and ripple) or \"mean-value\" (displacement and leakage, no \
                 chamber states)"
            )),
        }
    }
}

/// An orbit set of the model.
#[derive(Debug, Clone)]
pub struct OrbitSet {
    /// Name in the model file (e.g. `small`, `large`).
    pub name: String,
    /// The motor's chambers (the table and per-chamber leakage; the mean-value model is
    /// derived from it).
    pub motor: OrbitMotor,
    /// Connected through the shift valve (galleries LG2/RG2) rather than directly to LG/RG.
    pub behind_shift_valve: bool,
    /// Chamber or mean-value model (set it before [`crate::system::System::new`]: the state
    /// layout follows it).
    pub model: OrbitModel,
}

impl OrbitSet {
    /// Number of chamber pressure states (0 for the mean-value model).
    pub fn chambers(&self) -> usize {
        match self.model {
            OrbitModel::Chambers => self.motor.chambers(),
            OrbitModel::MeanValue => 0,
        }
    }

    /// The mean-value motor equivalent to [`OrbitSet::motor`].
    pub fn mean_value(&self) -> MeanOrbitMotor {
        MeanOrbitMotor::from_chambers(&self.motor)
    }
}

/// A loaded, checked model in SI units.
#[derive(Debug, Clone)]
pub struct Model {
    /// The model file.
    pub path: PathBuf,
    /// Free text.
    pub description: String,
    /// Oil.
    pub fluid: Fluid,
    /// Orifice law.
    pub orifice: Orifice,
    /// Rotary valve table (passages resolved later against the circuit).
    pub valve_table: ValveTable,
    /// Leaf spring.
    pub spring: LeafSpring,
    /// Pin stop.
    pub pin: PinStop,
    /// Friction between spool and sleeve (relative motion).
    pub spool_sleeve_friction: Friction,
    /// Wheel + column + spool inertia.
    pub column: RotaryInertia,
    /// Column/spool friction against the housing.
    pub column_friction: Friction,
    /// Sleeve + cardan + gear inertia.
    pub sleeve: RotaryInertia,
    /// Sleeve friction against the housing.
    pub sleeve_friction: Friction,
    /// Cardan.
    pub cardan: Cardan,
    /// Orbit sets on the one shaft.
    pub orbits: Vec<OrbitSet>,
    /// Shift valve.
    pub shift_valve: ShiftValve,
    /// Node volumes, indexed like [`NODES`].
    pub volumes: Vec<HydraulicVolume>,
    /// Anti-cavitation check valves (T→L, T→R, T→P).
    pub check_valve: PressureValve,
    /// Supply.
    pub supply: Supply,
    /// Driver PID.
    pub driver: SteeringWheelActuator,
    /// Tank.
    pub tank: Tank,
    /// Switched-on candidate effects (none by default; see [`crate::effects`]).
    pub effects: crate::effects::Effects,
    /// Warnings met while loading (e.g. tables without metadata).
    pub warnings: Vec<String>,
}

/// Friction parameters in SI.
pub fn friction_si(f: &RawFriction, file: &Path, key: &str) -> Result<Friction, SimError> {
    let k = |s: &str| format!("{key}.{s}");
    let breakaway = si_in(&f.breakaway, Kind::Torque, file, &k("breakaway"), 0.0, 50.0)?;
    let coulomb = si_in(&f.coulomb, Kind::Torque, file, &k("coulomb"), 0.0, 50.0)?;
    if breakaway < coulomb {
        return Err(SimError::value(
            file,
            &k("breakaway"),
            "breakaway torque must be at least the Coulomb torque",
        ));
    }
    Ok(Friction {
        breakaway,
        coulomb,
        viscous: si_in(
            &f.viscous,
            Kind::RotationalDamping,
            file,
            &k("viscous"),
            0.0,
            100.0,
        )?,
        stribeck_speed: si_in(
            &f.stribeck_speed,
            Kind::AngularSpeed,
            file,
            &k("stribeck_speed"),
            1e-6,
            100.0,
        )?,
        coulomb_speed: si_in(
            &f.coulomb_speed,
            Kind::AngularSpeed,
            file,
            &k("coulomb_speed"),
            1e-6,
            100.0,
        )?,
    })
}

fn table_path(model: &Path, rel: &str) -> PathBuf {
    model.parent().unwrap_or(Path::new(".")).join(rel)
}

/// The table `rel` of model file `model` under `key`, which must exist: a model copied to
/// another folder keeps paths that resolve from its new place, so the error names the model
/// file, the key, the path as written and where it led.
fn existing_table(model: &Path, key: &str, rel: &str) -> Result<PathBuf, SimError> {
    let p = table_path(model, rel);
    if p.is_file() {
        return Ok(p);
    }
    Err(SimError::value(
        model,
        key,
        format!(
            "\"{rel}\" resolves to {}, which is not a file: a path in a model file is relative to the model file's folder; fix the path (or keep the edited copy beside the file it came from), or generate the table with `flowareas` (README)",
            std::path::absolute(&p).unwrap_or(p.clone()).display()
        ),
    ))
}

impl Model {
    /// Whether a rig relief cracking at `relief` (Pa) can open on this model: P is capped at
    /// the supply's max_pressure, so L and R never reach a relief at or above it, and the run
    /// would be of the supply's pressure under the relief's name. Err: why not, for a message
    /// that says where the relief came from and what to change.
    pub fn check_rig_relief(&self, relief: f64) -> Result<(), String> {
        let p_max = self.supply.relief.cracking;
        if relief < p_max {
            return Ok(());
        }
        Err(format!(
            "{} bar is not below the supply's max_pressure ({} bar in {}): the rig relief would \
             never open",
            relief / 1e5,
            p_max / 1e5,
            self.path.display()
        ))
    }

    /// Load a model file: units, bounds, tables and their staleness.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawModel = read_toml(path)?;
        let f = path;
        let mut warnings = Vec::new();
        let mut checked = |p: &Path| -> Result<(), SimError> {
            match check_table(p)? {
                Freshness::Unchecked(w) => warnings.push(w),
                Freshness::Fresh { .. } => {}
            }
            Ok(())
        };
        let fluid = Fluid {
            density: si_in(
                &raw.oil.density,
                Kind::Density,
                f,
                "oil.density",
                700.0,
                1100.0,
            )?,
            viscosity: si_in(
                &raw.oil.viscosity,
                Kind::KinematicViscosity,
                f,
                "oil.viscosity",
                1e-6,
                1e-3,
            )?,
            bulk_modulus: si_in(
                &raw.oil.bulk_modulus,
                Kind::Pressure,
                f,
                "oil.bulk_modulus",
                1e8,
                5e9,
            )?,
            air_fraction: si_in(
                &raw.oil.air_fraction,
                Kind::Ratio,
                f,
                "oil.air_fraction",
                0.0,
                0.1,
            )?,
            polytropic: si_in(
                &raw.oil.polytropic,
                Kind::Ratio,
                f,
                "oil.polytropic",
                1.0,
                1.4,
            )?,
        };
        let orifice = Orifice {
            cq_max: si_in(
                &raw.orifice.cq_max,
                Kind::Ratio,
                f,
                "orifice.cq_max",
                0.01,
                1.0,
            )?,
            lambda_crit: si_in(
                &raw.orifice.lambda_crit,
                Kind::Ratio,
                f,
                "orifice.lambda_crit",
                1.0,
                1e5,
            )?,
        };
        let vt_path = existing_table(f, "valve.table", &raw.valve.table)?;
        checked(&vt_path)?;
        let valve_table = ValveTable::read(&vt_path)?;
        let spring_path = existing_table(f, "valve.spring", &raw.valve.spring)?;
        let spring = LeafSpring::read(&spring_path)?;
        let pin = PinStop {
            max_angle: si_in(
                &raw.valve.pin_stop,
                Kind::Angle,
                f,
                "valve.pin_stop",
                1e-3,
                30f64.to_radians(),
            )?,
            stiffness: si_in(
                &raw.valve.pin_stiffness,
                Kind::RotationalStiffness,
                f,
                "valve.pin_stiffness",
                1.0,
                1e6,
            )?,
            damping: si_in(
                &raw.valve.pin_damping,
                Kind::RotationalDamping,
                f,
                "valve.pin_damping",
                0.0,
                1e3,
            )?,
            width: 0.02f64.to_radians(),
        };
        // beyond its rows the table holds its end values, which would stand for the areas
        // everywhere the valve can go past them: the pin stop bounds the relative angle
        let (lo, hi) = valve_table.range();
        let slack = 0.01f64.to_radians();
        if lo > -pin.max_angle + slack || hi < pin.max_angle - slack {
            return Err(SimError::Table {
                path: vt_path.clone(),
                message: format!(
                    "covers {:.2}…{:.2}° but the valve turns to ±{:.2}° (valve.pin_stop in {}): regenerate it with `flowareas mesh … --range {:.0}` or more",
                    lo.to_degrees(),
                    hi.to_degrees(),
                    pin.max_angle.to_degrees(),
                    f.display(),
                    pin.max_angle.to_degrees().ceil()
                ),
            });
        }
        let spool_sleeve_friction = friction_si(&raw.valve.friction, f, "valve.friction")?;
        let column = RotaryInertia {
            inertia: si_in(
                &raw.column.inertia,
                Kind::Inertia,
                f,
                "column.inertia",
                1e-6,
                10.0,
            )?,
        };
        let column_friction = friction_si(&raw.column.friction, f, "column.friction")?;
        let sleeve = RotaryInertia {
            inertia: si_in(
                &raw.sleeve.inertia,
                Kind::Inertia,
                f,
                "sleeve.inertia",
                1e-7,
                1.0,
            )?,
        };
        let sleeve_friction = friction_si(&raw.sleeve.friction, f, "sleeve.friction")?;
        let cardan = Cardan {
            angle: si_in(
                &raw.cardan.angle,
                Kind::Angle,
                f,
                "cardan.angle",
                0.0,
                20f64.to_radians(),
            )?,
        };
        if raw.orbit.is_empty() {
            return Err(SimError::value(
                f,
                "orbit",
                "at least one orbit set is needed ([orbit.<name>])",
            ));
        }
        let mut orbits = Vec::new();
        for (name, o) in &raw.orbit {
            let p = existing_table(f, &format!("orbit.{name}.table"), &o.table)?;
            checked(&p)?;
            let table = OrbitTable::read(&p)?;
            let model = match &o.model {
                None => OrbitModel::Chambers,
                Some(text) => OrbitModel::parse(text)
                    .map_err(|m| SimError::value(f, &format!("orbit.{name}.model"), m))?,
            };
            orbits.push(OrbitSet {
                name: name.clone(),
                motor: OrbitMotor {
                    table,
                    leakage: si_in(
                        &o.leakage,
                        Kind::FlowGain,
                        f,
                        &format!("orbit.{name}.leakage"),
                        0.0,
                        1e-9,
                    )?,
                },
                behind_shift_valve: o.behind_shift_valve,
                model,
            });
        }
        let sv = &raw.shift_valve;
        let shift_valve = ShiftValve {
            setting: si_in(
                &sv.setting,
                Kind::Pressure,
                f,
                "shift_valve.setting",
                0.0,
                50e5,
            )?,
            width: si_in(&sv.width, Kind::Pressure, f, "shift_valve.width", 1e3, 20e5)?,
            area: si_in(&sv.area, Kind::Area, f, "shift_valve.area", 1e-8, 1e-3)?,
            dh: si_in(
                &sv.hydraulic_diameter,
                Kind::Length,
                f,
                "shift_valve.hydraulic_diameter",
                1e-5,
                0.05,
            )?,
        };
        for key in raw.volumes.keys() {
            if !NODES.contains(&key.as_str()) {
                return Err(SimError::value(
                    f,
                    &format!("volumes.{key}"),
                    format!("unknown node; nodes are {}", NODES.join(", ")),
                ));
            }
        }
        let mut volumes = Vec::new();
        for n in NODES {
            let v = raw.volumes.get(n).ok_or_else(|| {
                SimError::value(
                    f,
                    &format!("volumes.{n}"),
                    "missing: every node needs a volume",
                )
            })?;
            let volume = v
                .volume
                .si(Kind::Volume, f, &format!("volumes.{n}.volume"))?;
            if volume <= 0.0 {
                return Err(SimError::value(
                    f,
                    &format!("volumes.{n}.volume"),
                    "a volume must be positive",
                ));
            }
            let volume = si_in(
                &v.volume,
                Kind::Volume,
                f,
                &format!("volumes.{n}.volume"),
                1e-9,
                0.1,
            )?;
            let wall = match &v.wall_modulus {
                Quantity::Text(t) if t.trim() == "rigid" => f64::INFINITY,
                q => si_in(
                    q,
                    Kind::Pressure,
                    f,
                    &format!("volumes.{n}.wall_modulus"),
                    1e7,
                    1e12,
                )?,
            };
            volumes.push(HydraulicVolume {
                volume,
                wall_modulus: wall,
            });
        }
        let cv = &raw.check_valves;
        let check_valve = PressureValve {
            cracking: si_in(
                &cv.cracking,
                Kind::Pressure,
                f,
                "check_valves.cracking",
                0.0,
                10e5,
            )?,
            gain: si_in(
                &cv.gain,
                Kind::FlowGain,
                f,
                "check_valves.gain",
                1e-12,
                1e-6,
            )?,
            width: si_in(
                &cv.width,
                Kind::Pressure,
                f,
                "check_valves.width",
                10.0,
                5e5,
            )?,
        };
        let s = &raw.supply;
        let gain = si_in(&s.gain, Kind::FlowGain, f, "supply.gain", 1e-12, 1e-6)?;
        let supply = Supply {
            flow: si_in(&s.flow, Kind::Flow, f, "supply.flow", 1e-7, 1e-2)?,
            bypass: PressureValve {
                cracking: si_in(&s.margin, Kind::Pressure, f, "supply.margin", 1e5, 100e5)?,
                gain,
                width: 0.2e5,
            },
            relief: PressureValve {
                cracking: si_in(
                    &s.max_pressure,
                    Kind::Pressure,
                    f,
                    "supply.max_pressure",
                    10e5,
                    500e5,
                )?,
                gain,
                width: 0.2e5,
            },
        };
        // the relief would cap P below stand-by: the bypass never governs and the closed
        // centre sits at max_pressure instead of the margin
        if supply.relief.cracking <= supply.bypass.cracking {
            return Err(SimError::value(
                f,
                "supply.max_pressure",
                format!(
                    "{} bar is not above supply.margin ({} bar), the stand-by pressure: raise \
                     max_pressure or lower margin",
                    supply.relief.cracking / 1e5,
                    supply.bypass.cracking / 1e5
                ),
            ));
        }
        let driver = SteeringWheelActuator {
            kp: si_in(
                &raw.driver.kp,
                Kind::RotationalStiffness,
                f,
                "driver.kp",
                1e-3,
                1e6,
            )?,
            ki: si_in(&raw.driver.ki, Kind::IntegralGain, f, "driver.ki", 0.0, 1e8)?,
            kd: si_in(
                &raw.driver.kd,
                Kind::RotationalDamping,
                f,
                "driver.kd",
                0.0,
                1e4,
            )?,
        };
        let tank = Tank {
            pressure: si_in(
                &raw.tank.pressure,
                Kind::Pressure,
                f,
                "tank.pressure",
                0.0,
                10e5,
            )?,
        };
        let effects = match &raw.effects {
            Some(t) => crate::effects::parse_effects(t, f)?,
            None => crate::effects::Effects::default(),
        };
        Ok(Model {
            path: path.to_path_buf(),
            description: raw.description.unwrap_or_default(),
            fluid,
            orifice,
            valve_table,
            spring,
            pin,
            spool_sleeve_friction,
            column,
            column_friction,
            sleeve,
            sleeve_friction,
            cardan,
            orbits,
            shift_valve,
            volumes,
            check_valve,
            supply,
            driver,
            tank,
            effects,
            warnings,
        })
    }

    /// Model every orbit set the same way (e.g. [`OrbitModel::MeanValue`] for a fast
    /// manoeuvre); before [`crate::system::System::new`].
    pub fn set_orbit_model(&mut self, model: OrbitModel) {
        for o in &mut self.orbits {
            o.model = model;
        }
    }

    /// Total orbit displacement per revolution (m³), from the tables.
    pub fn displacement(&self) -> f64 {
        self.orbits
            .iter()
            .map(|o| o.motor.table.displacement())
            .sum()
    }
}

//! The tractor's model file (`sim/models/tractor.toml`): `base = "<steering-unit model>"`
//! (loaded by [`crate::model::Model::load`], unchanged) plus the sections the tractor adds:
//! `[pump]`, `[priority_valve]`, `[cylinders]`, `[linkage]`, `[vehicle]`,
//! `[kingpin_friction]`. Every value carries its unit; unknown keys are errors with line and
//! column; values are bounds-checked with errors naming the file and the key. A key left out
//! takes the default written beside it below (physics.md section 2 ranges; the choice is
//! stated), parsed by the same code as a value from the file.
//!
//! The base is a separate file rather than copied sections because `Model::load` denies
//! unknown sections: the steering unit stays one file that the rig and the tractor share, and
//! the tractor file holds only what the tractor adds.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::components::friction::Friction;
use crate::components::hydraulic_volume::HydraulicVolume;
use crate::error::SimError;
use crate::model::{Model, read_toml};
use crate::units::{Kind, Quantity, si_in};
use crate::vehicle::ackermann::AckermannLinkage;
use crate::vehicle::cylinder::Cylinder;
use crate::vehicle::end_stop::EndStop;
use crate::vehicle::load::{SupplyLines, TractorLoad};
use crate::vehicle::ls_pump::LoadSensingPump;
use crate::vehicle::priority_valve::PriorityValve;
use crate::vehicle::single_track::SingleTrack;

type Q = Option<Quantity>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTractor {
    base: String,
    description: Option<String>,
    pump: RawPump,
    priority_valve: RawPriority,
    cylinders: RawCylinders,
    linkage: RawLinkage,
    vehicle: RawVehicle,
    kingpin_friction: RawFriction,
    line_relief: Option<RawLineRelief>,
}

/// Cylinder-line relief (shock) valves L→T and R→T; the section absent: none.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLineRelief {
    cracking: Q,
    gain: Q,
    width: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPump {
    max_displacement: Q,
    drive_ratio: Q,
    margin: Q,
    band: Q,
    cutoff: Q,
    time_constant: Q,
    leakage: Q,
    line_volume: Q,
    line_wall_modulus: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPriority {
    spring: Q,
    band: Q,
    max_area: Q,
    edge_hydraulic_diameter: Q,
    pilot_area: Q,
    time_constant: Q,
    excess_user_area: Q,
    ls_line_volume: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCylinders {
    bore: Q,
    rod: Q,
    stroke: Q,
    dead_volume: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLinkage {
    kingpin_spacing: Q,
    arm_length: Q,
    ackermann_angle: Q,
    cylinder_arm: Q,
    cylinder_length_mid: Q,
    cylinder_length_min: Q,
    knuckle_inertia: Q,
    max_wheel_angle: Q,
    stop_stiffness: Q,
    stop_damping: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVehicle {
    mass: Q,
    yaw_inertia: Q,
    wheelbase: Q,
    front_share: Q,
    front_cornering_stiffness: Q,
    rear_cornering_stiffness: Q,
    pneumatic_trail: Q,
    caster: Q,
    dynamic_radius: Q,
    kingpin_inclination: Q,
    scrub_offset: Q,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFriction {
    breakaway: Q,
    coulomb: Q,
    viscous: Q,
    stribeck_speed: Q,
    coulomb_speed: Q,
}

/// The tractor's sections in SI, and the steering-unit model they sit on.
#[derive(Debug, Clone, PartialEq)]
pub struct TractorConfig {
    /// The tractor file.
    pub path: PathBuf,
    /// The steering-unit model file (`base`), resolved against the tractor file's folder.
    pub base: PathBuf,
    /// Free text.
    pub description: String,
    /// The load, with the orifice law and oil still to be taken from the base model.
    pub load: TractorLoad,
}

/// Lock angles and volumes of a linkage with its cylinders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockReport {
    /// Left wheel angle at the right lock (right wheel on its stop at −δ_max) (rad).
    pub q_right_lock: f64,
    /// Left wheel angle at the left lock (= δ_max) (rad).
    pub q_left_lock: f64,
    /// Right (outer) wheel angle at the left lock (rad).
    pub outer_at_left_lock: f64,
    /// Cylinder positions at the right and left locks (m): [[x₁, x₂] right, [x₁, x₂] left].
    pub positions: [[f64; 2]; 2],
    /// Oil into L from right lock to left lock (m³).
    pub volume_l: f64,
    /// Oil out of R over the same travel (m³).
    pub volume_r: f64,
}

impl LockReport {
    /// Steering-wheel turns lock to lock at orbit displacement `displacement` (m³/rev), for
    /// the L line (steering left from the right lock).
    pub fn turns(&self, displacement: f64) -> f64 {
        self.volume_l / displacement
    }
}

struct Reader<'a> {
    file: &'a Path,
}

impl Reader<'_> {
    fn std(
        &self,
        q: &Q,
        default: &str,
        kind: Kind,
        key: &str,
        lo: f64,
        hi: f64,
    ) -> Result<f64, SimError> {
        let d = Quantity::Text(default.to_string());
        si_in(q.as_ref().unwrap_or(&d), kind, self.file, key, lo, hi)
    }
}

impl TractorConfig {
    /// Load and check a tractor file (not its base: see [`TractorConfig::tractor_load`]).
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let raw: RawTractor = read_toml(path)?;
        let r = Reader { file: path };
        let base = path.parent().unwrap_or(Path::new(".")).join(&raw.base);
        let p = &raw.pump;
        let pump = LoadSensingPump {
            // 45 cm³/rev: a tractor's steering/auxiliary LS pump (estimate).
            max_displacement: r.std(
                &p.max_displacement,
                "45 cm³/rev",
                Kind::Displacement,
                "pump.max_displacement",
                1e-7,
                1e-4,
            )?,
            drive_ratio: r.std(
                &p.drive_ratio,
                "1",
                Kind::Ratio,
                "pump.drive_ratio",
                0.1,
                5.0,
            )?,
            // physics.md: margin 15–30 bar, cut-off 175–210 bar.
            margin: r.std(
                &p.margin,
                "20 bar",
                Kind::Pressure,
                "pump.margin",
                5e5,
                40e5,
            )?,
            band: r.std(&p.band, "2 bar", Kind::Pressure, "pump.band", 0.1e5, 20e5)?,
            cutoff: r.std(
                &p.cutoff,
                "190 bar",
                Kind::Pressure,
                "pump.cutoff",
                50e5,
                350e5,
            )?,
            time_constant: r.std(
                &p.time_constant,
                "30 ms",
                Kind::Time,
                "pump.time_constant",
                1e-4,
                1.0,
            )?,
            // Off by default (ls_pump.rs says why); ≈ 0.015 L/min/bar for a real pump; at most
            // 60 L/min/bar, which catches a unit slip.
            leakage: r.std(
                &p.leakage,
                "0 L/min/bar",
                Kind::FlowGain,
                "pump.leakage",
                0.0,
                1e-11,
            )?,
        };
        let pump_line = HydraulicVolume {
            volume: r.std(
                &p.line_volume,
                "100 cm³",
                Kind::Volume,
                "pump.line_volume",
                1e-6,
                0.01,
            )?,
            wall_modulus: r.std(
                &p.line_wall_modulus,
                "0.7 GPa",
                Kind::Pressure,
                "pump.line_wall_modulus",
                1e7,
                1e12,
            )?,
        };
        let v = &raw.priority_valve;
        let priority = PriorityValve {
            // physics.md: spring 4–10 bar, typically 7.
            spring: r.std(
                &v.spring,
                "7 bar",
                Kind::Pressure,
                "priority_valve.spring",
                1e5,
                20e5,
            )?,
            band: r.std(
                &v.band,
                "1 bar",
                Kind::Pressure,
                "priority_valve.band",
                0.05e5,
                10e5,
            )?,
            max_area: r.std(
                &v.max_area,
                "40 mm²",
                Kind::Area,
                "priority_valve.max_area",
                1e-6,
                1e-3,
            )?,
            pilot_area: r.std(
                &v.pilot_area,
                "0 mm²",
                Kind::Area,
                "priority_valve.pilot_area",
                0.0,
                1e-5,
            )?,
            time_constant: r.std(
                &v.time_constant,
                "5 ms",
                Kind::Time,
                "priority_valve.time_constant",
                1e-4,
                0.5,
            )?,
        };
        let lines = SupplyLines {
            pump_line,
            edge_dh: r.std(
                &v.edge_hydraulic_diameter,
                "2 mm",
                Kind::Length,
                "priority_valve.edge_hydraulic_diameter",
                1e-4,
                0.02,
            )?,
            excess_user_area: r.std(
                &v.excess_user_area,
                "0 mm²",
                Kind::Area,
                "priority_valve.excess_user_area",
                0.0,
                1e-3,
            )?,
            ls_line_volume: r.std(
                &v.ls_line_volume,
                "10 cm³",
                Kind::Volume,
                "priority_valve.ls_line_volume",
                0.0,
                1e-3,
            )?,
        };
        let cy = &raw.cylinders;
        // physics.md estimate: bore 56, rod 28, stroke 250 mm.
        let bore = r.std(
            &cy.bore,
            "56 mm",
            Kind::Length,
            "cylinders.bore",
            0.02,
            0.15,
        )?;
        let rod = r.std(&cy.rod, "28 mm", Kind::Length, "cylinders.rod", 0.005, 0.14)?;
        if rod >= bore {
            return Err(SimError::value(
                path,
                "cylinders.rod",
                format!("rod {rod} m must be thinner than the bore {bore} m"),
            ));
        }
        let cylinder = Cylinder {
            bore,
            rod,
            stroke: r.std(
                &cy.stroke,
                "250 mm",
                Kind::Length,
                "cylinders.stroke",
                0.02,
                1.0,
            )?,
            dead_volume: r.std(
                &cy.dead_volume,
                "20 cm³",
                Kind::Volume,
                "cylinders.dead_volume",
                1e-7,
                1e-3,
            )?,
        };
        let ve = &raw.vehicle;
        // physics.md: 7.5–9.8 t, L 2.7–2.95 m, front share 38–45 %, I_z ≈ 15 000 kg·m².
        let wheelbase = r.std(
            &ve.wheelbase,
            "2.8 m",
            Kind::Length,
            "vehicle.wheelbase",
            1.0,
            6.0,
        )?;
        let share = r.std(
            &ve.front_share,
            "42 %",
            Kind::Ratio,
            "vehicle.front_share",
            0.2,
            0.8,
        )?;
        let caster = r.std(
            &ve.caster,
            "6 deg",
            Kind::Angle,
            "vehicle.caster",
            0.0,
            20f64.to_radians(),
        )?;
        let radius = r.std(
            &ve.dynamic_radius,
            "0.8 m",
            Kind::Length,
            "vehicle.dynamic_radius",
            0.2,
            1.5,
        )?;
        let vehicle = SingleTrack {
            mass: r.std(&ve.mass, "8500 kg", Kind::Mass, "vehicle.mass", 500.0, 50e3)?,
            yaw_inertia: r.std(
                &ve.yaw_inertia,
                "15000 kg·m²",
                Kind::Inertia,
                "vehicle.yaw_inertia",
                100.0,
                1e6,
            )?,
            lf: wheelbase * (1.0 - share),
            lr: wheelbase * share,
            // physics.md: 80–160 kN/rad per front tyre; the axle has two.
            cf: 2.0
                * r.std(
                    &ve.front_cornering_stiffness,
                    "120 kN/rad",
                    Kind::CorneringStiffness,
                    "vehicle.front_cornering_stiffness",
                    1e3,
                    1e7,
                )?,
            cr: 2.0
                * r.std(
                    &ve.rear_cornering_stiffness,
                    "160 kN/rad",
                    Kind::CorneringStiffness,
                    "vehicle.rear_cornering_stiffness",
                    1e3,
                    1e7,
                )?,
            pneumatic_trail: r.std(
                &ve.pneumatic_trail,
                "60 mm",
                Kind::Length,
                "vehicle.pneumatic_trail",
                0.0,
                0.3,
            )?,
            caster_trail: radius * caster.tan(),
            kingpin_inclination: r.std(
                &ve.kingpin_inclination,
                "7 deg",
                Kind::Angle,
                "vehicle.kingpin_inclination",
                0.0,
                20f64.to_radians(),
            )?,
            scrub_offset: r.std(
                &ve.scrub_offset,
                "100 mm",
                Kind::Length,
                "vehicle.scrub_offset",
                0.0,
                0.5,
            )?,
        };
        let li = &raw.linkage;
        let spacing = r.std(
            &li.kingpin_spacing,
            "1.8 m",
            Kind::Length,
            "linkage.kingpin_spacing",
            0.5,
            3.0,
        )?;
        let ackermann_default = format!("{} rad", (0.5 * spacing / wheelbase).atan());
        let linkage = AckermannLinkage {
            kingpin_spacing: spacing,
            arm_length: r.std(
                &li.arm_length,
                "200 mm",
                Kind::Length,
                "linkage.arm_length",
                0.05,
                0.6,
            )?,
            // Default: the arms' lines meet at the rear axle's centre (classic Ackermann).
            ackermann_angle: r.std(
                &li.ackermann_angle,
                &ackermann_default,
                Kind::Angle,
                "linkage.ackermann_angle",
                0.0,
                45f64.to_radians(),
            )?,
            cylinder_arm: r.std(
                &li.cylinder_arm,
                "190 mm",
                Kind::Length,
                "linkage.cylinder_arm",
                0.03,
                0.6,
            )?,
            cylinder_length_mid: r.std(
                &li.cylinder_length_mid,
                "500 mm",
                Kind::Length,
                "linkage.cylinder_length_mid",
                0.1,
                2.0,
            )?,
            cylinder_length_min: r.std(
                &li.cylinder_length_min,
                "375 mm",
                Kind::Length,
                "linkage.cylinder_length_min",
                0.05,
                2.0,
            )?,
            knuckle_inertia: r.std(
                &li.knuckle_inertia,
                "40 kg·m²",
                Kind::Inertia,
                "linkage.knuckle_inertia",
                0.1,
                1e3,
            )?,
        };
        let end_stop = EndStop {
            max_angle: r.std(
                &li.max_wheel_angle,
                "55 deg",
                Kind::Angle,
                "linkage.max_wheel_angle",
                20f64.to_radians(),
                70f64.to_radians(),
            )?,
            stiffness: r.std(
                &li.stop_stiffness,
                "1e6 N·m/rad",
                Kind::RotationalStiffness,
                "linkage.stop_stiffness",
                1e3,
                1e9,
            )?,
            damping: r.std(
                &li.stop_damping,
                "1e4 N·m·s/rad",
                Kind::RotationalDamping,
                "linkage.stop_damping",
                0.0,
                1e7,
            )?,
            width: 0.1f64.to_radians(),
        };
        let kf = &raw.kingpin_friction;
        // physics.md estimate: 50–300 N·m per side; Coulomb 120, breakaway 150 N·m.
        let breakaway = r.std(
            &kf.breakaway,
            "150 N·m",
            Kind::Torque,
            "kingpin_friction.breakaway",
            0.0,
            5e3,
        )?;
        let coulomb = r.std(
            &kf.coulomb,
            "120 N·m",
            Kind::Torque,
            "kingpin_friction.coulomb",
            0.0,
            5e3,
        )?;
        if breakaway < coulomb {
            return Err(SimError::value(
                path,
                "kingpin_friction.breakaway",
                "breakaway torque must be at least the Coulomb torque",
            ));
        }
        let kingpin_friction = Friction {
            breakaway,
            coulomb,
            viscous: r.std(
                &kf.viscous,
                "50 N·m·s/rad",
                Kind::RotationalDamping,
                "kingpin_friction.viscous",
                0.0,
                1e5,
            )?,
            stribeck_speed: r.std(
                &kf.stribeck_speed,
                "0.05 rad/s",
                Kind::AngularSpeed,
                "kingpin_friction.stribeck_speed",
                1e-4,
                10.0,
            )?,
            coulomb_speed: r.std(
                &kf.coulomb_speed,
                "0.005 rad/s",
                Kind::AngularSpeed,
                "kingpin_friction.coulomb_speed",
                1e-5,
                10.0,
            )?,
        };
        // Shock valves: cracking default 230 bar, 40 bar above the pump's default cut-off so
        // that steering against the cut-off never opens them; gain 4 L/min/bar (the rig's
        // relief: 20 L/min at 5 bar override); smoothing 0.2 bar.
        let line_relief = match &raw.line_relief {
            None => None,
            Some(lr) => Some(crate::components::pressure_valve::PressureValve {
                cracking: r.std(
                    &lr.cracking,
                    "230 bar",
                    Kind::Pressure,
                    "line_relief.cracking",
                    10e5,
                    500e5,
                )?,
                gain: r.std(
                    &lr.gain,
                    "4 L/min/bar",
                    Kind::FlowGain,
                    "line_relief.gain",
                    1e-12,
                    1e-6,
                )?,
                width: r.std(
                    &lr.width,
                    "0.2 bar",
                    Kind::Pressure,
                    "line_relief.width",
                    1e2,
                    10e5,
                )?,
            }),
        };
        let load = TractorLoad {
            line_relief,
            cylinder,
            linkage,
            vehicle,
            kingpin_friction,
            end_stop,
            pump,
            priority,
            lines,
            // Placeholders until the base model is joined (tractor_load): the load is not
            // usable before that, and TractorConfig does not hand it out alone.
            orifice: crate::components::orifice::Orifice {
                cq_max: 0.7,
                lambda_crit: 1000.0,
            },
            fluid: crate::components::hydraulic_volume::Fluid {
                density: 870.0,
                viscosity: 32e-6,
                bulk_modulus: 1.6e9,
                air_fraction: 0.0,
                polytropic: 1.4,
            },
        };
        let config = TractorConfig {
            path: path.to_path_buf(),
            base,
            description: raw.description.unwrap_or_default(),
            load,
        };
        config.lock_report()?;
        Ok(config)
    }

    /// The load with the orifice law and oil of the steering-unit model `model` (the base).
    pub fn tractor_load(&self, model: &Model) -> TractorLoad {
        TractorLoad {
            orifice: model.orifice,
            fluid: model.fluid,
            ..self.load.clone()
        }
    }

    /// Locks of the linkage and the oil volumes between them; an error (naming the
    /// `[linkage]` section) if the loop cannot close over the travel (toggle), or a cylinder
    /// would leave its stroke.
    pub fn lock_report(&self) -> Result<LockReport, SimError> {
        let l = &self.load.linkage;
        let stop = self.load.end_stop.max_angle;
        let err = |m: String| SimError::value(&self.path, "linkage", m);
        // The loop closes while the right wheel's solution has a finite, positive ratio; walk
        // the travel in 0.1° steps and look for the toggle (ratio blowing up or vanishing).
        let ok = |q: f64| {
            let s = l.state(q);
            s.ratio_right.is_finite() && s.ratio_right > 0.2 && s.ratio_right < 5.0
        };
        // Right lock: walk q down from 0 in 0.1° steps until δ_R(q) reaches −δ_max (toggle
        // before that is an error), then bisect on the last step.
        let step = 0.1f64.to_radians();
        let mut a = 0.0;
        loop {
            let next = a - step;
            if !ok(next) {
                return Err(err(format!(
                    "the tie-rod loop reaches its toggle position near a left-wheel angle of {:.1}°, before the right wheel reaches its {:.1}° stop: lengthen the arms, change the Ackermann angle or reduce linkage.max_wheel_angle",
                    next.to_degrees(),
                    stop.to_degrees()
                )));
            }
            if l.right_angle(next) <= -stop {
                break;
            }
            if next < -2.0 * stop {
                return Err(err(
                    "the right wheel does not reach its stop: check the geometry".into(),
                ));
            }
            a = next;
        }
        let (mut hi, mut lo) = (a, a - step);
        for _ in 0..60 {
            let m = 0.5 * (hi + lo);
            if l.right_angle(m) > -stop {
                hi = m
            } else {
                lo = m
            }
        }
        let q_right_lock = 0.5 * (hi + lo);
        let q_left_lock = stop;
        let n = ((q_left_lock - q_right_lock).to_degrees() * 10.0).ceil() as usize;
        for i in 0..=n {
            let q = q_right_lock + (q_left_lock - q_right_lock) * i as f64 / n as f64;
            if !ok(q) {
                return Err(err(format!(
                    "the tie-rod loop reaches its toggle position near a left-wheel angle of {:.1}°, inside the travel to the {:.1}° stop: lengthen the arms, change the Ackermann angle or reduce linkage.max_wheel_angle",
                    q.to_degrees(),
                    stop.to_degrees()
                )));
            }
            let s = l.state(q);
            for (k, x) in s.cylinder_position.iter().enumerate() {
                let st = self.load.cylinder.stroke;
                if *x < 0.0 || *x > st {
                    return Err(err(format!(
                        "cylinder {} would be at {:.1} mm of its {:.0} mm stroke at a left-wheel angle of {:.1}°: adjust cylinder_length_min / cylinder_length_mid / cylinder_arm",
                        k + 1,
                        x * 1e3,
                        st * 1e3,
                        q.to_degrees()
                    )));
                }
            }
        }
        let (sr, sl) = (l.state(q_right_lock), l.state(q_left_lock));
        let (vl0, vr0) = self.load.chamber_volumes(q_right_lock);
        let (vl1, vr1) = self.load.chamber_volumes(q_left_lock);
        Ok(LockReport {
            q_right_lock,
            q_left_lock,
            outer_at_left_lock: sl.delta_right,
            positions: [sr.cylinder_position, sl.cylinder_position],
            volume_l: vl1 - vl0,
            volume_r: vr0 - vr1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sim/models/tractor.toml")
    }

    #[test]
    fn tractor_file_loads_to_the_test_tractor_and_its_locks_by_hand() {
        let c = TractorConfig::load(&shipped()).unwrap_or_else(|e| panic!("{e}"));
        let mut expected = crate::vehicle::load::tests::tractor();
        expected.orifice = c.load.orifice;
        expected.fluid = c.load.fluid;
        // the shipped tractor is static LS; the load tests keep a 0.5 mm² pilot to exercise it
        expected.priority.pilot_area = 0.0;
        // Same numbers as the load tests use: every number of the two Debug dumps agrees to
        // 1e-5 relative (the Ackermann angle is written to 0.001° in the file).
        let nums = |s: String| -> Vec<f64> {
            s.split(|ch: char| !(ch.is_ascii_digit() || ch == '.' || ch == '-' || ch == 'e'))
                .filter_map(|w| w.parse::<f64>().ok())
                .collect()
        };
        let (got, want) = (nums(format!("{:?}", c.load)), nums(format!("{expected:?}")));
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() <= 1e-5 * w.abs().max(1e-30), "{g} {w}");
        }
        assert!(c.base.ends_with("baseline.toml"));
        let r = c.lock_report().unwrap();
        eprintln!(
            "locks: q {:.2}..{:.2} deg, outer at left lock {:.2} deg, positions {:?} mm, V_L {:.1} cm³, V_R {:.1} cm³, turns {:.3}",
            r.q_right_lock.to_degrees(),
            r.q_left_lock.to_degrees(),
            r.outer_at_left_lock.to_degrees(),
            r.positions
                .map(|p| p.map(|x| (x * 1e3 * 10.0).round() / 10.0)),
            r.volume_l * 1e6,
            r.volume_r * 1e6,
            r.turns(245e-6)
        );
        // Symmetric linkage: at the right lock the left (outer) wheel is at minus the outer
        // angle of the left lock.
        assert!(
            (r.q_right_lock + r.outer_at_left_lock).abs() < 1e-6,
            "{r:?}"
        );
        // The design target: 3–5 steering-wheel turns at 245 cm³/rev.
        let turns = r.turns(245e-6);
        assert!((3.0..=5.0).contains(&turns), "{turns}");
        // Volume by the cylinder positions: ΔV_L = A_h Δx₂ − A_r Δx₁ (oil into L).
        let cy = c.load.cylinder;
        let dv = cy.head_area() * (r.positions[1][1] - r.positions[0][1])
            - cy.rod_area() * (r.positions[1][0] - r.positions[0][0]);
        assert!((dv - r.volume_l).abs() < 1e-12);
        // The differential areas: the rod sides are smaller, so V_L ≠ V_R unless the strokes
        // compensate; both lie between the all-rod and all-head swept volumes.
        let travel = (r.positions[1][1] - r.positions[0][1]).abs();
        assert!(
            r.volume_l < 2.0 * cy.head_area() * travel
                && r.volume_l > 2.0 * cy.rod_area() * 0.5 * travel
        );
    }

    #[test]
    fn base_model_loads_when_its_tables_exist() {
        let c = TractorConfig::load(&shipped()).unwrap();
        // The rig baseline needs the generated areas/ tables; skip quietly where they are not
        // generated (a fresh checkout), but when present the whole pair must load.
        let areas = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../areas/rotary_valve.csv");
        if areas.exists() {
            let m = Model::load(&c.base).unwrap_or_else(|e| panic!("{e}"));
            let load = c.tractor_load(&m);
            assert_eq!(load.fluid, m.fluid);
        }
    }

    #[test]
    fn bad_values_name_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let text = std::fs::read_to_string(shipped()).unwrap();
        for (from, to, expect) in [
            ("bore = \"56 mm\"", "bore = \"56 bar\"", "cylinders.bore"),
            ("rod = \"28 mm\"", "rod = \"60 mm\"", "cylinders.rod"),
            ("mass = \"8500 kg\"", "mass = 8500", "vehicle.mass"),
            (
                "spring = \"7 bar\"",
                "spring = \"70 bar\"",
                "priority_valve.spring",
            ),
            ("[pump]", "[pump]\nmargn = \"20 bar\"", "unknown field"),
            (
                "cylinder_length_min = \"375 mm\"",
                "cylinder_length_min = \"200 mm\"",
                "stroke",
            ),
            (
                "ackermann_angle = \"17.819 deg\"",
                "ackermann_angle = \"40 deg\"",
                "toggle",
            ),
        ] {
            assert!(text.contains(from), "{from}");
            let p = dir.path().join("bad.toml");
            std::fs::write(&p, text.replace(from, to)).unwrap();
            let e = TractorConfig::load(&p).unwrap_err().to_string();
            assert!(e.contains("bad.toml") && e.contains(expect), "{from}: {e}");
        }
    }
}

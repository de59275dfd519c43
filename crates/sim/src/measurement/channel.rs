//! Measured channels: the column names a campaign CSV may carry, each with the one unit it is
//! written in, and how the simulator produces the same quantity from its state.
//!
//! Conventions (the simulator's): angles positive anticlockwise (steering left), so turning
//! clockwise decreases `sw_angle_deg`; the steering-wheel torque is the driver's torque on the
//! wheel, signed like the angle (negative while turning clockwise); pressures are relative to
//! the model's tank pressure.

use crate::model::node_index;
use crate::system::{Diagnostics, System, idx};

/// A channel of a time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// Steering-wheel angle (deg); the input that drives the model, unless the run also has
    /// the rig motor's set point ([`Channel::SwSetpoint`]), when it is an output.
    SwAngle,
    /// The rig motor's set point for the steering-wheel angle (deg), as its controller logged
    /// it. When present it drives the model through the model's actuator
    /// ([`crate::system::ColumnDrive::Pid`], the `[driver]` gains standing for the rig
    /// motor's loop), and the measured angle is compared like any output.
    SwSetpoint,
    /// Steering-wheel (driver) torque (N·m).
    SwTorque,
    /// Pressure of a node of the unit (bar), by node name (P, LS, LG, RG, L, R).
    Pressure(Node),
    /// Spool minus sleeve angle (deg).
    ValveAngle,
    /// Supply flow into P (L/min).
    SupplyFlow,
    /// Road-wheel angle of a vehicle run (deg): the mean of the two steered wheels' angles,
    /// positive steering left.
    WheelAngle,
}

/// Nodes a pressure channel may name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Node {
    /// Supply port.
    P,
    /// Load-sensing port.
    LS,
    /// Left orbit gallery.
    LG,
    /// Right orbit gallery.
    RG,
    /// Left cylinder port.
    L,
    /// Right cylinder port.
    R,
}

const NODE_NAMES: [(Node, &str); 6] = [
    (Node::P, "P"),
    (Node::LS, "LS"),
    (Node::LG, "LG"),
    (Node::RG, "RG"),
    (Node::L, "L"),
    (Node::R, "R"),
];

/// Every accepted column name besides `time_s`, for error messages and docs.
pub fn known_columns() -> Vec<String> {
    let mut v = vec![
        "sw_angle_deg".to_string(),
        "sw_setpoint_deg".to_string(),
        "sw_torque_Nm".to_string(),
        "valve_angle_deg".to_string(),
        "q_supply_L_min".to_string(),
        "wheel_angle_deg".to_string(),
    ];
    v.extend(NODE_NAMES.iter().map(|(_, n)| format!("p_{n}_bar")));
    v
}

/// Why a column name is not accepted.
#[derive(Debug, Clone, PartialEq)]
pub enum NameError {
    /// A known quantity written in another unit (or none).
    WrongUnit {
        /// The quantity, e.g. `p_L`.
        quantity: String,
        /// The unit found (may be empty).
        found: String,
        /// The expected column name.
        expected: String,
    },
    /// Not a channel of the simulator.
    Unknown,
}

impl Channel {
    /// Column name with its unit.
    pub fn column(&self) -> String {
        match self {
            Channel::SwAngle => "sw_angle_deg".into(),
            Channel::SwSetpoint => "sw_setpoint_deg".into(),
            Channel::SwTorque => "sw_torque_Nm".into(),
            Channel::Pressure(n) => format!("p_{}_bar", node_name(*n)),
            Channel::ValveAngle => "valve_angle_deg".into(),
            Channel::SupplyFlow => "q_supply_L_min".into(),
            Channel::WheelAngle => "wheel_angle_deg".into(),
        }
    }

    /// Whether the channel's values carry the direction of steering (angles and the torque,
    /// negative while turning clockwise); pressures and the supply flow are magnitudes, the
    /// same sign both ways.
    pub fn signed_by_direction(&self) -> bool {
        match self {
            Channel::SwAngle
            | Channel::SwSetpoint
            | Channel::SwTorque
            | Channel::ValveAngle
            | Channel::WheelAngle => true,
            Channel::Pressure(_) | Channel::SupplyFlow => false,
        }
    }

    /// Unit as written in the column name, for reports.
    pub fn unit(&self) -> &'static str {
        match self {
            Channel::SwAngle | Channel::SwSetpoint | Channel::ValveAngle | Channel::WheelAngle => {
                "deg"
            }
            Channel::SwTorque => "N·m",
            Channel::Pressure(_) => "bar",
            Channel::SupplyFlow => "L/min",
        }
    }

    /// Parse a column name; a known quantity with another unit is a [`NameError::WrongUnit`].
    pub fn parse(name: &str) -> Result<Channel, NameError> {
        let name = name.trim();
        let all = [
            Channel::SwAngle,
            Channel::SwSetpoint,
            Channel::SwTorque,
            Channel::ValveAngle,
            Channel::SupplyFlow,
            Channel::WheelAngle,
        ]
        .into_iter()
        .chain(NODE_NAMES.iter().map(|(n, _)| Channel::Pressure(*n)));
        let mut wrong = None;
        for ch in all {
            let col = ch.column();
            if name == col {
                return Ok(ch);
            }
            let quantity = quantity_of(&col);
            let found = if name == quantity {
                Some(String::new())
            } else {
                name.strip_prefix(&format!("{quantity}_"))
                    .map(str::to_string)
            };
            if let Some(found) = found
                && wrong.is_none()
            {
                wrong = Some(NameError::WrongUnit {
                    quantity: quantity.to_string(),
                    found,
                    expected: col,
                });
            }
        }
        Err(wrong.unwrap_or(NameError::Unknown))
    }

    /// Whether the channel is measured on the road only (the rig has no road wheels).
    pub fn vehicle_only(&self) -> bool {
        matches!(self, Channel::WheelAngle)
    }

    /// Whether the channel is measured on the rig only (a driver has no logged set point).
    pub fn rig_only(&self) -> bool {
        matches!(self, Channel::SwSetpoint)
    }

    /// The simulated value of this channel at time `t` (s), in the column's unit (NaN for a
    /// vehicle channel of a rig system, which campaigns refuse on loading). The set point is
    /// the system's command.
    pub fn simulated(&self, system: &System, t: f64, x: &[f64], d: &Diagnostics) -> f64 {
        let tank = system.model.tank.pressure;
        match self {
            Channel::SwAngle => x[idx::COLUMN_ANGLE].to_degrees(),
            Channel::SwSetpoint => system.command(t).0.to_degrees(),
            Channel::SwTorque => d.driver_torque,
            Channel::Pressure(n) => (x[idx::PRESSURES + n.state_index()] - tank) / 1e5,
            Channel::ValveAngle => d.valve_angle.to_degrees(),
            Channel::SupplyFlow => d.q_supply * 60_000.0,
            Channel::WheelAngle => system
                .tractor_flows(x)
                .map_or(f64::NAN, |f| f.delta_mean.to_degrees()),
        }
    }
}

impl Node {
    /// The model's name of the node ("P", "LS", …).
    pub fn name(self) -> &'static str {
        node_name(self)
    }

    /// Index of the node's pressure among the model's nodes (the state is
    /// `idx::PRESSURES` + this).
    pub fn state_index(self) -> usize {
        node_index(node_name(self)).expect("node names are the model's")
    }
}

fn node_name(n: Node) -> &'static str {
    NODE_NAMES.iter().find(|(m, _)| *m == n).unwrap().1
}

/// `p_L_bar` → `p_L`, `sw_torque_Nm` → `sw_torque`, `q_supply_L_min` → `q_supply`.
fn quantity_of(column: &str) -> &str {
    match column {
        "q_supply_L_min" => "q_supply",
        c => c.rsplit_once('_').map_or(c, |(q, _)| q),
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.column())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_wrong_units_are_named() {
        for c in known_columns() {
            assert_eq!(Channel::parse(&c).unwrap().column(), c);
        }
        assert_eq!(
            Channel::parse("p_L_psi"),
            Err(NameError::WrongUnit {
                quantity: "p_L".into(),
                found: "psi".into(),
                expected: "p_L_bar".into()
            })
        );
        assert!(matches!(
            Channel::parse("sw_torque"),
            Err(NameError::WrongUnit { .. })
        ));
        assert!(matches!(
            Channel::parse("sw_torque_Ncm"),
            Err(NameError::WrongUnit { .. })
        ));
        assert_eq!(Channel::parse("wheel_speed_rpm"), Err(NameError::Unknown));
        assert_eq!(
            Channel::parse("p_LS_bar").unwrap(),
            Channel::Pressure(Node::LS)
        );
    }
}

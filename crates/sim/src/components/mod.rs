//! Physical components, one a file: each states its equation, ports and parameters.

pub mod cardan;
pub mod friction;
pub mod hydraulic_volume;
pub mod leaf_spring;
pub mod orbit_mean;
pub mod orbit_motor;
pub mod orifice;
pub mod pin_stop;
pub mod pressure_valve;
pub mod rotary_inertia;
pub mod rotary_valve;
pub mod shift_valve;
pub mod steering_wheel_actuator;
pub mod supply;
pub mod tank;

//! The valve's unit parsing is the crate's one parser ([`crate::units`]).

pub use crate::units::{LENGTH_UNITS, LengthUnit, length_unit, parse_angle, parse_length};

//! The gerotor's unit parsing is the crate's one parser ([`crate::units`]).

pub use crate::units::{Dimension, parse_quantity};

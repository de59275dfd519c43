//! Model against measurement (issue 8): campaigns, comparison, diagnosis, fitting.
//!
//! - [`campaign`], [`time_series`], [`summary_table`], [`channel`]: the measured data as files,
//!   checked on reading.
//! - [`command`], [`simulate`]: the model driven by the measured wheel angle.
//! - [`residuals`], [`noise`], [`regime`], [`errors`], [`compare`]: where the model departs.
//! - [`lsq`] (the least-squares library), [`parameters`], [`fit`], [`diagnose`]: which effect
//!   is missing, and its fitted size.
//! - [`synthetic_campaign`]: campaigns made by the model with hidden effects, for tests.

pub mod campaign;
pub mod channel;
pub mod command;
pub mod compare;
pub mod diagnose;
pub mod errors;
pub mod fit;
pub mod lsq;
pub mod noise;
pub mod parameters;
pub mod regime;
pub mod residuals;
pub mod simulate;
pub mod summary_table;
pub mod synthetic_campaign;
pub mod time_series;

//! Errors of the simulator, each with the context a user needs to act on.

use std::path::PathBuf;

/// Everything that can go wrong while loading, running or calibrating a model.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A file could not be read (missing, unreadable).
    #[error("{path}: cannot read: {source}")]
    Io {
        /// File that failed.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A TOML file has a syntax error or an unknown/missing key (line and column in the message).
    #[error("{path}: {message}")]
    Toml {
        /// File that failed.
        path: PathBuf,
        /// Parser message, with line, column and key.
        message: String,
    },
    /// A value in a config file is wrong: bad number, missing or wrong unit, out of bounds.
    #[error("{path}: key `{key}`: {message}")]
    Value {
        /// File that holds the value.
        path: PathBuf,
        /// Dotted key, e.g. `valve.cq_max`.
        key: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A table (CSV) is missing, malformed or inconsistent.
    #[error("{path}: {message}")]
    Table {
        /// Table file.
        path: PathBuf,
        /// What is wrong, with line or column.
        message: String,
    },
    /// A table is older than the meshes it was generated from.
    #[error("{message}")]
    StaleTable {
        /// Human-readable message naming the table, the changed input and the command to rerun.
        message: String,
    },
    /// The ODE solver could not proceed.
    #[error("solver failed at t = {time:.6} s: {reason}; state: {state}")]
    Solver {
        /// Simulated time of the failure (s).
        time: f64,
        /// The solver's own message (step size too small, too many steps, ...).
        reason: String,
        /// The named state values at the failure, in SI units.
        state: String,
    },
    /// A command-line value is wrong (the message names the option).
    #[error("{0}")]
    Input(String),
    /// Calibration did not converge or could not start.
    #[error("calibration: {0}")]
    Calibration(String),
    /// Writing an output failed.
    #[error("{path}: cannot write: {message}")]
    Output {
        /// Output file.
        path: PathBuf,
        /// Reason.
        message: String,
    },
}

impl SimError {
    /// A solver failure with `context()` (which run, which trial values) added to its reason:
    /// the time and state alone do not say which of a campaign's runs, or which of a fit's
    /// trial models, failed, and a trial's values are in no file. Other errors are returned as
    /// they are: they already name their file.
    pub fn in_context(self, context: impl FnOnce() -> String) -> Self {
        match self {
            SimError::Solver {
                time,
                reason,
                state,
            } => SimError::Solver {
                time,
                reason: format!("{reason} ({})", context()),
                state,
            },
            other => other,
        }
    }

    /// Shorthand for a [`SimError::Value`].
    pub fn value(path: &std::path::Path, key: &str, message: impl Into<String>) -> Self {
        SimError::Value {
            path: path.to_path_buf(),
            key: key.to_string(),
            message: message.into(),
        }
    }
}

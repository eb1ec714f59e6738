//! Errors of the learners.
use thiserror::Error;

/// What went wrong while configuring, training, saving or loading a learner.
#[derive(Debug, Error)]
pub enum LearnError {
    /// A configuration value outside its valid range.
    #[error("invalid configuration: {field} = {value} ({why})")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value, as text.
        value: String,
        /// What would be valid.
        why: String,
    },
    /// A loss or parameter became NaN or infinite.
    #[error("training diverged at update {update}: {what} is not finite; the last good checkpoint is kept")]
    Diverged {
        /// The update at which it happened.
        update: usize,
        /// What became non-finite.
        what: String,
    },
    /// A checkpoint that is missing, truncated, or does not fit.
    #[error("checkpoint {path}: {why}")]
    Checkpoint {
        /// The file or directory.
        path: String,
        /// What is wrong with it.
        why: String,
    },
    /// An error of the environment.
    #[error(transparent)]
    Env(#[from] irgail_core::EnvError),
    /// An error of candle.
    #[error("tensor error: {0}")]
    Candle(#[from] candle_core::Error),
    /// An I/O error.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The error.
        source: std::io::Error,
    },
}

impl LearnError {
    /// A configuration error.
    pub fn config(field: &'static str, value: impl ToString, why: impl Into<String>) -> Self {
        LearnError::Config {
            field,
            value: value.to_string(),
            why: why.into(),
        }
    }
}

/// Result with [`LearnError`].
pub type Result<T> = std::result::Result<T, LearnError>;

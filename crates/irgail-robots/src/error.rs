//! Errors a user of a robot family can cause.
use irgail_core::EnvError;
use thiserror::Error;

/// What went wrong when choosing, building or driving a robot.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RobotError {
    /// A robot family name that does not exist.
    #[error("unknown robot '{name}'; valid robots: {valid}")]
    UnknownFamily {
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// A configuration parameter the family does not have.
    #[error("robot '{family}' has no parameter '{name}'; its parameters: {valid}")]
    UnknownParam {
        /// The family.
        family: &'static str,
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// The same parameter named twice in one configuration.
    #[error(
        "parameter '{name}' is given twice (values {first} and {second}); name each parameter once"
    )]
    RepeatedParam {
        /// The name.
        name: String,
        /// Its first value.
        first: f64,
        /// Its second value.
        second: f64,
    },
    /// A parameter value outside the family's configuration space (or not a number).
    #[error("{family}.{param} = {value} is outside the configuration space [{low}, {high}]")]
    OutOfRange {
        /// The family.
        family: &'static str,
        /// The parameter.
        param: &'static str,
        /// The value given.
        value: f64,
        /// Lower bound of the space.
        low: f64,
        /// Upper bound of the space.
        high: f64,
    },
    /// A configuration vector of the wrong length.
    #[error(
        "robot '{family}' has {expected} configuration parameters ({names}), got {got} values"
    )]
    ConfigLen {
        /// The family.
        family: &'static str,
        /// Its number of parameters.
        expected: usize,
        /// Their names.
        names: String,
        /// The number given.
        got: usize,
    },
    /// A `k=v` item that does not parse.
    #[error("cannot parse configuration item '{item}': expected name=value with a number, e.g. {example}")]
    BadConfigItem {
        /// The item as written.
        item: String,
        /// An example of a valid item for this family.
        example: String,
    },
    /// An observation mode that does not exist.
    #[error("unknown observation mode '{0}'; valid modes: angle, keypoint")]
    UnknownObsMode(String),
    /// MuJoCo rejected the generated model (a bug, or a configuration MuJoCo cannot handle).
    #[error("MuJoCo could not compile the {family} model: {message}")]
    Compile {
        /// The family.
        family: &'static str,
        /// MuJoCo's message.
        message: String,
    },
    /// A bad action or state.
    #[error(transparent)]
    Env(#[from] EnvError),
}

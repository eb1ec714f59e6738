//! Errors a user of an environment can cause.
use thiserror::Error;

/// What went wrong when building, resetting or stepping an environment.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EnvError {
    /// An action whose length is not the action space's dimension.
    #[error("action has {got} entries, the action space has dimension {expected}")]
    ActionDim {
        /// The action space's dimension.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// An action entry that is NaN or infinite.
    #[error("action entry {index} is {value}; actions must be finite")]
    NonFiniteAction {
        /// Index of the bad entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A state (qpos or qvel) of the wrong size.
    #[error("{field} has {got} entries, this robot has {expected}")]
    StateDim {
        /// `qpos` or `qvel`.
        field: &'static str,
        /// The robot's size.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A state entry that is NaN or infinite.
    #[error("{field}[{index}] is {value}; states must be finite")]
    NonFiniteState {
        /// `qpos` or `qvel`.
        field: &'static str,
        /// Index of the bad entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A vectorised step got a flat action buffer of the wrong size.
    #[error("vectorised step got {got} action values for {num_envs} envs of action dimension {dim} (expected {})", num_envs * dim)]
    VecActionDim {
        /// Number of environments.
        num_envs: usize,
        /// Action dimension of each.
        dim: usize,
        /// Length of the buffer given.
        got: usize,
    },
    /// Environments in one vectorised env must share observation and action dimensions.
    #[error("env {index} has observation/action dimensions {got:?}, env 0 has {expected:?}")]
    MixedDims {
        /// Index of the mismatching env.
        index: usize,
        /// (obs, act) of env 0.
        expected: (usize, usize),
        /// (obs, act) of env `index`.
        got: (usize, usize),
    },
    /// A snapshot ([`crate::Env::snapshot`]) that does not fit the environment it is restored into.
    #[error("cannot restore the environment's snapshot: {0}")]
    Snapshot(String),
    /// Anything else the backend reports (e.g. a model that does not compile).
    #[error("{0}")]
    Backend(String),
}

/// Checks that an action has the right length and only finite entries.
pub fn check_action(action: &[f64], expected: usize) -> Result<(), EnvError> {
    if action.len() != expected {
        return Err(EnvError::ActionDim {
            expected,
            got: action.len(),
        });
    }
    match action.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteAction {
            index,
            value: action[index],
        }),
        None => Ok(()),
    }
}

/// Checks that a state vector has the right length and only finite entries.
pub fn check_state(field: &'static str, values: &[f64], expected: usize) -> Result<(), EnvError> {
    if values.len() != expected {
        return Err(EnvError::StateDim {
            field,
            expected,
            got: values.len(),
        });
    }
    match values.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(EnvError::NonFiniteState {
            field,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn action_checks_name_the_bad_value() {
        assert_eq!(
            check_action(&[0.0, 1.0], 3),
            Err(EnvError::ActionDim {
                expected: 3,
                got: 2
            })
        );
        let e = check_action(&[0.0, f64::NAN, 1.0], 3).unwrap_err();
        assert!(matches!(e, EnvError::NonFiniteAction { index: 1, .. }));
        assert!(e.to_string().contains("entry 1 is NaN"), "{e}");
        assert!(check_action(&[0.0, 1.0, -2.0], 3).is_ok());
        let e = check_state("qvel", &[0.0, f64::INFINITY], 2).unwrap_err();
        assert_eq!(e.to_string(), "qvel[1] is inf; states must be finite");
    }
}

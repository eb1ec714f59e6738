//! The single-environment API, with Gymnasium semantics.
use crate::{BoxSpace, EnvError};

/// Episodes are truncated after this many steps (Gymnasium's `TimeLimit(max_episode_steps=1000)`
/// that `gymnasium.make` adds to all six MuJoCo environments).
pub const TIME_LIMIT: usize = 1000;

/// One named term of a step's reward (Gymnasium's `info["reward_*"]` entries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardTerm {
    /// Gymnasium's info key, e.g. `reward_forward`, `reward_ctrl`, `reward_survive`.
    pub name: &'static str,
    /// Its value; costs are negative, as in Gymnasium.
    pub value: f64,
}

/// Everything a step reports besides observation, reward and the two flags.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepInfo {
    /// The reward's terms; they sum to the reward.
    pub terms: Vec<RewardTerm>,
    /// The simulation went unstable (a MuJoCo warning or a non-finite state). The episode is then
    /// ended with `truncated = true` and the observation is the last finite one.
    pub unstable: bool,
}

impl StepInfo {
    /// The value of the term called `name`, if present.
    pub fn term(&self, name: &str) -> Option<f64> {
        self.terms.iter().find(|t| t.name == name).map(|t| t.value)
    }
}

/// The result of one environment step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Vec<f64>,
    /// Reward of the step.
    pub reward: f64,
    /// The episode ended in a terminal state (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut short (time limit or instability): bootstrap from `obs`.
    pub truncated: bool,
    /// Reward terms and flags.
    pub info: StepInfo,
}

impl Step {
    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A Gymnasium-style environment.
///
/// `reset(Some(seed))` re-seeds the environment's random generator (reset noise); `reset(None)`
/// continues its stream, as in Gymnasium.
pub trait Env: Send {
    /// The observation space.
    fn observation_space(&self) -> &BoxSpace;
    /// The action space (the actuators' control range).
    fn action_space(&self) -> &BoxSpace;
    /// Starts a new episode and returns its first observation.
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64>;
    /// Applies one action. Errors only for bad input (wrong length, NaN/inf).
    fn step(&mut self, action: &[f64]) -> Result<Step, EnvError>;
    /// Observation dimension.
    fn obs_dim(&self) -> usize {
        self.observation_space().dim()
    }
    /// Action dimension.
    fn act_dim(&self) -> usize {
        self.action_space().dim()
    }
    /// Everything the env's future depends on (simulation state, random generator, step count,
    /// current observation), as JSON, so that a checkpoint can resume a run bit for bit; `None`
    /// for an env that cannot (a resumed run then starts fresh episodes).
    fn snapshot(&self) -> Option<serde_json::Value> {
        None
    }
    /// Puts the env back into the state of a [`Env::snapshot`] taken from an env of the same
    /// configuration; returns its current observation.
    fn restore(&mut self, snapshot: &serde_json::Value) -> Result<Vec<f64>, EnvError> {
        let _ = snapshot;
        Err(EnvError::Snapshot(
            "this environment keeps no snapshots".into(),
        ))
    }
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn observation_space(&self) -> &BoxSpace {
        (**self).observation_space()
    }
    fn action_space(&self) -> &BoxSpace {
        (**self).action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        (**self).reset(seed)
    }
    fn step(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        (**self).step(action)
    }
    fn snapshot(&self) -> Option<serde_json::Value> {
        (**self).snapshot()
    }
    fn restore(&mut self, snapshot: &serde_json::Value) -> Result<Vec<f64>, EnvError> {
        (**self).restore(snapshot)
    }
}

//! The data of one rollout, as named arrays (time-major `[T, N]`, rows flattened).
/// One rollout of `T` steps on `N` environments.
#[derive(Debug, Clone, Default)]
pub struct Rollout {
    /// Environments.
    pub num_envs: usize,
    /// Observation dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub act_dim: usize,
    /// Raw observations s_t, `[T, N, obs]`.
    pub obs_raw: Vec<f64>,
    /// Normalised observations as the policy saw them, `[T, N, obs]`.
    pub obs: Vec<f32>,
    /// Sampled actions, unclipped, `[T, N, A]`.
    pub actions: Vec<f32>,
    /// Actions as sent to the environment (clipped if configured), `[T, N, A]`.
    pub env_actions: Vec<f64>,
    /// log π(a_t | s_t) at collection, `[T, N]`.
    pub log_probs: Vec<f32>,
    /// V(s_t) at collection, `[T, N]`.
    pub values: Vec<f32>,
    /// Environment rewards, `[T, N]`.
    pub rewards: Vec<f64>,
    /// The observation that followed step t before any auto-reset, `[T, N, obs]`.
    pub next_obs_raw: Vec<f64>,
    /// V of that observation, `[T, N]` (ignored where `terminated`).
    pub next_values: Vec<f32>,
    /// s_{t+1} is terminal, `[T, N]`.
    pub terminated: Vec<bool>,
    /// The episode ended at step t (terminated or truncated), `[T, N]`.
    pub ends: Vec<bool>,
}

impl Rollout {
    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }
    /// Whether it holds no transition.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }
}

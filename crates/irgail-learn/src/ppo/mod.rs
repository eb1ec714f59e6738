//! Proximal Policy Optimisation (Schulman et al. 2017) with GAE, after CleanRL's
//! `ppo_continuous_action.py`: config, rollout, advantages, update, evaluation.
pub mod config;
pub mod eval;
pub mod fused;
pub mod loss;
pub mod rollout;
pub mod trainer;

pub use config::{PpoConfig, PRESETS};
pub use eval::{evaluate, EvalResult, FrozenPolicy};
pub use rollout::Rollout;
pub use trainer::{EpisodesUnderWay, Ppo, PpoState, Saved, UpdateStats};

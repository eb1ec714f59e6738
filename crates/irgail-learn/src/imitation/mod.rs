//! Adversarial imitation with a PPO learner: GAIL (raw (s, a)), IR-GAIL (encoded (z_s, z_a) from
//! a frozen representation module) and TPIL (domain-confused features), all through one
//! discriminator implementation ([`disc`]) and one training loop ([`trainer`]).
pub mod disc;
pub mod features;
pub mod method;
pub mod trainer;

pub use disc::{DiscStats, Discriminator};
pub use features::{Encoded, EncodedParts, Featurizer};
pub use method::{Features, Method, MethodSpec};
pub use trainer::{ExpertData, Imitator, ImitatorState};

use crate::{LearnError, Result};
use serde::{Deserialize, Serialize};

/// Settings of the discriminator (the same for every algorithm in a comparison).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscConfig {
    /// Hidden sizes, ReLU (authors' example code: 100-100).
    pub hidden: Vec<usize>,
    /// Adam learning rate (authors: 3e-4).
    pub learning_rate: f64,
    /// Discriminator steps per PPO iteration (authors: 10).
    pub updates: usize,
    /// Expert rows and agent rows per step, each (authors: 64).
    pub batch_size: usize,
    /// Standardise inputs by running statistics (choice: yes; method_notes §5).
    pub normalize_inputs: bool,
    /// TPIL: weight of the domain cross-entropy (TPIL paper: 0.2).
    pub domain_weight: f64,
    /// TPIL: the gradient reversal layer's scale (choice: 1; with `domain_weight` 0.2 the
    /// features receive −0.2 × the domain gradient, the TPIL paper's λ).
    pub grl_scale: f64,
    /// The imitation reward computed from D. Missing in a saved run: `gail`.
    #[serde(default)]
    pub reward: RewardKind,
    /// Weight λ of the gradient penalty λ·E[(‖∇ₓ l(x̂)‖ − 1)²] on the logit l at random
    /// interpolates x̂ of expert and agent rows (Gulrajani et al. 2017, as in Kostrikov et al.'s
    /// DAC: λ 10; method_notes §5); 0 = none (the paper's and the authors' example code's).
    /// Missing in a saved run: 0.
    #[serde(default)]
    pub grad_penalty: f64,
    /// Posterior samples per learner transition that its reward averages over, where the
    /// features are sampled latents (IR-GAIL): the reward is then a Monte Carlo estimate of
    /// E_z[r(D(z))] over the encoders' noise instead of one draw; the discriminator still
    /// trains on one sample per row. Raw features are deterministic, so GAIL and TPIL are
    /// unaffected. 1: one draw (the paper's). Missing in a saved run: 1.
    #[serde(default = "one")]
    pub reward_samples: usize,
}

fn one() -> usize {
    1
}

/// The most posterior samples a reward may average over.
pub const MAX_REWARD_SAMPLES: usize = 64;

/// The learner's reward from the discriminator's logit l = log D − log(1 − D).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardKind {
    /// −log(1 − D) = softplus(l) (the paper's and GAIL's): positive on every step, so on a robot
    /// that can fall it also pays for staying alive.
    #[default]
    Gail,
    /// log D − log(1 − D) = l: no sign of its own, so no bonus for surviving.
    Logit,
}

impl Default for DiscConfig {
    fn default() -> Self {
        Self {
            hidden: vec![100, 100],
            learning_rate: 3e-4,
            updates: 10,
            batch_size: 64,
            normalize_inputs: true,
            domain_weight: 0.2,
            grl_scale: 1.0,
            reward: RewardKind::Gail,
            grad_penalty: 0.0,
            reward_samples: 1,
        }
    }
}

impl DiscConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(LearnError::config(
                "disc.hidden",
                format!("{:?}", self.hidden),
                "one or more positive layer sizes",
            ));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return Err(LearnError::config(
                "disc.learning_rate",
                self.learning_rate,
                "a positive number",
            ));
        }
        if self.batch_size < 2 {
            return Err(LearnError::config(
                "disc.batch_size",
                self.batch_size,
                "at least 2",
            ));
        }
        if !(1..=MAX_REWARD_SAMPLES).contains(&self.reward_samples) {
            return Err(LearnError::config(
                "disc.reward_samples",
                self.reward_samples,
                format!("1 to {MAX_REWARD_SAMPLES} posterior samples per transition"),
            ));
        }
        for (f, v) in [
            ("disc.domain_weight", self.domain_weight),
            ("disc.grl_scale", self.grl_scale),
            ("disc.grad_penalty", self.grad_penalty),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(LearnError::config(f, v, "a number ≥ 0"));
            }
        }
        Ok(())
    }
}

//! PPO hyperparameters: a default preset equal to CleanRL's `ppo_continuous_action.py` and tuned
//! presets per robot from rl-baselines3-zoo's `hyperparams/ppo.yml` (mujoco_envs.md §10.3).
use crate::mlp::Activation;
use crate::policy::NetConfig;
use crate::{LearnError, Result};
use serde::{Deserialize, Serialize};

/// Every PPO setting. Field docs name the source of the default (CleanRL unless stated).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Parallel environments (CleanRL: 1).
    pub num_envs: usize,
    /// Steps per environment per rollout (CleanRL: 2048).
    pub num_steps: usize,
    /// Minibatches per epoch (CleanRL: 32, i.e. minibatches of 64).
    pub num_minibatches: usize,
    /// Epochs over each rollout (CleanRL: 10).
    pub update_epochs: usize,
    /// Adam learning rate (CleanRL: 3e-4).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over training (CleanRL: true).
    pub anneal_lr: bool,
    /// Adam epsilon (CleanRL: 1e-5).
    pub adam_eps: f64,
    /// Discount (CleanRL: 0.99).
    pub gamma: f64,
    /// GAE λ (CleanRL: 0.95).
    pub gae_lambda: f64,
    /// Surrogate clip range (CleanRL: 0.2).
    pub clip_coef: f64,
    /// Clip the value loss around the old values with `clip_coef` (CleanRL: true; SB3: false).
    pub clip_vloss: bool,
    /// Entropy bonus coefficient (CleanRL: 0).
    pub ent_coef: f64,
    /// Value loss coefficient (CleanRL: 0.5).
    pub vf_coef: f64,
    /// Global gradient-norm clip (CleanRL: 0.5).
    pub max_grad_norm: f64,
    /// Normalise advantages per minibatch (CleanRL: true).
    pub norm_adv: bool,
    /// Stop an update's epochs early when the approximate KL exceeds this (CleanRL: none).
    pub target_kl: Option<f64>,
    /// Running observation normalisation (CleanRL: `NormalizeObservation`).
    pub norm_obs: bool,
    /// Clip normalised observations to ±this (CleanRL: 10).
    pub obs_clip: f64,
    /// Scale rewards by the running std of the discounted return (CleanRL: `NormalizeReward`).
    pub norm_reward: bool,
    /// Clip scaled rewards to ±this (CleanRL: 10).
    pub reward_clip: f64,
    /// Clip actions to the action space before stepping (CleanRL: `ClipAction`).
    pub clip_actions: bool,
    /// Networks (CleanRL: 64-64 tanh, orthogonal init, log-std 0).
    pub net: NetConfig,
    /// Threads that step the environments (ours; the networks run on the calling thread).
    pub env_threads: usize,
    /// Truncate training episodes after this many steps, bootstrapping from the value of the
    /// last observation as at the time limit (ours; none: the environment's own limit, 1000).
    /// More episode starts per step; evaluation keeps the environment's limit. The training
    /// returns a run logs (`progress.csv`, learning curves) join the cut segments up to 1000
    /// steps, so they keep the evaluation's scale.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_horizon: Option<usize>,
    /// With `train_horizon = N`: instead of cutting every training episode at N steps, end it
    /// after each step with probability 1/N (ours), so that segments are geometric with mean N
    /// and some run to the environment's limit: as many starts per step as the fixed cut, and
    /// the learner still meets the states a long episode drifts into.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub train_horizon_random: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_envs: 1,
            num_steps: 2048,
            num_minibatches: 32,
            update_epochs: 10,
            learning_rate: 3e-4,
            anneal_lr: true,
            adam_eps: 1e-5,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            norm_adv: true,
            target_kl: None,
            norm_obs: true,
            obs_clip: 10.0,
            norm_reward: true,
            reward_clip: 10.0,
            clip_actions: true,
            net: NetConfig {
                hidden: vec![64, 64],
                activation: Activation::Tanh,
                ortho_init: true,
                log_std_init: 0.0,
            },
            env_threads: 1,
            train_horizon: None,
            train_horizon_random: false,
        }
    }
}

/// The fields absent from a serialised config at their defaults (TOML has no null); `FIELD=none`
/// returns them to it.
const OPTIONAL_FIELDS: [&str; 3] = ["target_kl", "train_horizon", "train_horizon_random"];

/// The names of the presets: `default` (CleanRL), `fast` (CleanRL's batch on 8 envs) and one
/// tuned preset per robot.
pub const PRESETS: [&str; 8] = [
    "default",
    "fast",
    "inverted_pendulum",
    "inverted_double_pendulum",
    "hopper",
    "walker2d",
    "swimmer",
    "half_cheetah",
];

/// rl-zoo's common settings: SB3 PPO (no value clipping, constant learning rate), VecNormalize.
fn zoo(n_envs: usize, n_steps: usize, batch: usize) -> PpoConfig {
    PpoConfig {
        num_envs: n_envs,
        num_steps: n_steps,
        num_minibatches: (n_envs * n_steps / batch).max(1),
        anneal_lr: false,
        clip_vloss: false,
        ..PpoConfig::default()
    }
}

fn big_relu() -> NetConfig {
    NetConfig {
        hidden: vec![256, 256],
        activation: Activation::Relu,
        ortho_init: false,
        log_std_init: -2.0,
    }
}

impl PpoConfig {
    /// A named preset (see [`PRESETS`]).
    pub fn preset(name: &str) -> Result<Self> {
        let c = match name {
            "default" => PpoConfig::default(),
            // CleanRL's 2048-step batch as 8 envs × 256 steps on two env threads (the threads do
            // not change the result): docs/ppo.md and docs/benchmarks.md for its speed and returns.
            "fast" => PpoConfig {
                num_envs: 8,
                num_steps: 256,
                env_threads: 2,
                ..PpoConfig::default()
            },
            // rl-zoo InvertedPendulum-v2 (its pendulum keys are v2: there are no v4/v5 keys).
            "inverted_pendulum" => PpoConfig {
                gamma: 0.999,
                learning_rate: 2.22425e-4,
                ent_coef: 1.37976e-7,
                clip_coef: 0.4,
                update_epochs: 5,
                gae_lambda: 0.9,
                max_grad_norm: 0.3,
                vf_coef: 0.19816,
                ..zoo(1, 32, 64)
            },
            // rl-zoo InvertedDoublePendulum-v2: batch 512 > rollout 128, so one full-rollout minibatch.
            "inverted_double_pendulum" => PpoConfig {
                gamma: 0.98,
                learning_rate: 1.55454e-4,
                ent_coef: 1.05057e-6,
                clip_coef: 0.4,
                update_epochs: 10,
                gae_lambda: 0.8,
                max_grad_norm: 0.5,
                vf_coef: 0.695929,
                ..zoo(1, 128, 512)
            },
            // rl-zoo Hopper-v4.
            "hopper" => PpoConfig {
                gamma: 0.999,
                learning_rate: 9.80828e-5,
                ent_coef: 2.29519e-3,
                clip_coef: 0.2,
                update_epochs: 5,
                gae_lambda: 0.99,
                max_grad_norm: 0.7,
                vf_coef: 0.835671,
                net: big_relu(),
                ..zoo(1, 512, 32)
            },
            // rl-zoo Walker2d-v4 (SB3 default network).
            "walker2d" => PpoConfig {
                gamma: 0.99,
                learning_rate: 5.05041e-5,
                ent_coef: 5.85045e-4,
                clip_coef: 0.1,
                update_epochs: 20,
                gae_lambda: 0.95,
                max_grad_norm: 1.0,
                vf_coef: 0.871923,
                ..zoo(1, 512, 32)
            },
            // rl-zoo Swimmer-v4: γ = 0.9999 is what makes Swimmer learnable (mujoco_envs.md §11.6).
            "swimmer" => PpoConfig {
                gamma: 0.9999,
                learning_rate: 6e-4,
                gae_lambda: 0.98,
                ..zoo(4, 1024, 256)
            },
            // rl-zoo HalfCheetah-v4.
            "half_cheetah" => PpoConfig {
                gamma: 0.98,
                learning_rate: 2.0633e-5,
                ent_coef: 4.01762e-4,
                clip_coef: 0.1,
                update_epochs: 20,
                gae_lambda: 0.92,
                max_grad_norm: 0.8,
                vf_coef: 0.58096,
                net: big_relu(),
                ..zoo(1, 512, 64)
            },
            other => {
                return Err(LearnError::config(
                    "preset",
                    other,
                    format!("valid presets: {}", PRESETS.join(", ")),
                ));
            }
        };
        Ok(c)
    }

    /// Reads a TOML file: a full or partial config on top of `base`.
    pub fn from_toml(base: &PpoConfig, text: &str) -> Result<Self> {
        let mut table = toml::Value::try_from(base)
            .map_err(|e| LearnError::config("config", "(file)", e.to_string()))?;
        let overrides: toml::Value = toml::from_str(text)
            .map_err(|e| LearnError::config("config", "(file)", format!("not valid TOML: {e}")))?;
        merge(&mut table, overrides);
        let cfg: PpoConfig = table
            .try_into()
            .map_err(|e: toml::de::Error| LearnError::config("config", "(file)", e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Applies one `field=value` override (`net.hidden=[128,128]` for nested fields;
    /// `target_kl=none` and `train_horizon=none` unset those).
    pub fn set(&self, assignment: &str) -> Result<Self> {
        let (key, value) = assignment.split_once('=').ok_or_else(|| {
            LearnError::config(
                "override",
                assignment,
                "expected field=value, e.g. learning_rate=1e-4",
            )
        })?;
        let (key, value) = (key.trim(), value.trim());
        if OPTIONAL_FIELDS.contains(&key) && value == "none" {
            let mut cfg = self.clone();
            match key {
                "target_kl" => cfg.target_kl = None,
                "train_horizon" => cfg.train_horizon = None,
                _ => cfg.train_horizon_random = false,
            }
            cfg.validate()?;
            return Ok(cfg);
        }
        let parsed: toml::Value = toml::from_str(&format!("x = {value}"))
            .or_else(|_| toml::from_str(&format!("x = \"{value}\"")))
            .map_err(|e| LearnError::config("override", assignment, e.to_string()))?;
        let mut path: Vec<&str> = key.split('.').collect();
        let leaf = path.pop().expect("split yields one item");
        let mut doc = String::new();
        for p in &path {
            doc.push_str(&format!("[{p}]\n"));
        }
        let mut t = toml::value::Table::new();
        t.insert(leaf.to_string(), parsed["x"].clone());
        doc.push_str(&toml::to_string(&t).expect("a table serialises"));
        let mut table = toml::Value::try_from(self).expect("config serialises");
        let known = path
            .iter()
            .try_fold(&table, |v, p| v.get(*p))
            .and_then(|v| v.get(leaf))
            .is_some()
            || (path.is_empty() && OPTIONAL_FIELDS.contains(&leaf));
        if !known {
            let valid = table
                .as_table()
                .map(|t| t.keys().cloned().collect::<Vec<_>>().join(", "))
                .unwrap_or_default();
            return Err(LearnError::config("override", key, format!("unknown field; fields: {valid}, {}, net.hidden, net.activation, net.ortho_init, net.log_std_init", OPTIONAL_FIELDS.join(", "))));
        }
        merge(
            &mut table,
            toml::from_str(&doc)
                .map_err(|e| LearnError::config("override", assignment, e.to_string()))?,
        );
        let cfg: PpoConfig = table.try_into().map_err(|e: toml::de::Error| {
            LearnError::config("override", assignment, e.to_string())
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Transitions per rollout.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Transitions per minibatch.
    pub fn minibatch_size(&self) -> usize {
        self.batch_size() / self.num_minibatches
    }

    /// Checks every value; the error names the field and what is valid.
    pub fn validate(&self) -> Result<()> {
        let pos = |f: &'static str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(LearnError::config(f, v, "must be positive"))
            }
        };
        let nonneg = |f: &'static str, v: f64| {
            if v >= 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(LearnError::config(f, v, "must be ≥ 0"))
            }
        };
        let unit = |f: &'static str, v: f64| {
            if v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(LearnError::config(f, v, "must be in (0, 1]"))
            }
        };
        for (f, v) in [
            ("num_envs", self.num_envs),
            ("num_steps", self.num_steps),
            ("num_minibatches", self.num_minibatches),
        ] {
            if v == 0 {
                return Err(LearnError::config(f, v, "must be at least 1"));
            }
        }
        if self.update_epochs == 0 {
            return Err(LearnError::config("update_epochs", 0, "must be at least 1"));
        }
        if self.num_minibatches > self.batch_size() {
            return Err(LearnError::config(
                "num_minibatches",
                self.num_minibatches,
                format!("a minibatch would be empty: the rollout holds {} transitions (num_envs × num_steps)", self.batch_size()),
            ));
        }
        pos("learning_rate", self.learning_rate)?;
        pos("adam_eps", self.adam_eps)?;
        unit("gamma", self.gamma)?;
        unit("gae_lambda", self.gae_lambda)?;
        pos("clip_coef", self.clip_coef)?;
        nonneg("ent_coef", self.ent_coef)?;
        nonneg("vf_coef", self.vf_coef)?;
        pos("max_grad_norm", self.max_grad_norm)?;
        pos("obs_clip", self.obs_clip)?;
        pos("reward_clip", self.reward_clip)?;
        if self.train_horizon == Some(0) {
            return Err(LearnError::config(
                "train_horizon",
                0,
                "must be at least 1 step (or unset for the environment's limit)",
            ));
        }
        if self.train_horizon_random && self.train_horizon.is_none() {
            return Err(LearnError::config(
                "train_horizon_random",
                true,
                "needs train_horizon (the segments' mean length), e.g. train_horizon=200",
            ));
        }
        if let Some(k) = self.target_kl {
            pos("target_kl", k)?;
        }
        if self.net.hidden.is_empty() || self.net.hidden.contains(&0) {
            return Err(LearnError::config(
                "net.hidden",
                format!("{:?}", self.net.hidden),
                "needs at least one layer, all sizes ≥ 1",
            ));
        }
        if self.env_threads == 0 {
            return Err(LearnError::config("env_threads", 0, "must be at least 1"));
        }
        Ok(())
    }
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_table() && v.is_table() => merge(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_cleanrl() {
        let c = PpoConfig::default();
        assert_eq!(
            (
                c.num_steps,
                c.num_minibatches,
                c.update_epochs,
                c.minibatch_size()
            ),
            (2048, 32, 10, 64)
        );
        assert_eq!(
            (
                c.learning_rate,
                c.gamma,
                c.gae_lambda,
                c.clip_coef,
                c.ent_coef,
                c.vf_coef,
                c.max_grad_norm
            ),
            (3e-4, 0.99, 0.95, 0.2, 0.0, 0.5, 0.5)
        );
        for p in PRESETS {
            PpoConfig::preset(p).unwrap().validate().unwrap();
        }
        assert_eq!(PpoConfig::preset("swimmer").unwrap().gamma, 0.9999);
        // `fast` is CleanRL's learner with the same batch and minibatches on 8 envs.
        let f = PpoConfig::preset("fast").unwrap();
        assert_eq!(
            (f.num_envs, f.num_steps, f.batch_size(), f.minibatch_size()),
            (8, 256, 2048, 64)
        );
        assert_eq!(
            PpoConfig {
                num_envs: 1,
                num_steps: 2048,
                env_threads: 1,
                ..f
            },
            PpoConfig::default()
        );
        assert_eq!(
            PpoConfig::preset("inverted_double_pendulum")
                .unwrap()
                .num_minibatches,
            1
        );
    }

    #[test]
    fn overrides_and_files() {
        let c = PpoConfig::default()
            .set("learning_rate=1e-4")
            .unwrap()
            .set("net.hidden=[32, 16]")
            .unwrap();
        assert_eq!(c.learning_rate, 1e-4);
        assert_eq!(c.net.hidden, vec![32, 16]);
        let c = c.set("net.activation=relu").unwrap();
        assert_eq!(c.net.activation, Activation::Relu);
        let f = PpoConfig::from_toml(
            &PpoConfig::default(),
            "gamma = 0.9\n[net]\nlog_std_init = -1.0\n",
        )
        .unwrap();
        assert_eq!(
            (f.gamma, f.net.log_std_init, f.num_steps),
            (0.9, -1.0, 2048)
        );
    }

    #[test]
    fn bad_values_are_named() {
        let e = PpoConfig::default()
            .set("learning_rate=-1")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("learning_rate = -1") && e.contains("positive"),
            "{e}"
        );
        let e = PpoConfig::default()
            .set("num_minibatches=4096")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("num_minibatches = 4096") && e.contains("2048 transitions"),
            "{e}"
        );
        let e = PpoConfig::default().set("lr=1").unwrap_err().to_string();
        assert!(
            e.contains("unknown field") && e.contains("learning_rate"),
            "{e}"
        );
        let e = PpoConfig::preset("fastest").unwrap_err().to_string();
        assert!(
            e.contains("preset = fastest") && e.contains("hopper"),
            "{e}"
        );
        assert!(PpoConfig::from_toml(&PpoConfig::default(), "gama = 0.9").is_err());
    }
}

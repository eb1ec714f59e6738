//! The adversarial imitation loop: collect a rollout with PPO, train the discriminator on expert
//! rows vs this rollout's rows, reward every transition with −log(1 − D), update PPO.
//!
//! The environment's own reward is never used for learning; it is only logged (the PPO
//! statistics' episode returns are true returns), which is how the imitation is scored.
use super::disc::{DiscBatchSource, DiscState, DiscStats, Discriminator};
use super::features::Featurizer;
use crate::ppo::{Ppo, UpdateStats};
use crate::{LearnError, Result};
use irgail_core::Env;
use rand::SeedableRng;
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Transitions of the demonstrating side: rows of s, a, the robot's configuration c, and a domain
/// label (the robot's index; TPIL's domain head predicts it).
#[derive(Debug, Clone, Default)]
pub struct ExpertData {
    /// States `[n, obs]`.
    pub s: Vec<f32>,
    /// Actions `[n, act]`.
    pub a: Vec<f32>,
    /// Configurations `[n, cfg]`.
    pub c: Vec<f32>,
    /// Domain of each row.
    pub domain: Vec<u32>,
}

/// Resumable state besides the PPO learner's.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ImitatorState {
    /// The discriminator's.
    pub disc: DiscState,
    /// Generator of discriminator minibatches.
    pub rng: Pcg32,
}

/// Statistics of one iteration.
#[derive(Debug, Clone, Serialize)]
pub struct IterationStats {
    /// PPO's (episode returns there are the environment's true returns).
    pub ppo: UpdateStats,
    /// The discriminator's.
    pub disc: DiscStats,
    /// Mean imitation reward −log(1 − D) over the rollout, before scaling.
    pub mean_reward: f64,
}

/// A PPO learner imitating through a discriminator.
pub struct Imitator<E: Env> {
    /// The learner on the target robot.
    pub ppo: Ppo<E>,
    /// The discriminator.
    pub disc: Discriminator,
    featurizer: Featurizer,
    expert_data: ExpertData,
    expert: Vec<f32>,
    expert_domains: Vec<u32>,
    negatives: Option<(Vec<f32>, Vec<u32>)>,
    target_c: Vec<f32>,
    target_domain: u32,
    rng: Pcg32,
}

impl<E: Env> Imitator<E> {
    /// An imitator: `expert` rows are the demonstrations (featurized with their own c),
    /// `negatives` extra rows labelled non-expert (TPIL), `target_c` the learner's robot's
    /// configuration, `target_domain` its domain label, `seed` the run's seed; `saved_rng` is a
    /// resumed run's generator (from [`Imitator::state`]), `None` for a fresh run.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ppo: Ppo<E>,
        disc: Discriminator,
        featurizer: Featurizer,
        expert: &ExpertData,
        negatives: Option<&ExpertData>,
        target_c: Vec<f32>,
        target_domain: u32,
        seed: u64,
        saved_rng: Option<Pcg32>,
    ) -> Result<Self> {
        let (od, ad) = featurizer.input_dims();
        let envs = ppo.envs();
        if envs[0].obs_dim() != od || envs[0].act_dim() != ad {
            return Err(LearnError::config(
                "target robot",
                format!(
                    "observations {} / actions {}",
                    envs[0].obs_dim(),
                    envs[0].act_dim()
                ),
                format!("the features were built for {od} / {ad}"),
            ));
        }
        if disc.state.input_dim != featurizer.dim() {
            return Err(LearnError::config(
                "discriminator input",
                disc.state.input_dim,
                format!("the features have {} columns", featurizer.dim()),
            ));
        }
        // The first rows are drawn as a fresh run of `seed` draws them, also when resuming (the
        // negatives are drawn only here); a resumed run then continues the saved generator.
        let mut rng = Pcg32::seed_from_u64(seed ^ 0xd15c);
        let mut feats = |d: &ExpertData| featurizer.rows(&d.s, &d.a, &d.c, &mut rng);
        let expert_rows = feats(expert)?;
        if expert_rows.is_empty() {
            return Err(LearnError::config(
                "demonstrations",
                "empty",
                "need at least one transition",
            ));
        }
        let negatives = match negatives {
            Some(n) => Some((feats(n)?, n.domain.clone())),
            None => None,
        };
        let rng = saved_rng.unwrap_or(rng);
        Ok(Self {
            ppo,
            disc,
            featurizer,
            expert_data: expert.clone(),
            expert: expert_rows,
            expert_domains: expert.domain.clone(),
            negatives,
            target_c,
            target_domain,
            rng,
        })
    }

    /// The state to save with the PPO learner's.
    pub fn state(&self) -> ImitatorState {
        ImitatorState {
            disc: self.disc.state.clone(),
            rng: self.rng.clone(),
        }
    }

    /// One iteration: rollout, discriminator steps, imitation rewards, PPO update.
    pub fn iteration(&mut self) -> Result<IterationStats> {
        let t = Instant::now();
        let r = self.ppo.collect()?;
        let s: Vec<f32> = r.obs_raw.iter().map(|&x| x as f32).collect();
        let a: Vec<f32> = r.env_actions.iter().map(|&x| x as f32).collect();
        let c: Vec<f32> = (0..r.len())
            .flat_map(|_| self.target_c.iter().copied())
            .collect();
        let agent = self.featurizer.rows(&s, &a, &c, &mut self.rng)?;
        if self.featurizer.is_stochastic() {
            // Fresh latent samples of the demonstrations every iteration.
            let e = &self.expert_data;
            self.expert = self.featurizer.rows(&e.s, &e.a, &e.c, &mut self.rng)?;
        }
        let src = DiscBatchSource {
            expert: &self.expert,
            expert_domains: Some(&self.expert_domains),
            agent: &agent,
            agent_domain: self.target_domain,
            negatives: self.negatives.as_ref().map(|(x, d)| (&x[..], &d[..])),
        };
        let disc = self.disc.train(&src, &mut self.rng)?;
        let rewards = self.disc.rewards(&agent)?;
        let mean_reward = rewards.iter().sum::<f64>() / rewards.len().max(1) as f64;
        let scaled = self.ppo.scale_rewards(rewards, &r);
        let ppo = self.ppo.update(&r, &scaled, t.elapsed().as_secs_f64())?;
        Ok(IterationStats {
            ppo,
            disc,
            mean_reward,
        })
    }
}

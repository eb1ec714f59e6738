//! The adversarial imitation loop: collect a rollout with PPO, train the discriminator on expert
//! rows vs this rollout's rows, reward every transition with −log(1 − D), update PPO.
//!
//! The environment's own reward is never used for learning; it is only logged (the PPO
//! statistics' episode returns are true returns), which is how the imitation is scored.
use super::disc::{DiscBatchSource, DiscState, DiscStats, Discriminator};
use super::features::{Encoded, Featurizer};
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
        let encoded = self.featurizer.encode(&s, &a, &c)?;
        let agent = encoded.draw(&mut self.rng);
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
        let rewards = mean_rewards(&self.disc, &encoded, &agent, &mut self.rng)?;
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

/// The rewards of the learner's transitions `encoded`, whose feature rows `rows` (one draw) the
/// discriminator has just seen: their own where the features are deterministic or
/// `disc.reward_samples` is 1, otherwise the mean over `rows` and `reward_samples − 1` further
/// posterior draws (from `rng`; the encoders run once).
pub fn mean_rewards(
    disc: &Discriminator,
    encoded: &Encoded,
    rows: &[f32],
    rng: &mut Pcg32,
) -> Result<Vec<f64>> {
    let mut rewards = disc.rewards(rows)?;
    let k = disc.state.cfg.reward_samples;
    if k > 1 && encoded.is_stochastic() {
        for _ in 1..k {
            let more = disc.rewards(&encoded.draw(rng))?;
            for (r, x) in rewards.iter_mut().zip(more) {
                *r += x;
            }
        }
        for r in &mut rewards {
            *r /= k as f64;
        }
    }
    Ok(rewards)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imitation::{DiscConfig, EncodedParts};
    use crate::repr::model::untrained;
    use candle_core::Device;

    /// A fresh discriminator of 5 inputs (an untrained module's codes 2 + 3, or raw rows of
    /// 4 state and 1 action numbers; c has 2), and 50 learner transitions.
    fn setup(reward_samples: usize) -> (Discriminator, Vec<f32>, Vec<f32>, Vec<f32>) {
        let mut rng = Pcg32::seed_from_u64(9);
        let cfg = DiscConfig {
            hidden: vec![8],
            reward_samples,
            ..DiscConfig::default()
        };
        let d = Discriminator::new(cfg, 5, 0, &mut rng, &Device::Cpu).unwrap();
        let n = 50;
        let mut u = |k: usize| -> Vec<f32> {
            (0..k)
                .map(|_| rand::Rng::random_range(&mut rng, -1.0f32..1.0))
                .collect()
        };
        (d, u(n * 4), u(n), u(n * 2))
    }

    fn latent(sample: bool) -> Featurizer {
        Featurizer::Latent {
            model: Box::new(untrained((4, 1, 2), (2, 3))),
            sample,
            parts: EncodedParts::Both,
        }
    }

    fn rewards(f: &Featurizer, k: usize, seed: u64) -> Vec<f64> {
        let (d, s, a, c) = setup(k);
        let mut rng = Pcg32::seed_from_u64(seed);
        let encoded = f.encode(&s, &a, &c).unwrap();
        let rows = encoded.draw(&mut rng);
        mean_rewards(&d, &encoded, &rows, &mut rng).unwrap()
    }

    /// One sample: the rows' own rewards. Deterministic features (means, raw): the same
    /// rewards for every count. Sampled features: the mean over k draws, so its spread over
    /// generator seeds shrinks like 1/√k and it converges to the same expectation from any seed.
    #[test]
    fn reward_samples_average_the_posterior_noise_only() {
        let f = latent(true);
        let (d, s, a, c) = setup(1);
        let mut rng = Pcg32::seed_from_u64(4);
        let rows = f.rows(&s, &a, &c, &mut rng).unwrap();
        assert_eq!(rewards(&f, 1, 4), d.rewards(&rows).unwrap());
        let means = latent(false);
        assert_eq!(rewards(&means, 16, 4), rewards(&means, 1, 4));
        let raw = Featurizer::Raw {
            obs_dim: 4,
            act_dim: 1,
        };
        let (d8, ..) = setup(8);
        let raw_rows = raw.rows(&s, &a, &c, &mut rng).unwrap();
        let once = d8.rewards(&raw_rows).unwrap();
        let raw_encoded = raw.encode(&s, &a, &c).unwrap();
        let avg = mean_rewards(&d8, &raw_encoded, &raw_rows, &mut rng).unwrap();
        assert_eq!(avg, once);
        // The spread over 8 generator seeds, per transition, averaged over transitions.
        let spread = |k: usize| {
            let runs: Vec<Vec<f64>> = (0..8).map(|seed| rewards(&f, k, 100 + seed)).collect();
            let n = runs[0].len();
            (0..n)
                .map(|i| {
                    let m = runs.iter().map(|r| r[i]).sum::<f64>() / 8.0;
                    (runs.iter().map(|r| (r[i] - m).powi(2)).sum::<f64>() / 7.0).sqrt()
                })
                .sum::<f64>()
                / n as f64
        };
        let (s1, s16) = (spread(1), spread(16));
        assert!(s1 > 1e-4, "the posterior noise moves the reward: {s1}");
        // 1/√16 = 0.25 in expectation; 8 seeds leave room up to 0.4.
        assert!(
            s16 < 0.4 * s1,
            "spread {s16} at 16 samples against {s1} at 1"
        );
        let (x, y) = (rewards(&f, 64, 1), rewards(&f, 64, 2));
        let gap = x.iter().zip(&y).map(|(p, q)| (p - q).abs()).sum::<f64>() / x.len() as f64;
        assert!(
            gap < 0.4 * s1,
            "two 64-sample means differ by {gap} (one draw: {s1})"
        );
    }

    #[test]
    fn a_reward_sample_count_outside_its_range_is_refused() {
        for k in [0, crate::imitation::MAX_REWARD_SAMPLES + 1] {
            let cfg = DiscConfig {
                reward_samples: k,
                ..DiscConfig::default()
            };
            let e = cfg.validate().unwrap_err().to_string();
            assert!(
                e.contains("disc.reward_samples") && e.contains("1 to 64"),
                "{e}"
            );
        }
    }
}

//! Evaluation of a policy: episode returns on an environment, with frozen normalisation; and
//! the one place where a frozen policy turns raw observations into clipped actions.
use crate::normalize::ObsNormalizer;
use crate::policy::ActorCritic;
use crate::Result;
use irgail_core::{BoxSpace, Env};
use rand::{Rng, SeedableRng};
use serde::Serialize;

/// A trained policy frozen for rollouts: normalise the raw observation with the statistics it
/// was trained with (if it used any), act, clip to the action space. Every rollout of a saved
/// policy (evaluation, demonstrations, figures, the Python `predict`) goes through here.
pub struct FrozenPolicy<'a> {
    policy: &'a ActorCritic,
    obs_norm: Option<&'a ObsNormalizer>,
    space: BoxSpace,
    norm: Vec<f32>,
}

impl<'a> FrozenPolicy<'a> {
    /// `policy` with its observation normaliser (`None`: observations go in raw), clipping to
    /// `space`.
    pub fn new(
        policy: &'a ActorCritic,
        obs_norm: Option<&'a ObsNormalizer>,
        space: BoxSpace,
    ) -> Self {
        Self {
            policy,
            obs_norm,
            space,
            norm: Vec::new(),
        }
    }

    /// The clipped actions for raw observations `obs` (one or more rows, row-major): the
    /// policy's mean when `deterministic`, else a sample drawn from `rng`.
    pub fn act(
        &mut self,
        obs: &[f64],
        rng: &mut impl Rng,
        deterministic: bool,
    ) -> Result<Vec<f64>> {
        match self.obs_norm {
            Some(n) => n.normalize_into(obs, &mut self.norm),
            None => {
                self.norm.clear();
                self.norm.extend(obs.iter().map(|&x| x as f32));
            }
        }
        let acted = self.policy.act(&self.norm, rng, deterministic)?;
        let mut a: Vec<f64> = acted.actions.iter().map(|&x| x as f64).collect();
        for row in a.chunks_mut(self.space.dim().max(1)) {
            self.space.clip(row);
        }
        Ok(a)
    }
}

/// Returns and lengths of evaluation episodes.
#[derive(Debug, Clone, Serialize)]
pub struct EvalResult {
    /// Return of each episode.
    pub returns: Vec<f64>,
    /// Length of each episode.
    pub lengths: Vec<usize>,
}

impl EvalResult {
    /// (mean, population std) of the returns.
    pub fn return_mean_std(&self) -> (f64, f64) {
        mean_std(&self.returns)
    }
    /// (mean, population std) of the lengths.
    pub fn length_mean_std(&self) -> (f64, f64) {
        mean_std(&self.lengths.iter().map(|&l| l as f64).collect::<Vec<_>>())
    }
}

/// (mean, population std) of a sample.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len().max(1) as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

/// Runs `episodes` episodes of `policy` on `env` (reset seeds `seed`, `seed + 1`, …), actions
/// clipped to the action space; the mean action when `deterministic`.
pub fn evaluate<E: Env + ?Sized>(
    policy: &ActorCritic,
    obs_norm: Option<&ObsNormalizer>,
    env: &mut E,
    episodes: usize,
    seed: u64,
    deterministic: bool,
) -> Result<EvalResult> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0xe7a1);
    let mut frozen = FrozenPolicy::new(policy, obs_norm, env.action_space().clone());
    let mut out = EvalResult {
        returns: Vec::new(),
        lengths: Vec::new(),
    };
    for e in 0..episodes {
        let mut obs = env.reset(Some(seed + e as u64));
        let (mut ret, mut len) = (0.0, 0);
        loop {
            let a = frozen.act(&obs, &mut rng, deterministic)?;
            let s = env.step(&a)?;
            ret += s.reward;
            len += 1;
            obs = s.obs;
            if s.terminated || s.truncated {
                break;
            }
        }
        out.returns.push(ret);
        out.lengths.push(len);
    }
    Ok(out)
}

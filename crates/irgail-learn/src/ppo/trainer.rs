//! The PPO training loop: collect a rollout, compute advantages, update for several epochs.
use super::fused;
use super::loss::{explained_variance, normalize_advantages};
use super::{PpoConfig, Rollout};
use crate::adam::Adam;
use crate::gae::{compute_gae, GaeInput};
use crate::normalize::{ObsNormalizer, RewardScaler};
use crate::policy::ActorCritic;
use crate::{LearnError, Result};
use candle_core::{Device, Tensor};
use irgail_core::{Env, ThreadedVecEnv, VecStep, TIME_LIMIT};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::time::Instant;

/// Episodes kept for the "recent return" statistics.
const RECENT: usize = 20;

/// Everything besides the weights that a resumed run needs (saved as JSON next to them).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PpoState {
    /// The hyperparameters.
    pub cfg: PpoConfig,
    /// Seed of the run.
    pub seed: u64,
    /// Environment steps taken.
    pub global_step: u64,
    /// Updates done.
    pub update: usize,
    /// Updates planned (for learning-rate annealing).
    pub total_updates: usize,
    /// Adam steps taken.
    pub adam_step: usize,
    /// Observation statistics.
    pub obs_norm: ObsNormalizer,
    /// Reward statistics.
    pub rew_scaler: RewardScaler,
    /// Random generator of actions and minibatches (PCG32: its 64-bit state serialises to JSON).
    pub rng: Pcg32,
    /// Returns and lengths of the most recent finished episodes.
    pub recent: VecDeque<(f64, usize)>,
    /// The episodes under way when the checkpoint was written (only in saved states, from
    /// [`Ppo::checkpoint_state`]; absent in older checkpoints and for envs without snapshots, whose
    /// resumed runs start fresh episodes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<EpisodesUnderWay>,
}

/// The environments' episodes under way, for a resume that continues them bit for bit.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EpisodesUnderWay {
    /// Each environment's [`Env::snapshot`].
    pub envs: Vec<serde_json::Value>,
    /// Each episode's return so far.
    pub returns: Vec<f64>,
    /// Each episode's length so far.
    pub lengths: Vec<usize>,
    /// Steps since each environment's last reset, for `train_horizon` (differs from `lengths`
    /// only when the horizon cut an episode; missing in older checkpoints: `lengths`).
    #[serde(default)]
    pub segments: Vec<usize>,
}

/// Statistics of one update (one row of the training log).
#[derive(Debug, Clone, Default, Serialize)]
pub struct UpdateStats {
    /// Update index (1-based).
    pub update: usize,
    /// Environment steps so far.
    pub global_step: u64,
    /// Mean return of the recent finished episodes (NaN before the first).
    pub episode_return: f64,
    /// Mean length of the recent finished episodes.
    pub episode_length: f64,
    /// Episodes finished in this rollout.
    pub episodes: usize,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Last minibatch's policy loss.
    pub policy_loss: f64,
    /// Last minibatch's value loss.
    pub value_loss: f64,
    /// Policy entropy.
    pub entropy: f64,
    /// Approximate KL (CleanRL's k3 estimator), last minibatch.
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped, over the update.
    pub clip_fraction: f64,
    /// Explained variance of the values before the update.
    pub explained_variance: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Environment steps per second over this iteration.
    pub steps_per_second: f64,
    /// Seconds spent collecting the rollout.
    pub rollout_seconds: f64,
    /// Seconds spent in the update.
    pub update_seconds: f64,
}

/// What a learner's files are saved as: `checkpoint.*` resumes the run (with the episodes under
/// way), `policy.*` is the finished policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Saved {
    /// `checkpoint.{json,safetensors}`.
    Checkpoint,
    /// `policy.{json,safetensors}`.
    Policy,
}

impl Saved {
    /// The files' stem.
    pub fn stem(self) -> &'static str {
        match self {
            Saved::Checkpoint => "checkpoint",
            Saved::Policy => "policy",
        }
    }
}

/// A PPO learner on a vectorised environment.
pub struct Ppo<E: Env> {
    /// Networks.
    pub policy: ActorCritic,
    /// Run state (config, statistics, counters, random generator).
    pub state: PpoState,
    opt: Adam,
    venv: ThreadedVecEnv<E>,
    /// The update's second thread when the env pool has none (one env, `env_threads` ≥ 2).
    update_pool: Option<irgail_core::fork_join::ForkJoin>,
    obs: Vec<f64>,
    low: Vec<f64>,
    high: Vec<f64>,
    /// Return and length of each env's logged episode: segments cut by `train_horizon` are
    /// joined up to the environment's 1000-step limit, so that logged returns keep the
    /// evaluation's scale.
    ep_return: Vec<f64>,
    ep_len: Vec<usize>,
    /// Steps since each env's last reset (what `train_horizon` limits).
    seg_len: Vec<usize>,
    last_finished: usize,
}

impl<E: Env> Ppo<E> {
    /// A new learner on `envs` (`cfg.num_envs` of them) for `total_steps` environment steps.
    pub fn new(
        cfg: PpoConfig,
        envs: Vec<E>,
        total_steps: u64,
        seed: u64,
        device: &Device,
    ) -> Result<Self> {
        cfg.validate()?;
        if envs.len() != cfg.num_envs {
            return Err(LearnError::config(
                "num_envs",
                cfg.num_envs,
                format!("{} environments were given", envs.len()),
            ));
        }
        let (obs_dim, act_dim) = (envs[0].obs_dim(), envs[0].act_dim());
        let policy = ActorCritic::new(obs_dim, act_dim, &cfg.net, seed, device)?;
        let total_updates = (total_steps as usize).div_ceil(cfg.batch_size()).max(1);
        let state = PpoState {
            obs_norm: ObsNormalizer::new(obs_dim, cfg.obs_clip),
            rew_scaler: RewardScaler::new(cfg.num_envs, cfg.gamma, cfg.reward_clip),
            rng: Pcg32::seed_from_u64(seed ^ 0x5eed),
            cfg,
            seed,
            global_step: 0,
            update: 0,
            total_updates,
            adam_step: 0,
            recent: VecDeque::new(),
            episodes: None,
        };
        Self::assemble(policy, state, envs)
    }

    fn assemble(policy: ActorCritic, mut state: PpoState, envs: Vec<E>) -> Result<Self> {
        let vars = policy
            .vars
            .data()
            .lock()
            .expect("var map lock")
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let opt = Adam::new(vars, state.cfg.learning_rate, state.cfg.adam_eps)?;
        let space = envs[0].action_space().clone();
        let n = envs.len();
        let mut venv = ThreadedVecEnv::new(envs, state.cfg.env_threads)?;
        // The update splits into two halves (actor, critic) whatever the env count.
        let update_pool = if venv.pool().is_none() && state.cfg.env_threads >= 2 {
            Some(
                irgail_core::fork_join::ForkJoin::new(2).map_err(|source| LearnError::Io {
                    context: "starting the PPO update's second thread".into(),
                    source,
                })?,
            )
        } else {
            None
        };
        let (obs, ep_return, ep_len, seg_len) = match state.episodes.take() {
            // A checkpoint with its episodes under way continues them.
            Some(e) => {
                let bad = |why: String| LearnError::Checkpoint {
                    path: "(episodes under way)".into(),
                    why,
                };
                let sizes = [e.envs.len(), e.returns.len(), e.lengths.len()];
                if sizes != [n; 3] {
                    return Err(bad(format!(
                        "{sizes:?} snapshots / returns / lengths for a run of {n} environments"
                    )));
                }
                let mut obs = Vec::new();
                for (i, (env, snap)) in venv.envs_mut().iter_mut().zip(&e.envs).enumerate() {
                    let o = env
                        .restore(snap)
                        .map_err(|err| bad(format!("environment {i}: {err}")))?;
                    obs.extend(o);
                }
                let segments = if e.segments.is_empty() {
                    e.lengths.clone()
                } else {
                    e.segments
                };
                if segments.len() != n {
                    return Err(bad(format!(
                        "{} segment lengths for a run of {n} environments",
                        segments.len()
                    )));
                }
                (obs, e.returns, e.lengths, segments)
            }
            // Otherwise (a new run, or an older checkpoint) fresh resets, seeded by (seed, update).
            None => (
                venv.reset(state.seed.wrapping_add((state.update as u64) << 20)),
                vec![0.0; n],
                vec![0; n],
                vec![0; n],
            ),
        };
        Ok(Self {
            policy,
            state,
            opt,
            venv,
            update_pool,
            obs,
            low: space.low,
            high: space.high,
            ep_return,
            ep_len,
            seg_len,
            last_finished: 0,
        })
    }

    /// The state to save in a checkpoint: [`Ppo::state`] with the episodes under way, when every
    /// environment can snapshot itself, so that [`Ppo::restore`] continues the run bit for bit.
    pub fn checkpoint_state(&self) -> PpoState {
        let mut state = self.state.clone();
        let envs: Option<Vec<_>> = self.venv.envs().iter().map(|e| e.snapshot()).collect();
        state.episodes = envs.map(|envs| EpisodesUnderWay {
            envs,
            returns: self.ep_return.clone(),
            lengths: self.ep_len.clone(),
            segments: self.seg_len.clone(),
        });
        state
    }

    /// The state to save as `kind`: a checkpoint's holds the episodes under way
    /// ([`Ppo::checkpoint_state`]), a finished policy's does not.
    pub fn saved_state(&self, kind: Saved) -> PpoState {
        match kind {
            Saved::Checkpoint => self.checkpoint_state(),
            Saved::Policy => self.state.clone(),
        }
    }

    /// Rebuilds a learner from saved weights (`tensors`, as from [`Ppo::tensors`]) and state.
    pub fn restore(
        state: PpoState,
        tensors: &std::collections::HashMap<String, Tensor>,
        envs: Vec<E>,
        device: &Device,
    ) -> Result<Self> {
        let (obs_dim, act_dim) = (envs[0].obs_dim(), envs[0].act_dim());
        let policy = ActorCritic::new(obs_dim, act_dim, &state.cfg.net, state.seed, device)?;
        load_vars(&policy, tensors)?;
        let adam_step = state.adam_step;
        let mut me = Self::assemble(policy, state, envs)?;
        me.opt
            .restore(adam_step, |k| tensors.get(k).cloned())
            .map_err(|why| LearnError::Checkpoint {
                path: "(weights)".into(),
                why,
            })?;
        Ok(me)
    }

    /// All tensors to save: the networks' parameters and the optimiser's moments.
    pub fn tensors(&self) -> Result<Vec<(String, Tensor)>> {
        let mut out: Vec<(String, Tensor)> = self
            .policy
            .vars
            .data()
            .lock()
            .expect("var map lock")
            .iter()
            .map(|(k, v)| (k.clone(), v.as_tensor().clone()))
            .collect();
        out.extend(self.opt.state()?);
        out.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(out)
    }

    /// The environments.
    pub fn envs(&self) -> &[E] {
        self.venv.envs()
    }

    /// Whether the planned number of updates is done.
    pub fn finished(&self) -> bool {
        self.state.update >= self.state.total_updates
    }

    /// Collects `num_steps` steps on every environment with the current policy.
    pub fn collect(&mut self) -> Result<Rollout> {
        let (n, t_max) = (self.state.cfg.num_envs, self.state.cfg.num_steps);
        let (od, ad) = (self.policy.obs_dim(), self.policy.act_dim());
        let mut r = Rollout {
            num_envs: n,
            obs_dim: od,
            act_dim: ad,
            ..Default::default()
        };
        let mut norm = Vec::with_capacity(n * od);
        let mut final_norm = Vec::new();
        let mut finished_this_rollout = 0;
        for _ in 0..t_max {
            if self.state.cfg.norm_obs {
                self.state.obs_norm.rms.update(&self.obs);
            }
            self.normalize(&self.obs, &mut norm);
            let acted = self.policy.act(&norm, &mut self.state.rng, false)?;
            let mut env_actions: Vec<f64> = acted.actions.iter().map(|&a| a as f64).collect();
            if self.state.cfg.clip_actions {
                for (k, a) in env_actions.iter_mut().enumerate() {
                    *a = a.clamp(self.low[k % ad], self.high[k % ad]);
                }
            }
            let mut step = self.venv.step(&env_actions)?;
            // Which envs the horizon cut (empty, without allocating, when there is none).
            let cut = match self.state.cfg.train_horizon {
                Some(h) => self.truncate_at_horizon(&mut step, h, od),
                None => Vec::new(),
            };
            let joined = !cut.is_empty();
            r.obs_raw.extend_from_slice(&self.obs);
            r.obs.extend_from_slice(&norm);
            r.actions.extend_from_slice(&acted.actions);
            r.env_actions.extend_from_slice(&env_actions);
            r.log_probs.extend_from_slice(&acted.log_probs);
            r.values.extend_from_slice(&acted.values);
            r.rewards.extend_from_slice(&step.rewards);
            // The observation that followed each step, before auto-reset.
            let mut ended = Vec::new();
            for i in 0..n {
                let was_cut = cut.get(i) == Some(&true);
                let next = step.final_obs[i]
                    .as_deref()
                    .unwrap_or(&step.obs[i * od..(i + 1) * od]);
                r.next_obs_raw.extend_from_slice(next);
                let end = step.terminated[i] || step.truncated[i];
                r.terminated.push(step.terminated[i]);
                r.ends.push(end);
                self.ep_return[i] += step.rewards[i];
                self.ep_len[i] += 1;
                self.seg_len[i] += 1;
                if end {
                    ended.push(i);
                    self.seg_len[i] = 0;
                }
                // A cut segment continues the logged episode, which ends at the environment's
                // limit (a horizon that does not divide it ends one mid-segment).
                if (end && !was_cut) || (joined && self.ep_len[i] >= TIME_LIMIT) {
                    self.state
                        .recent
                        .push_back((self.ep_return[i], self.ep_len[i]));
                    if self.state.recent.len() > RECENT {
                        self.state.recent.pop_front();
                    }
                    finished_this_rollout += 1;
                    self.ep_return[i] = 0.0;
                    self.ep_len[i] = 0;
                }
            }
            // Next values: V(s_{t+1}) is the next step's value, except where an episode ended:
            // there, the value of the final observation (used only when truncated).
            r.next_values.extend(std::iter::repeat_n(f32::NAN, n));
            if !ended.is_empty() {
                let finals: Vec<f64> = ended
                    .iter()
                    .flat_map(|&i| {
                        step.final_obs[i]
                            .clone()
                            .expect("ended envs have a final obs")
                    })
                    .collect();
                self.normalize(&finals, &mut final_norm);
                let v = self.policy.values(&final_norm)?;
                let base = r.next_values.len() - n;
                for (&i, v) in ended.iter().zip(v) {
                    r.next_values[base + i] = v;
                }
            }
            self.obs = step.obs;
            self.state.global_step += n as u64;
        }
        // Fill the remaining next values from the following step's values, and the last row by
        // bootstrapping from the current observation.
        self.normalize(&self.obs.clone(), &mut norm);
        let last = self.policy.values(&norm)?;
        let len = r.next_values.len();
        for k in 0..len {
            if r.next_values[k].is_nan() {
                r.next_values[k] = if k + n < len {
                    r.values[k + n]
                } else {
                    last[k + n - len]
                };
            }
        }
        self.last_finished = finished_this_rollout;
        Ok(r)
    }

    /// Ends every episode that reaches `horizon` steps (with `train_horizon_random`: each episode
    /// that did not end, with probability 1 / `horizon`, one draw of the run's generator per
    /// such env) with this step as a truncation: its last observation becomes the final one
    /// (bootstrapped) and the env starts a new episode, continuing its reset stream as an
    /// auto-reset does. Returns which envs it cut.
    fn truncate_at_horizon(&mut self, step: &mut VecStep, horizon: usize, od: usize) -> Vec<bool> {
        let random = self.state.cfg.train_horizon_random;
        let mut cut = vec![false; self.seg_len.len()];
        for (i, c) in cut.iter_mut().enumerate() {
            let ended = step.terminated[i] || step.truncated[i];
            if ended {
                continue;
            }
            let reached = if random {
                self.state.rng.random::<f64>() * (horizon as f64) < 1.0
            } else {
                self.seg_len[i] + 1 >= horizon
            };
            if !reached {
                continue;
            }
            *c = true;
            let last = &mut step.obs[i * od..(i + 1) * od];
            let first = self.venv.envs_mut()[i].reset(None);
            step.final_obs[i] = Some(last.to_vec());
            last.copy_from_slice(&first);
            step.truncated[i] = true;
        }
        cut
    }

    fn normalize(&self, raw: &[f64], out: &mut Vec<f32>) {
        if self.state.cfg.norm_obs {
            self.state.obs_norm.normalize_into(raw, out);
        } else {
            out.clear();
            out.extend(raw.iter().map(|&x| x as f32));
        }
    }

    /// The rewards PPO trains on for an expert: the environment's, scaled if configured.
    pub fn training_rewards(&mut self, r: &Rollout) -> Vec<f64> {
        self.scale_rewards(r.rewards.clone(), r)
    }

    /// Per-transition `rewards` (`[T, N]`, e.g. an imitation reward) scaled by the running std
    /// of the discounted return if configured; `r` gives the episode ends.
    pub fn scale_rewards(&mut self, rewards: Vec<f64>, r: &Rollout) -> Vec<f64> {
        let mut out = rewards;
        if self.state.cfg.norm_reward {
            let n = r.num_envs;
            for (rew, ends) in out.chunks_mut(n).zip(r.ends.chunks(n)) {
                self.state.rew_scaler.scale(rew, ends);
            }
        }
        out
    }

    /// One PPO update on `r` with per-transition `rewards` (`[T, N]`).
    pub fn update(
        &mut self,
        r: &Rollout,
        rewards: &[f64],
        rollout_seconds: f64,
    ) -> Result<UpdateStats> {
        let start = Instant::now();
        let cfg = self.state.cfg.clone();
        let n = r.num_envs;
        let rewards: Vec<f32> = rewards.iter().map(|&x| x as f32).collect();
        let gae = GaeInput {
            rewards: &rewards,
            values: &r.values,
            next_values: &r.next_values,
            terminated: &r.terminated,
            ends: &r.ends,
            num_envs: n,
        };
        let (adv, returns) = compute_gae(&gae, cfg.gamma as f32, cfg.gae_lambda as f32);
        let lr = if cfg.anneal_lr {
            cfg.learning_rate * (1.0 - self.state.update as f64 / self.state.total_updates as f64)
        } else {
            cfg.learning_rate
        };
        self.opt.lr = lr;
        let batch = r.len();
        let mb = cfg.minibatch_size();
        let (od, ad) = (r.obs_dim, r.act_dim);
        let dev = self.policy.device().clone();
        let mut idx: Vec<usize> = (0..batch).collect();
        let mut stats = UpdateStats {
            explained_variance: explained_variance(&r.values, &returns),
            ..Default::default()
        };
        let (mut clipped, mut seen, mut norms, mut n_steps) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        'epochs: for _ in 0..cfg.update_epochs {
            idx.shuffle(&mut self.state.rng);
            for chunk in idx.chunks(mb) {
                if chunk.len() < mb {
                    continue;
                }
                let gather = |src: &[f32], w: usize| -> Vec<f32> {
                    chunk
                        .iter()
                        .flat_map(|&i| src[i * w..(i + 1) * w].iter().copied())
                        .collect()
                };
                // The actor's and the critic's losses share no parameter, so each is
                // back-propagated on its own, on two threads where the env pool has two; the
                // summed gradients equal those of pg_loss + vf·v_loss. The losses are fused candle
                // ops with analytic gradients (see fused.rs). Each half gathers its own inputs and
                // drops its own graph, so the calling thread does as little as possible alone.
                let (policy, opt) = (&self.policy, &self.opt);
                let obs_batch = || Tensor::from_vec(gather(&r.obs, od), (mb, od), &dev);
                let actor = || -> Result<_> {
                    let mut a = gather(&adv, 1);
                    if cfg.norm_adv {
                        a = normalize_advantages(&a);
                    }
                    let (pg_loss, diag) = fused::policy_loss(
                        &policy.mean(&obs_batch()?)?,
                        policy.log_std(),
                        fused::PolicyLoss {
                            actions: gather(&r.actions, ad),
                            old_log_probs: gather(&r.log_probs, 1),
                            advantages: a,
                            clip: cfg.clip_coef,
                            ent_coef: cfg.ent_coef,
                            diagnostics: Default::default(),
                        },
                    )?;
                    let grads = opt.read_grads(&pg_loss.backward()?)?;
                    Ok((pg_loss.to_scalar::<f32>()?, diag, grads))
                };
                let critic = || -> Result<_> {
                    let v_loss = fused::value_loss(
                        &policy.value(&obs_batch()?)?,
                        fused::ValueLoss {
                            old_values: gather(&r.values, 1),
                            returns: gather(&returns, 1),
                            clip: cfg.clip_vloss.then_some(cfg.clip_coef),
                        },
                    )?;
                    let scaled = (&v_loss * cfg.vf_coef)?;
                    let grads = opt.read_grads(&scaled.backward()?)?;
                    Ok((
                        v_loss.to_scalar::<f32>()?,
                        scaled.to_scalar::<f32>()?,
                        grads,
                    ))
                };
                // The critic on the pool's worker, the actor on this thread.
                let pool = self.venv.pool().or(self.update_pool.as_ref());
                let (critic, actor) = irgail_core::fork_join::both(pool, critic, actor);
                let ((pg_loss, diag, actor_grads), (v_loss, scaled_v, critic_grads)) =
                    (actor?, critic?);
                let loss_value = pg_loss + scaled_v;
                if !loss_value.is_finite() {
                    return Err(LearnError::Diverged {
                        update: self.state.update + 1,
                        what: format!("the PPO loss ({loss_value})"),
                    });
                }
                // Each half's variables are updated on the thread that computed their gradients.
                let norm = self.opt.step_parts(
                    vec![actor_grads, critic_grads],
                    Some(cfg.max_grad_norm),
                    pool,
                )?;
                let d = *diag.lock().expect("diagnostics lock");
                let kl = d.approx_kl;
                clipped += d.clipped as f64;
                seen += mb as f64;
                norms += norm;
                n_steps += 1.0;
                stats.policy_loss = d.pg_loss;
                stats.value_loss = v_loss as f64;
                stats.entropy = d.entropy;
                stats.approx_kl = kl;
                if cfg.target_kl.is_some_and(|t| kl > t) {
                    break 'epochs;
                }
            }
        }
        self.check_parameters()?;
        self.state.update += 1;
        self.state.adam_step = self.opt.step;
        let update_seconds = start.elapsed().as_secs_f64();
        let (ret, len) = self.recent_means();
        stats.update = self.state.update;
        stats.global_step = self.state.global_step;
        stats.episode_return = ret;
        stats.episode_length = len;
        stats.episodes = self.last_finished;
        stats.learning_rate = lr;
        stats.clip_fraction = clipped / seen.max(1.0);
        stats.grad_norm = norms / n_steps.max(1.0);
        stats.rollout_seconds = rollout_seconds;
        stats.update_seconds = update_seconds;
        stats.steps_per_second = batch as f64 / (rollout_seconds + update_seconds);
        Ok(stats)
    }

    /// Collect, scale the environment rewards, update: one training iteration of an expert.
    pub fn train_iteration(&mut self) -> Result<UpdateStats> {
        let t = Instant::now();
        let r = self.collect()?;
        let rewards = self.training_rewards(&r);
        let rollout_seconds = t.elapsed().as_secs_f64();
        self.update(&r, &rewards, rollout_seconds)
    }

    /// Mean (return, length) of the recent finished episodes (NaN before the first).
    pub fn recent_means(&self) -> (f64, f64) {
        let k = self.state.recent.len() as f64;
        if k == 0.0 {
            return (f64::NAN, f64::NAN);
        }
        (
            self.state.recent.iter().map(|e| e.0).sum::<f64>() / k,
            self.state.recent.iter().map(|e| e.1 as f64).sum::<f64>() / k,
        )
    }

    fn check_parameters(&self) -> Result<()> {
        for (name, t) in self.policy.vars.data().lock().expect("var map lock").iter() {
            let s = t.as_tensor().sqr()?.sum_all()?.to_scalar::<f32>()?;
            if !s.is_finite() {
                return Err(LearnError::Diverged {
                    update: self.state.update + 1,
                    what: format!("parameter {name}"),
                });
            }
        }
        Ok(())
    }
}

/// Copies saved tensors into the policy's variables, checking names and shapes.
pub fn load_vars(
    policy: &ActorCritic,
    tensors: &std::collections::HashMap<String, Tensor>,
) -> Result<()> {
    crate::checkpoint::load_into(&policy.vars, "", tensors).map_err(|why| LearnError::Checkpoint {
        path: "(weights)".into(),
        why,
    })
}

//! N environments stepped in parallel on a dedicated thread pool.
//!
//! # Auto-reset semantics (Stable-Baselines3 style)
//! When an environment's episode ends in [`ThreadedVecEnv::step`] (terminated or truncated), it is
//! reset at once with `reset(None)` (its own random stream continues). The returned [`VecStep`]
//! then holds, for that env, the reward and flags of the step that ended the episode, the **first
//! observation of the next episode** in `obs`, and the last observation of the finished episode in
//! `final_obs` (for bootstrapping a truncated episode). Environment `i` is seeded with `seed + i`
//! by [`ThreadedVecEnv::reset`].
use crate::fork_join::ForkJoin;
use crate::{Env, EnvError, Step, StepInfo};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// The result of one vectorised step; per-env vectors are indexed by env, `obs` is flat
/// `[num_envs * obs_dim]`, row-major.
#[derive(Debug, Clone, Default)]
pub struct VecStep {
    /// Observations after the step (after auto-reset where an episode ended).
    pub obs: Vec<f64>,
    /// Rewards of the step.
    pub rewards: Vec<f64>,
    /// Terminated flags of the step.
    pub terminated: Vec<bool>,
    /// Truncated flags of the step.
    pub truncated: Vec<bool>,
    /// For envs whose episode ended: the last observation of that episode.
    pub final_obs: Vec<Option<Vec<f64>>>,
    /// Per-env step info (reward terms, instability flag).
    pub infos: Vec<StepInfo>,
}

/// Environments of one family (any mix of configurations with equal dimensions), stepped on
/// `threads` threads (the caller and `threads − 1` workers of a [`ForkJoin`] pool). With one
/// thread, steps run on the caller's thread.
pub struct ThreadedVecEnv<E: Env> {
    envs: Vec<E>,
    pool: Option<ForkJoin>,
    obs_dim: usize,
    act_dim: usize,
}

/// One env's share of a vectorised step: the env, its action, its result.
type Slot<'a, E, T> = (&'a mut E, &'a [f64], Option<T>);

struct EnvOut {
    obs: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    final_obs: Option<Vec<f64>>,
    info: StepInfo,
}

fn step_one<E: Env>(env: &mut E, action: &[f64]) -> Result<EnvOut, EnvError> {
    let s = env.step(action)?;
    let (obs, final_obs) = if s.done() {
        (env.reset(None), Some(s.obs))
    } else {
        (s.obs, None)
    };
    Ok(EnvOut {
        obs,
        reward: s.reward,
        terminated: s.terminated,
        truncated: s.truncated,
        final_obs,
        info: s.info,
    })
}

impl<E: Env> ThreadedVecEnv<E> {
    /// Wraps `envs` (at least one); all must share observation and action dimensions.
    pub fn new(envs: Vec<E>, threads: usize) -> Result<Self, EnvError> {
        let first = envs
            .first()
            .ok_or_else(|| EnvError::Backend("a vectorised env needs at least one env".into()))?;
        let (obs_dim, act_dim) = (first.obs_dim(), first.act_dim());
        for (index, e) in envs.iter().enumerate() {
            if (e.obs_dim(), e.act_dim()) != (obs_dim, act_dim) {
                return Err(EnvError::MixedDims {
                    index,
                    expected: (obs_dim, act_dim),
                    got: (e.obs_dim(), e.act_dim()),
                });
            }
        }
        let threads = threads.clamp(1, envs.len());
        let pool = if threads > 1 {
            let p = ForkJoin::new(threads)
                .map_err(|e| EnvError::Backend(format!("cannot start env threads: {e}")))?;
            Some(p)
        } else {
            None
        };
        Ok(Self {
            envs,
            pool,
            obs_dim,
            act_dim,
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }
    /// Observation dimension of each env.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action dimension of each env.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }
    /// The wrapped environments.
    pub fn envs(&self) -> &[E] {
        &self.envs
    }
    /// The env threads' pool (none with one thread), for other work between steps.
    pub fn pool(&self) -> Option<&ForkJoin> {
        self.pool.as_ref()
    }
    /// Mutable access to the wrapped environments.
    pub fn envs_mut(&mut self) -> &mut [E] {
        &mut self.envs
    }

    /// Resets every env, env `i` with seed `seed + i`; returns the flat first observations.
    pub fn reset(&mut self, seed: u64) -> Vec<f64> {
        self.envs
            .iter_mut()
            .enumerate()
            .flat_map(|(i, e)| e.reset(Some(seed.wrapping_add(i as u64))))
            .collect()
    }

    /// Steps every env with its row of `actions` (flat `[num_envs * act_dim]`), auto-resetting
    /// finished episodes (see the module docs).
    pub fn step(&mut self, actions: &[f64]) -> Result<VecStep, EnvError> {
        self.check_actions(actions)?;
        let n = self.envs.len();
        let outs = self.map_envs(actions, &[], step_one);
        let mut out = VecStep {
            obs: Vec::with_capacity(n * self.obs_dim),
            ..Default::default()
        };
        for o in outs {
            let o = o.expect("no env is skipped")?;
            out.obs.extend_from_slice(&o.obs);
            out.rewards.push(o.reward);
            out.terminated.push(o.terminated);
            out.truncated.push(o.truncated);
            out.final_obs.push(o.final_obs);
            out.infos.push(o.info);
        }
        Ok(out)
    }

    /// Steps the envs whose `skip` entry is false (all when `skip` is empty) with their rows of
    /// `actions`, **without** auto-reset: a finished env stays finished until the caller resets
    /// it. Skipped envs give `None`. For front ends with other auto-reset rules (Gymnasium's
    /// next-step mode in the Python package).
    pub fn step_without_reset(
        &mut self,
        actions: &[f64],
        skip: &[bool],
    ) -> Result<Vec<Option<Step>>, EnvError> {
        self.check_actions(actions)?;
        if !skip.is_empty() && skip.len() != self.envs.len() {
            return Err(EnvError::Backend(format!(
                "skip mask has {} entries for {} envs",
                skip.len(),
                self.envs.len()
            )));
        }
        self.map_envs(actions, skip, |e, a| e.step(a))
            .into_iter()
            .map(Option::transpose)
            .collect()
    }

    fn check_actions(&self, actions: &[f64]) -> Result<(), EnvError> {
        let (n, dim) = (self.envs.len(), self.act_dim);
        if actions.len() != n * dim {
            return Err(EnvError::VecActionDim {
                num_envs: n,
                dim,
                got: actions.len(),
            });
        }
        Ok(())
    }

    /// `f(env, its action row)` for every env not skipped, on the pool's threads; results in env
    /// order.
    fn map_envs<T: Send>(
        &mut self,
        actions: &[f64],
        skip: &[bool],
        f: impl Fn(&mut E, &[f64]) -> T + Sync,
    ) -> Vec<Option<T>> {
        let dim = self.act_dim;
        let skipped = |i: usize| skip.get(i).copied().unwrap_or(false);
        match &self.pool {
            None => self
                .envs
                .iter_mut()
                .zip(actions.chunks(dim))
                .enumerate()
                .map(|(i, (e, a))| (!skipped(i)).then(|| f(e, a)))
                .collect(),
            Some(pool) => {
                // Threads (the caller included) take envs one at a time from a shared counter, so
                // a slower core or a costlier env (a reset, a contact-rich step) balances itself.
                let slots: Vec<Mutex<Slot<'_, E, T>>> = self
                    .envs
                    .iter_mut()
                    .zip(actions.chunks(dim))
                    .map(|(e, a)| Mutex::new((e, a, None)))
                    .collect();
                let next = AtomicUsize::new(0);
                pool.run(&|_| loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(slot) = slots.get(i) else { break };
                    if skipped(i) {
                        continue;
                    }
                    let mut guard = slot.lock().expect("each env is taken by one thread");
                    let (env, action, out) = &mut *guard;
                    *out = Some(f(&mut **env, action));
                });
                slots
                    .into_iter()
                    .map(|s| s.into_inner().expect("env lock").2)
                    .collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::PointMass;

    #[test]
    fn finished_episodes_reset_and_report_their_final_observation() {
        let envs: Vec<PointMass> = (0..3).map(|i| PointMass::new(2 + i)).collect();
        let mut v = ThreadedVecEnv::new(envs, 2).unwrap();
        let obs0 = v.reset(10);
        assert_eq!(obs0.len(), 6);
        let s1 = v.step(&[0.5, 0.5, 0.5]).unwrap();
        assert!(s1.final_obs.iter().all(Option::is_none));
        let s2 = v.step(&[0.5, 0.5, 0.5]).unwrap();
        // Env 0 (limit 2) was truncated and reset: obs is a fresh start (v = 0), final_obs the end.
        assert_eq!(s2.truncated, vec![true, false, false]);
        let fin = s2.final_obs[0].as_ref().unwrap();
        assert!(
            fin[1] > 0.0 && s2.obs[1] == 0.0,
            "final {fin:?}, new {:?}",
            &s2.obs[..2]
        );
        assert_eq!(v.envs()[0].elapsed(), 0);
        assert_eq!(v.envs()[1].elapsed(), 2);
    }

    #[test]
    fn threads_do_not_change_results() {
        let run = |threads| {
            let mut v =
                ThreadedVecEnv::new((0..5).map(|_| PointMass::new(7)).collect(), threads).unwrap();
            let mut obs = v.reset(1);
            for t in 0..20 {
                let acts: Vec<f64> = (0..5).map(|i| ((t * 5 + i) as f64 * 0.37).sin()).collect();
                obs = v.step(&acts).unwrap().obs;
            }
            obs
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn step_without_reset_skips_and_leaves_finished_envs_alone() {
        for threads in [1, 2] {
            let mut v =
                ThreadedVecEnv::new(vec![PointMass::new(2), PointMass::new(9)], threads).unwrap();
            v.reset(3);
            let a = v.step_without_reset(&[0.5, 0.5], &[]).unwrap();
            assert!(a.iter().all(|s| s.as_ref().is_some_and(|s| !s.done())));
            // Env 1 skipped: only env 0 moves, and it reaches its limit of 2 steps.
            let b = v.step_without_reset(&[0.5, 0.5], &[false, true]).unwrap();
            assert!(b[0].as_ref().unwrap().truncated && b[1].is_none());
            assert_eq!(v.envs()[0].elapsed(), 2, "not reset");
            assert_eq!(v.envs()[1].elapsed(), 1, "not stepped");
            assert!(v.step_without_reset(&[0.5, 0.5], &[true]).is_err());
        }
    }

    #[test]
    fn wrong_action_buffer_is_an_error() {
        let mut v = ThreadedVecEnv::new(vec![PointMass::new(5), PointMass::new(5)], 1).unwrap();
        v.reset(0);
        assert_eq!(
            v.step(&[0.0]).unwrap_err(),
            EnvError::VecActionDim {
                num_envs: 2,
                dim: 1,
                got: 1
            }
        );
    }
}

//! A tiny pure-Rust environment for fast tests of learners and wrappers (no physics engine).
use crate::error::check_action;
use crate::{BoxSpace, Env, EnvError, RewardTerm, Step, StepInfo};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// What [`PointMass::snapshot`](Env::snapshot) saves. The generator is kept as its JSON text:
/// its 128-bit words do not fit a JSON value's numbers.
#[derive(Serialize, Deserialize)]
struct PointMassSnapshot {
    x: f64,
    v: f64,
    t: usize,
    rng: String,
}

/// A 1-D point mass to be brought to and kept at the origin.
///
/// State (x, v), observation `[x, v]`, action a force in [−1, 1] through a motor of gear g
/// (1 unless made with [`PointMass::with_gear`]); each step v += g·a·dt,
/// x += v·dt with dt = 0.1. Reward 1 − x² − 0.1·v² per step; the episode terminates when |x| > 2
/// and is truncated after `max_steps`. Reset draws x ~ U(−1, 1), v = 0.
pub struct PointMass {
    x: f64,
    v: f64,
    t: usize,
    max_steps: usize,
    gear: f64,
    rng: Pcg64,
    obs_space: BoxSpace,
    act_space: BoxSpace,
}

impl PointMass {
    /// Time step of the dynamics.
    pub const DT: f64 = 0.1;

    /// A point mass whose episodes last at most `max_steps`.
    pub fn new(max_steps: usize) -> Self {
        Self::with_gear(max_steps, 1.0)
    }

    /// One whose motor has gear `gear` (a toy robot family for cross-domain tests).
    pub fn with_gear(max_steps: usize, gear: f64) -> Self {
        Self {
            x: 0.0,
            v: 0.0,
            t: 0,
            max_steps,
            gear,
            rng: Pcg64::seed_from_u64(0),
            obs_space: BoxSpace::unbounded(2),
            act_space: BoxSpace::new(vec![-1.0], vec![1.0]),
        }
    }

    /// Steps taken in the current episode.
    pub fn elapsed(&self) -> usize {
        self.t
    }
}

impl Env for PointMass {
    fn observation_space(&self) -> &BoxSpace {
        &self.obs_space
    }
    fn action_space(&self) -> &BoxSpace {
        &self.act_space
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        if let Some(s) = seed {
            self.rng = Pcg64::seed_from_u64(s);
        }
        self.x = self.rng.random_range(-1.0..1.0);
        self.v = 0.0;
        self.t = 0;
        vec![self.x, self.v]
    }
    fn step(&mut self, action: &[f64]) -> Result<Step, EnvError> {
        check_action(action, 1)?;
        let a = action[0].clamp(-1.0, 1.0);
        self.v += self.gear * a * Self::DT;
        self.x += self.v * Self::DT;
        self.t += 1;
        let reward = 1.0 - self.x * self.x - 0.1 * self.v * self.v;
        Ok(Step {
            obs: vec![self.x, self.v],
            reward,
            terminated: self.x.abs() > 2.0,
            truncated: self.t >= self.max_steps,
            info: StepInfo {
                terms: vec![RewardTerm {
                    name: "reward",
                    value: reward,
                }],
                unstable: false,
            },
        })
    }
    fn snapshot(&self) -> Option<serde_json::Value> {
        let rng = serde_json::to_string(&self.rng).expect("a PCG state serialises");
        let (x, v, t) = (self.x, self.v, self.t);
        serde_json::to_value(PointMassSnapshot { x, v, t, rng }).ok()
    }
    fn restore(&mut self, snapshot: &serde_json::Value) -> Result<Vec<f64>, EnvError> {
        let bad = |e: serde_json::Error| EnvError::Snapshot(format!("point mass: {e}"));
        let s: PointMassSnapshot = serde_json::from_value(snapshot.clone()).map_err(bad)?;
        self.rng = serde_json::from_str(&s.rng).map_err(bad)?;
        (self.x, self.v, self.t) = (s.x, s.v, s.t);
        Ok(vec![self.x, self.v])
    }
}

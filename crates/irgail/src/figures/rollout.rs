//! Deterministic rollouts of a saved policy that keep the simulation states (for pictures).
use crate::expert::Expert;
use anyhow::Result;
use irgail_core::Env;
use irgail_robots::{RobotEnv, RobotState};

/// States, observations and actions visited by `policy` on `env` over `steps` steps (episodes
/// restart from reset seeds `seed`, `seed + 1`, …).
pub struct Visited {
    /// Simulation state before each step.
    pub states: Vec<RobotState>,
    /// Observation before each step, `[n, obs]`.
    pub obs: Vec<f32>,
    /// Action taken, `[n, act]`.
    pub actions: Vec<f32>,
}

/// Rolls out the mean action of `expert` on `env`.
pub fn visit(expert: &Expert, env: &mut RobotEnv, steps: usize, seed: u64) -> Result<Visited> {
    let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(seed);
    let mut frozen = expert.frozen(env.action_space().clone());
    let mut out = Visited {
        states: Vec::with_capacity(steps),
        obs: Vec::new(),
        actions: Vec::new(),
    };
    let mut episode = 0;
    let mut obs = env.reset(Some(seed));
    for _ in 0..steps {
        let a = frozen.act(&obs, &mut rng, true)?;
        out.states.push(env.state());
        out.obs.extend(obs.iter().map(|&x| x as f32));
        out.actions.extend(a.iter().map(|&x| x as f32));
        let s = env.step(&a)?;
        obs = if s.done() {
            episode += 1;
            env.reset(Some(seed + episode))
        } else {
            s.obs
        };
    }
    Ok(out)
}

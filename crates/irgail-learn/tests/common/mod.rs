//! The toy family of the imitation tests: point masses with motors of different gears, their
//! PD experts, and rollouts into demonstration data.
#![allow(dead_code)]
use irgail_core::toy::PointMass;
use irgail_core::Env;
use irgail_learn::imitation::ExpertData;

/// The toy family: a point mass with a motor of gear `g`, episodes of at most 50 steps.
pub type GearedMass = PointMass;

pub fn geared(g: f64) -> GearedMass {
    PointMass::with_gear(50, g)
}

/// The expert of gear `g`: the force −2x − 3v through its own motor.
pub fn expert(g: f64) -> impl FnMut(&[f64]) -> f64 {
    move |o: &[f64]| ((-2.0 * o[0] - 3.0 * o[1]) / g).clamp(-1.0, 1.0)
}

/// Mean return over 20 episodes (reset seeds 100..120) of `act` on gear `g`; its rows go to
/// `data` with domain label `domain`.
pub fn roll(g: f64, act: &mut dyn FnMut(&[f64]) -> f64, domain: u32, data: &mut ExpertData) -> f64 {
    let mut env = geared(g);
    let mut total = 0.0;
    for ep in 0..20 {
        let mut obs = env.reset(Some(100 + ep));
        loop {
            let a = act(&obs);
            let s = env.step(&[a]).unwrap();
            data.s.extend(obs.iter().map(|&x| x as f32));
            data.a.push(a as f32);
            data.c.push(g as f32);
            data.domain.push(domain);
            total += s.reward;
            let done = s.done();
            obs = s.obs;
            if done {
                break;
            }
        }
    }
    total / 20.0
}

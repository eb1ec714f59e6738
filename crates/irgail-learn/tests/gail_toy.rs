//! GAIL on the pure-Rust point mass: with only an expert's (s, a) pairs and no reward, the
//! learner must reach most of the expert's return.
use candle_core::Device;
use irgail_core::toy::PointMass;
use irgail_core::Env;
use irgail_learn::imitation::{DiscConfig, Discriminator, ExpertData, Featurizer, Imitator};
use irgail_learn::ppo::{evaluate, Ppo, PpoConfig};
use rand::{Rng, SeedableRng};

/// The expert: a PD controller a = clip(−2x − 3v).
fn expert_action(obs: &[f64]) -> f64 {
    (-2.0 * obs[0] - 3.0 * obs[1]).clamp(-1.0, 1.0)
}

/// Mean return of `act` over 20 episodes (reset seeds 100..120), and its transitions.
fn roll(act: &mut dyn FnMut(&[f64]) -> f64) -> (f64, ExpertData) {
    let mut env = PointMass::new(50);
    let mut data = ExpertData::default();
    let mut total = 0.0;
    for ep in 0..20 {
        let mut obs = env.reset(Some(100 + ep));
        loop {
            let a = act(&obs);
            let s = env.step(&[a]).unwrap();
            data.s.extend(obs.iter().map(|&x| x as f32));
            data.a.push(a as f32);
            data.domain.push(0);
            total += s.reward;
            obs = s.obs;
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    (total / 20.0, data)
}

#[test]
fn gail_imitates_a_pd_controller_on_the_point_mass() {
    irgail_learn::single_threaded_numerics();
    let (r_expert, demos) = roll(&mut expert_action);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let (r_random, _) = roll(&mut |_| rng.random_range(-1.0..1.0));
    let cfg = PpoConfig {
        num_envs: 4,
        num_steps: 128,
        num_minibatches: 8,
        env_threads: 2,
        ..PpoConfig::default()
    };
    let envs = (0..4).map(|_| PointMass::new(50)).collect();
    let ppo = Ppo::new(cfg, envs, 60_000, 1, &Device::Cpu).unwrap();
    let mut drng = rand_pcg::Pcg32::seed_from_u64(1);
    let disc = Discriminator::new(DiscConfig::default(), 3, 0, &mut drng, &Device::Cpu).unwrap();
    let feat = Featurizer::Raw {
        obs_dim: 2,
        act_dim: 1,
    };
    let mut im = Imitator::new(ppo, disc, feat, &demos, None, vec![], 0, Ok(1)).unwrap();
    while !im.ppo.finished() {
        im.iteration().unwrap();
    }
    let mut env = PointMass::new(50);
    let r = evaluate(
        &im.ppo.policy,
        Some(&im.ppo.state.obs_norm),
        &mut env,
        20,
        100,
        true,
    )
    .unwrap()
    .return_mean_std()
    .0;
    let score = (r - r_random) / (r_expert - r_random);
    eprintln!("GAIL on the point mass: learner {r:.2}, expert {r_expert:.2}, random {r_random:.2}, normalised {score:.3}");
    assert!(
        score > 0.8,
        "normalised return {score:.3} (learner {r:.1}, expert {r_expert:.1}, random {r_random:.1})"
    );
}

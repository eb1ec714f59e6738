//! GAIL on the pure-Rust point mass: with only an expert's (s, a) pairs and no reward, the
//! learner must reach most of the expert's return.
use candle_core::Device;
use irgail_core::toy::PointMass;
use irgail_learn::imitation::{DiscConfig, Discriminator, ExpertData, Featurizer, Imitator};
use irgail_learn::ppo::{evaluate, Ppo, PpoConfig};
use rand::{Rng, SeedableRng};

mod common;
use common::{expert, roll};

/// Mean return of `act` over 20 episodes (reset seeds 100..120) on the gear-1 point mass (the
/// plain `PointMass`), and its transitions.
fn roll_plain(act: &mut dyn FnMut(&[f64]) -> f64) -> (f64, ExpertData) {
    let mut data = ExpertData::default();
    let r = roll(1.0, act, 0, &mut data);
    (r, data)
}

#[test]
fn gail_imitates_a_pd_controller_on_the_point_mass() {
    irgail_learn::single_threaded_numerics();
    let (r_expert, demos) = roll_plain(&mut expert(1.0));
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let (r_random, _) = roll_plain(&mut |_| rng.random_range(-1.0..1.0));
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
    let mut im = Imitator::new(ppo, disc, feat, &demos, None, vec![], 0, 1, None).unwrap();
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

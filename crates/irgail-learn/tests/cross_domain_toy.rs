//! TPIL and IR-GAIL on a toy family: point masses whose motors differ (gear 0.6 and 1.6)
//! demonstrate; the learner drives a third one (gear 1.0) with no reward. TPIL uses the
//! discriminator's domain head, gradient reversal and random-policy negatives; IR-GAIL a
//! representation module trained on random rollouts of eight gears. Each must reach most of
//! the target's own expert return.
use candle_core::Device;
use irgail_core::dataset::Transitions;
use irgail_core::Env;
use irgail_learn::imitation::{DiscConfig, Discriminator, ExpertData, Featurizer, Imitator};
use irgail_learn::ppo::{evaluate, Ppo, PpoConfig};
use irgail_learn::repr::{ReprConfig, ReprModel, ReprTrainer};
use rand::{Rng, SeedableRng};

mod common;
use common::{expert, geared, roll, GearedMass};

/// The PPO learner on four target robots (gear 1.0), 60k steps.
fn learner() -> Ppo<GearedMass> {
    let cfg = PpoConfig {
        num_envs: 4,
        num_steps: 128,
        num_minibatches: 8,
        env_threads: 2,
        ..PpoConfig::default()
    };
    let envs = (0..4).map(|_| geared(1.0)).collect();
    Ppo::new(cfg, envs, 60_000, 1, &Device::Cpu).unwrap()
}

/// The trained learner's normalised return on the target: (R − R_random)/(R_expert − R_random).
fn score(im: &Imitator<GearedMass>, what: &str) -> f64 {
    let mut sink = ExpertData::default();
    let r_expert = roll(1.0, &mut expert(1.0), 2, &mut sink);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
    let r_random = roll(1.0, &mut |_| rng.random_range(-1.0..1.0), 2, &mut sink);
    let mut env = geared(1.0);
    let norm = Some(&im.ppo.state.obs_norm);
    let r = evaluate(&im.ppo.policy, norm, &mut env, 20, 100, true)
        .unwrap()
        .return_mean_std()
        .0;
    let score = (r - r_random) / (r_expert - r_random);
    eprintln!("{what} on the geared point mass: learner {r:.2}, target expert {r_expert:.2}, random {r_random:.2}, normalised {score:.3}");
    score
}

#[test]
fn irgail_imitates_other_motors_experts_through_the_invariant_codes() {
    irgail_learn::single_threaded_numerics();
    // Representation data: random actions on eight gears (the family), c = the gear.
    let mut data = Transitions::new(2, 1, 1);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let mut episode = 0;
    for (robot, g) in [0.5, 0.7, 0.9, 1.1, 1.3, 1.5, 1.7, 1.9]
        .into_iter()
        .enumerate()
    {
        let mut env = geared(g);
        for ep in 0..20 {
            let mut obs = env.reset(Some(1000 + ep));
            loop {
                let a = rng.random_range(-1.0..1.0);
                let s = env.step(&[a]).unwrap();
                let done = s.done();
                data.push(
                    &obs,
                    &[a],
                    &s.obs,
                    &[g],
                    s.reward,
                    s.terminated,
                    s.truncated,
                    episode,
                    robot as u32,
                );
                obs = s.obs;
                if done {
                    break;
                }
            }
            episode += 1;
        }
    }
    let cfg = ReprConfig {
        z_state: 2,
        z_action: 1,
        ..ReprConfig::default()
    };
    let mut tr = ReprTrainer::new(cfg, &data, 5, &Device::Cpu).unwrap();
    for _ in 0..2000 {
        tr.step().unwrap();
    }
    let tensors = tr.tensors().unwrap().into_iter().collect();
    let model = ReprModel::from_checkpoint(&tensors, &tr.state_json(), &Device::Cpu).unwrap();
    let mut demos = ExpertData::default();
    for (domain, g) in [0.6, 1.6].into_iter().enumerate() {
        roll(g, &mut expert(g), domain as u32, &mut demos);
    }
    let feat = Featurizer::Latent {
        model: Box::new(model),
        sample: true,
        parts: irgail_learn::imitation::EncodedParts::Both,
    };
    let mut drng = rand_pcg::Pcg32::seed_from_u64(1);
    let disc = Discriminator::new(
        DiscConfig::default(),
        feat.dim(),
        0,
        &mut drng,
        &Device::Cpu,
    )
    .unwrap();
    let mut im = Imitator::new(learner(), disc, feat, &demos, None, vec![1.0], 0, 1, None).unwrap();
    while !im.ppo.finished() {
        im.iteration().unwrap();
    }
    let s = score(&im, "IR-GAIL");
    assert!(s > 0.8, "normalised return {s:.3}");
}

#[test]
fn tpil_imitates_other_motors_experts_on_the_point_mass() {
    irgail_learn::single_threaded_numerics();
    let (mut demos, mut negatives) = Default::default();
    for (domain, g) in [0.6, 1.6].into_iter().enumerate() {
        roll(g, &mut expert(g), domain as u32, &mut demos);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(domain as u64);
        roll(
            g,
            &mut |_| rng.random_range(-1.0..1.0),
            domain as u32,
            &mut negatives,
        );
    }
    let mut drng = rand_pcg::Pcg32::seed_from_u64(1);
    // Three domains: the two experts' motors and the learner's.
    let disc = Discriminator::new(DiscConfig::default(), 3, 3, &mut drng, &Device::Cpu).unwrap();
    let feat = Featurizer::Raw {
        obs_dim: 2,
        act_dim: 1,
    };
    let mut im = Imitator::new(
        learner(),
        disc,
        feat,
        &demos,
        Some(&negatives),
        vec![1.0],
        2,
        1,
        None,
    )
    .unwrap();
    let mut domain_loss = Vec::new();
    while !im.ppo.finished() {
        domain_loss.push(im.iteration().unwrap().disc.domain_loss);
    }
    eprintln!(
        "TPIL domain loss: first {:.3}, last {:.3} (chance ln 3 = 1.099)",
        domain_loss[0],
        domain_loss[domain_loss.len() - 1]
    );
    assert!(
        domain_loss.iter().all(|l| l.is_finite() && *l > 0.0),
        "the domain head was trained"
    );
    let s = score(&im, "TPIL");
    assert!(s > 0.8, "normalised return {s:.3}");
}

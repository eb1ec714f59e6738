//! PPO on the pure-Rust point mass: it learns, it is deterministic for a seed, and its
//! checkpoints round-trip.
use candle_core::Device;
use irgail_core::toy::PointMass;
use irgail_learn::ppo::{evaluate, Ppo, PpoConfig, PpoState, Saved};
use rand::SeedableRng;

fn config() -> PpoConfig {
    PpoConfig {
        num_envs: 4,
        num_steps: 128,
        num_minibatches: 8,
        env_threads: 2,
        ..PpoConfig::default()
    }
}

fn learner(seed: u64, steps: u64) -> Ppo<PointMass> {
    learner_on(seed, steps, 2)
}

fn learner_on(seed: u64, steps: u64, env_threads: usize) -> Ppo<PointMass> {
    learner_with(4, seed, steps, env_threads)
}

fn learner_with(n_envs: usize, seed: u64, steps: u64, env_threads: usize) -> Ppo<PointMass> {
    irgail_learn::single_threaded_numerics();
    let cfg = PpoConfig {
        env_threads,
        num_envs: n_envs,
        num_steps: 512 / n_envs,
        ..config()
    };
    Ppo::new(cfg, point_masses(n_envs), steps, seed, &Device::Cpu).unwrap()
}

/// `n` point masses with 50-step episodes.
fn point_masses(n: usize) -> Vec<PointMass> {
    (0..n).map(|_| PointMass::new(50)).collect()
}

/// A random policy scores ≈ 10 on 50-step episodes (the mass drifts off); holding it at the
/// origin scores ≈ 45. PPO must get past 35 in 60k steps.
#[test]
fn ppo_learns_to_hold_the_point_mass() {
    let mut ppo = learner(1, 60_000);
    let mut env = PointMass::new(50);
    let mut score = |ppo: &Ppo<PointMass>| {
        let r = evaluate(
            &ppo.policy,
            Some(&ppo.state.obs_norm),
            &mut env,
            20,
            100,
            true,
        )
        .unwrap();
        r.return_mean_std().0
    };
    let before = score(&ppo);
    while !ppo.finished() {
        ppo.train_iteration().unwrap();
    }
    let after = score(&ppo);
    assert!(
        after > 35.0,
        "deterministic return {after} (before training {before})"
    );
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let run = |seed| {
        let mut ppo = learner(seed, 4 * 128 * 3);
        (0..3)
            .map(|_| {
                let s = ppo.train_iteration().unwrap();
                (s.episode_return, s.policy_loss)
            })
            .collect::<Vec<_>>()
    };
    let a = run(7);
    assert!(
        a.iter().all(|(r, _)| r.is_finite()),
        "episodes finished: {a:?}"
    );
    assert_eq!(a, run(7));
    assert_ne!(a, run(8));
}

/// Three iterations' statistics of a learner with `n_envs` envs on `threads` threads.
fn three_iterations(n_envs: usize, seed: u64, threads: usize) -> Vec<(f64, f64, f64, f64)> {
    let mut ppo = learner_with(n_envs, seed, 512 * 3, threads);
    (0..3)
        .map(|_| {
            let s = ppo.train_iteration().unwrap();
            (s.episode_return, s.policy_loss, s.value_loss, s.grad_norm)
        })
        .collect()
}

/// With two threads the envs step in parallel and the actor's and critic's gradients are
/// computed on separate threads; nothing may change but the speed.
#[test]
fn two_threads_give_the_same_run_as_one() {
    assert_eq!(three_iterations(4, 3, 1), three_iterations(4, 3, 2));
}

/// With one env the update still takes a second thread (its own), with the same results.
#[test]
fn one_env_with_two_threads_gives_the_same_run_as_one_thread() {
    assert_eq!(three_iterations(1, 5, 1), three_iterations(1, 5, 2));
}

/// An environment whose rewards turn NaN after a while, to make the loss diverge.
struct PoisonedRewards(PointMass, usize);

impl irgail_core::Env for PoisonedRewards {
    fn observation_space(&self) -> &irgail_core::BoxSpace {
        self.0.observation_space()
    }
    fn action_space(&self) -> &irgail_core::BoxSpace {
        self.0.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.0.reset(seed)
    }
    fn step(&mut self, a: &[f64]) -> Result<irgail_core::Step, irgail_core::EnvError> {
        self.1 += 1;
        let mut s = self.0.step(a)?;
        if self.1 > 150 {
            s.reward = f64::NAN;
        }
        Ok(s)
    }
}

#[test]
fn a_nan_loss_stops_training_with_a_diverged_error() {
    let envs = (0..4)
        .map(|_| PoisonedRewards(PointMass::new(50), 0))
        .collect();
    let mut ppo = Ppo::new(config(), envs, 100_000, 1, &Device::Cpu).unwrap();
    ppo.train_iteration().unwrap();
    let before = ppo.policy.log_std().to_vec1::<f32>().unwrap();
    let err = ppo.train_iteration().unwrap_err();
    assert!(
        matches!(err, irgail_learn::LearnError::Diverged { update: 2, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("not finite"), "{err}");
    // The failed update changed nothing.
    assert_eq!(ppo.policy.log_std().to_vec1::<f32>().unwrap(), before);
    assert_eq!(ppo.state.update, 1);
}

#[test]
fn save_and_load_give_identical_actions() {
    let mut ppo = learner(3, 10_000);
    ppo.train_iteration().unwrap();
    let dir = std::env::temp_dir().join(format!("irgail-ppo-ckpt-{}", std::process::id()));
    let state_json = serde_json::to_value(&ppo.state).unwrap();
    irgail_learn::checkpoint::save(
        &dir,
        "policy",
        &ppo.tensors().unwrap(),
        serde_json::json!({ "ppo": state_json }),
    )
    .unwrap();
    let (tensors, meta) = irgail_learn::checkpoint::load(&dir, "policy", &Device::Cpu).unwrap();
    let state: PpoState = serde_json::from_value(meta["ppo"].clone()).unwrap();
    let restored = Ppo::restore(state, &tensors, point_masses(4), &Device::Cpu).unwrap();
    let obs = [0.3f32, -0.1, 1.0, 0.5];
    let mut r1 = rand_pcg::Pcg64::seed_from_u64(5);
    let mut r2 = rand_pcg::Pcg64::seed_from_u64(5);
    let a = ppo.policy.act(&obs, &mut r1, false).unwrap();
    let b = restored.policy.act(&obs, &mut r2, false).unwrap();
    assert_eq!(a.actions, b.actions);
    assert_eq!(a.values, b.values);
    assert_eq!(restored.state.update, 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The weights, optimiser moments and statistics of a learner, bit for bit.
fn fingerprint(ppo: &Ppo<PointMass>) -> Vec<(String, Vec<u32>)> {
    let mut out: Vec<(String, Vec<u32>)> = ppo
        .tensors()
        .unwrap()
        .into_iter()
        .map(|(k, t)| {
            let v = t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
            (k, v.into_iter().map(f32::to_bits).collect())
        })
        .collect();
    let mut stats = serde_json::to_value(&ppo.state).unwrap();
    stats["cfg"] = serde_json::Value::Null;
    out.push((
        "state".into(),
        stats.to_string().bytes().map(u32::from).collect(),
    ));
    out
}

/// Saving mid-run through JSON and the checkpoint files, then restoring into fresh envs, gives
/// the run that was never interrupted, bit for bit: the episodes under way continue (50-step
/// episodes do not line up with the 128-step rollouts, so some are mid-way at the save).
#[test]
fn a_resumed_run_is_the_uninterrupted_run_bit_for_bit() {
    let mut whole = learner(4, 6 * 512);
    for _ in 0..6 {
        whole.train_iteration().unwrap();
    }
    let mut first = learner(4, 6 * 512);
    for _ in 0..3 {
        first.train_iteration().unwrap();
    }
    let saved = first.saved_state(Saved::Checkpoint);
    let e = saved
        .episodes
        .as_ref()
        .expect("the point mass keeps snapshots");
    assert!(e.lengths.iter().any(|&l| l > 0), "{:?}", e.lengths);
    assert!(
        first.saved_state(Saved::Policy).episodes.is_none(),
        "a finished policy's state holds no episodes"
    );
    let dir = std::env::temp_dir().join(format!("irgail-ppo-resume-{}", std::process::id()));
    irgail_learn::checkpoint::save(
        &dir,
        Saved::Checkpoint.stem(),
        &first.tensors().unwrap(),
        serde_json::json!({ "ppo": saved }),
    )
    .unwrap();
    drop(first);
    let (tensors, meta) = irgail_learn::checkpoint::load(&dir, "checkpoint", &Device::Cpu).unwrap();
    let state: PpoState = serde_json::from_value(meta["ppo"].clone()).unwrap();
    let mut resumed = Ppo::restore(state, &tensors, point_masses(4), &Device::Cpu).unwrap();
    assert!(
        resumed.state.episodes.is_none(),
        "kept only in saved states"
    );
    for _ in 0..3 {
        resumed.train_iteration().unwrap();
    }
    assert!(resumed.finished() && whole.finished());
    assert!(
        fingerprint(&resumed) == fingerprint(&whole),
        "the resumed run differs"
    );
    // Without the episodes (a checkpoint of an older version) the run resumes from fresh
    // resets, which is a different run.
    let mut old = serde_json::from_value::<PpoState>(meta["ppo"].clone()).unwrap();
    old.episodes = None;
    let mut fresh = Ppo::restore(old, &tensors, point_masses(4), &Device::Cpu).unwrap();
    for _ in 0..3 {
        fresh.train_iteration().unwrap();
    }
    assert!(fingerprint(&fresh) != fingerprint(&whole));
    // Episodes for another number of environments are refused, naming both counts.
    let mut bad: PpoState = serde_json::from_value(meta["ppo"].clone()).unwrap();
    bad.episodes.as_mut().unwrap().envs.pop();
    let err = Ppo::restore(bad, &tensors, point_masses(4), &Device::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("[3, 4, 4]") && err.contains("4 environments"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `train_horizon` ends every training episode after that many steps as a truncation (not a
/// termination), starts the next from the env's reset stream, and changes nothing before.
#[test]
fn the_training_horizon_truncates_episodes_and_changes_nothing_before() {
    let rollout = |horizon: Option<usize>| {
        irgail_learn::single_threaded_numerics();
        let cfg = PpoConfig {
            num_envs: 2,
            num_steps: 64,
            num_minibatches: 2,
            env_threads: 1,
            train_horizon: horizon,
            ..config()
        };
        let mut ppo = Ppo::new(cfg, point_masses(2), 128, 4, &Device::Cpu).unwrap();
        let r = ppo.collect().unwrap();
        (r, ppo.checkpoint_state().episodes.unwrap())
    };
    let ((cut, under_way), (whole, _)) = (rollout(Some(7)), rollout(None));
    let (n, od) = (2, 2);
    let mut truncations = 0;
    for i in 0..n {
        let mut len = 0;
        for t in 0..64 {
            let k = t * n + i;
            len += 1;
            assert!(len <= 7, "env {i}: an episode of {len} steps at t = {t}");
            if cut.ends[k] {
                if len == 7 && !cut.terminated[k] {
                    truncations += 1;
                    // The next row starts a new episode: not the step's own next observation.
                    if t + 1 < 64 {
                        let next = &cut.next_obs_raw[k * od..(k + 1) * od];
                        let first = &cut.obs_raw[(k + n) * od..(k + n + 1) * od];
                        assert_ne!(next, first, "env {i} was not reset at t = {t}");
                    }
                }
                len = 0;
            }
        }
    }
    assert!(
        truncations >= 2 * 8,
        "{truncations} truncations at the horizon"
    );
    // The logged episode joins the cut segments (up to the env's 1000 steps): its length counts
    // from the last termination, the horizon's from the last reset.
    for i in 0..n {
        let since =
            |stop: &dyn Fn(usize) -> bool| (0..64).rev().take_while(|&t| !stop(t * n + i)).count();
        assert_eq!(
            under_way.lengths[i],
            since(&|k| cut.terminated[k]),
            "env {i}"
        );
        assert_eq!(under_way.segments[i], since(&|k| cut.ends[k]), "env {i}");
        assert!(under_way.segments[i] < 7);
    }
    assert!(
        (0..n).any(|i| under_way.lengths[i] > 7),
        "no logged episode outlived a segment: {:?}",
        under_way.lengths
    );
    // 50-step episodes: without the horizon the first seven steps of each env are the same.
    assert!((0..7 * n).all(|k| !whole.ends[k]));
    assert_eq!(cut.obs_raw[..7 * n * od], whole.obs_raw[..7 * n * od]);
    assert_eq!(cut.rewards[..7 * n], whole.rewards[..7 * n]);
    assert_ne!(cut.obs_raw, whole.obs_raw);
    // A zero horizon is refused, naming the field.
    let cfg = PpoConfig {
        train_horizon: Some(0),
        ..config()
    };
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("train_horizon"), "{err}");
    // Both unset-by-default fields can be set from the command line's `field=value`.
    let set = config()
        .set("train_horizon=200")
        .unwrap()
        .set("target_kl=0.02");
    let set = set.unwrap();
    assert_eq!((set.train_horizon, set.target_kl), (Some(200), Some(0.02)));
    let unset = set.set("train_horizon=none").unwrap().set("target_kl=none");
    assert_eq!(unset.unwrap(), config());
}

/// `train_horizon_random` ends each training step's episode with probability 1 / N instead of
/// at N steps: segments are geometric with mean N (so some outlive N), the run stays
/// reproducible, and the switch needs a horizon and is absent from a default config's record.
#[test]
fn the_random_training_horizon_gives_geometric_segments() {
    let rollout = |random: bool| {
        irgail_learn::single_threaded_numerics();
        let cfg = PpoConfig {
            num_envs: 2,
            num_steps: 1024,
            num_minibatches: 2,
            env_threads: 1,
            train_horizon: Some(7),
            train_horizon_random: random,
            ..config()
        };
        let mut ppo = Ppo::new(cfg, point_masses(2), 2048, 4, &Device::Cpu).unwrap();
        ppo.collect().unwrap()
    };
    let segments = |r: &irgail_learn::ppo::Rollout| {
        let n = 2;
        let mut out = Vec::new();
        for i in 0..n {
            let mut len = 0;
            for t in 0..1024 {
                len += 1;
                if r.ends[t * n + i] {
                    out.push(len);
                    len = 0;
                }
            }
        }
        out
    };
    let (random, again, fixed) = (rollout(true), rollout(true), rollout(false));
    assert_eq!(random.obs_raw, again.obs_raw, "not reproducible");
    assert_eq!(random.ends, again.ends);
    let (lens, fixed_lens) = (segments(&random), segments(&fixed));
    assert!(fixed_lens.iter().all(|&l| l <= 7), "{fixed_lens:?}");
    let mean = lens.iter().sum::<usize>() as f64 / lens.len() as f64;
    // Geometric with p = 1/7: mean 7, std ≈ 6.5; ≈ 290 segments give a standard error ≈ 0.4.
    assert!(
        (5.5..8.5).contains(&mean),
        "mean segment {mean} of {} segments",
        lens.len()
    );
    let longer = lens.iter().filter(|&&l| l > 14).count();
    assert!(
        longer * 20 > lens.len(),
        "{longer} of {} segments longer than 14",
        lens.len()
    );
    assert!(lens.contains(&1), "no one-step segment in {}", lens.len());
    // It needs a horizon; it is settable and unsettable; a default config does not record it.
    let err = PpoConfig {
        train_horizon_random: true,
        ..config()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(err.contains("train_horizon_random"), "{err}");
    let set = config()
        .set("train_horizon=200")
        .unwrap()
        .set("train_horizon_random=true")
        .unwrap();
    assert!(set.train_horizon_random && set.train_horizon == Some(200));
    assert!(config().set("train_horizon_random=true").is_err());
    let unset = set.set("train_horizon_random=none").unwrap();
    assert!(!unset.train_horizon_random);
    assert!(!toml::to_string(&unset)
        .unwrap()
        .contains("train_horizon_random"));
    assert!(toml::to_string(&set)
        .unwrap()
        .contains("train_horizon_random"));
}

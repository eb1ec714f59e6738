//! Gymnasium semantics of the environment API: reset noise, seeding, time limit, bad input and
//! instability handling.
use irgail_core::{Env, EnvError, TIME_LIMIT};
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv, RobotError, RobotState};

fn env(family: Family) -> RobotEnv {
    RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle).unwrap()
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

/// (qpos noise scale, qvel noise is normal) per family, from Gymnasium v5's `reset_model`.
fn noise(family: Family) -> (f64, bool) {
    match family {
        Family::InvertedPendulum => (0.01, false),
        Family::InvertedDoublePendulum => (0.1, true),
        Family::Hopper | Family::Walker2d => (5e-3, false),
        Family::Swimmer => (0.1, false),
        Family::HalfCheetah => (0.1, true),
    }
}

#[test]
fn reset_noise_has_gymnasium_v5_distributions() {
    for family in Family::ALL {
        let mut e = env(family);
        let init = e.init_state();
        let (scale, normal) = noise(family);
        let (mut dq, mut dv) = (Vec::new(), Vec::new());
        e.reset(Some(11));
        for _ in 0..4000 {
            e.reset(None);
            let s = e.state();
            dq.extend(s.qpos.iter().zip(&init.qpos).map(|(a, b)| a - b));
            dv.extend(s.qvel.iter().cloned());
        }
        // Uniform(±s): bounded, mean 0, std s/√3. Normal: std s, and some draws beyond s.
        assert!(
            dq.iter().all(|d| d.abs() <= scale),
            "{family}: qpos noise exceeds ±{scale}"
        );
        let (m, sd) = mean_std(&dq);
        assert!(
            m.abs() < 0.05 * scale && (sd / (scale / 3f64.sqrt()) - 1.0).abs() < 0.03,
            "{family}: qpos {m} {sd}"
        );
        let (m, sd) = mean_std(&dv);
        let want = if normal { scale } else { scale / 3f64.sqrt() };
        assert!(
            m.abs() < 0.05 * scale && (sd / want - 1.0).abs() < 0.03,
            "{family}: qvel mean {m} std {sd}, want {want}"
        );
        assert_eq!(
            dv.iter().any(|v| v.abs() > scale),
            normal,
            "{family}: qvel noise bounded iff uniform"
        );
    }
}

#[test]
fn seeds_make_resets_reproducible() {
    let (mut a, mut b) = (env(Family::Hopper), env(Family::Hopper));
    assert_eq!(a.reset(Some(3)), b.reset(Some(3)));
    assert_eq!(
        a.reset(None),
        b.reset(None),
        "unseeded resets continue the same stream"
    );
    assert_ne!(a.reset(Some(3)), a.reset(Some(4)));
}

#[test]
fn episodes_are_truncated_at_the_time_limit() {
    let mut e = env(Family::Swimmer);
    e.reset(Some(0));
    for t in 1..=TIME_LIMIT {
        let s = e.step(&[0.0, 0.0]).unwrap();
        assert_eq!(s.truncated, t == TIME_LIMIT, "step {t}");
        assert!(!s.terminated);
    }
    e.reset(None);
    assert!(
        !e.step(&[0.0, 0.0]).unwrap().truncated,
        "reset restarts the clock"
    );
}

#[test]
fn bad_actions_and_states_are_typed_errors() {
    let mut e = env(Family::Walker2d);
    e.reset(Some(0));
    assert_eq!(
        e.step(&[0.0; 5]).unwrap_err(),
        EnvError::ActionDim {
            expected: 6,
            got: 5
        }
    );
    let err = e.step(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(
        matches!(err, EnvError::NonFiniteAction { index: 2, .. }),
        "{err}"
    );
    let err = e
        .step(&[0.0, f64::NEG_INFINITY, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(err.to_string().contains("entry 1 is -inf"), "{err}");
    let bad = RobotState {
        qpos: vec![0.0; 8],
        qvel: vec![0.0; 9],
    };
    let err = e.set_state(&bad).unwrap_err();
    assert_eq!(
        err,
        RobotError::Env(EnvError::StateDim {
            field: "qpos",
            expected: 9,
            got: 8
        })
    );
    let mut s = e.init_state();
    s.qvel[3] = f64::NAN;
    assert!(matches!(
        e.set_state(&s).unwrap_err(),
        RobotError::Env(EnvError::NonFiniteState {
            field: "qvel",
            index: 3,
            ..
        })
    ));
    // The env still works after the rejected inputs.
    assert!(e.step(&[0.0; 6]).is_ok());
}

#[test]
fn an_unstable_simulation_ends_the_episode_instead_of_returning_nan() {
    for family in Family::ALL {
        let mut e = env(family);
        let mut s = e.init_state();
        s.qvel.iter_mut().for_each(|v| *v = 1e30);
        e.set_state(&s).unwrap();
        let a = vec![1.0; e.act_dim()];
        let step = e.step(&a).unwrap();
        assert!(step.info.unstable && step.truncated, "{family}: {step:?}");
        assert!(
            step.obs.iter().all(|x| x.is_finite()) && step.reward.is_finite(),
            "{family}: {step:?}"
        );
    }
}

/// Deterministic actions that move every joint (a fixed pattern, not a policy).
fn wavy_action(env: &RobotEnv, t: usize) -> Vec<f64> {
    let space = env.action_space();
    (0..env.act_dim())
        .map(|k| space.high[k] * (0.37 * t as f64 + 1.3 * k as f64).sin())
        .collect()
}

/// Steps `env` from step `from` to `to` with [`wavy_action`], resetting (`reset(None)`) after
/// every finished episode and once at `reset_at`; returns every step and reset observation.
fn roll(
    env: &mut RobotEnv,
    from: usize,
    to: usize,
    reset_at: usize,
) -> Vec<(Vec<f64>, f64, bool, bool)> {
    let mut out = Vec::new();
    for t in from..to {
        let s = env.step(&wavy_action(env, t)).unwrap();
        out.push((s.obs.clone(), s.reward, s.terminated, s.truncated));
        if s.done() || t == reset_at {
            out.push((env.reset(None), f64::NAN, false, false));
        }
    }
    out
}

#[test]
fn a_snapshot_continues_the_run_bit_for_bit_in_a_fresh_env() {
    for family in Family::ALL {
        for mode in [ObsMode::Angle, ObsMode::Keypoint] {
            let config = RobotConfig::default_for(family);
            let mut a = RobotEnv::new(&config, mode).unwrap();
            a.reset(Some(7));
            let before = roll(&mut a, 0, 60, usize::MAX);
            // Through JSON text, as a checkpoint stores it.
            let text = serde_json::to_string(&a.snapshot().unwrap()).unwrap();
            let snap: serde_json::Value = serde_json::from_str(&text).unwrap();
            let mut b = RobotEnv::new(&config, mode).unwrap();
            b.reset(Some(99));
            roll(&mut b, 0, 5, usize::MAX);
            let obs = b.restore(&snap).unwrap();
            assert_eq!(b.elapsed_steps(), a.elapsed_steps(), "{family:?} {mode:?}");
            let expect = roll(&mut a, 60, 160, 100);
            let got = roll(&mut b, 60, 160, 100);
            assert_eq!(obs, before.last().unwrap().0, "{family:?} {mode:?}");
            // Bitwise: the same observations, rewards and flags, through a reset's noise.
            assert_eq!(got.len(), expect.len(), "{family:?} {mode:?}");
            let bits = |(o, r, te, tr): &(Vec<f64>, f64, bool, bool)| {
                let o: Vec<u64> = o.iter().map(|x| x.to_bits()).collect();
                (o, r.to_bits(), *te, *tr)
            };
            if let Some(i) = (0..got.len()).find(|&i| bits(&got[i]) != bits(&expect[i])) {
                panic!(
                    "{family:?} {mode:?}: entry {i} differs: {:?} against {:?}",
                    got[i], expect[i]
                );
            }
        }
    }
}

#[test]
fn a_snapshot_that_does_not_fit_is_a_typed_error() {
    let mut e = env(Family::Hopper);
    e.reset(Some(0));
    let snap = e.snapshot().unwrap();
    let mut short = snap.clone();
    short["physics"].as_array_mut().unwrap().pop();
    let err = e.restore(&short).unwrap_err().to_string();
    assert!(
        err.contains("physics values") && err.contains("hopper"),
        "{err}"
    );
    // A NaN does not survive JSON (serde writes null): a null where a number belongs is refused.
    let mut null = snap.clone();
    null["physics"][3] = serde_json::Value::Null;
    let err = e.restore(&null).unwrap_err().to_string();
    assert!(
        err.contains("snapshot") && err.contains("hopper: invalid type: null"),
        "{err}"
    );
    // A swimmer's snapshot does not fit a hopper, nor one of another hopper or observation mode.
    let mut s = env(Family::Swimmer);
    s.reset(Some(0));
    let err = e.restore(&s.snapshot().unwrap()).unwrap_err().to_string();
    assert!(
        err.contains("taken from swimmer: ") && err.contains("this environment is hopper: "),
        "{err}"
    );
    let mut values = RobotConfig::default_for(Family::Hopper).values().to_vec();
    values[0] = 1.25;
    let other = RobotConfig::new(Family::Hopper, values).unwrap();
    let mut o = RobotEnv::new(&other, ObsMode::Angle).unwrap();
    o.reset(Some(0));
    let err = e.restore(&o.snapshot().unwrap()).unwrap_err().to_string();
    assert!(err.contains("=1.25"), "{err}");
    let mut k =
        RobotEnv::new(&RobotConfig::default_for(Family::Hopper), ObsMode::Keypoint).unwrap();
    k.reset(Some(0));
    let err = e.restore(&k.snapshot().unwrap()).unwrap_err().to_string();
    assert!(err.contains("(keypoint observations)"), "{err}");
    // Sizes are checked too (a snapshot edited by hand).
    let mut renamed = s.snapshot().unwrap();
    renamed["robot"] = snap["robot"].clone();
    let err = e.restore(&renamed).unwrap_err().to_string();
    assert!(err.contains("this robot has"), "{err}");
    // The env is unchanged by the refused snapshots and restores its own.
    let before = e.step(&[0.1, 0.2, 0.3]).unwrap();
    e.restore(&snap).unwrap();
    assert_eq!(e.step(&[0.1, 0.2, 0.3]).unwrap(), before);
}

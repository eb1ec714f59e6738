//! The representation module on a synthetic robot family whose observation is a known,
//! configuration-dependent invertible transform of one shared latent process:
//! x' = A x + b·a (A a damped rotation), s = R(θ(c))·diag(1, 0.1)·x with θ = c·π/2 for eight
//! robots c ∈ {0, 1/7, …, 1}; actions are the same for every robot. The orientation of s gives c
//! away, so a probe reads c from raw states; an encoder that is given c can undo the transform.
use candle_core::Device;
use irgail_core::dataset::Transitions;
use irgail_learn::repr::probe::{report, InvarianceReport};
use irgail_learn::repr::{ReprConfig, ReprTrainer};
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

type Rng64 = rand_pcg::Pcg64;

/// Eight robots c ∈ {0, 1/7, …, 1}, 20 episodes of 100 steps each, actions U(−1, 1): the latent
/// state starts at `init_sd`·N(0, I), moves by `next(x, a, rng)` and is seen as
/// R(c·π/2)·`squash`·x.
fn rotated_family(
    init_sd: [f64; 2],
    squash: [f64; 2],
    next: impl Fn(&[f64; 2], f64, &mut Rng64) -> [f64; 2],
) -> Transitions {
    let mut t = Transitions::new(2, 1, 1);
    let mut rng = Rng64::seed_from_u64(1);
    let mut episode = 0;
    for r in 0..8u32 {
        let c = r as f64 / 7.0;
        let th = c * std::f64::consts::FRAC_PI_2;
        let obs = |x: &[f64; 2]| {
            let (u, v) = (squash[0] * x[0], squash[1] * x[1]);
            [th.cos() * u - th.sin() * v, th.sin() * u + th.cos() * v]
        };
        for _ in 0..20 {
            let mut x = [
                rng.sample::<f64, _>(StandardNormal) * init_sd[0],
                rng.sample::<f64, _>(StandardNormal) * init_sd[1],
            ];
            for k in 0..100 {
                let a: f64 = rng.random_range(-1.0..1.0);
                let nx = next(&x, a, &mut rng);
                t.push(
                    &obs(&x),
                    &[a],
                    &obs(&nx),
                    &[c],
                    0.0,
                    false,
                    k == 99,
                    episode,
                    r,
                );
                x = nx;
            }
            episode += 1;
        }
    }
    t
}

fn synthetic_family() -> Transitions {
    let (ca, sa) = (0.3f64.cos() * 0.95, 0.3f64.sin() * 0.95);
    rotated_family([2.0, 2.0], [1.0, 0.1], |x, a, _| {
        [
            ca * x[0] - sa * x[1] + 0.5 * a,
            sa * x[0] + ca * x[1] + 0.2 * a,
        ]
    })
}

fn train(data: &Transitions, mi_gradient: bool, lambda_kl: f64) -> InvarianceReport {
    irgail_learn::single_threaded_numerics();
    let cfg = ReprConfig {
        z_state: 4,
        z_action: 2,
        mi_gradient,
        lambda_kl,
        ..ReprConfig::default()
    };
    let mut tr = ReprTrainer::new(cfg, data, 5, &Device::Cpu).unwrap();
    for _ in 0..3000 {
        tr.step().unwrap();
    }
    let r = report(&tr, 9).unwrap();
    eprintln!("mi_gradient {mi_gradient}, λ_kl {lambda_kl}: {r:?}");
    r
}

/// What holds, measured: raw states reveal c (R² ≈ 0.75), the trained z_s does not (R² < 0),
/// and states are reconstructed (error ≈ 0.01 of a variance of 1 per dimension).
///
/// (With the MI gradient off z_s is just as invariant on this family: the c-conditioned encoder
/// with its N(0, I) prior removes the rotation by itself; see the test below for where the MI
/// gradient matters.)
#[test]
fn the_trained_state_representation_is_invariant() {
    let on = train(&synthetic_family(), true, ReprConfig::default().lambda_kl);
    assert!(
        on.r2_c_from_state > 0.5,
        "raw states reveal c: R² {}",
        on.r2_c_from_state
    );
    assert!(
        on.r2_c_from_z_state < 0.1,
        "z_s should not reveal c: R² {}",
        on.r2_c_from_z_state
    );
    assert!(
        on.rec_state < 0.1,
        "states are still reconstructed: {}",
        on.rec_state
    );
    assert!(
        on.rec_action < 0.1,
        "actions are still reconstructed: {}",
        on.rec_action
    );
    // The per-dimension errors are the total split by dimension (one state of 2, one action).
    assert_eq!(on.rec_state_per_dim.len(), 2);
    assert_eq!(on.rec_action_per_dim.len(), 1);
    let total: f64 = on.rec_state_per_dim.iter().sum();
    assert!(
        (total - on.rec_state).abs() <= 1e-5 * on.rec_state.max(1e-3),
        "per-dimension state errors sum to {total}, total {}",
        on.rec_state
    );
    assert!((on.rec_action_per_dim[0] - on.rec_action).abs() <= 1e-5 * on.rec_action.max(1e-3));
}

/// A family in which nothing but MINE keeps c out of the codes: a damped random walk driven
/// along its first axis, x' = 0.95·x + (0.4·a, ε) (ε ~ N(0, 0.02²)), seen through a rotation
/// s = R(c·π/2)·x, eight robots c ∈ {0, 1/7, …, 1}, the same actions for all. The dynamics
/// commute with every rotation, so z_s = s (the transform kept) with z_a = R(θ)·(0.4·a, 0) fits one
/// shared F as well as the invariant code does; the raw states give c away by the orientation of
/// their spread.
fn rotated_random_walk() -> Transitions {
    rotated_family([1.0, 0.1], [1.0, 1.0], |x, a, rng| {
        let e: f64 = rng.sample::<f64, _>(StandardNormal) * 0.02;
        [0.95 * x[0] + 0.4 * a, 0.95 * x[1] + e]
    })
}

/// With the KL weight at 0 (no prior pulling the codes towards one shape), the action code
/// without the MI gradient carries the robot (the encoder folds R(θ) into z_a); with the gradient
/// it does not. Measured (seed 5, 3000 steps, probe on held-out sampled codes), R²(c | z_a)
/// with / without the gradient: −0.04 / 0.78 at commit 61e7fb9 (the step computed by hand,
/// MINE batches drawn up front); −0.04 / 0.83 with candle's split main step; −0.04 / 0.79 at
/// commit f995a86 (other random streams); with candle's unseeded sampler 0.00 / 0.82 and
/// −0.05 / 0.62 on two seeds. z_s moves the same way but by less and not always (0.31 / 0.35,
/// 0.39 / 0.49, 0.25 / 0.61, 0.47 / 0.42), so it is printed, not asserted; see
/// docs/representation.md.
#[test]
fn turning_the_mi_gradient_off_lets_c_into_the_action_code() {
    let data = rotated_random_walk();
    let (on, off) = std::thread::scope(|s| {
        let on = s.spawn(|| train(&data, true, 0.0));
        let off = train(&data, false, 0.0);
        (on.join().unwrap(), off)
    });
    assert!(
        on.r2_c_from_action < 0.1,
        "raw actions carry no c: R² {}",
        on.r2_c_from_action
    );
    assert!(
        on.r2_c_from_z_action < 0.1,
        "with the MI gradient z_a should not reveal c: R² {}",
        on.r2_c_from_z_action
    );
    assert!(
        off.r2_c_from_z_action > on.r2_c_from_z_action + 0.3,
        "without the MI gradient z_a should reveal c: R² {} (with it: {})",
        off.r2_c_from_z_action,
        on.r2_c_from_z_action
    );
    assert!(
        on.rec_action < 0.1 && on.rec_state < 0.1,
        "still reconstructed: {on:?}"
    );
}

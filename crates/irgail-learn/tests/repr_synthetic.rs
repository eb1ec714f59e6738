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

fn synthetic_family() -> Transitions {
    let mut t = Transitions::new(2, 1, 1);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let (ca, sa) = (0.3f64.cos() * 0.95, 0.3f64.sin() * 0.95);
    let mut episode = 0;
    for r in 0..8u32 {
        let c = r as f64 / 7.0;
        let th = c * std::f64::consts::FRAC_PI_2;
        let obs = |x: &[f64; 2]| {
            let (u, v) = (x[0], 0.1 * x[1]);
            [th.cos() * u - th.sin() * v, th.sin() * u + th.cos() * v]
        };
        for _ in 0..20 {
            let mut x = [
                rng.sample::<f64, _>(StandardNormal) * 2.0,
                rng.sample::<f64, _>(StandardNormal) * 2.0,
            ];
            for k in 0..100 {
                let a: f64 = rng.random_range(-1.0..1.0);
                let nx = [
                    ca * x[0] - sa * x[1] + 0.5 * a,
                    sa * x[0] + ca * x[1] + 0.2 * a,
                ];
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

fn train(mi_gradient: bool) -> InvarianceReport {
    irgail_learn::single_threaded_numerics();
    let cfg = ReprConfig {
        z_state: 4,
        z_action: 2,
        mi_gradient,
        ..ReprConfig::default()
    };
    let data = synthetic_family();
    let mut tr = ReprTrainer::new(cfg, &data, 5, &Device::Cpu).unwrap();
    for _ in 0..3000 {
        tr.step().unwrap();
    }
    let r = report(&tr, 9).unwrap();
    eprintln!("mi_gradient {mi_gradient}: {r:?}");
    r
}

/// What holds, measured: raw states reveal c (R² ≈ 0.75), the trained z_s does not (R² < 0),
/// and states are reconstructed (error ≈ 0.01 of a variance of 1 per dimension).
///
/// Not asserted, because it does not hold on this family: that turning the MI gradient off
/// raises the R². With the gradient off z_s is just as invariant: a c-conditioned encoder with a
/// N(0, I) prior already removes a rotation (or a per-robot offset, also tried) of the latent
/// process, so MINE has nothing left to remove here. See docs/representation.md.
#[test]
fn the_trained_state_representation_is_invariant() {
    let on = train(true);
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
}

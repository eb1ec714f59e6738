//! Every robot of every family, in both observation modes, at the corners and the centre of its
//! configuration space: it builds, steps with finite observations of the documented size, starts
//! on the floor, and its keypoint velocities agree with the motion of its keypoints.
use irgail_core::Env;
use irgail_robots::{keypoints, Family, ObsMode, RobotConfig, RobotEnv};
use rand::{Rng, SeedableRng};

/// The 2^d corners of the configuration space and its centre.
fn corners_and_centre(family: Family) -> Vec<RobotConfig> {
    let params = family.params();
    let d = params.len();
    let mut out: Vec<RobotConfig> = (0..1usize << d)
        .map(|mask| {
            let v = params
                .iter()
                .enumerate()
                .map(|(i, p)| if mask >> i & 1 == 1 { p.high } else { p.low })
                .collect();
            RobotConfig::new(family, v).unwrap()
        })
        .collect();
    out.push(
        RobotConfig::new(
            family,
            params.iter().map(|p| 0.5 * (p.low + p.high)).collect(),
        )
        .unwrap(),
    );
    out
}

fn angle_dim(family: Family) -> usize {
    match family {
        Family::InvertedPendulum => 4,
        Family::InvertedDoublePendulum => 9,
        Family::Hopper => 11,
        Family::Walker2d | Family::HalfCheetah => 17,
        Family::Swimmer => 8,
    }
}

#[test]
fn every_robot_builds_and_steps_in_both_modes() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    for family in Family::ALL {
        for config in corners_and_centre(family) {
            for mode in [ObsMode::Angle, ObsMode::Keypoint] {
                let mut env = RobotEnv::new(&config, mode).unwrap();
                let dim = match mode {
                    ObsMode::Angle => angle_dim(family),
                    ObsMode::Keypoint => keypoints::obs_dim(family),
                };
                assert_eq!(env.obs_dim(), dim, "{family} {config} {mode}");
                let obs = env.reset(Some(1));
                assert_eq!(obs.len(), dim);
                for t in 0..50 {
                    let a = env.action_space().sample(&mut rng);
                    let s = env.step(&a).unwrap();
                    assert_eq!(s.obs.len(), dim, "{family} {config} {mode} step {t}");
                    assert!(
                        s.obs.iter().all(|x| x.is_finite()),
                        "{family} {config} {mode} step {t}: {:?}",
                        s.obs
                    );
                    assert!(
                        s.reward.is_finite() && !s.info.unstable,
                        "{family} {config} {mode} step {t}"
                    );
                    if s.done() {
                        env.reset(None);
                    }
                }
            }
        }
    }
}

/// Lowest point of the robot's capsules (the floor plane excluded) in the current state.
fn lowest_point(env: &RobotEnv) -> f64 {
    let (m, d) = (env.model(), env.data());
    let (types, sizes, pos, mat) = (m.geom_type(), m.geom_size(), d.geom_xpos(), d.geom_xmat());
    (0..sizes.len())
        .filter(|&g| types[g] == mujoco_rs::prelude::MjtGeomBase::mjGEOM_CAPSULE)
        .map(|g| pos[g][2] - mat[g][8].abs() * sizes[g][1] - sizes[g][0])
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn scaled_robots_start_on_the_floor_and_healthy() {
    for family in [Family::Hopper, Family::Walker2d, Family::HalfCheetah] {
        let mut default = RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle).unwrap();
        default.set_state(&default.init_state()).unwrap();
        let clearance = lowest_point(&default);
        assert!(
            clearance > 0.0,
            "{family}: the default robot starts above the floor"
        );
        for config in corners_and_centre(family) {
            let mut env = RobotEnv::new(&config, ObsMode::Angle).unwrap();
            env.set_state(&env.init_state()).unwrap();
            let low = lowest_point(&env);
            assert!(
                low > -1e-9,
                "{family} {config}: starts in the floor (lowest point {low})"
            );
            assert!(
                low <= clearance + 1e-9,
                "{family} {config}: starts {low} above the floor, default {clearance}"
            );
            // With zero action the robot must not be unhealthy on its first steps.
            let zero = vec![0.0; env.act_dim()];
            for t in 0..5 {
                assert!(
                    !env.step(&zero).unwrap().terminated,
                    "{family} {config}: terminated at step {t}"
                );
            }
        }
    }
}

#[test]
fn upright_pendulums_are_alive_at_every_size() {
    for family in [Family::InvertedPendulum, Family::InvertedDoublePendulum] {
        for config in corners_and_centre(family) {
            let mut env = RobotEnv::new(&config, ObsMode::Angle).unwrap();
            env.set_state(&env.init_state()).unwrap();
            let s = env.step(&[0.0]).unwrap();
            assert!(!s.terminated, "{family} {config}");
            if family == Family::InvertedDoublePendulum {
                // Upright pays 10 − 0.64 at every size: the distance penalty is scale-free.
                assert!(
                    (s.reward - 9.36).abs() < 0.01,
                    "{family} {config}: reward {}",
                    s.reward
                );
            }
        }
    }
}

/// Keypoint velocities are the time derivative of the keypoint positions (positions of the
/// horizontal axes are relative to the root, so add the root's motion back).
#[test]
fn keypoint_velocities_match_finite_differences() {
    for family in Family::ALL {
        let config = RobotConfig::new(
            family,
            family
                .params()
                .iter()
                .map(|p| 0.3 * p.low + 0.7 * p.high)
                .collect(),
        )
        .unwrap();
        let mut env = RobotEnv::new(&config, ObsMode::Keypoint).unwrap();
        let mut state = env.init_state();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        for v in state.qvel.iter_mut() {
            *v = rng.random_range(-0.5..0.5);
        }
        let k = keypoints::names(family).len();
        let root_x = |env: &RobotEnv| env.data().xpos()[1];
        let obs0 = env.set_state(&state).unwrap();
        let r0 = root_x(&env);
        // Advance positions only, by qpos += h·qvel (integrated on the joint manifold).
        let h = 1e-6;
        let mut qpos = state.qpos.clone();
        env.model().integrate_pos(&mut qpos, &state.qvel, h);
        let obs1 = env
            .set_state(&irgail_robots::RobotState {
                qpos,
                qvel: state.qvel.clone(),
            })
            .unwrap();
        let r1 = root_x(&env);
        let [a0, a1] = keypoints::plane_axes(family);
        let [rel0, rel1] = keypoints::relative_axes(family);
        for i in 0..k {
            for (j, (axis, rel)) in [(a0, rel0), (a1, rel1)].into_iter().enumerate() {
                let shift = if rel { r1[axis] - r0[axis] } else { 0.0 };
                let fd = (obs1[2 * i + j] - obs0[2 * i + j] + shift) / h;
                let v = obs0[2 * k + 2 * i + j];
                assert!(
                    (fd - v).abs() < 1e-4 * (1.0 + v.abs()),
                    "{family} keypoint {i} axis {j}: fd {fd}, reported {v}"
                );
            }
        }
    }
}

#[test]
fn keypoint_mode_has_the_same_physics_as_angle_mode() {
    for family in Family::ALL {
        let config =
            RobotConfig::new(family, family.params().iter().map(|p| p.high).collect()).unwrap();
        let mut a = RobotEnv::new(&config, ObsMode::Angle).unwrap();
        let mut k = RobotEnv::new(&config, ObsMode::Keypoint).unwrap();
        a.reset(Some(5));
        k.reset(Some(5));
        let mut rng = rand_pcg::Pcg64::seed_from_u64(9);
        for _ in 0..100 {
            let act = a.action_space().sample(&mut rng);
            let (sa, sk) = (a.step(&act).unwrap(), k.step(&act).unwrap());
            assert_eq!(a.state(), k.state(), "{family}");
            assert_eq!(
                (sa.reward, sa.terminated),
                (sk.reward, sk.terminated),
                "{family}"
            );
            if sa.done() {
                break;
            }
        }
    }
}

//! Criterion micro-benchmarks: one env step of each robot at the default configuration, and the
//! raw `frame_skip × mj_step` it wraps. `irgail bench env` measures the same ratio over long
//! scripted runs; see docs/benchmarks.md.
use criterion::{criterion_group, criterion_main, Criterion};
use irgail_core::Env;
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};
use mujoco_rs::prelude::MjData;

fn env_step(c: &mut Criterion) {
    for family in Family::ALL {
        let mut env = RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle).unwrap();
        let zero = vec![0.0; env.act_dim()];
        let start = env.init_state();
        c.bench_function(&format!("{family}/env_step"), |b| {
            env.set_state(&start).unwrap();
            b.iter(|| {
                if env.step(&zero).unwrap().done() {
                    env.set_state(&start).unwrap();
                }
            })
        });
        let mut data = MjData::new(env.model());
        c.bench_function(
            &format!("{family}/raw_mj_step_x{}", family.frame_skip()),
            |b| {
                b.iter(|| {
                    for _ in 0..family.frame_skip() {
                        data.step();
                    }
                    if !data.qpos().iter().all(|q| q.abs() < 1e3) {
                        data.reset();
                    }
                })
            },
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = env_step
}
criterion_main!(benches);

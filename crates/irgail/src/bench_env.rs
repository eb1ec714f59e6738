//! `irgail bench env`: each robot's env step against `frame_skip` raw `mj_step` calls on the same
//! model doing the same work, and the vectorised env on 2 threads against 1.
use anyhow::Result;
use irgail_core::{Env, ThreadedVecEnv};
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv, RobotState};
use mujoco_rs::prelude::MjData;
use rand::SeedableRng;
use std::time::Instant;

/// Options of `irgail bench env`.
#[derive(clap::Args)]
pub struct BenchEnvArgs {
    /// Env steps per measurement.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 20_000)]
    pub steps: usize,
    /// Repeats; the median is reported.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 5)]
    pub repeats: usize,
    /// Robots (default: all six).
    #[arg(long, value_delimiter = ',')]
    pub robots: Vec<Family>,
    /// Envs in the vectorised measurement.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 8)]
    pub vec_envs: usize,
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(f64::total_cmp);
    x[x.len() / 2]
}

/// A recorded random-action run: actions, and the reset states at the steps where episodes began.
struct Script {
    actions: Vec<Vec<f64>>,
    resets: Vec<(usize, RobotState)>,
}

fn record(env: &mut RobotEnv, steps: usize) -> Result<Script> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    env.reset(Some(1));
    let mut script = Script {
        actions: Vec::with_capacity(steps),
        resets: vec![(0, env.state())],
    };
    for t in 0..steps {
        let a = env.action_space().sample(&mut rng);
        let done = env.step(&a)?.done();
        script.actions.push(a);
        if done {
            env.reset(None);
            script.resets.push((t + 1, env.state()));
        }
    }
    Ok(script)
}

/// Seconds for the env to run the script (step, observation, reward, and set_state at resets).
fn time_env(env: &mut RobotEnv, s: &Script) -> Result<f64> {
    let t = Instant::now();
    let mut next = 0;
    for (i, a) in s.actions.iter().enumerate() {
        if next < s.resets.len() && s.resets[next].0 == i {
            env.set_state(&s.resets[next].1)?;
            next += 1;
        }
        std::hint::black_box(env.step(a)?);
    }
    Ok(t.elapsed().as_secs_f64())
}

/// Seconds for bare MuJoCo to do the same physics: reset + set state + mj_forward at resets,
/// ctrl and `frame_skip` mj_step per env step.
fn time_raw(env: &RobotEnv, s: &Script) -> f64 {
    let frame_skip = env.family().frame_skip();
    let mut data = MjData::new(env.model());
    let t = Instant::now();
    let mut next = 0;
    for (i, a) in s.actions.iter().enumerate() {
        if next < s.resets.len() && s.resets[next].0 == i {
            data.reset();
            data.qpos_mut().copy_from_slice(&s.resets[next].1.qpos);
            data.qvel_mut().copy_from_slice(&s.resets[next].1.qvel);
            data.forward();
            next += 1;
        }
        data.ctrl_mut().copy_from_slice(a);
        for _ in 0..frame_skip {
            data.step();
        }
    }
    std::hint::black_box(data.qpos()[0]);
    t.elapsed().as_secs_f64()
}

fn time_vec(family: Family, n: usize, threads: usize, steps: usize) -> Result<f64> {
    let envs = (0..n)
        .map(|_| RobotEnv::new(&RobotConfig::default_for(family), ObsMode::Angle))
        .collect::<Result<Vec<_>, _>>()?;
    let space = envs[0].action_space().clone();
    let mut v = ThreadedVecEnv::new(envs, threads)?;
    v.reset(0);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
    let acts: Vec<Vec<f64>> = (0..64)
        .map(|_| (0..n).flat_map(|_| space.sample(&mut rng)).collect())
        .collect();
    let rounds = steps / n;
    let t = Instant::now();
    for r in 0..rounds {
        std::hint::black_box(v.step(&acts[r % acts.len()])?);
    }
    Ok((rounds * n) as f64 / t.elapsed().as_secs_f64())
}

pub fn run(args: &BenchEnvArgs) -> Result<()> {
    let robots = if args.robots.is_empty() {
        Family::ALL.to_vec()
    } else {
        args.robots.clone()
    };
    println!(
        "env step vs raw MuJoCo ({} steps, median of {} repeats, random actions, seed 1)\n",
        args.steps, args.repeats
    );
    println!("| robot | raw physics µs/step | env µs/step (angle) | ratio | env µs/step (keypoint) | ratio |");
    println!("|---|---|---|---|---|---|");
    for &family in &robots {
        let config = RobotConfig::default_for(family);
        let mut angle = RobotEnv::new(&config, ObsMode::Angle)?;
        let mut kp = RobotEnv::new(&config, ObsMode::Keypoint)?;
        let script = record(&mut angle, args.steps)?;
        let (mut raw, mut env_a, mut env_k) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..args.repeats {
            raw.push(time_raw(&angle, &script));
            env_a.push(time_env(&mut angle, &script)?);
            env_k.push(time_env(&mut kp, &script)?);
        }
        let per = |x: f64| x / args.steps as f64 * 1e6;
        let (r, a, k) = (per(median(raw)), per(median(env_a)), per(median(env_k)));
        println!(
            "| {family} | {r:.2} | {a:.2} | {:.3} | {k:.2} | {:.3} |",
            a / r,
            k / r
        );
    }
    println!(
        "\nvectorised env, {} envs at the default configuration, steps/s (median of {} repeats)\n",
        args.vec_envs, args.repeats
    );
    println!("| robot | 1 thread | 2 threads | speed-up |");
    println!("|---|---|---|---|");
    for &family in &robots {
        let (mut one, mut two) = (Vec::new(), Vec::new());
        for _ in 0..args.repeats {
            one.push(time_vec(family, args.vec_envs, 1, args.steps)?);
            two.push(time_vec(family, args.vec_envs, 2, args.steps)?);
        }
        let (o, t) = (median(one), median(two));
        println!("| {family} | {o:.0} | {t:.0} | {:.2} |", t / o);
    }
    Ok(())
}

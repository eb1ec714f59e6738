//! The built-in default job (until the imitation pipeline lands): every robot family at its
//! default and at the two extreme corners of its configuration space, under a uniform random
//! policy, rolled out on a vectorised env (2 threads).
use anyhow::Result;
use irgail_core::{Env, ThreadedVecEnv};
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};
use rand::SeedableRng;

/// Options of `irgail demo`.
#[derive(clap::Args)]
pub struct DemoArgs {
    /// Episodes per robot instance.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 10)]
    pub episodes: usize,
    /// Seed of the reset noise (env i gets seed + i) and of the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Observation mode (returns do not depend on it).
    #[arg(long, default_value = "angle")]
    pub obs: ObsMode,
}

impl Default for DemoArgs {
    fn default() -> Self {
        Self {
            episodes: 10,
            seed: 0,
            obs: ObsMode::Angle,
        }
    }
}

pub use irgail_learn::ppo::eval::mean_std;

/// Per-instance episode (returns, lengths) of a uniform random policy, `episodes` each.
fn random_rollouts(configs: &[RobotConfig], args: &DemoArgs) -> Result<Vec<(Vec<f64>, Vec<f64>)>> {
    let envs = configs
        .iter()
        .map(|c| RobotEnv::new(c, args.obs))
        .collect::<Result<Vec<_>, _>>()?;
    let space = envs[0].action_space().clone();
    let mut venv = ThreadedVecEnv::new(envs, 2)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(args.seed);
    venv.reset(args.seed);
    let n = configs.len();
    let mut out = vec![(Vec::new(), Vec::new()); n];
    let (mut ret, mut len) = (vec![0.0; n], vec![0.0; n]);
    while out.iter().any(|(r, _)| r.len() < args.episodes) {
        let actions: Vec<f64> = (0..n).flat_map(|_| space.sample(&mut rng)).collect();
        let s = venv.step(&actions)?;
        for i in 0..n {
            ret[i] += s.rewards[i];
            len[i] += 1.0;
            if s.terminated[i] || s.truncated[i] {
                if out[i].0.len() < args.episodes {
                    out[i].0.push(ret[i]);
                    out[i].1.push(len[i]);
                }
                (ret[i], len[i]) = (0.0, 0.0);
            }
        }
    }
    Ok(out)
}

pub fn run(args: &DemoArgs) -> Result<()> {
    let start = std::time::Instant::now();
    println!(
        "Random policy, {} episodes per robot instance, seed {}, {} observations\n",
        args.episodes, args.seed, args.obs
    );
    println!("| robot | configuration | return (mean ± std) | length |");
    println!("|---|---|---|---|");
    for family in Family::ALL {
        let lows = family.params().iter().map(|p| p.low).collect();
        let highs = family.params().iter().map(|p| p.high).collect();
        let configs = [
            RobotConfig::default_for(family),
            RobotConfig::new(family, lows)?,
            RobotConfig::new(family, highs)?,
        ];
        for (config, (returns, lengths)) in configs.iter().zip(random_rollouts(&configs, args)?) {
            let ((rm, rs), (lm, _)) = (mean_std(&returns), mean_std(&lengths));
            println!("| {family} | {config} | {rm:.2} ± {rs:.2} | {lm:.1} |");
        }
    }
    println!("\nfinished in {:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}

//! `irgail evaluate`: mean ± std return of a trained policy, on its own robot or another
//! instance of the family.
use anyhow::Result;
use irgail_core::Env;
use irgail_robots::{ObsMode, RobotConfig, RobotEnv};
use std::path::PathBuf;

/// Options of `irgail evaluate`.
#[derive(clap::Args)]
pub struct EvaluateArgs {
    /// A run directory from `irgail train-expert` or `irgail imitate`.
    #[arg(long)]
    pub policy: PathBuf,
    /// Robot family to evaluate on (must be the policy's; default: the policy's).
    #[arg(long)]
    pub robot: Option<irgail_robots::Family>,
    /// Another robot instance of the same family (default: the policy's own robot).
    #[arg(long)]
    pub config: Option<String>,
    /// Observation mode (default: the policy's).
    #[arg(long)]
    pub obs: Option<ObsMode>,
    /// Episodes.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 10)]
    pub episodes: usize,
    /// Use the mean action instead of sampling.
    #[arg(long)]
    pub deterministic: bool,
    /// Seed of the first reset (episode i uses seed + i).
    #[arg(long, default_value_t = 1000)]
    pub seed: u64,
    /// Print one JSON object (robot, settings, every episode's return and length) instead of
    /// the summary line.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &EvaluateArgs) -> Result<()> {
    let expert = crate::expert::load_dir(&args.policy)?;
    let family = args.robot.unwrap_or(expert.run.robot.family());
    if family != expert.run.robot.family() {
        anyhow::bail!(
            "{} holds a policy for robot family '{}', not '{family}'",
            args.policy.display(),
            expert.run.robot.family()
        );
    }
    let config = match &args.config {
        Some(c) => RobotConfig::parse(family, c)?,
        None => expert.run.robot.clone(),
    };
    let mode: ObsMode = args.obs.unwrap_or(expert.run.obs);
    let mut env = RobotEnv::new(&config, mode)?;
    crate::expert::check_fits(&expert, family, env.obs_dim(), env.act_dim())?;
    let res = expert.evaluate(&mut env, args.episodes, args.seed, args.deterministic)?;
    let ((rm, rs), (lm, ls)) = (res.return_mean_std(), res.length_mean_std());
    if args.json {
        let out = serde_json::json!({
            "family": family.to_string(),
            "robot": config.to_string(),
            "obs": mode.to_string(),
            "deterministic": args.deterministic,
            "episodes": args.episodes,
            "seed": args.seed,
            "returns": res.returns,
            "lengths": res.lengths,
            "return_mean": rm,
            "return_std": rs,
            "length_mean": lm,
        });
        println!("{out}");
        return Ok(());
    }
    println!(
        "{family} {config} ({mode}, {} policy, {} episodes): return {rm:.2} ± {rs:.2}, length {lm:.1} ± {ls:.1}",
        if args.deterministic { "deterministic" } else { "stochastic" },
        args.episodes
    );
    Ok(())
}

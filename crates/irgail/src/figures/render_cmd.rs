//! `irgail render`: a robot in a given state, or a filmstrip of a policy's rollout, as PNG.
use crate::RobotArgs;
use anyhow::{bail, Context, Result};
use irgail_robots::render;
use irgail_robots::{ObsMode, RobotEnv, RobotState};
use std::path::PathBuf;

/// Options of `irgail render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// Robot family (with --state).
    #[arg(long)]
    pub robot: Option<irgail_robots::Family>,
    /// Configuration, name=value factors (with --state).
    #[arg(long, default_value = "")]
    pub config: String,
    /// A JSON file `{"qpos": [...], "qvel": [...]}` to draw.
    #[arg(long)]
    pub state: Option<PathBuf>,
    /// A policy directory (train-expert or imitate): draw a filmstrip of its rollout.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Frames of the filmstrip.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 6)]
    pub frames: usize,
    /// Environment steps between frames.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 20)]
    pub every: usize,
    /// Reset seed of the rollout.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

fn save(pm: &tiny_skia::Pixmap, out: &std::path::Path) -> Result<()> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    pm.save_png(out)
        .with_context(|| format!("cannot write {}", out.display()))
}

pub fn run(args: &RenderArgs) -> Result<()> {
    match (&args.state, &args.policy) {
        (Some(state), None) => {
            let family = args.robot.context("--state needs --robot")?;
            let robot = RobotArgs {
                robot: family,
                config: args.config.clone(),
                obs: ObsMode::Angle,
            };
            let mut env = RobotEnv::new(&robot.robot_config()?, ObsMode::Angle)?;
            let text = std::fs::read_to_string(state)
                .with_context(|| format!("cannot read {}", state.display()))?;
            let s: RobotState = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{}: expected {{\"qpos\": [...], \"qvel\": [...]}}",
                    state.display()
                )
            })?;
            let pm = render::render(&mut env, &s)?;
            save(&pm, &args.out)?;
        }
        (None, Some(dir)) => {
            if args.frames == 0 || args.every == 0 {
                bail!("--frames and --every must be at least 1");
            }
            let expert = crate::expert::load_dir(dir)?;
            let mut env = RobotEnv::new(&expert.run.robot, expert.run.obs)?;
            let visited =
                super::rollout::visit(&expert, &mut env, args.frames * args.every, args.seed)?;
            let mut draw = RobotEnv::new(&expert.run.robot, ObsMode::Angle)?;
            let frames = visited
                .states
                .iter()
                .step_by(args.every)
                .map(|s| render::render(&mut draw, s))
                .collect::<Result<Vec<_>, _>>()?;
            let pm = render::strip(&frames, 8).context("no frames")?;
            save(&pm, &args.out)?;
        }
        _ => bail!("give either --state FILE (with --robot) or --policy DIR"),
    }
    println!("wrote {}", args.out.display());
    Ok(())
}

//! `irgail replay`: set a state exactly, apply a list of actions, print each step as JSON.
//! This is how anyone checks our physics against another implementation (see
//! `tools/parity/compare_replay.py`, which runs the same input through Gymnasium).
use crate::RobotArgs;
use anyhow::{Context, Result};
use irgail_core::Env;
use irgail_robots::{RobotEnv, RobotState};
use std::io::Write;

/// Options of `irgail replay`.
#[derive(clap::Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// JSON file `{"qpos": [...], "qvel": [...]}`.
    #[arg(long)]
    state: std::path::PathBuf,
    /// JSON file: a list of actions, each a list of numbers.
    #[arg(long)]
    actions: std::path::PathBuf,
}

fn read_json<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    what: &str,
    format: &str,
) -> Result<T> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read {what} file {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a valid {what} file (expected {format})",
            path.display()
        )
    })
}

pub fn run(args: &ReplayArgs) -> Result<()> {
    let config = args.robot.robot_config()?;
    let state: RobotState = read_json(&args.state, "state", r#"{"qpos": [...], "qvel": [...]}"#)?;
    let actions: Vec<Vec<f64>> = read_json(
        &args.actions,
        "actions",
        "a list of action lists of finite numbers",
    )?;
    let mut env = RobotEnv::new(&config, args.robot.obs)?;
    // Validate everything before printing anything.
    for (t, a) in actions.iter().enumerate() {
        irgail_core::error::check_action(a, env.act_dim())
            .with_context(|| format!("action {t}"))?;
    }
    env.set_state(&state)?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for a in &actions {
        let s = env.step(a)?;
        let line = serde_json::json!({
            "obs": s.obs, "reward": s.reward, "terminated": s.terminated, "truncated": s.truncated,
            "unstable": s.info.unstable,
        });
        writeln!(out, "{line}")?;
    }
    Ok(())
}

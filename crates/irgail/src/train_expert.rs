//! `irgail train-expert`: PPO on one robot instance with the true reward, resumable.
//!
//! The output directory holds `run.json` (what is being trained), `progress.csv` (one row per
//! update), `checkpoint.{safetensors,json}` (the latest resumable state, written atomically every
//! `--checkpoint-every` updates), and at the end `policy.{safetensors,json}` and
//! `learning_curve.png`. Started again with the same `--out`, a killed run resumes from its
//! checkpoint: the log is cut back to the checkpoint's update, so no row is lost or repeated, and
//! the episodes under way continue from their saved states, so the run is the uninterrupted
//! one bit for bit.
use crate::csv_log;
use crate::expert::{code_version, RunInfo};
use crate::RobotArgs;
use anyhow::{bail, Context, Result};
use candle_core::Device;
use irgail_learn::ppo::{Ppo, PpoConfig, PpoState, Saved, UpdateStats};
use irgail_robots::{Family, RobotEnv};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `irgail train-expert`.
#[derive(clap::Args, Clone)]
pub struct TrainExpertArgs {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Environment steps.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..), default_value_t = 1_000_000)]
    pub steps: u64,
    /// Seed of weights, actions, minibatches and resets.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (created; a run already there is resumed).
    #[arg(long)]
    pub out: PathBuf,
    /// PPO preset: auto (per family, the fastest preset whose returns matched CleanRL's: fast for
    /// the pendulums, Hopper and HalfCheetah, default for Walker2d and Swimmer), default (CleanRL),
    /// fast (CleanRL's batch on 8 envs and 2 env threads) or a robot name (rl-zoo's tuned settings).
    #[arg(long, default_value = AUTO)]
    pub preset: String,
    /// TOML file with PPO settings on top of the preset.
    #[arg(long)]
    pub ppo_config: Option<PathBuf>,
    /// PPO setting overrides, `field=value` (repeatable), e.g. --set num_envs=8 --set net.hidden=[128,128].
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// Updates between checkpoints.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 10)]
    pub checkpoint_every: usize,
    /// No progress bar (a line per checkpoint instead).
    #[arg(long)]
    pub quiet: bool,
}

/// The name of `--preset`'s default, resolved per family by [`resolve_preset`].
pub const AUTO: &str = "auto";

/// What `--preset auto` trains on each family. `fast` where its returns at 1M steps, 3 seeds,
/// matched or beat CleanRL's single env in the A/B of docs/benchmarks.md ("PPO's fast
/// configuration as the default", deterministic evaluation: IPend 1000 / 1000, IDPend 7234 /
/// 6100, Hopper 3050 / 2967, HalfCheetah 3616 / 1886); CleanRL's `default` where they fell short
/// (Walker2d 3487 / 4800, Swimmer 45 / 116).
pub fn auto_preset(family: Family) -> &'static str {
    match family {
        Family::Walker2d | Family::Swimmer => "default",
        Family::InvertedPendulum
        | Family::InvertedDoublePendulum
        | Family::Hopper
        | Family::HalfCheetah => "fast",
    }
}

/// `preset` with `auto` replaced by the family's choice ([`auto_preset`]); run.json records this
/// name, so a run started with `auto` resumes with the preset it resolved to, and vice versa.
pub fn resolve_preset(preset: &str, family: Family) -> &str {
    if preset == AUTO {
        auto_preset(family)
    } else {
        preset
    }
}

/// The PPO configuration: `base` (a preset), then file, then `--set` overrides.
pub fn ppo_config(base: PpoConfig, file: Option<&Path>, sets: &[String]) -> Result<PpoConfig> {
    let mut cfg = base;
    if let Some(f) = file {
        let text = std::fs::read_to_string(f)
            .with_context(|| format!("cannot read PPO config {}", f.display()))?;
        cfg = PpoConfig::from_toml(&cfg, &text).with_context(|| format!("in {}", f.display()))?;
    }
    for s in sets {
        cfg = cfg.set(s)?;
    }
    Ok(cfg)
}

/// `progress.csv`'s timing columns are written with these decimals (the rest in full).
const DECIMALS: &[(&str, usize)] = &[
    ("steps_per_second", 1),
    ("rollout_seconds", 4),
    ("update_seconds", 4),
];

fn make_envs(args: &TrainExpertArgs, n: usize) -> Result<Vec<RobotEnv>> {
    let config = args.robot.robot_config()?;
    Ok((0..n)
        .map(|_| RobotEnv::new(&config, args.robot.obs))
        .collect::<Result<Vec<_>, _>>()?)
}

/// Saves the run as `kind`; a checkpoint also holds the episodes under way, so that a resumed
/// run continues them bit for bit.
fn save(dir: &Path, kind: Saved, ppo: &Ppo<RobotEnv>, run: &RunInfo) -> Result<()> {
    let meta = serde_json::json!({ "run": run, "ppo": ppo.saved_state(kind) });
    irgail_learn::checkpoint::save(dir, kind.stem(), &ppo.tensors()?, meta)?;
    Ok(())
}

pub fn run(args: &TrainExpertArgs) -> Result<()> {
    let e = train(args, None)?;
    println!(
        "trained {} for {} steps: recent return {:.1}, length {:.0}; policy in {}",
        e.family,
        e.steps,
        e.recent_return,
        e.recent_length,
        e.dir.display()
    );
    Ok(())
}

/// What a finished expert run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertOutput {
    /// The run directory (`policy.safetensors`/`.json`, `progress.csv`, `learning_curve.png`).
    pub dir: PathBuf,
    /// The robot family.
    pub family: irgail_robots::Family,
    /// Environment steps taken.
    pub steps: u64,
    /// Mean return of the last finished training episodes.
    pub recent_return: f64,
    /// Their mean length.
    pub recent_length: f64,
}

/// Trains (or resumes) the run of `args`; `parent` (an experiment's overall bar) is advanced by
/// the environment steps taken.
pub fn train(
    args: &TrainExpertArgs,
    parent: Option<&indicatif::ProgressBar>,
) -> Result<ExpertOutput> {
    let config = args.robot.robot_config()?;
    let preset = resolve_preset(&args.preset, config.family());
    let base = PpoConfig::preset(preset)
        .with_context(|| format!("--preset {preset}: {AUTO} (the default) is valid too"))?;
    let cfg = ppo_config(base, args.ppo_config.as_deref(), &args.sets)?;
    if args.preset == AUTO {
        eprintln!(
            "--preset auto: {preset} on {} ({} env(s) × {} steps, {} env thread(s); docs/ppo.md)",
            config.family(),
            cfg.num_envs,
            cfg.num_steps,
            cfg.env_threads
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let run = RunInfo {
        robot: config.clone(),
        obs: args.robot.obs,
        preset: preset.to_string(),
        seed: args.seed,
        total_steps: args.steps,
        code_version: code_version(),
    };
    let log_path = args.out.join("progress.csv");
    let mut ppo = if args.out.join("checkpoint.json").exists() {
        let (tensors, meta) =
            irgail_learn::checkpoint::load(&args.out, "checkpoint", &Device::Cpu)?;
        let saved: RunInfo = serde_json::from_value(meta["run"].clone())
            .context("checkpoint.json has no valid 'run' section")?;
        let same = |a: &RunInfo, b: &RunInfo| {
            (&a.robot, a.obs, &a.preset, a.seed, a.total_steps)
                == (&b.robot, b.obs, &b.preset, b.seed, b.total_steps)
        };
        if !same(&saved, &run) {
            // Runs started before `auto` became the default recorded `default` on every family.
            let hint = if args.preset == AUTO && saved.preset != run.preset {
                format!(
                    " (--preset auto chose {} here; to resume this run, pass --preset {})",
                    run.preset, saved.preset
                )
            } else {
                String::new()
            };
            bail!(
                "{} holds a different run ({} {} preset {} seed {} for {} steps); use another --out or the same options{hint}",
                args.out.display(),
                saved.robot,
                saved.obs,
                saved.preset,
                saved.seed,
                saved.total_steps
            );
        }
        let state: PpoState = serde_json::from_value(meta["ppo"].clone())
            .context("checkpoint.json has no valid 'ppo' section")?;
        if state.cfg != cfg {
            bail!("the PPO settings differ from the checkpoint's; resume with the same --preset/--ppo-config/--set");
        }
        let envs = make_envs(args, state.cfg.num_envs)?;
        let ppo = Ppo::restore(state, &tensors, envs, &Device::Cpu)?;
        crate::csv_log::truncate(
            &log_path,
            &csv_log::header::<UpdateStats>(),
            ppo.state.update,
        )?;
        eprintln!(
            "resuming {} at update {} ({} steps)",
            args.out.display(),
            ppo.state.update,
            ppo.state.global_step
        );
        ppo
    } else {
        std::fs::write(&log_path, csv_log::header::<UpdateStats>() + "\n")?;
        Ppo::new(
            cfg.clone(),
            make_envs(args, cfg.num_envs)?,
            args.steps,
            args.seed,
            &Device::Cpu,
        )?
    };
    irgail_learn::checkpoint::write_atomic(
        &args.out.join("run.json"),
        serde_json::to_string_pretty(&run)?.as_bytes(),
    )?;
    let bar = crate::progress::bar(
        ppo.state.total_updates as u64 * cfg.batch_size() as u64,
        args.quiet,
    );
    bar.set_position(ppo.state.global_step);
    if let Some(p) = parent {
        p.inc(ppo.state.global_step);
    }
    let mut log = std::fs::OpenOptions::new().append(true).open(&log_path)?;
    while !ppo.finished() {
        let stats = match ppo.train_iteration() {
            Ok(s) => s,
            Err(e @ irgail_learn::LearnError::Diverged { .. }) => {
                bar.abandon();
                bail!("{e} ({}/checkpoint.*)", args.out.display());
            }
            Err(e) => return Err(e.into()),
        };
        writeln!(log, "{}", csv_log::row(&stats, DECIMALS))?;
        if let Some(p) = parent {
            p.inc(stats.global_step - bar.position());
        }
        bar.set_position(stats.global_step);
        bar.set_message(format!(
            "return {:.1}  {:.0} steps/s",
            stats.episode_return, stats.steps_per_second
        ));
        if stats.update % args.checkpoint_every == 0 || ppo.finished() {
            log.flush()?;
            save(&args.out, Saved::Checkpoint, &ppo, &run)?;
            if args.quiet {
                eprintln!(
                    "update {} step {} return {:.1}",
                    stats.update, stats.global_step, stats.episode_return
                );
            }
        }
    }
    if parent.is_some() {
        bar.finish_and_clear();
    } else {
        bar.finish();
    }
    save(&args.out, Saved::Policy, &ppo, &run)?;
    crate::plot::learning_curve(
        &log_path,
        &args.out.join("learning_curve.png"),
        &format!(
            "{} {} ({}, seed {})",
            config.family(),
            config,
            args.robot.obs,
            args.seed
        ),
    )?;
    let (recent_return, recent_length) = ppo.recent_means();
    Ok(ExpertOutput {
        dir: args.out.clone(),
        family: config.family(),
        steps: ppo.state.global_step,
        recent_return,
        recent_length,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_resolves_per_family_and_named_presets_pass_through() {
        for f in [
            Family::InvertedPendulum,
            Family::InvertedDoublePendulum,
            Family::Hopper,
            Family::HalfCheetah,
        ] {
            assert_eq!(resolve_preset(AUTO, f), "fast", "{f:?}");
        }
        for f in [Family::Walker2d, Family::Swimmer] {
            assert_eq!(resolve_preset(AUTO, f), "default", "{f:?}");
        }
        assert_eq!(resolve_preset("hopper", Family::Walker2d), "hopper");
        assert_eq!(resolve_preset("default", Family::Hopper), "default");
        for f in Family::ALL {
            PpoConfig::preset(auto_preset(f)).unwrap();
        }
    }
}

//! `irgail imitate`: one imitation run (GAIL, TPIL or IR-GAIL) on a target robot, from the
//! demonstrations of other robots, never seeing the target's reward. Resumable.
//!
//! The output directory holds `progress.csv` (one row per PPO iteration: true return, imitation
//! reward, discriminator loss and accuracies, PPO statistics), `checkpoint.{safetensors,json}`
//! (atomically, every `--checkpoint-every` iterations), and at the end `policy.{safetensors,json}`
//! (loadable by `irgail evaluate`), `learning_curve.png` and `result.json` (the deterministic
//! policy's return on the target).
use crate::csv_log;
use crate::expert::{code_version, RunInfo};
use crate::RobotArgs;
use anyhow::{bail, Context, Result};
use candle_core::Device;
use indicatif::ProgressBar;
use irgail_core::dataset::{self, DatasetHeader, Transitions};
use irgail_core::Env;
use irgail_learn::imitation::trainer::IterationStats;
use irgail_learn::imitation::{
    DiscConfig, Discriminator, EncodedParts, ExpertData, Features, Featurizer, Imitator,
    ImitatorState,
};
use irgail_learn::ppo::{evaluate, Ppo, PpoState, Saved};
use irgail_learn::repr::ReprModel;
use irgail_robots::{Family, ObsMode, RobotEnv};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use irgail_learn::imitation::Method;

/// What IR-GAIL's discriminator sees of the encoders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum LatentInput {
    /// Posterior samples, fresh every iteration.
    Sample,
    /// Posterior means.
    Mean,
}

/// Options of `irgail imitate`.
#[derive(clap::Args, Clone)]
pub struct ImitateArgs {
    /// Method: gail, tpil or irgail (what each needs: irgail_learn::imitation::method).
    #[arg(long)]
    pub method: Method,
    /// The target robot (the learner's).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// A directory from `irgail collect` (demos.safetensors; negatives.safetensors for TPIL).
    #[arg(long)]
    pub data: PathBuf,
    /// A directory from `irgail train-repr` (IR-GAIL only).
    #[arg(long)]
    pub repr: Option<PathBuf>,
    /// Environment steps on the target.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..), default_value_t = 1_000_000)]
    pub steps: u64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory (a run already there is resumed).
    #[arg(long)]
    pub out: PathBuf,
    /// PPO preset: family (the preset `experiment` gives the family's experts and learners:
    /// swimmer for Swimmer, default elsewhere), default (CleanRL), fast or a robot name.
    #[arg(long, default_value = FAMILY)]
    pub preset: String,
    /// PPO setting overrides, `field=value` (repeatable).
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// Discriminator setting overrides, `field=value` (repeatable), e.g. --disc updates=5.
    /// This command's defaults are the authors' 10 steps per iteration and one posterior
    /// sample per reward for every method; `irgail experiment`'s protocol `ours` gives IR-GAIL
    /// 40 steps and 8 samples (`--disc updates=40 --disc reward_samples=8` to match).
    #[arg(long = "disc")]
    pub disc_sets: Vec<String>,
    /// IR-GAIL's discriminator input: posterior samples of the encoders (the default, where the
    /// representation is invariant) or their means.
    #[arg(long, default_value = "sample")]
    pub latent: LatentInput,
    /// Which of the state and the action IR-GAIL's discriminator sees encoded: both (the
    /// paper's), state (z_s with the raw action) or action (the raw state with z_a); the last
    /// two are diagnostics of where the representation loses what the discriminator needs.
    #[arg(long, default_value = "both")]
    pub encode: EncodedParts,
    /// IR-GAIL with TPIL's discriminator: a domain head behind gradient reversal and the
    /// expert robots' random-policy negatives (from `--data`), so that what the codes keep of
    /// the robot cannot tell expert from agent rows. A deviation from the paper; off by default.
    #[arg(long)]
    pub confuse_domains: bool,
    /// Evaluation episodes of the final policy (deterministic).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 10)]
    pub eval_episodes: usize,
    /// Iterations between checkpoints.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 10)]
    pub checkpoint_every: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What `result.json` holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunResult {
    /// Method.
    pub method: Method,
    /// Target robot (text form).
    pub robot: String,
    /// Observation mode.
    pub obs: ObsMode,
    /// Seed.
    pub seed: u64,
    /// Environment steps trained.
    pub steps: u64,
    /// Deterministic evaluation returns on the target.
    pub returns: Vec<f64>,
    /// Their mean.
    pub return_mean: f64,
    /// Their standard deviation.
    pub return_std: f64,
    /// Mean episode length.
    pub length_mean: f64,
    /// Seconds of training and evaluation in the run's last session.
    pub wall_seconds: f64,
    /// Code version.
    pub code_version: String,
}

/// The name of `--preset`'s default, resolved per family by [`resolve_preset`].
pub const FAMILY: &str = "family";

/// `preset` with `family` replaced by the family's experiment preset
/// ([`crate::experiment::budget::preset`]); the checkpoint records the resolved name, so a
/// run started with `family` resumes with the preset it resolved to.
pub fn resolve_preset(preset: &str, family: Family) -> &str {
    if preset == FAMILY {
        crate::experiment::budget::preset(family)
    } else {
        preset
    }
}

/// Discriminator settings from `field=value` overrides.
pub fn disc_config(sets: &[String]) -> Result<DiscConfig> {
    let cfg: DiscConfig =
        crate::overrides::apply(&DiscConfig::default(), sets, "--disc", "discriminator")?;
    cfg.validate()?;
    Ok(cfg)
}

/// Loads a dataset and checks that it belongs to `family` with observation mode `obs`.
pub fn load_data(
    path: &Path,
    family: Family,
    obs: ObsMode,
) -> Result<(Transitions, DatasetHeader)> {
    let (t, h) = dataset::load(path)?;
    if h.family != family.name() || h.obs_mode != obs.to_string() {
        bail!(
            "{} holds {} data with {} observations; the target is {family} with {obs}",
            path.display(),
            h.family,
            h.obs_mode
        );
    }
    Ok((t, h))
}

fn expert_data(t: &Transitions) -> ExpertData {
    ExpertData {
        s: t.s.clone(),
        a: t.a.clone(),
        c: t.c.clone(),
        domain: t.robot.clone(),
    }
}

/// Mean return of the episodes in a demonstration set (finished episodes only).
pub fn demo_returns(t: &Transitions) -> Vec<f64> {
    let mut out = Vec::new();
    let mut acc = 0.0;
    for i in 0..t.len() {
        acc += t.reward[i] as f64;
        if t.terminated[i] || t.truncated[i] {
            out.push(acc);
            acc = 0.0;
        }
    }
    out
}

/// The representation module saved by `train-repr` in `dir`, checked against the family.
pub fn load_repr(dir: &Path, family: Family, obs: ObsMode) -> Result<ReprModel> {
    let (tensors, meta) = irgail_learn::checkpoint::load(dir, "repr", &Device::Cpu)
        .with_context(|| format!("no trained representation in {}", dir.display()))?;
    if meta["run"]["family"] != family.name() || meta["run"]["obs_mode"] != obs.to_string() {
        bail!(
            "{} holds a representation of {} with {} observations; the target is {family} with {obs}",
            dir.display(),
            meta["run"]["family"],
            meta["run"]["obs_mode"]
        );
    }
    Ok(ReprModel::from_checkpoint(
        &tensors,
        &meta["trainer"],
        &Device::Cpu,
    )?)
}

/// One row of an imitation run's `progress.csv`.
#[derive(Debug, Default, Serialize)]
struct ProgressRow {
    update: usize,
    global_step: u64,
    episode_return: f64,
    episode_length: f64,
    episodes: usize,
    mean_reward: f64,
    disc_loss: f64,
    disc_expert_accuracy: f64,
    disc_agent_accuracy: f64,
    domain_loss: f64,
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    approx_kl: f64,
    explained_variance: f64,
    steps_per_second: f64,
    /// Mean ‖∇ₓ logit‖ at the gradient penalty's interpolates; NaN without the penalty (last,
    /// so that logs written before it existed keep their columns).
    disc_grad_norm: f64,
}

impl From<&IterationStats> for ProgressRow {
    fn from(s: &IterationStats) -> Self {
        let p = &s.ppo;
        Self {
            update: p.update,
            global_step: p.global_step,
            episode_return: p.episode_return,
            episode_length: p.episode_length,
            episodes: p.episodes,
            mean_reward: s.mean_reward,
            disc_loss: s.disc.loss,
            disc_expert_accuracy: s.disc.expert_accuracy,
            disc_agent_accuracy: s.disc.agent_accuracy,
            domain_loss: s.disc.domain_loss,
            policy_loss: p.policy_loss,
            value_loss: p.value_loss,
            entropy: p.entropy,
            approx_kl: p.approx_kl,
            explained_variance: p.explained_variance,
            steps_per_second: p.steps_per_second,
            disc_grad_norm: s.disc.grad_norm,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct ImitationInfo {
    method: Method,
    data: String,
    repr: Option<String>,
    latent: Option<LatentInput>,
    /// Missing in runs from before it: `both`.
    #[serde(default)]
    encode: EncodedParts,
    /// `--confuse-domains` (missing in runs from before it: false).
    #[serde(default)]
    confuse_domains: bool,
    disc: DiscConfig,
}

/// The result of the finished run in `out` (a readable `result.json`), if there is one.
pub fn finished(out: &Path) -> Option<RunResult> {
    let text = std::fs::read_to_string(out.join("result.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Trains (or resumes, or finds finished) the run of `args`; `parent` is advanced by the
/// environment steps taken (the experiment's overall bar).
pub fn train(args: &ImitateArgs, parent: Option<&ProgressBar>) -> Result<RunResult> {
    let result_path = args.out.join("result.json");
    if let Some(r) = finished(&args.out) {
        if let Some(p) = parent {
            p.inc(r.steps);
        }
        return Ok(r);
    }
    let started = Instant::now();
    let config = args.robot.robot_config()?;
    let family = config.family();
    let obs = args.robot.obs;
    let preset = resolve_preset(&args.preset, family).to_string();
    let base = irgail_learn::ppo::PpoConfig::preset(&preset)?;
    let cfg = crate::train_expert::ppo_config(base, None, &args.sets)?;
    let disc_cfg = disc_config(&args.disc_sets)?;
    let (demos, header) = load_data(&args.data.join("demos.safetensors"), family, obs)?;
    let n_experts = header.robots.len() as u32;
    let expert = expert_data(&demos);
    let mut spec = args.method.spec();
    if args.confuse_domains {
        if spec.features != Features::Latent {
            bail!(
                "--confuse-domains is IR-GAIL's option (TPIL has a domain head already, GAIL has none by design); got --method {}",
                args.method
            );
        }
        spec = spec.with_domain_confusion();
    }
    let negatives = if spec.negatives {
        let (t, _) = load_data(&args.data.join("negatives.safetensors"), family, obs)
            .context("TPIL and --confuse-domains need random-policy negatives (irgail collect --negative-steps > 0)")?;
        Some(expert_data(&t))
    } else {
        None
    };
    let featurizer = match spec.features {
        Features::Latent => {
            let dir = args
                .repr
                .as_ref()
                .context("IR-GAIL needs --repr DIR (from irgail train-repr)")?;
            Featurizer::Latent {
                model: Box::new(load_repr(dir, family, obs)?),
                sample: args.latent == LatentInput::Sample,
                parts: args.encode,
            }
        }
        Features::Raw => {
            let env = RobotEnv::new(&config, obs)?;
            Featurizer::Raw {
                obs_dim: env.obs_dim(),
                act_dim: env.act_dim(),
            }
        }
    };
    let domains = spec.domains(n_experts as usize);
    let target_c: Vec<f32> = config.values().iter().map(|&x| x as f32).collect();
    let info = ImitationInfo {
        method: args.method,
        data: args.data.display().to_string(),
        repr: args.repr.as_ref().map(|p| p.display().to_string()),
        latent: (spec.features == Features::Latent).then_some(args.latent),
        encode: if spec.features == Features::Latent {
            args.encode
        } else {
            EncodedParts::Both
        },
        confuse_domains: args.confuse_domains,
        disc: disc_cfg.clone(),
    };
    let run = RunInfo {
        robot: config.clone(),
        obs,
        preset,
        seed: args.seed,
        total_steps: args.steps,
        code_version: code_version(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let make_envs = |n: usize| -> Result<Vec<RobotEnv>> {
        Ok((0..n)
            .map(|_| RobotEnv::new(&config, obs))
            .collect::<Result<Vec<_>, _>>()?)
    };
    let log_path = args.out.join("progress.csv");
    let (ppo, disc, rng_state) = if args.out.join("checkpoint.json").exists() {
        let (tensors, meta) =
            irgail_learn::checkpoint::load(&args.out, "checkpoint", &Device::Cpu)?;
        let saved: RunInfo = serde_json::from_value(meta["run"].clone())
            .context("checkpoint.json has no valid 'run' section")?;
        let saved_info: ImitationInfo = serde_json::from_value(meta["imitation"].clone())
            .context("checkpoint.json has no valid 'imitation' section")?;
        let state: PpoState = serde_json::from_value(meta["ppo"].clone())
            .context("checkpoint.json has no valid 'ppo' section")?;
        let same = (
            &saved.robot,
            saved.obs,
            &saved.preset,
            saved.seed,
            saved.total_steps,
        ) == (&run.robot, run.obs, &run.preset, run.seed, run.total_steps);
        if !same || saved_info != info || state.cfg != cfg {
            bail!(
                "{} holds a different run ({} {} on {}, seed {}); use another --out or the same options",
                args.out.display(),
                saved_info.method,
                saved.preset,
                saved.robot,
                saved.seed
            );
        }
        let im_state: ImitatorState = serde_json::from_value(meta["state"].clone())
            .context("checkpoint.json has no valid 'state' section")?;
        let ppo = Ppo::restore(state, &tensors, make_envs(cfg.num_envs)?, &Device::Cpu)?;
        let disc = Discriminator::restore(im_state.disc, &tensors, &Device::Cpu)?;
        crate::csv_log::truncate(
            &log_path,
            &csv_log::header::<ProgressRow>(),
            ppo.state.update,
        )?;
        (ppo, disc, Some(im_state.rng))
    } else {
        std::fs::write(&log_path, csv_log::header::<ProgressRow>() + "\n")?;
        let ppo = Ppo::new(
            cfg.clone(),
            make_envs(cfg.num_envs)?,
            args.steps,
            args.seed,
            &Device::Cpu,
        )?;
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(args.seed ^ 0xd1);
        let disc = Discriminator::new(
            disc_cfg.clone(),
            featurizer.dim(),
            domains,
            &mut rng,
            &Device::Cpu,
        )?;
        (ppo, disc, None)
    };
    let mut im = Imitator::new(
        ppo,
        disc,
        featurizer,
        &expert,
        negatives.as_ref(),
        target_c,
        n_experts,
        args.seed,
        rng_state,
    )?;
    let save = |im: &Imitator<RobotEnv>, kind: Saved| -> Result<()> {
        let mut tensors = im.ppo.tensors()?;
        tensors.extend(im.disc.tensors()?);
        // A checkpoint also holds the episodes under way (a resumed run continues them bit for bit).
        let meta = serde_json::json!({
            "run": run, "ppo": im.ppo.saved_state(kind), "imitation": info, "state": im.state()
        });
        irgail_learn::checkpoint::save(&args.out, kind.stem(), &tensors, meta)?;
        Ok(())
    };
    let total = im.ppo.state.total_updates as u64 * cfg.batch_size() as u64;
    let bar = crate::progress::bar(total, args.quiet);
    bar.set_position(im.ppo.state.global_step);
    if let Some(p) = parent {
        p.inc(im.ppo.state.global_step);
    }
    let mut log = std::fs::OpenOptions::new().append(true).open(&log_path)?;
    while !im.ppo.finished() {
        let before = im.ppo.state.global_step;
        let stats = match im.iteration() {
            Ok(s) => s,
            Err(e @ irgail_learn::LearnError::Diverged { .. }) => {
                bar.abandon();
                bail!("{e} ({}/checkpoint.*)", args.out.display());
            }
            Err(e) => return Err(e.into()),
        };
        writeln!(
            log,
            "{}",
            csv_log::row(&ProgressRow::from(&stats), &[("steps_per_second", 1)])
        )?;
        bar.set_position(stats.ppo.global_step);
        if let Some(p) = parent {
            p.inc(stats.ppo.global_step - before);
        }
        bar.set_message(format!(
            "return {:.1}  D acc {:.2}/{:.2}  {:.0} steps/s",
            stats.ppo.episode_return,
            stats.disc.expert_accuracy,
            stats.disc.agent_accuracy,
            stats.ppo.steps_per_second
        ));
        if stats.ppo.update % args.checkpoint_every == 0 || im.ppo.finished() {
            log.flush()?;
            save(&im, Saved::Checkpoint)?;
        }
    }
    bar.finish_and_clear();
    save(&im, Saved::Policy)?;
    crate::plot::learning_curve(
        &log_path,
        &args.out.join("learning_curve.png"),
        &format!(
            "{} on {} {} (seed {})",
            args.method, family, config, args.seed
        ),
    )?;
    let mut env = RobotEnv::new(&config, obs)?;
    let norm = im.ppo.state.cfg.norm_obs.then_some(&im.ppo.state.obs_norm);
    let ev = evaluate(
        &im.ppo.policy,
        norm,
        &mut env,
        args.eval_episodes,
        1_000_000 + args.seed * 1000,
        true,
    )?;
    let (m, s) = ev.return_mean_std();
    let result = RunResult {
        method: args.method,
        robot: config.to_string(),
        obs,
        seed: args.seed,
        steps: im.ppo.state.global_step,
        returns: ev.returns.clone(),
        return_mean: m,
        return_std: s,
        length_mean: ev.length_mean_std().0,
        wall_seconds: started.elapsed().as_secs_f64(),
        code_version: code_version(),
    };
    irgail_learn::checkpoint::write_atomic(
        &result_path,
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    Ok(result)
}

/// `irgail imitate`.
pub fn run(args: &ImitateArgs) -> Result<()> {
    let r = train(args, None)?;
    println!(
        "{} on {} ({}), seed {}, {} steps: return {:.1} ± {:.1} (length {:.0}, {} episodes); {}",
        r.method,
        r.robot,
        r.obs,
        r.seed,
        r.steps,
        r.return_mean,
        r.return_std,
        r.length_mean,
        r.returns.len(),
        args.out.join("result.json").display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use irgail_learn::ppo::PpoConfig;

    #[test]
    fn family_preset_is_the_experiments_and_named_presets_pass_through() {
        // Swimmer's learners need rl-zoo's γ 0.9999 (CleanRL's 0.99 does not learn the gait).
        let swimmer = PpoConfig::preset(resolve_preset(FAMILY, Family::Swimmer)).unwrap();
        assert_eq!(swimmer.gamma, 0.9999);
        let hopper = PpoConfig::preset(resolve_preset(FAMILY, Family::Hopper)).unwrap();
        assert_eq!(hopper.gamma, 0.99);
        for f in Family::ALL {
            assert_eq!(
                resolve_preset(FAMILY, f),
                crate::experiment::budget::preset(f)
            );
            assert_eq!(resolve_preset("fast", f), "fast");
        }
    }
}

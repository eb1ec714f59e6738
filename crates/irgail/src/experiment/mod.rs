//! `irgail experiment`: the paper's protocol end to end for one family and observation mode.
//!
//! Stages, each cached on disk under `--out` and skipped when its output exists (a killed
//! experiment started again resumes where it stopped; the stage that was running resumes from
//! its own checkpoint):
//! 1. `experiment.json`: the plan (budget numbers), the settings (`--protocol`, `--set`), expert
//!    robots and targets (sampled with fixed seeds: experts 7000 in B, interpolation targets
//!    7001 in B, extrapolation targets 7002 outside B and spread over directions; `--target-draw N`:
//!    7001 + 2N and 7002 + 2N, held-out targets; or named with `--targets`);
//! 2. `experts/expert_<i>/`: PPO experts on the true reward (`train-expert`, seeds 100 + i,
//!    plus `--set expert.seed_offset`);
//! 3. `references/<mode>_<t>/`: a PPO expert on each target robot with the true reward, the
//!    experts' budget and preset (seed 300 + k): the per-target reference score;
//! 4. `data/`: demonstrations, representation data and TPIL negatives (`collect`, seed 0);
//! 5. `repr/{full,no_dyn,no_mi_grad}/seed_<s>/`: the representation module and its two
//!    ablations (`train-repr`, seed s: the representation's seed goes with the imitation seed,
//!    so the spread over seeds includes the representation's);
//! 6. `reference.json`: R_expert (mean demonstration return of the experts on their own robots),
//!    each target's expert return (deterministic, like the learners) and R_random of each
//!    target (uniform random actions, 20 episodes);
//! 7. `runs/<mode>_<t>/<variant>/seed_<s>/`: every variant on every target with every seed
//!    (`imitate`), seeds 1..=K;
//! 8. `results.json` and `table.md`: normalised returns (R − R_random)/(R_ref − R_random), with
//!    R_ref the target's own expert and, as in the paper, the pooled demonstrations; mean ± std
//!    over seeds and targets.
pub mod budget;
pub mod executor;
pub mod jobs;
pub mod results;
pub mod settings;

use crate::collect;
use crate::imitate::{self, ImitateArgs, Method};
use crate::train_expert::TrainExpertArgs;

use crate::RobotArgs;
use anyhow::{bail, Context, Result};
use budget::{Budget, Plan};
use irgail_core::Env;
use irgail_robots::sampling::Ball;
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};
use results::{Reference, Results, RunRecord};
use serde::{Deserialize, Serialize};
use settings::{Protocol, Settings};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `irgail experiment`.
#[derive(clap::Args, Clone)]
pub struct ExperimentArgs {
    /// Robot family.
    #[arg(long, default_value = "inverted_pendulum")]
    pub robot: Family,
    /// Observation mode.
    #[arg(long, default_value = "keypoint")]
    pub obs: ObsMode,
    /// Budget: smoke (minutes), small (about an hour per column), table (twice small: the whole Table 1 in about a day), paper.
    #[arg(long, default_value = "smoke")]
    pub budget: Budget,
    /// Imitation seeds per (variant, target): 1..=K.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..), default_value_t = 3)]
    pub seeds: u64,
    /// Output directory (default runs/experiment/<robot>_<obs>_<budget>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Settings, `[data.|repr.|disc.|ppo.]field=value` (repeatable; no prefix: PPO, experts and
    /// learners), applied after the protocol's: e.g. env_threads=1, repr.mine_rows=all,
    /// disc.reward=logit, data.random_region=ball.
    #[arg(long = "set")]
    pub sets: Vec<String>,
    /// The method settings to start from: ours (the best measured) or the paper's.
    #[arg(long, default_value = "ours")]
    pub protocol: Protocol,
    /// Evaluate on exactly these robots: `int:k=v,...;ext:k=v,...` (or `@FILE`), checked
    /// against the configuration space and against B.
    #[arg(long, conflicts_with = "target_draw")]
    pub targets: Option<String>,
    /// Which draw of the budget's targets to evaluate on: 0, the table's (seeds 7001 in B and
    /// 7002 outside it); N ≥ 1, other robots drawn the same way (seeds 7001 + 2N and
    /// 7002 + 2N): held-out targets, so that a setting can be chosen without looking at the
    /// table's own.
    #[arg(long, default_value_t = 0)]
    pub target_draw: u64,
    /// Run only these algorithms (comma separated; default all five).
    #[arg(long, value_delimiter = ',')]
    pub variants: Vec<Variant>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Write `plan.json` (every job: id, stage, command, inputs, outputs, dependencies, cost)
    /// and stop.
    #[arg(long)]
    pub plan: bool,
    /// Run this one job of the experiment in `--out` (ids as in `plan.json`; its dependencies
    /// must be done). The setup is read from `--out`'s experiment.json.
    #[arg(long, value_name = "ID")]
    pub job: Option<String>,
    /// Print every job's state (done, failed, started, pending) and stop.
    #[arg(long)]
    pub status: bool,
    /// Continue the experiment in `--out` as its experiment.json records it (robots, budget,
    /// settings, methods, seeds), whatever the defaults are now; only the options of how it
    /// runs (`--jobs`, `--quiet`, `--executor`, ...) apply.
    #[arg(long, requires = "out", conflicts_with_all = ["robot", "obs", "budget", "seeds", "sets", "protocol", "targets", "target_draw", "variants"])]
    pub resume: bool,
    /// Run up to N ready jobs at once, each in its own process (local executor).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub jobs: u64,
    /// Where jobs run: here (local) or as Slurm job arrays, one per stage (slurm).
    #[arg(long, default_value = "local")]
    pub executor: executor::Executor,
    /// With --executor slurm: write the sbatch scripts and print the commands, submit nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// With --executor slurm: the partition (default: the cluster's default).
    #[arg(long)]
    pub partition: Option<String>,
    /// With --executor slurm: CPUs per task.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub cpus_per_task: u64,
}

/// The built-in default job (`irgail` with no arguments, `./run.sh`): the paper's point in
/// about 12 minutes on 2 cores. Swimmer with keypoint observations at the `small` budget, the
/// small budget's first interpolation target (in B) and first extrapolation target (the
/// largest robot), GAIL, TPIL and IR-GAIL, 3 seeds, 2 jobs at once. Measured (docs/results.md):
/// at extrapolation raw-space GAIL fails (−0.01 pooled) and IR-GAIL does not (0.49).
pub const DEFAULT_TARGETS: &str = "int:head_length=1.1542093748906783,body_length=1.3679846362906103,tail_length=1.0884661704741618;ext:head_length=1.9775348321263164,body_length=1.91966692918218,tail_length=1.7458828852370365";

impl Default for ExperimentArgs {
    fn default() -> Self {
        Self {
            robot: Family::Swimmer,
            obs: ObsMode::Keypoint,
            budget: Budget::Small,
            seeds: 3,
            out: Some(PathBuf::from("runs/experiment/default")),
            sets: Vec::new(),
            protocol: Protocol::Ours,
            targets: Some(DEFAULT_TARGETS.to_string()),
            target_draw: 0,
            variants: vec![Variant::Gail, Variant::Tpil, Variant::Irgail],
            quiet: false,
            plan: false,
            job: None,
            status: false,
            resume: false,
            jobs: 2,
            executor: executor::Executor::Local,
            dry_run: false,
            partition: None,
            cpus_per_task: 1,
        }
    }
}

/// The algorithms of the table: the three methods and IR-GAIL's two ablations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
#[clap(rename_all = "snake_case")]
pub enum Variant {
    /// GAIL on raw (s, a).
    Gail,
    /// Third-person imitation learning.
    Tpil,
    /// IR-GAIL.
    Irgail,
    /// IR-GAIL on a representation trained with λ2 = 0.
    IrgailNoDyn,
    /// IR-GAIL on a representation trained without the MI gradient (the authors' code).
    IrgailNoMiGrad,
}

impl Variant {
    /// Every variant, in table order.
    pub const ALL: [Variant; 5] = [
        Variant::Gail,
        Variant::Tpil,
        Variant::Irgail,
        Variant::IrgailNoDyn,
        Variant::IrgailNoMiGrad,
    ];
    /// Directory name.
    pub fn key(self) -> &'static str {
        match self {
            Variant::Gail => "gail",
            Variant::Tpil => "tpil",
            Variant::Irgail => "irgail",
            Variant::IrgailNoDyn => "irgail_no_dyn",
            Variant::IrgailNoMiGrad => "irgail_no_mi_grad",
        }
    }
    /// Name in tables.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Gail => "GAIL",
            Variant::Tpil => "TPIL",
            Variant::Irgail => "IR-GAIL",
            Variant::IrgailNoDyn => "IR-GAIL w/o L_dyn",
            Variant::IrgailNoMiGrad => "IR-GAIL, no MI gradient",
        }
    }
    fn method(self) -> Method {
        match self {
            Variant::Gail => Method::Gail,
            Variant::Tpil => Method::Tpil,
            _ => Method::Irgail,
        }
    }
    /// The representation it imitates through, by name (`repr/<name>/`).
    pub fn repr(self) -> Option<&'static str> {
        match self {
            Variant::Irgail => Some("full"),
            Variant::IrgailNoDyn => Some("no_dyn"),
            Variant::IrgailNoMiGrad => Some("no_mi_grad"),
            _ => None,
        }
    }
}

/// Interpolation (targets in B) or extrapolation (targets outside B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Targets inside B.
    Interpolation,
    /// Targets outside B.
    Extrapolation,
}

impl Mode {
    /// Short name.
    pub fn key(self) -> &'static str {
        match self {
            Mode::Interpolation => "int",
            Mode::Extrapolation => "ext",
        }
    }
}

/// `experiment.json`: what the experiment is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    /// Family.
    pub family: Family,
    /// Observation mode.
    pub obs: ObsMode,
    /// Budget.
    pub budget: Budget,
    /// Seeds of imitation runs.
    pub seeds: u64,
    /// The numbers.
    pub plan: Plan,
    /// The ball B.
    pub ball: Ball,
    /// Expert robots.
    pub experts: Vec<RobotConfig>,
    /// Interpolation targets.
    pub interpolation: Vec<RobotConfig>,
    /// Extrapolation targets.
    pub extrapolation: Vec<RobotConfig>,
    /// The `--set` lines as given.
    pub sets: Vec<String>,
    /// What the protocol and `--set` chose.
    pub settings: Settings,
    /// The algorithms run.
    pub variants: Vec<Variant>,
}

impl Setup {
    /// Targets of a mode.
    pub fn targets(&self, mode: Mode) -> &[RobotConfig] {
        match mode {
            Mode::Interpolation => &self.interpolation,
            Mode::Extrapolation => &self.extrapolation,
        }
    }
}

fn setup(args: &ExperimentArgs) -> Result<Setup> {
    let probe = RobotEnv::new(&RobotConfig::default_for(args.robot), args.obs)?;
    let mut plan = budget::plan(args.robot, args.budget, probe.obs_dim(), probe.act_dim());
    let ball = Ball::default_for(args.robot);
    if args.seeds == 0 {
        bail!("--seeds 0: at least one seed is needed");
    }
    let settings = Settings::new(args.protocol, args.robot, &args.sets)?;
    if !settings.plan.is_empty() {
        plan = crate::overrides::apply(&plan, &settings.plan, "--set plan.", "plan")?;
        let numbers = serde_json::to_value(&plan)?;
        for (field, v) in numbers.as_object().expect("a struct") {
            if v.as_u64() == Some(0) {
                bail!("--set plan.{field}=0: the plan needs at least 1");
            }
        }
    }
    let (interpolation, extrapolation) = match &args.targets {
        Some(spec) => settings::parse_targets(args.robot, &ball, spec)?,
        None => {
            let seed = args
                .target_draw
                .checked_mul(2)
                .and_then(|d| d.checked_add(7002))
                .with_context(|| {
                    format!("--target-draw {}: too large for a seed", args.target_draw)
                })?;
            (
                ball.sample_inside(args.robot, plan.targets_per_mode, seed - 1)?,
                ball.sample_outside_spread(args.robot, plan.targets_per_mode, seed)?,
            )
        }
    };
    let variants = if args.variants.is_empty() {
        Variant::ALL.to_vec()
    } else {
        Variant::ALL
            .into_iter()
            .filter(|v| args.variants.contains(v))
            .collect()
    };
    Ok(Setup {
        family: args.robot,
        obs: args.obs,
        budget: args.budget,
        seeds: args.seeds,
        experts: ball.sample_inside(args.robot, plan.experts, 7000)?,
        interpolation,
        extrapolation,
        plan,
        ball,
        sets: args.sets.clone(),
        settings,
        variants,
    })
}

/// The directory of representation `name` trained with seed `seed`.
pub fn repr_dir(out: &Path, name: &str, seed: u64) -> PathBuf {
    out.join("repr").join(name).join(format!("seed_{seed}"))
}

/// The directory of the reference expert of target `t` of `mode`.
pub fn reference_dir(out: &Path, mode: Mode, t: usize) -> PathBuf {
    out.join("references").join(format!("{}_{t}", mode.key()))
}

/// The default output directory of an experiment.
pub fn default_out(args: &ExperimentArgs) -> PathBuf {
    PathBuf::from("runs/experiment").join(format!("{}_{}_{}", args.robot, args.obs, args.budget))
}

fn robot_args(config: &RobotConfig, obs: ObsMode) -> RobotArgs {
    RobotArgs {
        robot: config.family(),
        config: config.to_string(),
        obs,
    }
}

fn write_json(path: &Path, v: &impl Serialize) -> Result<()> {
    irgail_learn::checkpoint::write_atomic(path, serde_json::to_string_pretty(v)?.as_bytes())?;
    Ok(())
}

/// The experiment's folder and setup: `experiment.json` written, or checked against the options
/// when it exists. An existing experiment may be extended by more methods (`--variants` naming
/// a superset of the folder's) and more seeds: every finished job is kept, the new ones run,
/// and the table is rebuilt. Without `--variants` the folder's methods are resumed.
pub fn prepare(args: &ExperimentArgs) -> Result<(PathBuf, Setup)> {
    if args.resume {
        let out = args
            .out
            .clone()
            .context("--resume needs --out (the experiment folder)")?;
        return Ok((out.clone(), load_setup(&out)?));
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(args));
    let mut s = setup(args)?;
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let setup_path = out.join("experiment.json");
    if let Ok(text) = std::fs::read_to_string(&setup_path) {
        let saved: Setup = serde_json::from_str(&text)
            .with_context(|| format!("{} is not an experiment setup", setup_path.display()))?;
        if args.variants.is_empty() {
            s.variants = saved.variants.clone();
        }
        // The settings are compared by the values they choose (`Settings::same_choice`), so
        // that `--set` lines restoring an older default resume its folder.
        let same_but_size = Setup {
            variants: saved.variants.clone(),
            seeds: saved.seeds,
            sets: saved.sets.clone(),
            settings: saved.settings.clone(),
            ..s.clone()
        } == saved
            && s.settings.same_choice(&saved.settings);
        if !same_but_size {
            bail!(
                "{} holds a different experiment ({} {} budget {} with {} seeds, protocol {}, --set {:?}; differs in: {}); use another --out, the same options, or --resume to continue it as recorded",
                out.display(),
                saved.family,
                saved.obs,
                saved.budget,
                saved.seeds,
                saved.settings.protocol,
                saved.sets,
                differing_fields(&saved, &s).join(", ")
            );
        }
        let keys = |v: &[Variant]| v.iter().map(|v| v.key()).collect::<Vec<_>>().join(",");
        if let Some(v) = saved.variants.iter().find(|v| !s.variants.contains(v)) {
            bail!(
                "--variants {} would drop {} from {}, which holds {}: --variants may add methods to an experiment, not remove them (leave it out to resume the folder's)",
                keys(&s.variants),
                v.key(),
                out.display(),
                keys(&saved.variants)
            );
        }
        if s.seeds < saved.seeds {
            bail!(
                "--seeds {} would drop seeds from {}, which holds {} seeds: --seeds may add seeds to an experiment, not remove them",
                s.seeds,
                out.display(),
                saved.seeds
            );
        }
        // The folder keeps the record of how it was made (the same values).
        s.sets = saved.sets.clone();
        s.settings = saved.settings.clone();
        if s != saved {
            eprintln!(
                "extending {}: methods {} -> {}, seeds {} -> {}; finished jobs are kept, the table is rebuilt (the old one is kept as table.previous.md and results.previous.json)",
                out.display(),
                keys(&saved.variants),
                keys(&s.variants),
                saved.seeds,
                s.seeds
            );
            // The results job's outputs are its completion marker: move them aside so that it
            // runs again once the new jobs are done, and the old table stays readable until then
            // (table.md first, as it is written last).
            for (f, kept) in [
                ("table.md", "table.previous.md"),
                ("results.json", "results.previous.json"),
            ] {
                match std::fs::rename(out.join(f), out.join(kept)) {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(e).with_context(|| {
                            format!("cannot move {f} to {kept} in {}", out.display())
                        })
                    }
                    _ => {}
                }
            }
            write_json(&setup_path, &s)?;
        }
    } else {
        write_json(&setup_path, &s)?;
    }
    Ok((out, s))
}

/// Every leaf field of two setups that differs, as `path (value in a, value in b)`, so that a
/// refused folder names the `--set` line it would take (objects are followed down; lists and
/// values are compared whole).
fn differing_fields(a: &Setup, b: &Setup) -> Vec<String> {
    use serde_json::Value;
    use std::collections::BTreeMap;
    fn leaves(prefix: &str, v: Value, out: &mut BTreeMap<String, Value>) {
        match v {
            Value::Object(m) => {
                for (k, v) in m {
                    let path = if prefix.is_empty() {
                        k
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&path, v, out);
                }
            }
            v => {
                out.insert(prefix.to_string(), v);
            }
        }
    }
    let fields = |s: &Setup| {
        let mut out = BTreeMap::new();
        if let Ok(v) = serde_json::to_value(s) {
            leaves("", v, &mut out);
        }
        out
    };
    let (a, b) = (fields(a), fields(b));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let shown = |v: Option<&Value>| v.map_or("none".to_string(), |v| v.to_string());
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            format!(
                "{k} ({} in the folder, {} asked)",
                shown(a.get(k)),
                shown(b.get(k))
            )
        })
        .collect()
}

/// The setup of an existing experiment folder (for `--job`, `--status`, `--resume`).
pub fn load_setup(out: &Path) -> Result<Setup> {
    let path = out.join("experiment.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{} not found: --job, --status and --resume need an experiment folder made by `irgail experiment` (or --plan)",
            path.display()
        )
    })?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not an experiment setup", path.display()))
}

/// Runs (or resumes) the experiment; returns its results.
pub fn run(args: &ExperimentArgs) -> Result<Results> {
    let started = Instant::now();
    let (out, s) = prepare(args)?;
    let p = &s.plan;
    let n_targets = s.interpolation.len() + s.extrapolation.len();
    let n_runs = n_targets * s.variants.len() * s.seeds as usize;
    let total = (p.experts + n_targets) as u64 * p.expert_steps + n_runs as u64 * p.imitation_steps;
    let multi = indicatif::MultiProgress::new();
    if args.quiet {
        multi.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    crate::progress::set_multi(Some(multi.clone()));
    let overall = crate::progress::styled(
        total,
        args.quiet,
        "{elapsed_precise} experiment [{wide_bar}] {percent}%  ETA {eta}  {msg}",
    );
    let say = |msg: String| {
        if args.quiet {
            eprintln!("{msg}");
        }
        overall.set_message(msg);
    };
    let result = (|| -> Result<Results> {
        let all = jobs::jobs(&out, &s);
        let n_jobs = all.len();
        let ran_any = all.iter().any(|j| !j.is_done());
        for (k, job) in all.iter().enumerate() {
            say(format!("job {}/{n_jobs}: {}", k + 1, job.id));
            executor::run_in_process(&out, &s, job, args.quiet, &overall)?;
        }
        overall.finish_and_clear();
        executor::finish(&out, started, ran_any)
    })();
    crate::progress::set_multi(None);
    result
}

/// Writes `results.json` and `table.md` from the finished runs (`table.md` last: the results
/// job's completion marker).
fn write_results(out: &Path) -> Result<Results> {
    let mut results = partial_results(out)?.context("reference.json vanished")?;
    // Wall time since the experiment was set up (the executors that time themselves overwrite
    // it with their own measurement).
    results.wall_seconds = std::fs::metadata(out.join("experiment.json"))
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .map_or(0.0, |d| d.as_secs_f64());
    write_json(&out.join("results.json"), &results)?;
    let table = crate::table::experiment_markdown(&results);
    irgail_learn::checkpoint::write_atomic(&out.join("table.md"), table.as_bytes())?;
    Ok(results)
}

/// The directory of one imitation run.
pub fn run_dir(out: &Path, mode: Mode, t: usize, v: Variant, seed: u64) -> PathBuf {
    out.join("runs")
        .join(format!("{}_{t}", mode.key()))
        .join(v.key())
        .join(format!("seed_{seed}"))
}

fn run_args(
    out: &Path,
    s: &Setup,
    mode: Mode,
    t: usize,
    v: Variant,
    seed: u64,
    quiet: bool,
) -> ImitateArgs {
    let p = &s.plan;
    ImitateArgs {
        method: v.method(),
        robot: robot_args(&s.targets(mode)[t], s.obs),
        data: out.join("data"),
        repr: v.repr().map(|r| repr_dir(out, r, seed)),
        steps: p.imitation_steps,
        seed,
        out: run_dir(out, mode, t, v, seed),
        preset: p.preset.clone(),
        sets: s.settings.ppo.clone(),
        disc_sets: disc_lines(s, v),
        latent: s.settings.imitate.latent,
        encode: s.settings.imitate.encode,
        confuse_domains: s.settings.imitate.confuse_domains && v.repr().is_some(),
        eval_episodes: p.eval_episodes,
        checkpoint_every: 10,
        quiet,
    }
}

/// The `--disc` lines of variant `v`'s runs: `imitate.latent_disc_updates` and
/// `imitate.latent_reward_samples` first where it reads the codes (so that the protocol's and
/// the user's `disc.` lines override them), then the `disc.` lines.
fn disc_lines(s: &Setup, v: Variant) -> Vec<String> {
    let i = &s.settings.imitate;
    let mut lines = Vec::new();
    if v.repr().is_some() {
        if i.latent_disc_updates > 0 {
            lines.push(format!("updates={}", i.latent_disc_updates));
        }
        if i.latent_reward_samples > 0 {
            lines.push(format!("reward_samples={}", i.latent_reward_samples));
        }
    }
    lines.extend(s.settings.disc.iter().cloned());
    lines
}

/// The results of the runs of `out` that have finished (an experiment still running, or stopped):
/// `None` before the reference returns exist.
pub fn partial_results(out: &Path) -> Result<Option<Results>> {
    let s: Setup = serde_json::from_str(
        &std::fs::read_to_string(out.join("experiment.json"))
            .with_context(|| format!("{} is not an experiment directory", out.display()))?,
    )?;
    let Ok(text) = std::fs::read_to_string(out.join("reference.json")) else {
        return Ok(None);
    };
    let reference: Reference = serde_json::from_str(&text)?;
    let mut records = Vec::new();
    for seed in 1..=s.seeds {
        for mode in [Mode::Interpolation, Mode::Extrapolation] {
            for t in 0..s.targets(mode).len() {
                for &v in &s.variants {
                    let dir = run_dir(out, mode, t, v, seed);
                    let Ok(text) = std::fs::read_to_string(dir.join("result.json")) else {
                        continue;
                    };
                    let r: imitate::RunResult = serde_json::from_str(&text)?;
                    records.push(RunRecord {
                        mode,
                        target: t,
                        variant: v,
                        seed,
                        return_mean: r.return_mean,
                        length_mean: r.length_mean,
                        normalized: reference.normalize(mode, t, r.return_mean),
                        normalized_target: reference.normalize_target(mode, t, r.return_mean),
                        dir: dir.strip_prefix(out).unwrap_or(&dir).display().to_string(),
                    });
                }
            }
        }
    }
    Ok(Some(Results::new(&s, reference, records, f64::NAN)))
}

/// The representation settings of representation `name` (`full` or an ablation).
fn repr_sets(s: &Setup, name: &str) -> Vec<String> {
    let p = &s.plan;
    let mut sets = vec![
        format!("steps={}", p.repr_steps),
        format!("z_state={}", p.latent.0),
        format!("z_action={}", p.latent.1),
    ];
    sets.extend(s.settings.repr.iter().cloned());
    match name {
        "no_dyn" => sets.push("lambda_dyn=0".into()),
        "no_mi_grad" => sets.push("mi_gradient=false".into()),
        _ => {}
    }
    sets
}

/// Trains (or resumes) a PPO expert with the true reward on `config`, at the experts' budget:
/// the best of `expert.tries` seeds (`crate::best_of`).
fn expert(
    s: &Setup,
    config: &RobotConfig,
    seed: u64,
    dir: &Path,
    quiet: bool,
    overall: &indicatif::ProgressBar,
) -> Result<()> {
    let a = TrainExpertArgs {
        robot: robot_args(config, s.obs),
        steps: s.plan.expert_steps,
        seed,
        out: dir.to_path_buf(),
        preset: s.plan.preset.clone(),
        ppo_config: None,
        sets: s.settings.ppo.clone(),
        checkpoint_every: 10,
        quiet,
    };
    crate::best_of::train(
        &a,
        s.settings.expert.tries,
        s.plan.eval_episodes,
        Some(overall),
    )?;
    Ok(())
}

/// The deterministic return of the reference expert in `dir` on its robot, evaluated like the
/// learners (`eval_episodes` episodes, the same reset seeds as a seed-1 run).
fn reference_return(s: &Setup, dir: &Path) -> Result<f64> {
    crate::expert::own_robot_return(dir, s.obs, s.plan.eval_episodes, 1_000_000 + 1000)
        .with_context(|| format!("reference expert {}", dir.display()))
}

fn reference(out: &Path, s: &Setup) -> Result<Reference> {
    let path = out.join("reference.json");
    if let Ok(text) = std::fs::read_to_string(&path) {
        if let Ok(r) = serde_json::from_str::<Reference>(&text) {
            if r.target_expert_interpolation.len() == s.interpolation.len()
                && r.target_expert_extrapolation.len() == s.extrapolation.len()
            {
                return Ok(r);
            }
        }
    }
    let targets = |mode: Mode| -> Result<Vec<f64>> {
        (0..s.targets(mode).len())
            .map(|t| reference_return(s, &reference_dir(out, mode, t)))
            .collect()
    };
    let (demos, _) = imitate::load_data(&out.join("data/demos.safetensors"), s.family, s.obs)?;
    let demo = imitate::demo_returns(&demos);
    let expert_return = demo.iter().sum::<f64>() / demo.len().max(1) as f64;
    let random = |targets: &[RobotConfig], seed: u64| -> Result<Vec<f64>> {
        targets
            .iter()
            .map(|t| {
                let mut env = RobotEnv::new(t, s.obs)?;
                let mut sink = irgail_core::dataset::Transitions::new(
                    env.obs_dim(),
                    env.act_dim(),
                    t.values().len(),
                );
                let mut ep = 0;
                let r = collect::rollout(
                    &mut env,
                    &collect::Actor::Random,
                    s.plan.random_eval_episodes,
                    usize::MAX,
                    seed,
                    0,
                    &mut ep,
                    &mut sink,
                )?;
                Ok(r.iter().sum::<f64>() / r.len().max(1) as f64)
            })
            .collect()
    };
    let r = Reference {
        expert_return,
        expert_returns: demo,
        target_expert_interpolation: targets(Mode::Interpolation)?,
        target_expert_extrapolation: targets(Mode::Extrapolation)?,
        random_interpolation: random(&s.interpolation, 500)?,
        random_extrapolation: random(&s.extrapolation, 600)?,
    };
    write_json(&path, &r)?;
    Ok(r)
}

/// `irgail experiment`: runs it (or plans it, runs one job, reports its jobs' states, submits
/// it to Slurm) and prints the table.
pub fn main(args: &ExperimentArgs) -> Result<()> {
    if let Some(id) = &args.job {
        let out = args
            .out
            .clone()
            .context("--job needs --out (the experiment folder)")?;
        return executor::run_one(&out, id, args.quiet);
    }
    if args.status {
        let out = args.out.clone().unwrap_or_else(|| default_out(args));
        return executor::print_status(&out);
    }
    if args.plan {
        let (out, s) = prepare(args)?;
        let path = executor::write_plan(&out, &s)?;
        println!("{}", path.display());
        return Ok(());
    }
    if args.executor == executor::Executor::Slurm {
        let (out, s) = prepare(args)?;
        return executor::submit_slurm(&out, &s, args);
    }
    let r = if args.jobs > 1 {
        let (out, s) = prepare(args)?;
        executor::run_parallel(&out, &s, args.jobs as usize, args.quiet)?
    } else {
        run(args)?
    };
    println!("{}", crate::table::experiment_markdown(&r));
    println!(
        "{} {} budget {}: {} runs in {:.0} s; results in {}",
        r.family,
        r.obs,
        r.budget,
        r.runs.len(),
        r.wall_seconds,
        args.out
            .clone()
            .unwrap_or_else(|| default_out(args))
            .display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_job_is_a_valid_experiment_with_one_target_per_mode() {
        let s = setup(&ExperimentArgs::default()).unwrap();
        assert_eq!(
            (s.family, s.obs, s.budget),
            (Family::Swimmer, ObsMode::Keypoint, Budget::Small)
        );
        assert_eq!((s.interpolation.len(), s.extrapolation.len()), (1, 1));
        assert!(s.ball.contains(&s.interpolation[0]) && !s.ball.contains(&s.extrapolation[0]));
        // The small budget's own first targets (what the measured run used).
        let ball = Ball::default_for(Family::Swimmer);
        assert_eq!(
            s.interpolation[0],
            ball.sample_inside(Family::Swimmer, 3, 7001).unwrap()[0]
        );
        assert_eq!(
            s.extrapolation[0],
            ball.sample_outside_spread(Family::Swimmer, 3, 7002)
                .unwrap()[0]
        );
        assert_eq!(
            s.variants,
            vec![Variant::Gail, Variant::Tpil, Variant::Irgail]
        );
    }

    /// `--target-draw 1` evaluates on other robots than the table's, drawn the same way: three
    /// per mode, inside B and outside it, none of them one of draw 0's.
    #[test]
    fn a_second_target_draw_gives_other_targets_drawn_the_same_way() {
        let draw = |n: u64| {
            setup(&ExperimentArgs {
                robot: Family::Hopper,
                obs: ObsMode::Angle,
                targets: None,
                target_draw: n,
                ..ExperimentArgs::default()
            })
            .unwrap()
        };
        let (table, held_out) = (draw(0), draw(1));
        let ball = Ball::default_for(Family::Hopper);
        assert_eq!(
            table.interpolation,
            ball.sample_inside(Family::Hopper, 3, 7001).unwrap()
        );
        assert_eq!(held_out.interpolation.len(), 3);
        assert_eq!(held_out.extrapolation.len(), 3);
        assert!(held_out.interpolation.iter().all(|c| ball.contains(c)));
        assert!(held_out.extrapolation.iter().all(|c| !ball.contains(c)));
        for t in held_out.interpolation.iter().chain(&held_out.extrapolation) {
            let seen = table.interpolation.iter().chain(&table.extrapolation);
            assert!(
                seen.into_iter().all(|u| u != t),
                "{t:?} is one of the table's"
            );
        }
        let e = setup(&ExperimentArgs {
            targets: None,
            target_draw: u64::MAX,
            ..ExperimentArgs::default()
        })
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("--target-draw 18446744073709551615"), "{e}");
    }

    /// The codes' discriminator takes 40 steps in `ours` and the raw ones the authors' 10; the
    /// paper's protocol and a user's `disc.updates` set every method's.
    #[test]
    fn discriminator_steps_follow_what_the_discriminator_reads() {
        let steps = |args: &ExperimentArgs, v: Variant| {
            let s = setup(args).unwrap();
            crate::imitate::disc_config(&disc_lines(&s, v))
                .unwrap()
                .updates
        };
        let ours = ExperimentArgs::default();
        let all: Vec<usize> = Variant::ALL.iter().map(|&v| steps(&ours, v)).collect();
        assert_eq!(all, [10, 10, 40, 40, 40]);
        let paper = ExperimentArgs {
            protocol: Protocol::Paper,
            ..ExperimentArgs::default()
        };
        assert_eq!(
            (steps(&paper, Variant::Gail), steps(&paper, Variant::Irgail)),
            (10, 10)
        );
        let user = ExperimentArgs {
            sets: vec!["disc.updates=5".into()],
            ..ExperimentArgs::default()
        };
        assert_eq!(
            (
                steps(&user, Variant::Tpil),
                steps(&user, Variant::IrgailNoDyn)
            ),
            (5, 5)
        );
    }

    /// A fresh temporary folder for an IDPend experiment, and the arguments that make or resume
    /// it with `--set` lines.
    fn idp_folder(name: &str) -> (PathBuf, impl Fn(&[&str]) -> ExperimentArgs) {
        let out = std::env::temp_dir().join(format!("irgail_{name}_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let dir = out.clone();
        let args = move |sets: &[&str]| ExperimentArgs {
            robot: Family::InvertedDoublePendulum,
            obs: ObsMode::Angle,
            targets: None,
            out: Some(dir.clone()),
            sets: sets.iter().map(|s| s.to_string()).collect(),
            ..ExperimentArgs::default()
        };
        (out, args)
    }

    /// A folder made before a default changed (here IDPend's before the alignment) is refused
    /// with the default as it is now, and resumes, keeping its record, with `--set` lines that
    /// restore its values.
    #[test]
    fn a_folder_from_an_older_default_resumes_with_lines_restoring_its_values() {
        let (out, args) = idp_folder("old_default");
        let (_, made) = prepare(&args(&[])).unwrap();
        // What `ours` wrote for IDPend before e9b1f3b: no alignment, no pruning (and the
        // state reconstruction weight 1, before 318e1f36).
        let path = out.join("experiment.json");
        let mut old: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let before = ["c_scaling=batch", "mine_rows=random", "mine_input=sample"];
        old["settings"]["repr"] = serde_json::json!(before);
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        assert!(made.settings.repr.len() > before.len());
        let e = prepare(&args(&[])).unwrap_err().to_string();
        assert!(e.contains("settings.repr"), "{e}");
        let restore = [
            "repr.align_robots=false",
            "repr.align_scale=true",
            "repr.prune_snr=0",
            "repr.prune_refit_steps=0",
            "repr.lambda_recon=1",
        ];
        let (_, resumed) = prepare(&args(&restore)).unwrap();
        assert_eq!(resumed.settings.repr, before, "the folder's record is kept");
        assert!(resumed.sets.is_empty());
        let kept: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(kept, old, "experiment.json unchanged");
        // Lines that choose other values are still refused.
        let e = prepare(&args(&["repr.align_robots=false"])).unwrap_err();
        assert!(e.to_string().contains("settings.repr"), "{e}");
        let _ = std::fs::remove_dir_all(&out);
    }

    /// `--resume` continues a folder as its experiment.json records it, whatever the options'
    /// defaults are now (here a folder made with a `--set` line and with a default that has
    /// since changed), and leaves the record as it was; without a folder it names the file.
    #[test]
    fn resume_continues_a_folder_as_recorded() {
        let (out, args) = idp_folder("resume");
        let (_, made) = prepare(&args(&["repr.prune_snr=0.2"])).unwrap();
        let path = out.join("experiment.json");
        let mut old: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        old["plan"]["eval_episodes"] = serde_json::json!(10);
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let resume = ExperimentArgs {
            out: Some(out.clone()),
            resume: true,
            targets: None,
            ..ExperimentArgs::default()
        };
        let plain = ExperimentArgs {
            resume: false,
            ..resume.clone()
        };
        let e = prepare(&plain).unwrap_err().to_string();
        assert!(e.contains("--resume to continue it"), "{e}");
        let (dir, s) = prepare(&resume).unwrap();
        assert_eq!(dir, out);
        let mut expected = made.clone();
        expected.plan.eval_episodes = 10;
        assert!(s == expected, "the folder's own setup");
        assert_eq!(s.family, Family::InvertedDoublePendulum);
        assert_eq!(s.sets, vec!["repr.prune_snr=0.2".to_string()]);
        let kept: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(kept, old, "experiment.json unchanged");
        let missing = ExperimentArgs {
            out: Some(out.join("none")),
            ..resume.clone()
        };
        let e = format!("{:#}", prepare(&missing).unwrap_err());
        assert!(e.contains("none/experiment.json not found"), "{e}");
        let _ = std::fs::remove_dir_all(&out);
    }

    /// `--resume` needs `--out` and takes none of the options that define an experiment.
    #[test]
    fn resume_refuses_the_options_that_define_an_experiment() {
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            a: ExperimentArgs,
        }
        let ok = Cli::try_parse_from(["x", "--out", "d", "--resume", "--jobs", "2", "--quiet"]);
        assert!(ok.unwrap().a.resume);
        let defining: [&[&str]; 9] = [
            &["--robot", "hopper"],
            &["--obs", "angle"],
            &["--budget", "small"],
            &["--seeds", "5"],
            &["--set", "repr.prune_snr=0.2"],
            &["--protocol", "paper"],
            &["--targets", "int:pole_length=1"],
            &["--target-draw", "1"],
            &["--variants", "gail"],
        ];
        for extra in defining {
            let mut argv = vec!["x", "--out", "d", "--resume"];
            argv.extend(extra);
            assert!(Cli::try_parse_from(argv).is_err(), "{extra:?}");
        }
        assert!(
            Cli::try_parse_from(["x", "--resume"]).is_err(),
            "needs --out"
        );
    }

    /// The budgets evaluate on 100 episodes since 2026-12-21: a folder made with 10 is refused
    /// with the field named, and resumes with the line restoring it.
    #[test]
    fn a_folder_evaluated_on_ten_episodes_resumes_with_its_line() {
        let (out, args) = idp_folder("eval10");
        let (_, made) = prepare(&args(&[])).unwrap();
        assert_eq!(made.plan.eval_episodes, 100);
        let path = out.join("experiment.json");
        let mut old: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        old["plan"]["eval_episodes"] = serde_json::json!(10);
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let e = prepare(&args(&[])).unwrap_err().to_string();
        assert!(
            e.contains("plan.eval_episodes (10 in the folder, 100 asked)"),
            "{e}"
        );
        let (_, resumed) = prepare(&args(&["plan.eval_episodes=10"])).unwrap();
        assert_eq!(resumed.plan.eval_episodes, 10);
        let _ = std::fs::remove_dir_all(&out);
    }

    /// IDPend's PPO runs cut training episodes at 200 steps since 2026-12-22: a folder made
    /// before is refused naming `settings.ppo`, and resumes with `--set train_horizon=none`.
    #[test]
    fn an_idpend_folder_from_before_the_training_horizon_resumes_with_its_line() {
        let (out, args) = idp_folder("horizon");
        let (_, made) = prepare(&args(&[])).unwrap();
        assert_eq!(made.settings.ppo, vec!["train_horizon=200"]);
        let path = out.join("experiment.json");
        let mut old: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        old["settings"]["ppo"] = serde_json::json!([]);
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let e = prepare(&args(&[])).unwrap_err().to_string();
        assert!(e.contains("settings.ppo"), "{e}");
        let (_, resumed) = prepare(&args(&["train_horizon=none"])).unwrap();
        assert!(
            resumed.settings.ppo.is_empty(),
            "the folder's record is kept"
        );
        let e = prepare(&args(&["train_horizon=300"])).unwrap_err();
        assert!(e.to_string().contains("settings.ppo"), "{e}");
        let _ = std::fs::remove_dir_all(&out);
    }

    /// IDPend's state reconstruction weight is 10 since 2026-12-25 (5 from 318e1f36, 1 before):
    /// a folder made with either earlier weight (no `lambda_recon` line, or `lambda_recon=5`)
    /// is refused naming `settings.repr`, and resumes with `--set repr.lambda_recon=` its weight.
    #[test]
    fn an_idpend_folder_from_before_the_reconstruction_weight_resumes_with_its_line() {
        for (name, line, weight) in [
            ("recon1", None, 1.0),
            ("recon5", Some("lambda_recon=5"), 5.0),
        ] {
            let (out, args) = idp_folder(name);
            let (_, made) = prepare(&args(&[])).unwrap();
            assert!(made.settings.repr.contains(&"lambda_recon=10".to_string()));
            let path = out.join("experiment.json");
            let mut old: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let mut before: Vec<String> = made
                .settings
                .repr
                .iter()
                .filter(|l| l.as_str() != "lambda_recon=10")
                .cloned()
                .collect();
            before.extend(line.map(String::from));
            old["settings"]["repr"] = serde_json::json!(before);
            std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
            let e = prepare(&args(&[])).unwrap_err().to_string();
            assert!(e.contains("settings.repr"), "{name}: {e}");
            let restore = format!("repr.lambda_recon={weight}");
            let (_, resumed) = prepare(&args(&[restore.as_str()])).unwrap();
            let cfg = crate::train_repr::config(&resumed.settings.repr).unwrap();
            assert_eq!(cfg.lambda_recon, weight, "{name}");
            assert_eq!(
                resumed.settings.repr, before,
                "{name}: the folder's record is kept"
            );
            let _ = std::fs::remove_dir_all(&out);
        }
    }

    /// `imitate.latent_reward_samples` reaches only the variants that read the codes (8 in
    /// `ours`, none in `paper`); a user's `disc.reward_samples` sets every method's.
    #[test]
    fn reward_samples_reach_the_codes_variants_only() {
        let samples = |sets: &[&str]| -> Vec<usize> {
            let args = ExperimentArgs {
                sets: sets.iter().map(|s| s.to_string()).collect(),
                ..ExperimentArgs::default()
            };
            let s = setup(&args).unwrap();
            Variant::ALL
                .iter()
                .map(|&v| {
                    crate::imitate::disc_config(&disc_lines(&s, v))
                        .unwrap()
                        .reward_samples
                })
                .collect()
        };
        // `ours`: 8 for the codes' variants; `paper`: one draw for every method.
        assert_eq!(samples(&[]), [1, 1, 8, 8, 8]);
        let paper = ExperimentArgs {
            protocol: Protocol::Paper,
            ..ExperimentArgs::default()
        };
        let s = setup(&paper).unwrap();
        let irgail = crate::imitate::disc_config(&disc_lines(&s, Variant::Irgail)).unwrap();
        assert_eq!(irgail.reward_samples, 1);
        assert_eq!(
            samples(&["imitate.latent_reward_samples=5"]),
            [1, 1, 5, 5, 5]
        );
        assert_eq!(
            samples(&["imitate.latent_reward_samples=5", "disc.reward_samples=3"]),
            [3, 3, 3, 3, 3]
        );
        let args = ExperimentArgs {
            sets: vec!["imitate.latent_reward_samples=65".into()],
            ..ExperimentArgs::default()
        };
        let e = setup(&args).unwrap_err().to_string();
        assert!(
            e.contains("latent_reward_samples=65") && e.contains("0 (the disc. setting) to 64"),
            "{e}"
        );
    }
}

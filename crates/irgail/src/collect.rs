//! `irgail collect`: expert demonstrations, and the representation module's training data
//! (random-policy rollouts on robots sampled in the ball B, plus expert rollouts where random
//! data does not cover the states that matter).
//!
//! Choices (the paper's counts, its sampling details left open):
//! - demonstrations: `--trajectories` (32) episodes split evenly over the experts, each with the
//!   expert's mean action (deterministic), reset seeds `seed + k`;
//! - random data: `--random-robots` (16) robots drawn from B (`irgail_robots::sampling`), each
//!   rolled out for `--random-steps` (4000) steps of uniform random actions with auto-reset;
//! - TPIL's negatives: `--negative-steps` (2000) random-policy steps on each expert's robot,
//!   in `negatives.safetensors` (robot id = expert index, as in the demonstrations);
//! - expert data mixed into the representation set: `--expert-repr-steps` (2000) steps per expert
//!   with its stochastic policy. A random policy falls within ~6 (pendulums) to ~20 (Hopper,
//!   Walker2d) steps and never runs or swims at speed (Swimmer, HalfCheetah), so every family
//!   gets expert data by default; `--expert-repr-steps 0` turns it off.
use crate::expert::{code_version, load_dir, Expert};
use anyhow::{bail, Context, Result};
use irgail_core::dataset::{self, DatasetHeader, RobotSource, Transitions};
use irgail_core::Env;
use irgail_robots::sampling::Ball;
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};
use rand::SeedableRng;
use std::path::{Path, PathBuf};

/// Options of `irgail collect`.
#[derive(clap::Args)]
pub struct CollectArgs {
    /// Robot family.
    #[arg(long)]
    pub robot: Family,
    /// Observation mode (must be the experts').
    #[arg(long, default_value = "angle")]
    pub obs: ObsMode,
    /// Expert run directories (from `irgail train-expert`), comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub experts: Vec<PathBuf>,
    /// Output directory: demos.safetensors and repr.safetensors.
    #[arg(long)]
    pub out: PathBuf,
    /// Demonstration episodes in total.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 32)]
    pub trajectories: usize,
    /// Robots sampled in B for random rollouts.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 16)]
    pub random_robots: usize,
    /// Random-policy steps per robot.
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 4000)]
    pub random_steps: usize,
    /// More random-policy robots, drawn uniformly from the whole configuration space (not only
    /// B; a deviation from the paper, which samples them in B), `--random-steps` each.
    #[arg(long, default_value_t = 0)]
    pub space_robots: usize,
    /// More random-policy robots named exactly, `name=value,...` each (repeatable; e.g. the
    /// targets, for `experiment --set data.target_rollouts=true`), `--random-steps` each.
    #[arg(long = "random-robot", value_name = "CONFIG")]
    pub extra_robots: Vec<String>,
    /// Expert steps per expert mixed into the representation data.
    #[arg(long, default_value_t = 2000)]
    pub expert_repr_steps: usize,
    /// Random-policy steps on each expert's robot, for TPIL's negatives (negatives.safetensors).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..), default_value_t = 2000)]
    pub negative_steps: usize,
    /// Seed of sampling, resets and actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// How a rollout chooses actions.
pub enum Actor<'a> {
    /// Uniform random actions.
    Random,
    /// An expert, with its mean action when `deterministic`.
    Expert {
        expert: &'a Expert,
        deterministic: bool,
    },
}

/// Rolls out `actor` on `env` until `episodes` episodes or `steps` steps, whichever comes first,
/// appending to `out` with robot id `robot`; episode ids start at `*next_episode`. Returns the
/// returns of the finished episodes.
#[allow(clippy::too_many_arguments)]
pub fn rollout(
    env: &mut RobotEnv,
    actor: &Actor,
    episodes: usize,
    steps: usize,
    seed: u64,
    robot: u32,
    next_episode: &mut u32,
    out: &mut Transitions,
) -> Result<Vec<f64>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0xc011ec7);
    let space = env.action_space().clone();
    let c = env.config().values().to_vec();
    let mut returns = Vec::new();
    let (mut t, mut ep) = (0, 0);
    let mut frozen = match actor {
        Actor::Random => None,
        Actor::Expert {
            expert,
            deterministic,
        } => Some((expert.frozen(space.clone()), *deterministic)),
    };
    while ep < episodes && t < steps {
        let mut obs = env.reset(Some(seed + ep as u64));
        let mut ret = 0.0;
        loop {
            let a = match &mut frozen {
                // A uniform sample lies in the box already.
                None => space.sample(&mut rng),
                Some((policy, deterministic)) => policy.act(&obs, &mut rng, *deterministic)?,
            };
            let s = env.step(&a)?;
            out.push(
                &obs,
                &a,
                &s.obs,
                &c,
                s.reward,
                s.terminated,
                s.truncated,
                *next_episode,
                robot,
            );
            ret += s.reward;
            t += 1;
            obs = s.obs.clone();
            if s.done() || t >= steps {
                if s.done() {
                    returns.push(ret);
                }
                break;
            }
        }
        ep += 1;
        *next_episode += 1;
    }
    Ok(returns)
}

fn header(family: Family, obs: ObsMode, robots: Vec<RobotSource>, purpose: &str) -> DatasetHeader {
    DatasetHeader {
        version: dataset::FORMAT_VERSION,
        family: family.name().into(),
        obs_mode: obs.to_string(),
        config_names: family.params().iter().map(|p| p.name.to_string()).collect(),
        robots,
        purpose: purpose.into(),
        code_version: code_version(),
    }
}

fn source(config: &RobotConfig, policy: Option<&Path>, seed: u64) -> RobotSource {
    RobotSource {
        config: config.values().to_vec(),
        policy_kind: if policy.is_some() { "expert" } else { "random" }.into(),
        policy: policy.map(|p| p.display().to_string()),
        seed,
    }
}

/// One expert's demonstrations.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertDemos {
    /// The expert's robot.
    pub robot: RobotConfig,
    /// Episodes it demonstrated.
    pub episodes: usize,
    /// Their mean return.
    pub return_mean: f64,
    /// Their return's standard deviation.
    pub return_std: f64,
}

/// What `collect` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectOutput {
    /// `demos.safetensors`.
    pub demos: PathBuf,
    /// Demonstration transitions.
    pub demo_transitions: usize,
    /// Demonstration episodes.
    pub demo_episodes: usize,
    /// Each expert's demonstrations.
    pub experts: Vec<ExpertDemos>,
    /// `repr.safetensors` (written last: the stage's completion marker).
    pub repr: PathBuf,
    /// Representation transitions.
    pub repr_transitions: usize,
    /// Random-policy robots in the representation data.
    pub random_robots: usize,
    /// Experts whose rollouts are in the representation data.
    pub repr_experts: usize,
}

impl CollectOutput {
    /// The experts whose mean demonstration return is below `fraction` of the best expert's
    /// (with non-negative best returns): their demonstrations show another behaviour than the
    /// best expert's, and the pooled demonstrations mix them.
    pub fn weak_experts(&self, fraction: f64) -> Vec<usize> {
        let best = self.best_return();
        if best <= 0.0 {
            return Vec::new();
        }
        (0..self.experts.len())
            .filter(|&i| self.experts[i].return_mean < fraction * best)
            .collect()
    }

    /// A warning naming the weak experts (see [`CollectOutput::weak_experts`]), if any.
    pub fn weak_expert_warning(&self) -> Option<String> {
        let weak = self.weak_experts(WEAK_EXPERT_FRACTION);
        if weak.is_empty() {
            return None;
        }
        let list: Vec<String> = weak
            .iter()
            .map(|&i| format!("expert {i} ({:.1})", self.experts[i].return_mean))
            .collect();
        Some(format!(
            "warning: {} demonstrate(s) below {:.0} % of the best expert's return {:.1}: the pooled demonstrations mix behaviours (train the experts longer, or keep the best of several PPO seeds: `irgail experiment --set expert.tries=3`)",
            list.join(", "),
            WEAK_EXPERT_FRACTION * 100.0,
            self.best_return()
        ))
    }

    /// The best expert's mean demonstration return.
    fn best_return(&self) -> f64 {
        self.experts
            .iter()
            .map(|e| e.return_mean)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// An expert below this fraction of the best expert's demonstration return is reported.
pub const WEAK_EXPERT_FRACTION: f64 = 0.6;

/// `irgail collect`: collects and prints what was written.
pub fn run(args: &CollectArgs) -> Result<()> {
    let o = collect(args)?;
    for (i, e) in o.experts.iter().enumerate() {
        println!(
            "expert {i} ({}): {} demonstrations, return {:.1} ± {:.1}",
            e.robot, e.episodes, e.return_mean, e.return_std
        );
    }
    if let Some(w) = o.weak_expert_warning() {
        eprintln!("{w}");
    }
    println!(
        "{}: {} transitions ({} episodes); {}: {} transitions from {} random robots and {} experts",
        o.demos.display(),
        o.demo_transitions,
        o.demo_episodes,
        o.repr.display(),
        o.repr_transitions,
        o.random_robots,
        o.repr_experts
    );
    Ok(())
}

/// Collects the demonstrations, TPIL's negatives and the representation data of `args`.
pub fn collect(args: &CollectArgs) -> Result<CollectOutput> {
    if args.trajectories < args.experts.len() {
        bail!(
            "--trajectories {} is fewer than the {} experts: every expert needs at least one",
            args.trajectories,
            args.experts.len()
        );
    }
    let experts = args
        .experts
        .iter()
        .map(|d| load_dir(d).with_context(|| format!("expert {}", d.display())))
        .collect::<Result<Vec<_>>>()?;
    for (e, d) in experts.iter().zip(&args.experts) {
        if e.run.robot.family() != args.robot || e.run.obs != args.obs {
            bail!(
                "expert {} was trained on {} with {} observations, not {} with {}",
                d.display(),
                e.run.robot.family(),
                e.run.obs,
                args.robot,
                args.obs
            );
        }
    }
    std::fs::create_dir_all(&args.out)?;
    let cfg_dim = args.robot.params().len();
    let probe = RobotEnv::new(&RobotConfig::default_for(args.robot), args.obs)?;
    let (od, ad) = (probe.obs_dim(), probe.act_dim());

    // Demonstrations.
    let mut demos = Transitions::new(od, ad, cfg_dim);
    let mut sources = Vec::new();
    let mut demo_experts = Vec::new();
    let mut next_episode = 0;
    for (i, (e, dir)) in experts.iter().zip(&args.experts).enumerate() {
        let episodes =
            args.trajectories / experts.len() + usize::from(i < args.trajectories % experts.len());
        let mut env = RobotEnv::new(&e.run.robot, args.obs)?;
        let seed = args.seed + 1000 * i as u64;
        let actor = Actor::Expert {
            expert: e,
            deterministic: true,
        };
        let returns = rollout(
            &mut env,
            &actor,
            episodes,
            usize::MAX,
            seed,
            i as u32,
            &mut next_episode,
            &mut demos,
        )?;
        let (m, s) = crate::demo::mean_std(&returns);
        demo_experts.push(ExpertDemos {
            robot: e.run.robot.clone(),
            episodes,
            return_mean: m,
            return_std: s,
        });
        sources.push(source(&e.run.robot, Some(dir), seed));
    }
    let demo_path = args.out.join("demos.safetensors");
    dataset::save(
        &demo_path,
        &demos,
        &header(args.robot, args.obs, sources, "expert demonstrations"),
    )?;

    // TPIL's negatives: random-policy rollouts on the experts' own robots (robot id = expert).
    if args.negative_steps > 0 {
        let mut neg = Transitions::new(od, ad, cfg_dim);
        let mut sources = Vec::new();
        let mut next_episode = 0;
        for (i, e) in experts.iter().enumerate() {
            let mut env = RobotEnv::new(&e.run.robot, args.obs)?;
            let seed = args.seed + 90_000 + 1000 * i as u64;
            rollout(
                &mut env,
                &Actor::Random,
                usize::MAX,
                args.negative_steps,
                seed,
                i as u32,
                &mut next_episode,
                &mut neg,
            )?;
            sources.push(source(&e.run.robot, None, seed));
        }
        dataset::save(
            &args.out.join("negatives.safetensors"),
            &neg,
            &header(
                args.robot,
                args.obs,
                sources,
                "random-policy rollouts on the expert robots (TPIL negatives)",
            ),
        )?;
    }

    // Representation data: random rollouts on robots from B (and from the whole space), then
    // expert rollouts.
    let ball = Ball::default_for(args.robot);
    let mut robots = ball.sample_inside(args.robot, args.random_robots, args.seed)?;
    robots.extend(Ball::sample_space(
        args.robot,
        args.space_robots,
        args.seed + 1,
    )?);
    for text in &args.extra_robots {
        robots.push(
            RobotConfig::parse(args.robot, text)
                .with_context(|| format!("--random-robot {text}"))?,
        );
    }
    let mut repr = Transitions::new(od, ad, cfg_dim);
    let mut sources = Vec::new();
    let mut next_episode = 0;
    for (i, config) in robots.iter().enumerate() {
        let mut env = RobotEnv::new(config, args.obs)?;
        let seed = args.seed + 10_000 + 1000 * i as u64;
        rollout(
            &mut env,
            &Actor::Random,
            usize::MAX,
            args.random_steps,
            seed,
            i as u32,
            &mut next_episode,
            &mut repr,
        )?;
        sources.push(source(config, None, seed));
    }
    if args.expert_repr_steps > 0 {
        for (i, (e, dir)) in experts.iter().zip(&args.experts).enumerate() {
            let mut env = RobotEnv::new(&e.run.robot, args.obs)?;
            let seed = args.seed + 50_000 + 1000 * i as u64;
            let actor = Actor::Expert {
                expert: e,
                deterministic: false,
            };
            let id = sources.len() as u32;
            rollout(
                &mut env,
                &actor,
                usize::MAX,
                args.expert_repr_steps,
                seed,
                id,
                &mut next_episode,
                &mut repr,
            )?;
            sources.push(source(&e.run.robot, Some(dir), seed));
        }
    }
    let repr_path = args.out.join("repr.safetensors");
    dataset::save(
        &repr_path,
        &repr,
        &header(
            args.robot,
            args.obs,
            sources,
            "representation training data",
        ),
    )?;
    Ok(CollectOutput {
        demos: demo_path,
        demo_transitions: demos.len(),
        demo_episodes: demos
            .episode
            .iter()
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        experts: demo_experts,
        repr: repr_path,
        repr_transitions: repr.len(),
        random_robots: robots.len(),
        repr_experts: if args.expert_repr_steps > 0 {
            experts.len()
        } else {
            0
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn output(returns: &[f64]) -> CollectOutput {
        CollectOutput {
            demos: PathBuf::from("demos.safetensors"),
            demo_transitions: 0,
            demo_episodes: 0,
            experts: returns
                .iter()
                .map(|&r| ExpertDemos {
                    robot: RobotConfig::default_for(Family::Swimmer),
                    episodes: 8,
                    return_mean: r,
                    return_std: 1.0,
                })
                .collect(),
            repr: PathBuf::from("repr.safetensors"),
            repr_transitions: 0,
            random_robots: 0,
            repr_experts: 0,
        }
    }

    #[test]
    fn experts_far_below_the_best_are_named() {
        // The Swimmer (A) column's experts: two never found the fast gait.
        let o = output(&[152.0, 110.0, 339.0, 350.0]);
        assert_eq!(o.weak_experts(0.6), [0, 1]);
        let w = o.weak_expert_warning().unwrap();
        assert!(w.contains("expert 0 (152.0), expert 1 (110.0)"), "{w}");
        assert!(w.contains("best expert's return 350.0"), "{w}");
        // The keypoint Swimmer's: all competent.
        assert!(output(&[290.0, 316.0, 330.0, 344.0])
            .weak_expert_warning()
            .is_none());
        // Returns at or below zero give no ratio to compare.
        assert!(output(&[-5.0, -50.0]).weak_experts(0.6).is_empty());
    }
}

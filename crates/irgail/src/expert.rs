//! Expert policies on disk: a PPO checkpoint (`<stem>.safetensors` + `<stem>.json`) in a run
//! directory, with the robot instance and observation mode it was trained on.
use anyhow::{bail, Context, Result};
use candle_core::Device;
use irgail_learn::policy::ActorCritic;
use irgail_learn::ppo::PpoState;
use irgail_robots::{Family, ObsMode, RobotConfig, RobotEnv};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What a run directory was trained on; stored in every checkpoint's JSON under `run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    /// The robot instance.
    pub robot: RobotConfig,
    /// The observation mode.
    pub obs: ObsMode,
    /// The PPO preset the run started from.
    pub preset: String,
    /// The seed.
    pub seed: u64,
    /// Planned environment steps.
    pub total_steps: u64,
    /// irgail version and git commit that wrote the checkpoint.
    pub code_version: String,
}

/// The version string written into metadata.
pub fn code_version() -> String {
    format!(
        "irgail {} ({})",
        env!("CARGO_PKG_VERSION"),
        env!("IRGAIL_COMMIT")
    )
}

/// The kind of CPU a run's numbers depend on: its architecture and widest SIMD level (gemm picks
/// its matrix kernels by it at run time, so trained networks are bit-identical only between
/// hosts of one kind), and the model name where `/proc/cpuinfo` gives one.
pub fn host_cpu() -> String {
    #[cfg(target_arch = "x86_64")]
    let simd = if std::arch::is_x86_feature_detected!("avx512f") {
        "AVX-512"
    } else if std::arch::is_x86_feature_detected!("avx2") {
        "AVX2, no AVX-512"
    } else {
        "no AVX2"
    };
    #[cfg(not(target_arch = "x86_64"))]
    let simd = "SIMD level not detected";
    let model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("model name"))
            .map(|l| l.trim_start_matches([' ', '\t', ':']).trim().to_string())
    });
    let arch = std::env::consts::ARCH;
    match model {
        Some(m) => format!("{arch}, {simd} ({m})"),
        None => format!("{arch}, {simd}"),
    }
}

/// A loaded policy with its normalisation and provenance.
pub struct Expert {
    /// Networks.
    pub policy: ActorCritic,
    /// Learner state (observation statistics, hyperparameters, counters).
    pub state: PpoState,
    /// What it was trained on.
    pub run: RunInfo,
}

impl Expert {
    /// The policy frozen for rollouts, with the observation statistics it was trained with
    /// (where it normalised observations), clipping to `space`.
    pub fn frozen(&self, space: irgail_core::BoxSpace) -> irgail_learn::ppo::FrozenPolicy<'_> {
        let norm = self.state.cfg.norm_obs.then_some(&self.state.obs_norm);
        irgail_learn::ppo::FrozenPolicy::new(&self.policy, norm, space)
    }

    /// `episodes` episodes on `env` from reset seeds `seed`, `seed + 1`, … (the mean action when
    /// `deterministic`), with the observation statistics it was trained with.
    pub fn evaluate(
        &self,
        env: &mut RobotEnv,
        episodes: usize,
        seed: u64,
        deterministic: bool,
    ) -> Result<irgail_learn::ppo::EvalResult> {
        let norm = self.state.cfg.norm_obs.then_some(&self.state.obs_norm);
        Ok(irgail_learn::ppo::evaluate(
            &self.policy,
            norm,
            env,
            episodes,
            seed,
            deterministic,
        )?)
    }
}

/// The mean deterministic return of the policy in `dir` on the robot it was trained on,
/// observed in `obs`, over `episodes` episodes from reset seed `seed` on.
pub fn own_robot_return(dir: &Path, obs: ObsMode, episodes: usize, seed: u64) -> Result<f64> {
    let e = load_dir(dir).with_context(|| format!("expert {}", dir.display()))?;
    let mut env = RobotEnv::new(&e.run.robot, obs)?;
    Ok(e.evaluate(&mut env, episodes, seed, true)?
        .return_mean_std()
        .0)
}

/// Loads checkpoint `stem` from `dir` (`policy` for a finished run, `checkpoint` for the latest).
pub fn load(dir: &Path, stem: &str) -> Result<Expert> {
    let (tensors, meta) = irgail_learn::checkpoint::load(dir, stem, &Device::Cpu)?;
    let run: RunInfo = serde_json::from_value(meta["run"].clone()).with_context(|| {
        format!(
            "{}/{stem}.json has no valid 'run' section (not an irgail checkpoint?)",
            dir.display()
        )
    })?;
    let state: PpoState = serde_json::from_value(meta["ppo"].clone())
        .with_context(|| format!("{}/{stem}.json has no valid 'ppo' section", dir.display()))?;
    let obs_dim = state.obs_norm.rms.mean.len();
    let act_dim = tensors
        .get("log_std")
        .map(|t| t.dims()[0])
        .with_context(|| {
            format!(
                "{}/{stem}.safetensors has no 'log_std' tensor",
                dir.display()
            )
        })?;
    let policy = ActorCritic::new(obs_dim, act_dim, &state.cfg.net, state.seed, &Device::Cpu)?;
    irgail_learn::ppo::trainer::load_vars(&policy, &tensors)?;
    Ok(Expert { policy, state, run })
}

/// Loads the final policy of a run directory, or its latest checkpoint if it has not finished.
pub fn load_dir(dir: &Path) -> Result<Expert> {
    for stem in ["policy", "checkpoint"] {
        if dir.join(format!("{stem}.json")).exists() {
            return load(dir, stem);
        }
    }
    bail!("{} holds no policy (expected policy.json/.safetensors or checkpoint.json/.safetensors from `irgail train-expert`)", dir.display())
}

/// Checks that a policy fits a robot: same family and observation size.
pub fn check_fits(expert: &Expert, family: Family, obs_dim: usize, act_dim: usize) -> Result<()> {
    if expert.run.robot.family() != family {
        bail!(
            "the policy was trained on robot family '{}', not '{family}'",
            expert.run.robot.family()
        );
    }
    if expert.policy.obs_dim() != obs_dim || expert.policy.act_dim() != act_dim {
        bail!(
            "the policy takes observations of size {} and gives actions of size {}; this robot has {obs_dim} and {act_dim} (other observation mode?)",
            expert.policy.obs_dim(),
            expert.policy.act_dim()
        );
    }
    Ok(())
}

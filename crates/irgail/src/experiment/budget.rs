//! What each budget spends, per family, and the per-family choices the paper leaves open.
//!
//! Every number here is a choice (the paper gives no budgets); all algorithms of one
//! experiment get the same learner, discriminator and steps.
use irgail_robots::Family;
use serde::{Deserialize, Serialize};

/// How much an experiment spends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Budget {
    /// Minutes on 2 cores: the whole chain with tiny budgets (pipeline check, README default).
    Smoke,
    /// About an hour per family on 2 cores: usable experts, short imitation.
    Small,
    /// Twice `small` in every stage (experts at the paper's 2M steps, the authors' 10 000
    /// representation steps), meant to fit the whole Table 1 in a day of 2 cores (an estimate,
    /// docs/imitation.md).
    Table,
    /// The paper's scale (hours to days on 2 cores).
    Paper,
}

impl std::fmt::Display for Budget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Budget::Smoke => "smoke",
            Budget::Small => "small",
            Budget::Table => "table",
            Budget::Paper => "paper",
        })
    }
}

/// The numbers of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Expert instances sampled in B (paper: 4).
    pub experts: usize,
    /// PPO steps per expert.
    pub expert_steps: u64,
    /// PPO preset of experts and of every imitation learner.
    pub preset: String,
    /// Demonstration episodes in total (paper: 32).
    pub trajectories: usize,
    /// Robots in B with random rollouts for the representation (paper: 16).
    pub random_robots: usize,
    /// Random steps per such robot.
    pub random_steps: usize,
    /// Expert steps per expert mixed into the representation data.
    pub expert_repr_steps: usize,
    /// Random steps per expert robot for TPIL's negatives.
    pub negative_steps: usize,
    /// Representation training steps (authors: 10 000).
    pub repr_steps: usize,
    /// Representation latent sizes (z_s, z_a).
    pub latent: (usize, usize),
    /// Environment steps of every imitation run.
    pub imitation_steps: u64,
    /// Interpolation targets, and as many extrapolation targets.
    pub targets_per_mode: usize,
    /// Deterministic evaluation episodes per run.
    pub eval_episodes: usize,
    /// Random-policy episodes on each target (R_random).
    pub random_eval_episodes: usize,
}

/// The PPO preset of a family's experts and learners: CleanRL's defaults, except Swimmer
/// (γ 0.9999 needed). HalfCheetah uses the defaults too: rl-zoo's tuned preset is far better
/// on Gymnasium's own cheetah (5029 vs 1783 at 1M steps, docs/benchmarks.md), but on the
/// enlarged cheetahs the experiments train (a robot of B and the largest extrapolation target)
/// the defaults gave 6875 / 9012 and 7771 / 7757 (seeds 1 / 2) against the tuned preset's 8837
/// and 7284 (seed 1), at about 1/7.7 of the cost (59 s against 453 s per 1M steps, means;
/// bench/half_cheetah_presets.sh, docs/benchmarks.md).
pub fn preset(family: Family) -> &'static str {
    match family {
        Family::Swimmer => "swimmer",
        _ => "default",
    }
}

/// Latent sizes: the authors' (12, 8) for InvertedDoublePendulum, grown to obs + 1 and
/// 2 × actions where a robot's observation or action is larger (choice; the paper is silent).
pub fn latent(obs_dim: usize, act_dim: usize) -> (usize, usize) {
    ((obs_dim + 1).max(12), (2 * act_dim).max(8))
}

/// Deterministic evaluation episodes of every run and per-target reference at the `small`,
/// `table` and `paper` budgets. An episode of a robot that can fall either lasts or ends early,
/// so a run's return is close to the fraction of its episodes that last: 10 episodes (the
/// budgets' value until 2026-12-21; 20 at `paper`) left up to ±0.16 of binomial error on one
/// IDPend run's score: measured again at 100, 432 IDPend runs' per-target scores moved by 0.157
/// (median) and 16 of 24 per-target references by more than 10 % (docs/results.md, "Ten
/// evaluation episodes are a noisy measure on IDPend").
/// The episodes cost little beside training (at most 100 × 1000 steps against 300k–2M).
pub const EVAL_EPISODES: usize = 100;

/// The plan of `family` at `budget` (observation and action sizes for the latent sizes).
pub fn plan(family: Family, budget: Budget, obs_dim: usize, act_dim: usize) -> Plan {
    use Family::*;
    let pendulum = matches!(family, InvertedPendulum);
    let (expert_steps, imitation_steps, repr_steps, targets, eval) = match budget {
        Budget::Smoke => (
            if pendulum { 80_000 } else { 100_000 },
            if pendulum { 30_000 } else { 50_000 },
            400,
            1,
            5,
        ),
        Budget::Small => (
            match family {
                InvertedPendulum => 150_000,
                _ => 1_000_000,
            },
            match family {
                InvertedPendulum => 100_000,
                // 300k until 2026-12-23: twice the steps raised IR-GAIL's mean return in both
                // modes on fresh target draws 8 and 9, by a rule fixed before they ran
                // (docs/results.md, "Next rule, fixed before its runs").
                InvertedDoublePendulum => 600_000,
                _ => 500_000,
            },
            5_000,
            3,
            EVAL_EPISODES,
        ),
        Budget::Table => (
            match family {
                InvertedPendulum => 300_000,
                _ => 2_000_000,
            },
            match family {
                InvertedPendulum => 200_000,
                InvertedDoublePendulum => 1_200_000,
                _ => 1_000_000,
            },
            10_000,
            3,
            EVAL_EPISODES,
        ),
        Budget::Paper => (
            match family {
                InvertedPendulum => 300_000,
                _ => 2_000_000,
            },
            match family {
                InvertedPendulum => 300_000,
                _ => 2_000_000,
            },
            10_000,
            3,
            EVAL_EPISODES,
        ),
    };
    Plan {
        experts: 4,
        expert_steps,
        preset: preset(family).to_string(),
        trajectories: 32,
        random_robots: 16,
        random_steps: if budget == Budget::Smoke { 1000 } else { 4000 },
        expert_repr_steps: if budget == Budget::Smoke { 1000 } else { 2000 },
        negative_steps: 2000,
        repr_steps,
        latent: latent(obs_dim, act_dim),
        imitation_steps,
        targets_per_mode: targets,
        eval_episodes: eval,
        random_eval_episodes: 20,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_budget_doubles_every_stage_of_small() {
        for family in Family::ALL {
            let (s, t) = (
                plan(family, Budget::Small, 10, 3),
                plan(family, Budget::Table, 10, 3),
            );
            assert_eq!(t.expert_steps, 2 * s.expert_steps, "{family}");
            assert_eq!(t.imitation_steps, 2 * s.imitation_steps, "{family}");
            assert_eq!(t.repr_steps, 2 * s.repr_steps, "{family}");
            assert_eq!(
                (t.targets_per_mode, t.eval_episodes, &t.preset),
                (s.targets_per_mode, s.eval_episodes, &s.preset)
            );
        }
        // The paper's expert budget, the authors' representation steps.
        let t = plan(Family::Hopper, Budget::Table, 11, 3);
        assert_eq!((t.expert_steps, t.repr_steps), (2_000_000, 10_000));
    }
}

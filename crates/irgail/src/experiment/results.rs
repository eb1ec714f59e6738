//! Scores: normalised returns per run, aggregated per (mode, variant).
use super::{Mode, Setup, Variant};
use crate::expert::code_version;
use irgail_robots::{Family, ObsMode};
use serde::{Deserialize, Serialize};

/// `reference.json`: the returns that define the normalisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Mean demonstration return of the experts on their own robots (R_expert).
    pub expert_return: f64,
    /// Every demonstration episode's return.
    pub expert_returns: Vec<f64>,
    /// Random-policy mean return on each interpolation target (R_random).
    pub random_interpolation: Vec<f64>,
    /// Random-policy mean return on each extrapolation target.
    pub random_extrapolation: Vec<f64>,
    /// Each interpolation target's own expert (PPO with the true reward, the experts' budget):
    /// its deterministic mean return. Empty in experiments from before this reference.
    #[serde(default)]
    pub target_expert_interpolation: Vec<f64>,
    /// Each extrapolation target's own expert.
    #[serde(default)]
    pub target_expert_extrapolation: Vec<f64>,
}

impl Reference {
    /// (R − R_random) / (R_expert − R_random) on target `t` of `mode`.
    pub fn normalize(&self, mode: Mode, t: usize, r: f64) -> f64 {
        let random = match mode {
            Mode::Interpolation => self.random_interpolation[t],
            Mode::Extrapolation => self.random_extrapolation[t],
        };
        (r - random) / (self.expert_return - random)
    }

    /// (R − R_random) / (R_target − R_random) with R_target the target's own expert, if known.
    pub fn normalize_target(&self, mode: Mode, t: usize, r: f64) -> Option<f64> {
        let (random, expert) = match mode {
            Mode::Interpolation => (
                &self.random_interpolation,
                &self.target_expert_interpolation,
            ),
            Mode::Extrapolation => (
                &self.random_extrapolation,
                &self.target_expert_extrapolation,
            ),
        };
        Some((r - random[t]) / (expert.get(t)? - random[t]))
    }
}

/// One imitation run's score.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    /// Mode.
    pub mode: Mode,
    /// Target index within the mode.
    pub target: usize,
    /// Variant.
    pub variant: Variant,
    /// Seed.
    pub seed: u64,
    /// Deterministic evaluation return on the target.
    pub return_mean: f64,
    /// Mean episode length of the evaluation.
    #[serde(default)]
    pub length_mean: f64,
    /// Its normalised return against the experts' pooled demonstrations (the paper's).
    pub normalized: f64,
    /// Its normalised return against the target's own expert.
    #[serde(default)]
    pub normalized_target: Option<f64>,
    /// The run's directory, relative to the experiment's.
    pub dir: String,
}

/// Mean ± std of one (mode, variant) cell over seeds and targets.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Cell {
    /// Mode.
    pub mode: Mode,
    /// Variant.
    pub variant: Variant,
    /// Mean normalised return (against the pooled demonstrations, the paper's).
    pub mean: f64,
    /// Its standard deviation (population, over seeds × targets).
    pub std: f64,
    /// Mean and std against each target's own expert (where every run has one).
    #[serde(default)]
    pub target: Option<(f64, f64)>,
    /// Runs in the cell.
    pub n: usize,
}

/// `results.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Results {
    /// Family.
    pub family: Family,
    /// Observation mode.
    pub obs: ObsMode,
    /// Budget name.
    pub budget: String,
    /// Seeds per (variant, target).
    pub seeds: u64,
    /// The normalisation.
    pub reference: Reference,
    /// Every run.
    pub runs: Vec<RunRecord>,
    /// Aggregates.
    pub cells: Vec<Cell>,
    /// Seconds of the last session of the experiment (stages reused from disk cost nothing).
    pub wall_seconds: f64,
    /// Code version.
    pub code_version: String,
    /// The CPU kind of the session that wrote the table ([`crate::expert::host_cpu`]); empty
    /// in results written before it was recorded.
    #[serde(default)]
    pub host: String,
}

impl Results {
    /// Aggregates `runs`.
    pub fn new(s: &Setup, reference: Reference, runs: Vec<RunRecord>, wall_seconds: f64) -> Self {
        let mut cells = Vec::new();
        for mode in [Mode::Interpolation, Mode::Extrapolation] {
            for v in Variant::ALL {
                let x: Vec<f64> = runs
                    .iter()
                    .filter(|r| r.mode == mode && r.variant == v)
                    .map(|r| r.normalized)
                    .collect();
                if x.is_empty() {
                    continue;
                }
                let (mean, std) = irgail_learn::ppo::eval::mean_std(&x);
                let per_target: Option<Vec<f64>> = runs
                    .iter()
                    .filter(|r| r.mode == mode && r.variant == v)
                    .map(|r| r.normalized_target)
                    .collect();
                cells.push(Cell {
                    mode,
                    variant: v,
                    mean,
                    std,
                    target: per_target.map(|t| irgail_learn::ppo::eval::mean_std(&t)),
                    n: x.len(),
                });
            }
        }
        Self {
            family: s.family,
            obs: s.obs,
            budget: s.budget.to_string(),
            seeds: s.seeds,
            reference,
            runs,
            cells,
            wall_seconds,
            code_version: code_version(),
            host: crate::expert::host_cpu(),
        }
    }

    /// The cell of (mode, variant), if run.
    pub fn cell(&self, mode: Mode, v: Variant) -> Option<&Cell> {
        self.cells.iter().find(|c| c.mode == mode && c.variant == v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_against_the_pooled_demonstrations_and_the_targets_own_expert() {
        let r = Reference {
            expert_return: 1000.0,
            expert_returns: vec![1000.0],
            random_interpolation: vec![100.0],
            random_extrapolation: vec![0.0, 50.0],
            target_expert_interpolation: vec![400.0],
            target_expert_extrapolation: vec![2000.0, 550.0],
        };
        // 250 on the interpolation target: (250 − 100)/(1000 − 100) = 1/6 of the way from
        // random to the pooled demonstrations, (250 − 100)/(400 − 100) = 1/2 to its own expert.
        assert!((r.normalize(Mode::Interpolation, 0, 250.0) - 150.0 / 900.0).abs() < 1e-12);
        assert_eq!(r.normalize_target(Mode::Interpolation, 0, 250.0), Some(0.5));
        assert_eq!(r.normalize_target(Mode::Extrapolation, 1, 300.0), Some(0.5));
        assert_eq!(
            r.normalize_target(Mode::Extrapolation, 0, 500.0),
            Some(0.25)
        );
        let old = Reference {
            target_expert_interpolation: vec![],
            target_expert_extrapolation: vec![],
            ..r
        };
        assert_eq!(old.normalize_target(Mode::Interpolation, 0, 250.0), None);
    }
}

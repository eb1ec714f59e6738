//! Running normalisation: observations by their running mean and variance, rewards by the
//! running standard deviation of the discounted return (Gymnasium's `NormalizeObservation` and
//! `NormalizeReward`, as CleanRL and Stable-Baselines3's `VecNormalize` use them).
use serde::{Deserialize, Serialize};

/// Running mean and variance (Chan et al.'s parallel update), per dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Variance per dimension.
    pub var: Vec<f64>,
    /// Number of samples seen (starts at 1e-4, as in Gymnasium).
    pub count: f64,
}

impl RunningMeanStd {
    /// Statistics of dimension `dim`, starting at mean 0, variance 1.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Adds a batch of rows (`[B, dim]`, row-major).
    pub fn update(&mut self, batch: &[f64]) {
        let dim = self.mean.len();
        let b = batch.len() / dim;
        if b == 0 {
            return;
        }
        let mut mean = vec![0.0; dim];
        let mut var = vec![0.0; dim];
        for row in batch.chunks(dim) {
            for (m, x) in mean.iter_mut().zip(row) {
                *m += x / b as f64;
            }
        }
        for row in batch.chunks(dim) {
            for ((v, x), m) in var.iter_mut().zip(row).zip(&mean) {
                *v += (x - m).powi(2) / b as f64;
            }
        }
        let (n_a, n_b) = (self.count, b as f64);
        let total = n_a + n_b;
        for d in 0..dim {
            let delta = mean[d] - self.mean[d];
            let m2 = self.var[d] * n_a + var[d] * n_b + delta * delta * n_a * n_b / total;
            self.mean[d] += delta * n_b / total;
            self.var[d] = m2 / total;
        }
        self.count = total;
    }
}

/// Observation normaliser: (x − mean) / sqrt(var + 1e-8), clipped to ±`clip`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNormalizer {
    /// The statistics.
    pub rms: RunningMeanStd,
    /// Clip range after normalisation (10 in Gymnasium/CleanRL).
    pub clip: f64,
}

impl ObsNormalizer {
    /// A normaliser for observations of dimension `dim`.
    pub fn new(dim: usize, clip: f64) -> Self {
        Self {
            rms: RunningMeanStd::new(dim),
            clip,
        }
    }

    /// Normalises a batch of rows into `out` (f32, for the networks).
    pub fn normalize_into(&self, batch: &[f64], out: &mut Vec<f32>) {
        let dim = self.rms.mean.len();
        out.clear();
        for row in batch.chunks(dim) {
            for ((x, m), v) in row.iter().zip(&self.rms.mean).zip(&self.rms.var) {
                out.push(((x - m) / (v + 1e-8).sqrt()).clamp(-self.clip, self.clip) as f32);
            }
        }
    }
}

/// Reward scaler: divides rewards by the running std of the discounted return of each env,
/// then clips to ±`clip`. The return accumulator is reset where an episode ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// Statistics of the discounted return.
    pub rms: RunningMeanStd,
    /// Discounted return so far, per env.
    pub returns: Vec<f64>,
    /// Discount of the return.
    pub gamma: f64,
    /// Clip range after scaling.
    pub clip: f64,
}

impl RewardScaler {
    /// A scaler for `n` envs.
    pub fn new(n: usize, gamma: f64, clip: f64) -> Self {
        Self {
            rms: RunningMeanStd::new(1),
            returns: vec![0.0; n],
            gamma,
            clip,
        }
    }

    /// Scales one vectorised step's rewards in place (updating the statistics first).
    pub fn scale(&mut self, rewards: &mut [f64], dones: &[bool]) {
        for (g, r) in self.returns.iter_mut().zip(rewards.iter()) {
            *g = *g * self.gamma + r;
        }
        self.rms.update(&self.returns);
        let std = (self.rms.var[0] + 1e-8).sqrt();
        for r in rewards.iter_mut() {
            *r = (*r / std).clamp(-self.clip, self.clip);
        }
        for (g, &d) in self.returns.iter_mut().zip(dones) {
            if d {
                *g = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_equal_the_pooled_statistics() {
        let data: Vec<f64> = (0..60).map(|i| ((i * 7 % 13) as f64) * 0.5 - 2.0).collect();
        let mut rms = RunningMeanStd::new(2);
        rms.update(&data[..20]);
        rms.update(&data[20..]);
        for d in 0..2 {
            let col: Vec<f64> = data.iter().skip(d).step_by(2).copied().collect();
            let m = col.iter().sum::<f64>() / 30.0;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 30.0;
            // The 1e-4 prior sample at mean 0, var 1 shifts the result by O(1e-5).
            assert!(
                (rms.mean[d] - m).abs() < 1e-4 && (rms.var[d] - v).abs() < 1e-4,
                "{rms:?} vs {m} {v}"
            );
        }
    }

    #[test]
    fn reward_scaling_uses_the_discounted_return() {
        // Constant reward 1, γ = 0.5: returns 1, 1.5, 1.75, ... The scale is their running std.
        let mut s = RewardScaler::new(1, 0.5, 10.0);
        let mut last = 0.0;
        for _ in 0..50 {
            let mut r = [1.0];
            s.scale(&mut r, &[false]);
            last = r[0];
        }
        assert!((s.returns[0] - 2.0).abs() < 1e-9);
        assert!((last - 1.0 / (s.rms.var[0] + 1e-8).sqrt()).abs() < 1e-12);
        s.scale(&mut [1.0], &[true]);
        assert_eq!(s.returns[0], 0.0);
    }
}

//! Mutual information neural estimation (Belghazi et al. 2018) for I(z; c).
//!
//! A statistics network T(z, c) scores joint samples (z_i, c_i) and marginal samples (z_i, c_π(i))
//! with c shuffled within the batch (batches are stratified, so the empirical p(c) is balanced).
//!
//! - Donsker–Varadhan: I ≥ E_joint[T] − log E_marg[e^T]. Its gradient through the log is biased on
//!   minibatches; the bias-corrected gradient replaces E_marg[e^T] in the denominator by a moving
//!   average (rate 0.01, started from the first batch), which is the gradient of the surrogate
//!   E_joint[T] − E_marg[e^T] / ma (ma held constant).
//! - f-divergence (NWJ) bound E_joint[T] − E_marg[e^{T−1}]: unbiased minibatch gradients, no moving
//!   average. `shared/reference/method_notes.md` calls it the Jensen–Shannon variant.
use crate::mlp::{Activation, Mlp};
use crate::Result;
use candle_core::{Device, Tensor, D};
use candle_nn::VarMap;
use rand::seq::SliceRandom;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Which lower bound on the mutual information.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MineBound {
    /// Donsker–Varadhan, with the bias-corrected (moving-average) gradient.
    DonskerVaradhan,
    /// E[T] − E[e^{T−1}] (NWJ / f-divergence; the notes' "Jensen–Shannon variant").
    FDivergence,
}

/// Shape and bound of a [`Mine`].
pub struct MineSpec<'a> {
    /// Hidden layer sizes of T.
    pub hidden: &'a [usize],
    /// Hidden activation of T.
    pub activation: Activation,
    /// Which bound.
    pub bound: MineBound,
    /// Moving-average rate of the DV correction.
    pub ma_rate: f64,
}

/// A MINE statistics network and its moving average.
pub struct Mine {
    /// Parameters of T.
    pub vars: VarMap,
    t: Mlp,
    bound: MineBound,
    ma_rate: f64,
    ma: Option<f64>,
}

/// One evaluation of the bound on a batch.
pub struct MineEval {
    /// The bound's value (the MI estimate), a scalar tensor (differentiable).
    pub estimate: Tensor,
    /// The surrogate whose gradient is the (bias-corrected) gradient of the bound.
    pub surrogate: Tensor,
}

impl Mine {
    /// T: an MLP over [z, c] shaped by `spec`.
    pub fn new(
        z_dim: usize,
        c_dim: usize,
        spec: &MineSpec,
        rng: &mut impl Rng,
        dev: &Device,
    ) -> Result<Self> {
        let vars = VarMap::new();
        let sizes = [&[z_dim + c_dim][..], spec.hidden, &[1]].concat();
        let t = Mlp::new_default_init(&vars, "t", &sizes, spec.activation, rng, dev)?;
        Ok(Self {
            vars,
            t,
            bound: spec.bound,
            ma_rate: spec.ma_rate,
            ma: None,
        })
    }

    /// The DV moving average (None before the first batch).
    pub fn moving_average(&self) -> Option<f64> {
        self.ma
    }

    /// Restores the DV moving average.
    pub fn set_moving_average(&mut self, ma: Option<f64>) {
        self.ma = ma;
    }

    fn score(&self, z: &Tensor, c: &Tensor) -> Result<Tensor> {
        Ok(self
            .t
            .forward(&Tensor::cat(&[z, c], D::Minus1)?)?
            .squeeze(1)?)
    }

    /// The bound on a batch (`z [B, dz]`, `c [B, dc]`), with c permuted by `rng` for the marginal
    /// term. `update_average` advances the moving average (do it once per T step).
    pub fn eval(
        &mut self,
        z: &Tensor,
        c: &Tensor,
        rng: &mut impl Rng,
        update_average: bool,
    ) -> Result<MineEval> {
        let b = z.dims()[0];
        let mut perm: Vec<u32> = (0..b as u32).collect();
        perm.shuffle(rng);
        let perm = Tensor::from_vec(perm, b, z.device())?;
        let joint = self.score(z, c)?;
        let marg = self.score(z, &c.index_select(&perm, 0)?)?;
        let mean_joint = joint.mean_all()?;
        Ok(match self.bound {
            MineBound::DonskerVaradhan => {
                let exp_marg = marg.exp()?.mean_all()?;
                let e = exp_marg.to_scalar::<f32>()? as f64;
                let ma = match self.ma {
                    None => e,
                    Some(m) => (1.0 - self.ma_rate) * m + self.ma_rate * e,
                };
                if update_average || self.ma.is_none() {
                    self.ma = Some(ma);
                }
                MineEval {
                    estimate: (&mean_joint - exp_marg.log()?)?,
                    surrogate: (&mean_joint - (exp_marg / ma)?)?,
                }
            }
            MineBound::FDivergence => {
                let est = (&mean_joint - (marg - 1.0)?.exp()?.mean_all()?)?;
                MineEval {
                    estimate: est.clone(),
                    surrogate: est,
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adam::Adam;
    use rand::SeedableRng;
    use rand_distr::StandardNormal;

    /// Trains T on samples of a bivariate Gaussian with correlation ρ and returns the final
    /// estimate, averaged over the last 200 steps on fresh batches.
    fn estimate(rho: f64, bound: MineBound) -> f64 {
        let dev = Device::Cpu;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let spec = MineSpec {
            hidden: &[64, 64],
            activation: Activation::Elu,
            bound,
            ma_rate: 0.01,
        };
        let mut mine = Mine::new(1, 1, &spec, &mut rng, &dev).unwrap();
        let vars = mine
            .vars
            .data()
            .lock()
            .unwrap()
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let mut opt = Adam::new(vars, 1e-3, 1e-8).unwrap();
        let b = 512;
        let mut tail = Vec::new();
        for step in 0..2500 {
            let (mut x, mut y) = (Vec::with_capacity(b), Vec::with_capacity(b));
            for _ in 0..b {
                let (u, v): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
                x.push(u as f32);
                y.push((rho * u + (1.0 - rho * rho).sqrt() * v) as f32);
            }
            let (x, y) = (
                Tensor::from_vec(x, (b, 1), &dev).unwrap(),
                Tensor::from_vec(y, (b, 1), &dev).unwrap(),
            );
            let e = mine.eval(&x, &y, &mut rng, true).unwrap();
            opt.step(&e.surrogate.neg().unwrap().backward().unwrap(), None)
                .unwrap();
            if step >= 2300 {
                tail.push(e.estimate.to_scalar::<f32>().unwrap() as f64);
            }
        }
        tail.iter().sum::<f64>() / tail.len() as f64
    }

    /// True MI −½·ln(1 − ρ²): 0, 0.1438, 0.8304 nats. Tolerance 0.03 nats (measured here: within
    /// 0.003 for both bounds after 2500 steps of batch 512).
    #[test]
    fn both_bounds_approach_the_gaussian_mutual_information() {
        for bound in [MineBound::DonskerVaradhan, MineBound::FDivergence] {
            for rho in [0.0, 0.5, 0.9] {
                let truth = -0.5 * (1.0f64 - rho * rho).ln();
                let est = estimate(rho, bound);
                eprintln!("{bound:?} rho {rho}: estimate {est:.4}, truth {truth:.4}");
                assert!(
                    (est - truth).abs() < 0.03,
                    "{bound:?} ρ = {rho}: estimate {est:.4}, truth {truth:.4}"
                );
            }
        }
    }
}

//! PPO's policy and value losses as two fused candle ops with analytic gradients.
//!
//! The composed versions in [`super::loss`] (log-probability, ratio, clipping, max, mean) are
//! about 50 small tensor operations per minibatch with their backward passes; candle's per-op
//! overhead (~2 µs on this CPU) made them half of an update. These ops compute the same losses
//! and gradients in one pass over plain slices; tests check both against the composed versions.
//!
//! Policy loss, for a batch of B samples and A action dimensions, with z = (a − μ)/σ,
//! log π = −½Σz² − Σ log σ − A/2·ln 2π, r = exp(log π − log π_old):
//!   L = mean_i max(−Âᵢ rᵢ, −Âᵢ clip(rᵢ, 1 ± c)) − ent·(Σ log σ + A/2·(1 + ln 2π)),
//!   ∂L/∂μᵢⱼ = gᵢ rᵢ zᵢⱼ / (σⱼ B),  ∂L/∂log σⱼ = Σᵢ gᵢ rᵢ (zᵢⱼ² − 1) / B − ent,
//! where gᵢ = −Âᵢ when the unclipped term is the larger (or rᵢ is inside the clip range) and 0
//! otherwise. Value loss: L = ½·mean((v − R)²), or with clipping
//! ½·mean(max((v − R)², (v_old + clip(v − v_old, ±c) − R)²)).
use crate::Result;
use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Shape, Tensor};
use std::sync::{Arc, Mutex};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Diagnostics of one policy-loss evaluation (CleanRL's).
#[derive(Debug, Clone, Copy, Default)]
pub struct PolicyDiagnostics {
    /// Surrogate part of the loss.
    pub pg_loss: f64,
    /// Entropy of the policy.
    pub entropy: f64,
    /// mean((r − 1) − log r).
    pub approx_kl: f64,
    /// Samples with |r − 1| > c.
    pub clipped: usize,
}

fn slice<'a>(s: &'a CpuStorage, l: &Layout) -> candle_core::Result<&'a [f32]> {
    let CpuStorage::F32(d) = s else {
        candle_core::bail!("fused PPO losses support f32 only")
    };
    let Some((a, b)) = l.contiguous_offsets() else {
        candle_core::bail!("fused PPO losses need contiguous inputs")
    };
    Ok(&d[a..b])
}

/// The clipped-surrogate loss (minus the entropy bonus) as a function of (μ `[B, A]`, log σ `[A]`).
pub struct PolicyLoss {
    /// Actions `[B, A]`.
    pub actions: Vec<f32>,
    /// Old log-probabilities `[B]`.
    pub old_log_probs: Vec<f32>,
    /// Advantages `[B]` (already normalised if wanted).
    pub advantages: Vec<f32>,
    /// Clip range c.
    pub clip: f64,
    /// Entropy coefficient.
    pub ent_coef: f64,
    /// Filled by the forward pass.
    pub diagnostics: Arc<Mutex<PolicyDiagnostics>>,
}

impl PolicyLoss {
    /// Per-sample (z, r, g) for μ and log σ.
    fn terms(
        &self,
        mean: &[f32],
        log_std: &[f32],
    ) -> (Vec<f64>, Vec<f64>, Vec<f64>, PolicyDiagnostics) {
        let a = log_std.len();
        let b = self.advantages.len();
        let sum_ls: f64 = log_std.iter().map(|&l| l as f64).sum();
        let inv_std: Vec<f64> = log_std.iter().map(|&l| (-(l as f64)).exp()).collect();
        let (mut z, mut r, mut g) = (vec![0.0; b * a], vec![0.0; b], vec![0.0; b]);
        let mut d = PolicyDiagnostics::default();
        let (lo, hi) = (1.0 - self.clip, 1.0 + self.clip);
        for i in 0..b {
            let mut quad = 0.0;
            for j in 0..a {
                let zij = (self.actions[i * a + j] as f64 - mean[i * a + j] as f64) * inv_std[j];
                z[i * a + j] = zij;
                quad += zij * zij;
            }
            let logp = -0.5 * quad - sum_ls - 0.5 * a as f64 * LN_2PI;
            let log_ratio = logp - self.old_log_probs[i] as f64;
            let ri = log_ratio.exp();
            let adv = self.advantages[i] as f64;
            let (unclipped, clipped) = (-adv * ri, -adv * ri.clamp(lo, hi));
            d.pg_loss += unclipped.max(clipped) / b as f64;
            g[i] = if unclipped >= clipped || (lo..=hi).contains(&ri) {
                -adv
            } else {
                0.0
            };
            r[i] = ri;
            d.approx_kl += ((ri - 1.0) - log_ratio) / b as f64;
            d.clipped += usize::from((ri - 1.0).abs() > self.clip);
        }
        d.entropy = sum_ls + 0.5 * a as f64 * (1.0 + LN_2PI);
        (z, r, g, d)
    }
}

impl CustomOp2 for PolicyLoss {
    fn name(&self) -> &'static str {
        "ppo-policy-loss"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (_, _, _, d) = self.terms(slice(s1, l1)?, slice(s2, l2)?);
        *self.diagnostics.lock().expect("diagnostics lock") = d;
        let loss = d.pg_loss - self.ent_coef * d.entropy;
        Ok((CpuStorage::F32(vec![loss as f32]), Shape::from(())))
    }

    fn bwd(
        &self,
        mean: &Tensor,
        log_std: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let m = mean.flatten_all()?.to_vec1::<f32>()?;
        let ls = log_std.to_vec1::<f32>()?;
        let up = grad.to_scalar::<f32>()? as f64;
        let (z, r, g, _) = self.terms(&m, &ls);
        let (a, b) = (ls.len(), self.advantages.len());
        let mut dm = vec![0.0f32; b * a];
        let mut dls = vec![-self.ent_coef; a];
        for i in 0..b {
            let w = g[i] * r[i] / b as f64;
            for j in 0..a {
                let zij = z[i * a + j];
                dm[i * a + j] = (up * w * zij * (-(ls[j] as f64)).exp()) as f32;
                dls[j] += w * (zij * zij - 1.0);
            }
        }
        let dls: Vec<f32> = dls.iter().map(|&x| (x * up) as f32).collect();
        Ok((
            Some(Tensor::from_vec(dm, mean.shape(), mean.device())?),
            Some(Tensor::from_vec(dls, log_std.shape(), log_std.device())?),
        ))
    }
}

/// The value loss as a function of v `[B]`.
pub struct ValueLoss {
    /// Values at collection `[B]`.
    pub old_values: Vec<f32>,
    /// Returns `[B]`.
    pub returns: Vec<f32>,
    /// Clip range, if the loss is clipped.
    pub clip: Option<f64>,
}

impl ValueLoss {
    /// (loss, ∂loss/∂v).
    fn eval(&self, v: &[f32]) -> (f64, Vec<f32>) {
        let b = v.len() as f64;
        let mut loss = 0.0;
        let mut grad = vec![0.0f32; v.len()];
        for (i, (&vi, (&old, &ret))) in v
            .iter()
            .zip(self.old_values.iter().zip(&self.returns))
            .enumerate()
        {
            let (vi, old, ret) = (vi as f64, old as f64, ret as f64);
            let e = vi - ret;
            let (l, g) = match self.clip {
                None => (e * e, e),
                Some(c) => {
                    let d = (vi - old).clamp(-c, c);
                    let ec = old + d - ret;
                    if e * e >= ec * ec {
                        (e * e, e)
                    } else {
                        (ec * ec, if (vi - old).abs() < c { ec } else { 0.0 })
                    }
                }
            };
            loss += 0.5 * l / b;
            grad[i] = (g / b) as f32;
        }
        (loss, grad)
    }
}

impl CustomOp1 for ValueLoss {
    fn name(&self) -> &'static str {
        "ppo-value-loss"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let (loss, _) = self.eval(slice(s, l)?);
        Ok((CpuStorage::F32(vec![loss as f32]), Shape::from(())))
    }

    fn bwd(&self, v: &Tensor, _res: &Tensor, grad: &Tensor) -> candle_core::Result<Option<Tensor>> {
        let (_, g) = self.eval(&v.to_vec1::<f32>()?);
        let up = grad.to_scalar::<f32>()?;
        Ok(Some(Tensor::from_vec(
            g.iter().map(|x| x * up).collect::<Vec<_>>(),
            v.shape(),
            v.device(),
        )?))
    }
}

/// The fused policy loss of `mean` and `log_std`; returns the loss tensor and its diagnostics.
pub fn policy_loss(
    mean: &Tensor,
    log_std: &Tensor,
    op: PolicyLoss,
) -> Result<(Tensor, Arc<Mutex<PolicyDiagnostics>>)> {
    let diag = Arc::clone(&op.diagnostics);
    Ok((
        mean.contiguous()?.apply_op2(&log_std.contiguous()?, op)?,
        diag,
    ))
}

/// The fused value loss of `values`.
pub fn value_loss(values: &Tensor, op: ValueLoss) -> Result<Tensor> {
    Ok(values.contiguous()?.apply_op1(op)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::{gaussian_entropy, gaussian_log_prob};
    use crate::ppo::loss;
    use candle_core::{Device, Var};
    use rand::{Rng, SeedableRng};

    fn rand_vec(rng: &mut impl Rng, n: usize, s: f32) -> Vec<f32> {
        (0..n).map(|_| rng.random_range(-s..s)).collect()
    }

    /// Loss values and gradients agree with the composed candle ops (autograd) on random data,
    /// with ratios spread across and beyond the clip range.
    #[test]
    fn fused_losses_equal_the_composed_ones() {
        let dev = Device::Cpu;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
        let (b, a) = (16, 3);
        for clip_v in [None, Some(0.2)] {
            let mean_v = rand_vec(&mut rng, b * a, 1.0);
            let ls_v = rand_vec(&mut rng, a, 0.5);
            let actions = rand_vec(&mut rng, b * a, 1.5);
            let old = rand_vec(&mut rng, b, 1.0)
                .iter()
                .map(|x| x - 3.0)
                .collect::<Vec<_>>();
            let adv = rand_vec(&mut rng, b, 2.0);
            let (clip, ent) = (0.2, 0.01);
            // Composed.
            let mean =
                Var::from_tensor(&Tensor::from_vec(mean_v.clone(), (b, a), &dev).unwrap()).unwrap();
            let ls = Var::from_tensor(&Tensor::from_vec(ls_v.clone(), a, &dev).unwrap()).unwrap();
            let act_t = Tensor::from_vec(actions.clone(), (b, a), &dev).unwrap();
            let new_lp = gaussian_log_prob(&act_t, mean.as_tensor(), ls.as_tensor()).unwrap();
            let (pg, _) = loss::clipped_surrogate(
                &new_lp,
                &Tensor::new(old.as_slice(), &dev).unwrap(),
                &Tensor::new(adv.as_slice(), &dev).unwrap(),
                clip,
            )
            .unwrap();
            let composed =
                (pg - (gaussian_entropy(ls.as_tensor()).unwrap() * ent).unwrap()).unwrap();
            let cg = composed.backward().unwrap();
            // Fused.
            let m2 = Var::from_tensor(&Tensor::from_vec(mean_v, (b, a), &dev).unwrap()).unwrap();
            let l2 = Var::from_tensor(&Tensor::from_vec(ls_v, a, &dev).unwrap()).unwrap();
            let op = PolicyLoss {
                actions,
                old_log_probs: old,
                advantages: adv,
                clip,
                ent_coef: ent,
                diagnostics: Default::default(),
            };
            let (fused, _) = policy_loss(m2.as_tensor(), l2.as_tensor(), op).unwrap();
            let fg = fused.backward().unwrap();
            let close = |x: &Tensor, y: &Tensor| {
                let (x, y) = (
                    x.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                    y.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                );
                x.iter()
                    .zip(&y)
                    .all(|(p, q)| (p - q).abs() < 1e-4 * (1.0 + q.abs()))
            };
            assert!(close(&fused, &composed), "loss {fused} vs {composed}");
            assert!(
                close(
                    fg.get(m2.as_tensor()).unwrap(),
                    cg.get(mean.as_tensor()).unwrap()
                ),
                "dmean"
            );
            assert!(
                close(
                    fg.get(l2.as_tensor()).unwrap(),
                    cg.get(ls.as_tensor()).unwrap()
                ),
                "dlog_std"
            );
            // Value loss.
            let v_v = rand_vec(&mut rng, b, 2.0);
            let old_v = rand_vec(&mut rng, b, 2.0);
            let ret = rand_vec(&mut rng, b, 2.0);
            let v = Var::from_tensor(&Tensor::new(v_v.as_slice(), &dev).unwrap()).unwrap();
            let composed = loss::value_loss(
                v.as_tensor(),
                &Tensor::new(old_v.as_slice(), &dev).unwrap(),
                &Tensor::new(ret.as_slice(), &dev).unwrap(),
                clip_v,
            )
            .unwrap();
            let cg = composed.backward().unwrap();
            let v2 = Var::from_tensor(&Tensor::new(v_v.as_slice(), &dev).unwrap()).unwrap();
            let fused = value_loss(
                v2.as_tensor(),
                ValueLoss {
                    old_values: old_v,
                    returns: ret,
                    clip: clip_v,
                },
            )
            .unwrap();
            let fg = fused.backward().unwrap();
            assert!(close(&fused, &composed));
            assert!(
                close(
                    fg.get(v2.as_tensor()).unwrap(),
                    cg.get(v.as_tensor()).unwrap()
                ),
                "dv {clip_v:?}"
            );
        }
    }
}

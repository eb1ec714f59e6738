//! The discriminator shared by GAIL, IR-GAIL and TPIL: an MLP trunk on feature rows, an
//! expert-vs-agent head, and (TPIL) a domain head behind gradient reversal.
//!
//! GAIL and IR-GAIL differ only in the features (raw (s, a) or encoded (z_s, z_a)); TPIL adds the
//! domain head and extra negatives. One implementation, so that every choice below is the same for
//! all algorithms in a comparison:
//! - inputs standardised by running statistics of every row the discriminator has trained on
//!   (expert and agent), clipped to ±10;
//! - loss: binary cross-entropy with logits, expert label 1, mean over the expert half plus mean
//!   over the agent half (extra negatives join the agent half);
//! - reward −log(1 − D) = softplus(logit) (method_notes §5);
//! - `updates` Adam steps per PPO iteration on fresh minibatches of `batch_size` expert and
//!   `batch_size` agent rows (authors' example code: 10 steps of batch 64, Adam 3e-4, 100-100 ReLU);
//! - optionally (`grad_penalty` λ > 0) λ·mean (‖∇ₓ l(x̂)‖ − 1)² at x̂ = αx_E + (1 − α)x_A, one
//!   α ~ U(0, 1) per pair of rows, in the standardised input space. The input gradient of the
//!   ReLU network is written out ([`Discriminator::input_gradient`]: the product of the
//!   layers' weights and ReLU masks), so that it is an ordinary candle expression of the
//!   weights and the penalty's own gradient flows to them.
use super::DiscConfig;
use crate::adam::named_vars as named;
use crate::adam::Adam;
use crate::mlp::{Activation, Mlp};
use crate::normalize::RunningMeanStd;
use crate::{LearnError, Result};
use candle_core::{Device, Tensor, D};
use candle_nn::VarMap;
use rand::Rng;
use serde::{Deserialize, Serialize};

/// softplus(x) = log(1 + eˣ), computed stably as max(x, 0) + log(1 + e^−|x|).
pub fn softplus(x: &Tensor) -> Result<Tensor> {
    Ok((x.relu()? + ((x.abs()?.neg()?.exp()? + 1.0)?.log()?))?)
}

/// softplus on one number, in f64.
pub fn softplus_f64(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// Binary cross-entropy of expert logits (label 1) and agent logits (label 0):
/// mean softplus(−l_E) + mean softplus(l_A).
pub fn bce_loss(expert_logits: &Tensor, agent_logits: &Tensor) -> Result<Tensor> {
    let e = softplus(&expert_logits.neg()?)?.mean_all()?;
    let a = softplus(agent_logits)?.mean_all()?;
    Ok((e + a)?)
}

/// Identity forward, −`scale`·gradient backward (Ganin & Lempitsky's gradient reversal layer):
/// y = (1 + s)·detach(x) − s·x.
pub fn gradient_reversal(x: &Tensor, scale: f64) -> Result<Tensor> {
    Ok(((x.detach() * (1.0 + scale))? - (x * scale)?)?)
}

/// Mean cross-entropy of `logits [B, K]` against class indices.
pub fn cross_entropy(logits: &Tensor, labels: &[u32]) -> Result<Tensor> {
    // log-sum-exp shifted by the row max for stability.
    let max = logits.max_keepdim(D::Minus1)?.detach();
    let lse = (logits
        .broadcast_sub(&max)?
        .exp()?
        .sum_keepdim(D::Minus1)?
        .log()?
        + &max)?;
    let idx = Tensor::from_vec(labels.to_vec(), (labels.len(), 1), logits.device())?;
    let picked = logits.gather(&idx, D::Minus1)?;
    Ok((lse - picked)?.mean_all()?)
}

/// Diagnostics of one iteration's discriminator updates (means over the updates).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct DiscStats {
    /// Binary cross-entropy.
    pub loss: f64,
    /// Fraction of expert rows classified expert (D > ½).
    pub expert_accuracy: f64,
    /// Fraction of agent rows classified agent (D < ½).
    pub agent_accuracy: f64,
    /// Domain cross-entropy (TPIL; 0 otherwise).
    pub domain_loss: f64,
    /// Mean ‖∇ₓ l‖ at the gradient penalty's interpolates (NaN without the penalty).
    pub grad_norm: f64,
}

/// Saved state besides the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DiscState {
    /// The settings.
    pub cfg: DiscConfig,
    /// Input dimension.
    pub input_dim: usize,
    /// Domains of the domain head (0 = none).
    pub domains: usize,
    /// Input statistics.
    pub norm: RunningMeanStd,
    /// Adam steps taken.
    pub adam_step: usize,
}

/// Rows for one discriminator training iteration.
pub struct DiscBatchSource<'a> {
    /// Expert feature rows.
    pub expert: &'a [f32],
    /// Domain label of each expert row (TPIL).
    pub expert_domains: Option<&'a [u32]>,
    /// Agent feature rows (this iteration's rollout).
    pub agent: &'a [f32],
    /// Domain label of the agent rows (TPIL: the target's).
    pub agent_domain: u32,
    /// Extra negatives, labelled non-expert, with their domains (TPIL's random-policy rows).
    pub negatives: Option<(&'a [f32], &'a [u32])>,
}

/// The discriminator.
pub struct Discriminator {
    /// Saved state.
    pub state: DiscState,
    /// Parameters.
    pub vars: VarMap,
    trunk: Mlp,
    head: Mlp,
    domain_head: Option<Mlp>,
    opt: Adam,
    device: Device,
}

impl Discriminator {
    /// A fresh discriminator on `input_dim` features; `domains > 0` adds TPIL's domain head.
    pub fn new(
        cfg: DiscConfig,
        input_dim: usize,
        domains: usize,
        rng: &mut impl Rng,
        device: &Device,
    ) -> Result<Self> {
        cfg.validate()?;
        if input_dim == 0 {
            return Err(LearnError::config(
                "discriminator input",
                0,
                "needs at least one feature",
            ));
        }
        let vars = VarMap::new();
        let sizes = [&[input_dim][..], &cfg.hidden].concat();
        let trunk = Mlp::new_default_init(&vars, "trunk", &sizes, Activation::Relu, rng, device)?;
        let last = *cfg.hidden.last().expect("validated: hidden layers");
        let head = Mlp::new_default_init(&vars, "head", &[last, 1], Activation::Relu, rng, device)?;
        let domain_head = if domains > 0 {
            Some(Mlp::new_default_init(
                &vars,
                "domain_head",
                &[last, domains],
                Activation::Relu,
                rng,
                device,
            )?)
        } else {
            None
        };
        let opt = Adam::new(named(&vars), cfg.learning_rate, 1e-8)?;
        Ok(Self {
            state: DiscState {
                cfg,
                input_dim,
                domains,
                norm: RunningMeanStd::new(input_dim),
                adam_step: 0,
            },
            vars,
            trunk,
            head,
            domain_head,
            opt,
            device: device.clone(),
        })
    }

    fn check(&self, what: &'static str, rows: &[f32]) -> Result<usize> {
        let d = self.state.input_dim;
        if !rows.len().is_multiple_of(d) {
            return Err(LearnError::config(
                what,
                format!("{} numbers", rows.len()),
                format!("rows of {d} features"),
            ));
        }
        if let Some(i) = rows.iter().position(|v| !v.is_finite()) {
            return Err(LearnError::config(
                what,
                format!("non-finite value at index {i}"),
                "features must be finite",
            ));
        }
        Ok(rows.len() / d)
    }

    fn normalized(&self, rows: &[f32]) -> Result<Tensor> {
        let d = self.state.input_dim;
        let (m, v) = (&self.state.norm.mean, &self.state.norm.var);
        let x: Vec<f32> = rows
            .chunks(d)
            .flat_map(|r| {
                r.iter().enumerate().map(|(k, &x)| {
                    ((x as f64 - m[k]) / (v[k] + 1e-8).sqrt()).clamp(-10.0, 10.0) as f32
                })
            })
            .collect();
        Ok(Tensor::from_vec(x, (rows.len() / d, d), &self.device)?)
    }

    fn features(&self, x: &Tensor) -> Result<Tensor> {
        Ok(self.trunk.forward(x)?.relu()?)
    }

    /// ∇ₓ l(x) of each row of `x` (standardised inputs `[B, D]`), `[B, D]`, as a candle
    /// expression of the weights: with hᵢ = relu(Wᵢhᵢ₋₁ + bᵢ) for every trunk layer (the
    /// trunk's last one is followed by the ReLU of [`Self::features`]) and l = w·h_L + b, the
    /// gradient is (…((w ⊙ m_L)W_L ⊙ m_{L−1})W_{L−1} … ⊙ m₁)W₁ with mᵢ = [Wᵢhᵢ₋₁ + bᵢ > 0]. The
    /// masks are constants (ReLU's derivative is 0 almost everywhere), so candle's backward of
    /// a function of this gradient is exact.
    pub fn input_gradient(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        let mut masks = Vec::new();
        for (w, b) in self.trunk.layers() {
            let pre = h.matmul(&w.t()?)?.broadcast_add(b)?;
            masks.push(pre.gt(0.0)?.to_dtype(candle_core::DType::F32)?);
            h = pre.relu()?;
        }
        let (w_head, _) = &self.head.layers()[0];
        let mut v = masks
            .last()
            .expect("validated: hidden layers")
            .broadcast_mul(w_head)?;
        let layers = self.trunk.layers();
        for i in (0..layers.len()).rev() {
            v = v.matmul(&layers[i].0)?;
            if i > 0 {
                v = (v * &masks[i - 1])?;
            }
        }
        Ok(v)
    }

    /// The gradient penalty's mean (‖∇ₓ l(x̂)‖ − 1)² and mean ‖∇ₓ l(x̂)‖ at x̂ = αe + (1 − α)a,
    /// α one uniform draw per row pair (`e`, `a` standardised `[B, D]`).
    fn gradient_penalty(
        &self,
        e: &Tensor,
        a: &Tensor,
        rng: &mut impl Rng,
    ) -> Result<(Tensor, f64)> {
        let b = e.dim(0)?;
        let alpha: Vec<f32> = (0..b).map(|_| rng.random::<f32>()).collect();
        let alpha = Tensor::from_vec(alpha, (b, 1), &self.device)?;
        let x = (e.broadcast_mul(&alpha)? + a.broadcast_mul(&(alpha.neg()? + 1.0)?)?)?;
        let g = self.input_gradient(&x)?;
        let norm = (g.sqr()?.sum_keepdim(1)? + 1e-12)?.sqrt()?;
        let mean_norm = norm.mean_all()?.to_scalar::<f32>()? as f64;
        Ok((((norm - 1.0)?.sqr()?.mean_all())?, mean_norm))
    }

    /// Logits (log D − log(1 − D)) of feature rows.
    pub fn logits(&self, rows: &[f32]) -> Result<Vec<f32>> {
        let n = self.check("discriminator input", rows)?;
        if n == 0 {
            return Ok(Vec::new());
        }
        let h = self.features(&self.normalized(rows)?)?;
        Ok(self.head.forward(&h)?.flatten_all()?.to_vec1::<f32>()?)
    }

    /// Rewards of feature rows: −log(1 − D) = softplus(logit), or the logit itself
    /// (`cfg.reward`).
    pub fn rewards(&self, rows: &[f32]) -> Result<Vec<f64>> {
        let reward = self.state.cfg.reward;
        Ok(self
            .logits(rows)?
            .into_iter()
            .map(|l| match reward {
                super::RewardKind::Gail => softplus_f64(l as f64),
                super::RewardKind::Logit => l as f64,
            })
            .collect())
    }

    /// One iteration's `cfg.updates` steps on minibatches drawn from `src`.
    pub fn train(&mut self, src: &DiscBatchSource, rng: &mut impl Rng) -> Result<DiscStats> {
        let d = self.state.input_dim;
        let ne = self.check("expert features", src.expert)?;
        let na = self.check("agent features", src.agent)?;
        if ne == 0 || na == 0 {
            return Err(LearnError::config(
                "discriminator data",
                format!("{ne} expert and {na} agent rows"),
                "both sides need rows",
            ));
        }
        let negatives = match src.negatives {
            Some((rows, dom)) => {
                let n = self.check("negative features", rows)?;
                (n > 0).then_some((rows, dom, n))
            }
            None => None,
        };
        let as_f64 = |x: &[f32]| x.iter().map(|&v| v as f64).collect::<Vec<_>>();
        let cfg = self.state.cfg.clone();
        let b = cfg.batch_size;
        let mut stats = DiscStats {
            grad_norm: if cfg.grad_penalty > 0.0 {
                0.0
            } else {
                f64::NAN
            },
            ..DiscStats::default()
        };
        for _ in 0..cfg.updates {
            let pick =
                |rows: &[f32], n: usize, rng: &mut dyn rand::RngCore| -> (Vec<f32>, Vec<usize>) {
                    let idx: Vec<usize> = (0..b).map(|_| rng.random_range(0..n)).collect();
                    let out = idx
                        .iter()
                        .flat_map(|&i| rows[i * d..(i + 1) * d].iter().copied())
                        .collect();
                    (out, idx)
                };
            let (xe, ie) = pick(src.expert, ne, rng);
            let (mut xa, _) = pick(src.agent, na, rng);
            let mut agent_dom = vec![src.agent_domain; b];
            if let Some((rows, dom, n)) = negatives {
                // Half of the negative side from the extra negatives.
                let (xn, inn) = pick(rows, n, rng);
                xa.truncate(b / 2 * d);
                agent_dom.truncate(b / 2);
                xa.extend_from_slice(&xn[..(b - b / 2) * d]);
                agent_dom.extend(inn[..b - b / 2].iter().map(|&i| dom[i]));
            }
            if cfg.normalize_inputs {
                self.state.norm.update(&as_f64(&xe));
                self.state.norm.update(&as_f64(&xa));
            }
            let (te, ta) = (self.normalized(&xe)?, self.normalized(&xa)?);
            let (he, ha) = (self.features(&te)?, self.features(&ta)?);
            let (le, la) = (self.head.forward(&he)?, self.head.forward(&ha)?);
            let mut loss = bce_loss(&le, &la)?;
            if let (Some(dh), Some(edom)) = (&self.domain_head, src.expert_domains) {
                let h = Tensor::cat(&[&he, &ha], 0)?;
                let dl = dh.forward(&gradient_reversal(&h, cfg.grl_scale)?)?;
                let labels: Vec<u32> = ie.iter().map(|&i| edom[i]).chain(agent_dom).collect();
                let dloss = cross_entropy(&dl, &labels)?;
                stats.domain_loss += dloss.to_scalar::<f32>()? as f64 / cfg.updates as f64;
                loss = (loss + (dloss * cfg.domain_weight)?)?;
            }
            if cfg.grad_penalty > 0.0 {
                let (gp, norm) = self.gradient_penalty(&te, &ta, rng)?;
                stats.grad_norm += norm / cfg.updates as f64;
                loss = (loss + (gp * cfg.grad_penalty)?)?;
            }
            let lv = loss.to_scalar::<f32>()?;
            if !lv.is_finite() {
                return Err(LearnError::Diverged {
                    update: self.state.adam_step,
                    what: format!("the discriminator loss ({lv})"),
                });
            }
            self.opt.step(&loss.backward()?, None)?;
            let le: Vec<f32> = le.flatten_all()?.to_vec1()?;
            let la: Vec<f32> = la.flatten_all()?.to_vec1()?;
            let k = cfg.updates as f64;
            stats.loss += bce_loss_value(&le, &la) / k;
            stats.expert_accuracy += le.iter().filter(|&&l| l > 0.0).count() as f64 / b as f64 / k;
            stats.agent_accuracy += la.iter().filter(|&&l| l < 0.0).count() as f64 / b as f64 / k;
        }
        self.state.adam_step = self.opt.step;
        Ok(stats)
    }

    /// Weights and optimiser moments, names prefixed `disc.`.
    pub fn tensors(&self) -> Result<Vec<(String, Tensor)>> {
        let mut out: Vec<(String, Tensor)> = named(&self.vars)
            .into_iter()
            .map(|(k, v)| (format!("disc.{k}"), v.as_tensor().clone()))
            .collect();
        out.extend(
            self.opt
                .state()?
                .into_iter()
                .map(|(k, t)| (format!("disc.{k}"), t)),
        );
        Ok(out)
    }

    /// Rebuilds a discriminator from [`Discriminator::tensors`] and its state.
    pub fn restore(
        state: DiscState,
        tensors: &std::collections::HashMap<String, Tensor>,
        device: &Device,
    ) -> Result<Self> {
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(0);
        let mut me = Self::new(
            state.cfg.clone(),
            state.input_dim,
            state.domains,
            &mut rng,
            device,
        )?;
        let bad = |why: String| LearnError::Checkpoint {
            path: "(discriminator)".into(),
            why,
        };
        crate::checkpoint::load_into(&me.vars, "disc.", tensors).map_err(bad)?;
        me.opt
            .restore(state.adam_step, |k| {
                tensors.get(&format!("disc.{k}")).cloned()
            })
            .map_err(bad)?;
        me.state = state;
        Ok(me)
    }
}

fn bce_loss_value(le: &[f32], la: &[f32]) -> f64 {
    let m = |v: &[f32], sign: f64| {
        v.iter()
            .map(|&l| softplus_f64(sign * l as f64))
            .sum::<f64>()
            / v.len().max(1) as f64
    };
    m(le, -1.0) + m(la, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(v: &[f32]) -> Tensor {
        Tensor::new(v, &Device::Cpu).unwrap()
    }

    /// Expert logits (0, 2), agent logits (0, −1):
    /// ½(ln 2 + ln(1 + e⁻²)) + ½(ln 2 + ln(1 + e⁻¹)) = ½(0.693147 + 0.126928) + ½(0.693147 + 0.313262)
    /// = 0.410038 + 0.503205 = 0.913242.
    #[test]
    fn bce_loss_by_hand() {
        let l = bce_loss(&t(&[0.0, 2.0]), &t(&[0.0, -1.0]))
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!((l - 0.913242).abs() < 1e-5, "{l}");
        assert!((bce_loss_value(&[0.0, 2.0], &[0.0, -1.0]) - 0.913242).abs() < 1e-6);
    }

    /// −log(1 − D) with D = σ(l): l = 0 → ln 2; l = 2 → −ln(1 − 0.880797) = 2.126928;
    /// l = −3 → −ln(1 − 0.047426) = 0.048587; l = 40 → 40 (no overflow).
    #[test]
    fn reward_is_minus_log_one_minus_d() {
        for (l, want) in [
            (0.0, std::f64::consts::LN_2),
            (2.0, 2.126928),
            (-3.0, 0.048587),
            (40.0, 40.0),
        ] {
            assert!((softplus_f64(l) - want).abs() < 1e-6, "{l}");
            let d = 1.0 / (1.0 + (-l).exp());
            if l < 20.0 {
                assert!((softplus_f64(l) + (1.0 - d).ln()).abs() < 1e-9);
            }
            let s = softplus(&t(&[l as f32])).unwrap().to_vec1::<f32>().unwrap()[0];
            assert!((s as f64 - want).abs() < 1e-5, "{l}: {s}");
        }
    }

    /// f(x) = Σ w·GRL(x)²: forward equals Σ w·x²; gradient is −s·2w·x (checked against a
    /// central finite difference of the forward, times −s).
    #[test]
    fn gradient_reversal_flips_and_scales() {
        let dev = Device::Cpu;
        let x = candle_core::Var::new(&[0.5f32, -1.5, 2.0], &dev).unwrap();
        let w = t(&[1.0, 2.0, -0.5]);
        let f = |x: &Tensor, s: f64| {
            gradient_reversal(x, s)
                .unwrap()
                .sqr()
                .unwrap()
                .mul(&w)
                .unwrap()
                .sum_all()
                .unwrap()
        };
        let s = 0.2;
        let y = f(x.as_tensor(), s);
        let plain = x
            .as_tensor()
            .sqr()
            .unwrap()
            .mul(&w)
            .unwrap()
            .sum_all()
            .unwrap();
        assert!((y.to_scalar::<f32>().unwrap() - plain.to_scalar::<f32>().unwrap()).abs() < 1e-5);
        let g = y.backward().unwrap();
        let g = g.get(x.as_tensor()).unwrap().to_vec1::<f32>().unwrap();
        let xs = [0.5f64, -1.5, 2.0];
        let ws = [1.0f64, 2.0, -0.5];
        #[allow(clippy::needless_range_loop)]
        for k in 0..3 {
            let h = 1e-3;
            let val = |d: f64| -> f64 {
                (0..3)
                    .map(|j| {
                        let xj = xs[j] + if j == k { d } else { 0.0 };
                        ws[j] * xj * xj
                    })
                    .sum()
            };
            let fd = (val(h) - val(-h)) / (2.0 * h);
            assert!(
                (g[k] as f64 - (-s * fd)).abs() < 1e-4,
                "{k}: {} vs {}",
                g[k],
                -s * fd
            );
        }
    }

    /// Logits (1, 2, 3) with label 2: log(e + e² + e³) − 3 = 0.407606.
    #[test]
    fn cross_entropy_by_hand() {
        let l = Tensor::new(&[[1.0f32, 2.0, 3.0], [1.0, 2.0, 3.0]], &Device::Cpu).unwrap();
        let ce = cross_entropy(&l, &[2, 0])
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        // label 0: log(e + e² + e³) − 1 = 2.407606; mean with 0.407606 = 1.407606.
        assert!((ce - 1.407606).abs() < 1e-5, "{ce}");
    }

    #[test]
    fn a_trained_discriminator_separates_the_sides_and_rewards_expert_rows() {
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(3);
        let cfg = DiscConfig {
            updates: 200,
            ..DiscConfig::default()
        };
        let mut d = Discriminator::new(cfg, 2, 0, &mut rng, &Device::Cpu).unwrap();
        // Expert rows near (1, 1), agent rows near (−1, −1).
        let expert: Vec<f32> = (0..200)
            .flat_map(|i| [1.0 + 0.1 * ((i % 7) as f32 - 3.0), 1.0])
            .collect();
        let agent: Vec<f32> = (0..200)
            .flat_map(|i| [-1.0, -1.0 + 0.1 * ((i % 5) as f32 - 2.0)])
            .collect();
        let src = two_sided(&expert, &agent);
        let s = d.train(&src, &mut rng).unwrap();
        assert!(s.expert_accuracy > 0.9 && s.agent_accuracy > 0.9, "{s:?}");
        let r = d.rewards(&[1.0, 1.0, -1.0, -1.0]).unwrap();
        assert!(r[0] > 2.0 && r[1] < 0.2, "{r:?}");
        let e = d.rewards(&[1.0, f32::NAN]).unwrap_err().to_string();
        assert!(e.contains("non-finite"), "{e}");
        let e = d.rewards(&[1.0, 2.0, 3.0]).unwrap_err().to_string();
        assert!(e.contains("rows of 2 features"), "{e}");
    }

    /// Expert and agent rows only (no domains, no negatives).
    fn two_sided<'a>(expert: &'a [f32], agent: &'a [f32]) -> DiscBatchSource<'a> {
        DiscBatchSource {
            expert,
            expert_domains: None,
            agent,
            agent_domain: 0,
            negatives: None,
        }
    }

    fn small_disc(grad_penalty: f64, seed: u64) -> Discriminator {
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(seed);
        let cfg = DiscConfig {
            hidden: vec![6, 5],
            grad_penalty,
            ..DiscConfig::default()
        };
        Discriminator::new(cfg, 3, 0, &mut rng, &Device::Cpu).unwrap()
    }

    fn rows(n: usize, seed: u64) -> Vec<f32> {
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(seed);
        (0..n * 3).map(|_| rng.random_range(-2.0f32..2.0)).collect()
    }

    /// The written-out input gradient equals central differences of the logits (a fresh
    /// discriminator standardises by mean 0, variance 1, so its input is the row itself).
    #[test]
    fn input_gradient_matches_finite_differences_of_the_logits() {
        let d = small_disc(0.0, 5);
        let x = rows(8, 6);
        let g = d
            .input_gradient(&Tensor::from_vec(x.clone(), (8, 3), &Device::Cpu).unwrap())
            .unwrap()
            .to_vec2::<f32>()
            .unwrap();
        let h = 1e-2f32;
        let mut nonzero = 0;
        for r in 0..8 {
            for k in 0..3 {
                let mut up = x[r * 3..r * 3 + 3].to_vec();
                let mut down = up.clone();
                up[k] += h;
                down[k] -= h;
                let fd = (d.logits(&up).unwrap()[0] - d.logits(&down).unwrap()[0]) / (2.0 * h);
                assert!(
                    (g[r][k] - fd).abs() < 2e-3,
                    "row {r} input {k}: {} vs {fd}",
                    g[r][k]
                );
                nonzero += usize::from(fd.abs() > 1e-3);
            }
        }
        assert!(
            nonzero >= 12,
            "too few rows with a gradient to check: {nonzero}"
        );
    }

    /// candle's gradient of the penalty with respect to a first-layer weight equals a central
    /// difference of the penalty itself (the same interpolates each time): the penalty's
    /// second-order path through the written-out input gradient is right.
    #[test]
    fn the_penalty_gradient_reaches_the_weights() {
        let d = small_disc(10.0, 7);
        let dev = Device::Cpu;
        let e = Tensor::from_vec(rows(16, 8), (16, 3), &dev).unwrap();
        let a = Tensor::from_vec(rows(16, 9), (16, 3), &dev).unwrap();
        let penalty = |d: &Discriminator| {
            let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(10);
            d.gradient_penalty(&e, &a, &mut rng).unwrap().0
        };
        let p = penalty(&d);
        let grads = p.backward().unwrap();
        let var = d.vars.data().lock().unwrap()["trunk.0.weight"].clone();
        let g = grads.get(var.as_tensor()).unwrap().flatten_all().unwrap();
        let g = g.to_vec1::<f32>().unwrap();
        let w0 = var
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let h = 1e-3f32;
        let mut checked = 0;
        for k in 0..w0.len() {
            let at = |delta: f32| {
                let mut w = w0.clone();
                w[k] += delta;
                var.set(&Tensor::from_vec(w, (6, 3), &dev).unwrap())
                    .unwrap();
                penalty(&d).to_scalar::<f32>().unwrap()
            };
            let (up, mid, down) = (at(h), at(0.0), at(-h));
            // The penalty jumps where a step flips a ReLU mask (of either layer: a first-layer
            // weight moves every second-layer pre-activation). Where the one-sided differences
            // disagree, the gradient must equal the side without the flip; elsewhere the
            // central difference.
            let (right, left) = ((up - mid) / h, (mid - down) / h);
            let close = |fd: f32| (g[k] - fd).abs() < 0.05 * fd.abs() + 2e-4;
            if (right - left).abs() > 0.05 * right.abs().max(left.abs()).max(0.1) {
                assert!(
                    close(right) || close(left),
                    "weight {k}: {} vs {right} / {left}",
                    g[k]
                );
                continue;
            }
            let fd = (up - down) / (2.0 * h);
            assert!(close(fd), "weight {k}: {} vs {fd}", g[k]);
            checked += usize::from(fd.abs() > 1e-3);
        }
        var.set(&Tensor::from_vec(w0.clone(), (6, 3), &dev).unwrap())
            .unwrap();
        assert!(
            checked >= 6,
            "too few smooth weights with a gradient: {checked} of 18"
        );
    }

    /// On separable rows an unpenalised discriminator grows steep between the sides; with the
    /// penalty its slope at the interpolates stays near 1 and it still separates them.
    #[test]
    fn the_penalty_keeps_the_slope_near_one() {
        let expert: Vec<f32> = (0..200)
            .flat_map(|i| [1.0 + 0.05 * ((i % 7) as f32 - 3.0), 1.0, 0.0])
            .collect();
        let agent: Vec<f32> = (0..200)
            .flat_map(|i| [0.8, 0.8 + 0.05 * ((i % 5) as f32 - 2.0), 0.0])
            .collect();
        let src = two_sided(&expert, &agent);
        let slope = |lambda: f64| {
            let mut d = small_disc(lambda, 11);
            d.state.cfg.updates = 1500;
            let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(12);
            let s = d.train(&src, &mut rng).unwrap();
            let e = d.normalized(&expert).unwrap();
            let a = d.normalized(&agent).unwrap();
            let (_, norm) = d.gradient_penalty(&e, &a, &mut rng).unwrap();
            let right = |rows: &[f32], expert: bool| {
                let l = d.logits(rows).unwrap();
                l.iter().filter(|&&l| (l > 0.0) == expert).count() as f64 / l.len() as f64
            };
            (s, norm, right(&expert, true), right(&agent, false))
        };
        let (plain, steep, ..) = slope(0.0);
        let (pen, kept, e_acc, a_acc) = slope(10.0);
        assert!(
            plain.grad_norm.is_nan() && pen.grad_norm.is_finite(),
            "{plain:?} {pen:?}"
        );
        assert!(
            (steep - 1.0).abs() > 1.0 && (kept - 1.0).abs() < 0.3,
            "slope at the interpolates: {steep} unpenalised, {kept} penalised"
        );
        assert!(
            e_acc > 0.9 && a_acc > 0.9,
            "penalised accuracy {e_acc} / {a_acc}"
        );
    }
}

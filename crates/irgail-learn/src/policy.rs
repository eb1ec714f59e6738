//! The PPO actor-critic: a Gaussian policy with state-independent log-std and a separate value
//! network, plus the Gaussian log-probability and entropy as pure functions.
use crate::mlp::{new_var, Activation, Mlp};
use crate::Result;
use candle_core::{Device, Tensor, D};
use candle_nn::VarMap;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// ln(2π).
const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Network shape of an [`ActorCritic`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetConfig {
    /// Hidden layer sizes of both networks.
    pub hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// Orthogonal initialisation (gains √2, 0.01 for the policy head, 1 for the value head);
    /// otherwise PyTorch's default `Linear` initialisation.
    pub ortho_init: bool,
    /// Initial log standard deviation of the policy.
    pub log_std_init: f64,
}

/// log N(a; mean, exp(log_std)) summed over the action dimension: `[B, A], [B, A], [A] → [B]`.
pub fn gaussian_log_prob(actions: &Tensor, mean: &Tensor, log_std: &Tensor) -> Result<Tensor> {
    let z = actions.sub(mean)?.broadcast_div(&log_std.exp()?)?;
    let a = log_std.dims()[0] as f64;
    let quad = z.sqr()?.sum(D::Minus1)?;
    Ok(((quad * -0.5)?.broadcast_sub(&log_std.sum_all()?)? - 0.5 * a * LN_2PI)?)
}

/// Entropy of the diagonal Gaussian: Σ log_std + A/2·(1 + ln 2π) (a scalar tensor).
pub fn gaussian_entropy(log_std: &Tensor) -> Result<Tensor> {
    let a = log_std.dims()[0] as f64;
    Ok((log_std.sum_all()? + 0.5 * a * (1.0 + LN_2PI))?)
}

/// Gaussian policy and value function over (normalised) observations.
pub struct ActorCritic {
    /// All parameters, by name (`actor.*`, `critic.*`, `log_std`).
    pub vars: VarMap,
    actor: Mlp,
    critic: Mlp,
    log_std: Tensor,
    obs_dim: usize,
    act_dim: usize,
    device: Device,
}

/// One batch of actions chosen by [`ActorCritic::act`].
pub struct Acted {
    /// Sampled (or mean) actions, unclipped, `[B · A]`.
    pub actions: Vec<f32>,
    /// Their log-probabilities, `[B]`.
    pub log_probs: Vec<f32>,
    /// V(s), `[B]`.
    pub values: Vec<f32>,
}

impl ActorCritic {
    /// A freshly initialised actor-critic; `seed` fixes the initial weights.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        cfg: &NetConfig,
        seed: u64,
        device: &Device,
    ) -> Result<Self> {
        let vars = VarMap::new();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let sizes = |out: usize| [&[obs_dim][..], &cfg.hidden, &[out]].concat();
        let (actor, critic) = if cfg.ortho_init {
            (
                Mlp::new(
                    &vars,
                    "actor",
                    &sizes(act_dim),
                    cfg.activation,
                    0.01,
                    &mut rng,
                    device,
                )?,
                Mlp::new(
                    &vars,
                    "critic",
                    &sizes(1),
                    cfg.activation,
                    1.0,
                    &mut rng,
                    device,
                )?,
            )
        } else {
            (
                Mlp::new_default_init(
                    &vars,
                    "actor",
                    &sizes(act_dim),
                    cfg.activation,
                    &mut rng,
                    device,
                )?,
                Mlp::new_default_init(
                    &vars,
                    "critic",
                    &sizes(1),
                    cfg.activation,
                    &mut rng,
                    device,
                )?,
            )
        };
        let log_std = new_var(
            &vars,
            "log_std",
            vec![cfg.log_std_init as f32; act_dim],
            &[act_dim],
            device,
        )?;
        Ok(Self {
            vars,
            actor,
            critic,
            log_std,
            obs_dim,
            act_dim,
            device: device.clone(),
        })
    }

    /// Observation dimension.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }
    /// Action dimension.
    pub fn act_dim(&self) -> usize {
        self.act_dim
    }
    /// The device the networks live on.
    pub fn device(&self) -> &Device {
        &self.device
    }
    /// Policy mean, `[B, obs] → [B, A]`.
    pub fn mean(&self, obs: &Tensor) -> Result<Tensor> {
        self.actor.forward(obs)
    }
    /// Value, `[B, obs] → [B]`.
    pub fn value(&self, obs: &Tensor) -> Result<Tensor> {
        Ok(self.critic.forward(obs)?.squeeze(1)?)
    }
    /// The log-std parameter `[A]`.
    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// A `[B, obs]` tensor from a flat buffer.
    pub fn obs_tensor(&self, obs: &[f32]) -> Result<Tensor> {
        Ok(Tensor::from_slice(
            obs,
            (obs.len() / self.obs_dim, self.obs_dim),
            &self.device,
        )?)
    }

    /// Actions for a batch of normalised observations: a ~ N(mean, std) drawn with `rng`, or the
    /// mean when `deterministic`; with their log-probabilities and the values.
    pub fn act(&self, obs: &[f32], rng: &mut impl Rng, deterministic: bool) -> Result<Acted> {
        let (mean, values) = self.forward_rows(obs)?;
        let log_std = self.log_std.to_vec1::<f32>()?;
        let a = self.act_dim;
        let mut actions = Vec::with_capacity(mean.len());
        let mut log_probs = Vec::with_capacity(values.len());
        let norm: f64 = log_std.iter().map(|&l| l as f64).sum::<f64>() + 0.5 * a as f64 * LN_2PI;
        for row in mean.chunks(a) {
            let mut quad = 0.0f64;
            for (m, &ls) in row.iter().zip(&log_std) {
                let eps: f64 = if deterministic {
                    0.0
                } else {
                    rng.sample(StandardNormal)
                };
                actions.push((*m as f64 + (ls as f64).exp() * eps) as f32);
                quad += eps * eps;
            }
            log_probs.push((-0.5 * quad - norm) as f32);
        }
        Ok(Acted {
            actions,
            log_probs,
            values,
        })
    }

    /// Values only, for a batch of normalised observations.
    pub fn values(&self, obs: &[f32]) -> Result<Vec<f32>> {
        if self.device.is_cpu() {
            return self.critic.forward_slice(obs, self.rows(obs)?);
        }
        Ok(self.value(&self.obs_tensor(obs)?)?.to_vec1::<f32>()?)
    }

    /// The flat means `[B·A]` and values `[B]` of a batch of normalised observations: on the
    /// CPU without a candle graph (the same kernels, so the same numbers as [`ActorCritic::mean`]
    /// and [`ActorCritic::value`]; a rollout step is then a few µs instead of a dozen tensors).
    fn forward_rows(&self, obs: &[f32]) -> Result<(Vec<f32>, Vec<f32>)> {
        if self.device.is_cpu() {
            let rows = self.rows(obs)?;
            return Ok((
                self.actor.forward_slice(obs, rows)?,
                self.critic.forward_slice(obs, rows)?,
            ));
        }
        let x = self.obs_tensor(obs)?;
        Ok((
            self.mean(&x)?.flatten_all()?.to_vec1::<f32>()?,
            self.value(&x)?.to_vec1::<f32>()?,
        ))
    }

    /// How many rows of `obs_dim` a flat buffer holds (an error unless a whole number).
    fn rows(&self, obs: &[f32]) -> Result<usize> {
        if !obs.len().is_multiple_of(self.obs_dim) {
            return Err(candle_core::Error::Msg(format!(
                "{} observation values are not whole rows of {}",
                obs.len(),
                self.obs_dim
            ))
            .into());
        }
        Ok(obs.len() / self.obs_dim)
    }
}

impl Mlp {
    /// Like [`Mlp::new`] with PyTorch's default `Linear` initialisation: weights and biases
    /// U(−1/√fan_in, 1/√fan_in).
    pub fn new_default_init(
        vars: &VarMap,
        prefix: &str,
        sizes: &[usize],
        act: Activation,
        rng: &mut impl Rng,
        dev: &Device,
    ) -> Result<Self> {
        let m = Mlp::new(vars, prefix, sizes, act, 1.0, rng, dev)?;
        let data = vars.data().lock().expect("var map lock");
        for (i, w) in sizes.windows(2).enumerate() {
            let bound = 1.0 / (w[0] as f32).sqrt();
            let mut u = |n: usize| {
                (0..n)
                    .map(|_| rng.random_range(-bound..bound))
                    .collect::<Vec<f32>>()
            };
            data[&format!("{prefix}.{i}.weight")].set(&Tensor::from_vec(
                u(w[0] * w[1]),
                (w[1], w[0]),
                dev,
            )?)?;
            data[&format!("{prefix}.{i}.bias")].set(&Tensor::from_vec(u(w[1]), w[1], dev)?)?;
        }
        drop(data);
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t1(v: &[f32]) -> Tensor {
        Tensor::new(v, &Device::Cpu).unwrap()
    }

    /// a = (0.5, −1), mean = (0, 0), log_std = (0, ln 2):
    /// log p = −½(0.25 + 0.25) − (0 + ln 2) − ln 2π = −0.25 − 0.693147 − 1.837877 = −2.781024.
    /// Entropy = ln 2 + (1 + ln 2π) = 0.693147 + 2.837877 = 3.531024.
    #[test]
    fn gaussian_log_prob_and_entropy_by_hand() {
        let log_std = t1(&[0.0, 2f32.ln()]);
        let a = Tensor::new(&[[0.5f32, -1.0]], &Device::Cpu).unwrap();
        let m = Tensor::zeros((1, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
        let lp = gaussian_log_prob(&a, &m, &log_std)
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()[0];
        assert!((lp - -2.781024).abs() < 1e-5, "{lp}");
        let h = gaussian_entropy(&log_std)
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!((h - 3.531024).abs() < 1e-5, "{h}");
    }

    #[test]
    fn sampled_log_probs_agree_with_the_tensor_formula() {
        let cfg = NetConfig {
            hidden: vec![8, 8],
            activation: Activation::Tanh,
            ortho_init: true,
            log_std_init: -0.5,
        };
        let ac = ActorCritic::new(3, 2, &cfg, 1, &Device::Cpu).unwrap();
        let obs = [0.1f32, -0.2, 0.3, 1.0, 0.0, -1.0];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(2);
        let acted = ac.act(&obs, &mut rng, false).unwrap();
        let x = ac.obs_tensor(&obs).unwrap();
        let a = Tensor::from_slice(&acted.actions, (2, 2), &Device::Cpu).unwrap();
        let lp = gaussian_log_prob(&a, &ac.mean(&x).unwrap(), ac.log_std())
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        for (p, q) in lp.iter().zip(&acted.log_probs) {
            assert!((p - q).abs() < 1e-4, "{lp:?} vs {:?}", acted.log_probs);
        }
    }
}

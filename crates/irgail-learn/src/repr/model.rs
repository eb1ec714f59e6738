//! The networks: Gaussian encoders Φ_s(s, c), Φ_a(a, c), decoders Γ_s(z_s, c), Γ_a(z_a, c) and the
//! linear latent dynamics F(z_s, z_a) → z_s', with the input standardisation they were trained on.
use super::config::{ReprConfig, ReprInit};
use crate::mlp::{new_var, orthogonal, Activation, Mlp};
use crate::{LearnError, Result};
use candle_core::{Device, Tensor, D};
use candle_nn::VarMap;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Per-dimension standardisation (x − mean) / std, fitted on the training data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standardizer {
    /// Mean per dimension.
    pub mean: Vec<f32>,
    /// Standard deviation per dimension (floored at 1e-3 so constant columns stay finite).
    pub std: Vec<f32>,
}

impl Standardizer {
    /// Fits rows of `dim` numbers.
    pub fn fit(data: &[f32], dim: usize) -> Self {
        let n = (data.len() / dim).max(1) as f64;
        let mut mean = vec![0.0f64; dim];
        let mut var = vec![0.0f64; dim];
        for row in data.chunks(dim) {
            row.iter()
                .zip(&mut mean)
                .for_each(|(x, m)| *m += *x as f64 / n);
        }
        for row in data.chunks(dim) {
            row.iter()
                .zip(&mean)
                .zip(&mut var)
                .for_each(|((x, m), v)| *v += (*x as f64 - m).powi(2) / n);
        }
        Self {
            mean: mean.iter().map(|&m| m as f32).collect(),
            std: var.iter().map(|&v| (v.sqrt() as f32).max(1e-3)).collect(),
        }
    }

    /// Standardised copy of rows.
    pub fn apply(&self, data: &[f32]) -> Vec<f32> {
        let d = self.mean.len();
        data.chunks(d)
            .flat_map(|r| {
                r.iter()
                    .zip(&self.mean)
                    .zip(&self.std)
                    .map(|((x, m), s)| (x - m) / s)
            })
            .collect()
    }
}

/// [`Standardizer::fit`] then [`Standardizer::apply`] on a batch `[rows, dim]` as a candle
/// graph, the statistics held constant (no gradient flows through them; deviation floored at
/// 1e-3): how the penalties on the means (`adversary`, `hsic`) read the codes.
pub(crate) fn standardised_graph(mu: &Tensor) -> Result<Tensor> {
    let m = mu.mean_keepdim(0)?.detach();
    let centred = mu.broadcast_sub(&m)?;
    let std = centred
        .detach()
        .sqr()?
        .mean_keepdim(0)?
        .sqrt()?
        .maximum(1e-3)?;
    Ok(centred.broadcast_div(&std)?)
}

/// The representation module's networks.
pub struct ReprModel {
    /// Settings.
    pub cfg: ReprConfig,
    /// Observation, action and configuration dimensions.
    pub dims: (usize, usize, usize),
    /// Parameters of encoders, decoders and dynamics.
    pub vars: VarMap,
    pub(crate) enc_s: Mlp,
    pub(crate) enc_a: Mlp,
    pub(crate) dec_s: Mlp,
    pub(crate) dec_a: Mlp,
    pub(crate) dyn_w: Tensor,
    pub(crate) dyn_b: Tensor,
    /// Standardisation of states, actions and configurations.
    pub norm: (Standardizer, Standardizer, Standardizer),
    /// The code dimensions kept after training (`cfg.prune_snr > 0`; `None`: all of them, as
    /// during training): a pruned dimension's posterior is N(0, 1) for every input.
    pub active: Option<super::active::ActiveDims>,
    /// The per-robot alignment of the codes (`cfg.align_robots`; `None`: the codes as the
    /// encoders give them, as during training), applied where codes leave the module: the
    /// posteriors of [`ReprModel::state_posteriors`] and the like, and the invariance probes.
    pub align: Option<super::align::RobotAlignment>,
    device: Device,
}

/// A diagonal Gaussian `[B, z]`: mean and log-variance.
pub struct Gaussian {
    /// Mean.
    pub mean: Tensor,
    /// Log-variance.
    pub logvar: Tensor,
}

impl Gaussian {
    /// A reparameterised sample mean + exp(½ logvar)·ε, ε ~ N(0, I) drawn from `rng` (not from
    /// candle's unseedable CPU generator, so that a seed fixes a run).
    pub fn sample(&self, rng: &mut impl Rng) -> Result<Tensor> {
        let n = self.mean.elem_count();
        let eps: Vec<f32> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
        let eps = Tensor::from_vec(eps, self.mean.dims(), self.mean.device())?;
        Ok((&self.mean + ((&self.logvar * 0.5)?.exp()? * eps)?)?)
    }

    /// The means and standard deviations, row-major.
    pub(crate) fn to_vecs(&self) -> Result<(Vec<f32>, Vec<f32>)> {
        Ok((
            self.mean.flatten_all()?.to_vec1::<f32>()?,
            (&self.logvar * 0.5)?
                .exp()?
                .flatten_all()?
                .to_vec1::<f32>()?,
        ))
    }

    /// KL(N(mean, exp(logvar)) ‖ N(0, I)) per row, `[B]`: ½Σ(μ² + σ² − 1 − log σ²).
    pub fn kl_to_standard_normal(&self) -> Result<Tensor> {
        Ok((self.twice_kl_elements()?.sum(D::Minus1)? * 0.5)?)
    }

    /// 2·KL per coordinate, `[B, dim]`: μ² + σ² − 1 − log σ².
    fn twice_kl_elements(&self) -> Result<Tensor> {
        Ok(((self.mean.sqr()? + self.logvar.exp()?)? - 1.0)?.sub(&self.logvar)?)
    }

    /// The batch's KL (the mean over rows of [`Gaussian::kl_to_standard_normal`]) and its KL
    /// term with a free-bits floor of `floor` nats on each dimension: without one (`floor` ≤ 0)
    /// the KL itself; with one Σ_d max(`floor`, KL_d), KL_d the dimension's KL averaged over
    /// rows, whose gradient is KL_d's where KL_d ≥ `floor` and 0 elsewhere. Two scalars.
    pub fn kl_term(&self, floor: f64) -> Result<(Tensor, Tensor)> {
        let kl = self.kl_to_standard_normal()?.mean_all()?;
        if floor <= 0.0 {
            return Ok((kl.clone(), kl));
        }
        let per_dim = (self.twice_kl_elements()?.mean(0)? * 0.5)?;
        let above = per_dim.ge(floor)?.to_dtype(per_dim.dtype())?.detach();
        let below = above.affine(-1.0, 1.0)?;
        Ok((kl, ((per_dim * &above)? + (below * floor)?)?.sum_all()?))
    }
}

/// A ReLU network `inp → hidden… → out` initialised as `init` says.
#[allow(clippy::too_many_arguments)]
fn mlp(
    vars: &VarMap,
    name: &str,
    inp: usize,
    hidden: &[usize],
    out: usize,
    init: ReprInit,
    rng: &mut impl Rng,
    dev: &Device,
) -> Result<Mlp> {
    let sizes = [&[inp][..], hidden, &[out]].concat();
    match init {
        ReprInit::Torch => Mlp::new_default_init(vars, name, &sizes, Activation::Relu, rng, dev),
        ReprInit::Orthogonal => Mlp::new(vars, name, &sizes, Activation::Relu, 1.0, rng, dev),
    }
}

impl ReprModel {
    /// Fresh networks for data of the given dimensions and standardisation.
    pub fn new(
        cfg: ReprConfig,
        dims: (usize, usize, usize),
        norm: (Standardizer, Standardizer, Standardizer),
        rng: &mut impl Rng,
        device: &Device,
    ) -> Result<Self> {
        cfg.validate()?;
        let (od, ad, cd) = dims;
        let (zs, za) = (cfg.z_state, cfg.z_action);
        let vars = VarMap::new();
        let enc_s = mlp(
            &vars,
            "enc_s",
            od + cd,
            &cfg.encoder_hidden,
            2 * zs,
            cfg.init,
            rng,
            device,
        )?;
        let enc_a = mlp(
            &vars,
            "enc_a",
            ad + cd,
            &cfg.encoder_hidden,
            2 * za,
            cfg.init,
            rng,
            device,
        )?;
        let dec_s = mlp(
            &vars,
            "dec_s",
            zs + cd,
            &cfg.state_decoder_hidden,
            od,
            cfg.init,
            rng,
            device,
        )?;
        let dec_a = mlp(
            &vars,
            "dec_a",
            za + cd,
            &cfg.action_decoder_hidden,
            ad,
            cfg.init,
            rng,
            device,
        )?;
        let w: Vec<f32> = match cfg.init {
            ReprInit::Torch => {
                let bound = 1.0 / ((zs + za) as f32).sqrt();
                (0..zs * (zs + za))
                    .map(|_| rng.random_range(-bound..bound))
                    .collect()
            }
            ReprInit::Orthogonal => orthogonal(zs, zs + za, 1.0, rng),
        };
        let dyn_w = new_var(&vars, "dyn.weight", w, &[zs, zs + za], device)?;
        let dyn_b = new_var(&vars, "dyn.bias", vec![0.0; zs], &[zs], device)?;
        Ok(Self {
            cfg,
            dims,
            vars,
            enc_s,
            enc_a,
            dec_s,
            dec_a,
            dyn_w,
            dyn_b,
            norm,
            active: None,
            align: None,
            device: device.clone(),
        })
    }

    /// `nets`' parameters set to `other`'s values (a model of the same settings and dimensions).
    pub(crate) fn take_weights(
        &self,
        other: &ReprModel,
        nets: &[super::config::ReprNet],
    ) -> Result<()> {
        let theirs = other
            .vars
            .data()
            .lock()
            .expect("the other model's variables");
        for (name, var) in self
            .vars
            .data()
            .lock()
            .expect("the model's variables")
            .iter()
        {
            if nets.iter().any(|n| n.owns(name)) {
                let from = theirs.get(name).ok_or_else(|| LearnError::Checkpoint {
                    path: "(initial weights)".into(),
                    why: format!("the other model has no parameter {name}"),
                })?;
                var.set(from.as_tensor())?;
            }
        }
        Ok(())
    }

    /// The trained networks of a checkpoint written by `ReprTrainer` (`tensors` with
    /// `model.*` names, `state` its `state_json()`), frozen for use.
    pub fn from_checkpoint(
        tensors: &std::collections::HashMap<String, Tensor>,
        state: &serde_json::Value,
        device: &Device,
    ) -> Result<Self> {
        let bad = |why: String| LearnError::Checkpoint {
            path: "(representation checkpoint)".into(),
            why,
        };
        let cfg: ReprConfig =
            serde_json::from_value(state["cfg"].clone()).map_err(|e| bad(format!("cfg: {e}")))?;
        let dims: (usize, usize, usize) =
            serde_json::from_value(state["dims"].clone()).map_err(|e| bad(format!("dims: {e}")))?;
        let norm: (Standardizer, Standardizer, Standardizer) =
            serde_json::from_value(state["norm"].clone()).map_err(|e| bad(format!("norm: {e}")))?;
        let active = match state.get("active") {
            None | Some(serde_json::Value::Null) => None,
            Some(v) => Some(
                serde_json::from_value::<super::active::ActiveDims>(v.clone())
                    .map_err(|e| bad(format!("active: {e}")))?,
            ),
        };
        let align = match state.get("align") {
            None | Some(serde_json::Value::Null) => None,
            Some(v) => Some(
                serde_json::from_value::<super::align::RobotAlignment>(v.clone())
                    .map_err(|e| bad(format!("align: {e}")))?,
            ),
        };
        let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(0);
        let mut me = Self::new(cfg, dims, norm, &mut rng, device)?;
        crate::checkpoint::load_into(&me.vars, "model.", tensors).map_err(bad)?;
        if let Some(a) = &active {
            a.check((me.cfg.z_state, me.cfg.z_action)).map_err(bad)?;
        }
        if let Some(a) = &align {
            a.check((me.cfg.z_state, me.cfg.z_action), dims.2)
                .map_err(bad)?;
        }
        me.active = active;
        me.align = align;
        Ok(me)
    }

    /// The device.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The posterior from an encoder's output; with pruned dimensions (`active`), theirs set
    /// to the prior N(0, 1) (mean 0, log-variance 0).
    fn gaussian(&self, out: Tensor, z: usize, state: bool) -> Result<Gaussian> {
        let g = Gaussian {
            mean: out.narrow(1, 0, z)?,
            logvar: out.narrow(1, z, z)?.clamp(-10.0, 10.0)?,
        };
        let Some(active) = &self.active else {
            return Ok(g);
        };
        let keep = active.kept(state);
        let mask: Vec<f32> = keep.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect();
        let mask = Tensor::from_vec(mask, (1, z), out.device())?;
        Ok(Gaussian {
            mean: g.mean.broadcast_mul(&mask)?,
            logvar: g.logvar.broadcast_mul(&mask)?,
        })
    }

    /// Φ_s on standardised `s [B, obs]` and `c [B, cfg]`.
    pub fn encode_state(&self, s: &Tensor, c: &Tensor) -> Result<Gaussian> {
        self.gaussian(
            self.enc_s.forward(&Tensor::cat(&[s, c], D::Minus1)?)?,
            self.cfg.z_state,
            true,
        )
    }
    /// Φ_a on standardised `a [B, act]` and `c`.
    pub fn encode_action(&self, a: &Tensor, c: &Tensor) -> Result<Gaussian> {
        self.gaussian(
            self.enc_a.forward(&Tensor::cat(&[a, c], D::Minus1)?)?,
            self.cfg.z_action,
            false,
        )
    }
    /// Γ_s(z_s, c) → standardised s.
    pub fn decode_state(&self, z: &Tensor, c: &Tensor) -> Result<Tensor> {
        self.dec_s.forward(&Tensor::cat(&[z, c], D::Minus1)?)
    }
    /// Γ_a(z_a, c) → standardised a.
    pub fn decode_action(&self, z: &Tensor, c: &Tensor) -> Result<Tensor> {
        self.dec_a.forward(&Tensor::cat(&[z, c], D::Minus1)?)
    }
    /// F(z_s, z_a) → predicted z_s'.
    pub fn dynamics(&self, zs: &Tensor, za: &Tensor) -> Result<Tensor> {
        Ok(Tensor::cat(&[zs, za], D::Minus1)?
            .matmul(&self.dyn_w.t()?)?
            .broadcast_add(&self.dyn_b)?)
    }
    /// ½‖W_F‖², for the dynamics model's weight decay.
    pub fn dynamics_l2(&self) -> Result<Tensor> {
        Ok((self.dyn_w.sqr()?.sum_all()? * 0.5)?)
    }

    fn check(&self, what: &'static str, x: &[f32], dim: usize, c: &[f32]) -> Result<usize> {
        let cd = self.dims.2;
        if dim == 0 || !x.len().is_multiple_of(dim) {
            return Err(LearnError::config(
                what,
                x.len(),
                format!("expected rows of {dim} numbers"),
            ));
        }
        let n = x.len() / dim;
        if c.len() != n * cd {
            return Err(LearnError::config(
                "configuration",
                format!("{} numbers", c.len()),
                format!(
                    "{n} rows of {cd} configuration factors are needed ({} numbers)",
                    n * cd
                ),
            ));
        }
        if let Some(i) = x.iter().chain(c).position(|v| !v.is_finite()) {
            return Err(LearnError::config(
                what,
                format!("non-finite value at index {i}"),
                "inputs must be finite",
            ));
        }
        Ok(n)
    }

    /// Mean state representations of raw states `s [N, obs]` of robots with raw configurations
    /// `c [N, cfg]`: `[N, z_s]` (aligned, with `align`).
    pub fn encode_states(&self, s: &[f32], c: &[f32]) -> Result<Vec<f32>> {
        Ok(self.state_posteriors(s, c)?.0)
    }

    /// Mean and standard deviation of the state encoding of raw states `s [N, obs]`:
    /// (`[N, z_s]`, `[N, z_s]`), aligned with `align`.
    pub fn state_posteriors(&self, s: &[f32], c: &[f32]) -> Result<(Vec<f32>, Vec<f32>)> {
        let (m, sd, cs) = self.unaligned_posteriors(s, c, true)?;
        self.aligned(m, sd, &cs, true)
    }

    /// Mean and standard deviation of the action encoding of raw actions `a [N, act]`,
    /// aligned with `align`.
    pub fn action_posteriors(&self, a: &[f32], c: &[f32]) -> Result<(Vec<f32>, Vec<f32>)> {
        let (m, sd, cs) = self.unaligned_posteriors(a, c, false)?;
        self.aligned(m, sd, &cs, false)
    }

    /// Mean action representations of raw actions `a [N, act]`: `[N, z_a]` (aligned, with
    /// `align`).
    pub fn encode_actions(&self, a: &[f32], c: &[f32]) -> Result<Vec<f32>> {
        Ok(self.action_posteriors(a, c)?.0)
    }

    /// The encoders' posteriors (means, standard deviations) of raw states (`state`) or
    /// actions `x` of robots `c`, before any alignment, and the standardised configurations.
    fn unaligned_posteriors(
        &self,
        x: &[f32],
        c: &[f32],
        state: bool,
    ) -> Result<(Vec<f32>, Vec<f32>, Vec<f32>)> {
        let (what, dim, norm) = if state {
            ("states", self.dims.0, &self.norm.0)
        } else {
            ("actions", self.dims.1, &self.norm.1)
        };
        let n = self.check(what, x, dim, c)?;
        let xt = Tensor::from_vec(norm.apply(x), (n, dim), &self.device)?;
        let cs = self.norm.2.apply(c);
        let ct = Tensor::from_vec(cs.clone(), (n, self.dims.2), &self.device)?;
        let g = if state {
            self.encode_state(&xt, &ct)?
        } else {
            self.encode_action(&xt, &ct)?
        };
        let (m, sd) = g.to_vecs()?;
        Ok((m, sd, cs))
    }

    /// Posteriors (means, standard deviations) of rows with standardised configurations `cs`,
    /// aligned to their robots with `align` (as they are without).
    pub(crate) fn aligned(
        &self,
        mut m: Vec<f32>,
        mut sd: Vec<f32>,
        cs: &[f32],
        state: bool,
    ) -> Result<(Vec<f32>, Vec<f32>)> {
        let Some(al) = &self.align else {
            return Ok((m, sd));
        };
        let z = if state {
            self.cfg.z_state
        } else {
            self.cfg.z_action
        };
        let cd = self.dims.2;
        let n2 = &self.norm.2;
        let raw = |i: usize| -> Vec<f32> {
            (0..cd)
                .map(|k| cs[i * cd + k] * n2.std[k] + n2.mean[k])
                .collect()
        };
        al.apply(&mut m, &mut sd, cs, (z, cd), state, raw)?;
        Ok((m, sd))
    }

    /// The moments of the codes of one robot's rows (raw states `s`, actions `a`, its raw
    /// configuration `c` repeated per row), before any alignment: an entry of
    /// [`super::align::RobotAlignment`].
    pub fn robot_moments(
        &self,
        s: &[f32],
        a: &[f32],
        c: &[f32],
    ) -> Result<super::align::RobotMoments> {
        let cd = self.dims.2;
        if c.len() < cd {
            return Err(LearnError::config("robot rows", 0, "at least one row"));
        }
        if let Some(i) = c.chunks(cd).position(|r| r != &c[..cd]) {
            return Err(LearnError::config(
                "robot rows",
                format!("row {i} of configuration {:?}", &c[i * cd..(i + 1) * cd]),
                format!("rows of one robot ({:?})", &c[..cd]),
            ));
        }
        let (ms, ss, cs) = self.unaligned_posteriors(s, c, true)?;
        let (ma, sa, _) = self.unaligned_posteriors(a, c, false)?;
        let (state_shift, state_scale) = super::align::moments(&ms, &ss, self.cfg.z_state);
        let (action_shift, action_scale) = super::align::moments(&ma, &sa, self.cfg.z_action);
        Ok(super::align::RobotMoments {
            c: cs[..cd].to_vec(),
            rows: cs.len() / cd,
            state_shift,
            state_scale,
            action_shift,
            action_scale,
        })
    }
}

/// An untrained model (seed 0) for data of `dims` (state, action, configuration) with codes of
/// `z` (state, action) and identity standardisation, for tests.
#[cfg(test)]
pub(crate) fn untrained(dims: (usize, usize, usize), z: (usize, usize)) -> ReprModel {
    let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(0);
    let id = |d| Standardizer {
        mean: vec![0.0; d],
        std: vec![1.0; d],
    };
    let cfg = ReprConfig {
        z_state: z.0,
        z_action: z.1,
        ..ReprConfig::default()
    };
    ReprModel::new(
        cfg,
        dims,
        (id(dims.0), id(dims.1), id(dims.2)),
        &mut rng,
        &Device::Cpu,
    )
    .expect("a valid configuration")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// KL(N(μ, σ²) ‖ N(0, 1)) = ½(μ² + σ² − 1 − ln σ²): for μ = (1, 0), σ² = (1, e):
    /// ½(1 + 1 − 1 − 0) + ½(0 + e − 1 − 1) = 0.5 + 0.359141 = 0.859141.
    #[test]
    fn kl_of_diagonal_gaussians_by_hand() {
        let dev = Device::Cpu;
        let g = Gaussian {
            mean: Tensor::new(&[[1.0f32, 0.0]], &dev).unwrap(),
            logvar: Tensor::new(&[[0.0f32, 1.0]], &dev).unwrap(),
        };
        let kl = g.kl_to_standard_normal().unwrap().to_vec1::<f32>().unwrap()[0];
        assert!((kl - 0.859141).abs() < 1e-5, "{kl}");
    }

    #[test]
    fn encoding_checks_the_configuration_length() {
        let m = untrained((3, 1, 2), (2, 1));
        assert_eq!(m.encode_states(&[0.0; 6], &[1.0; 4]).unwrap().len(), 4);
        let e = m
            .encode_states(&[0.0; 6], &[1.0; 3])
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 rows of 2 configuration factors"), "{e}");
        let e = m
            .encode_states(&[0.0, f32::NAN, 0.0], &[1.0; 2])
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
    }
}

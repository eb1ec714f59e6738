//! The pieces of representation training's loss computed by hand on row-major slices: each
//! network's pass keeps its layer outputs ([`crate::mlp::Trace`]) and the loss's gradient is
//! worked out term by term, so no candle graph is built (and no gradient is first zeroed, then
//! accumulated, per node, as candle's backward does). The same loss as one candle graph stays
//! in `train.rs` as the reference the tests compare against, and for non-CPU devices.
use super::model::ReprModel;
use crate::linear_op::{self, with_slice, Fused};
use crate::mlp::{Mlp, Trace};
use crate::Result;
use candle_core::backprop::GradStore;
use candle_core::Tensor;
use rand::Rng;
use rand_distr::StandardNormal;

/// The rows [x_i, c_i] of a batch of `batch` rows.
pub(crate) fn rows_with(x: &[f32], c: &[f32], batch: usize) -> Vec<f32> {
    let (xd, cd) = (x.len() / batch, c.len() / batch);
    let mut out = Vec::with_capacity(x.len() + c.len());
    for i in 0..batch {
        out.extend_from_slice(&x[i * xd..(i + 1) * xd]);
        out.extend_from_slice(&c[i * cd..(i + 1) * cd]);
    }
    out
}

/// The first `cols` columns of the rows of `m` (`batch` rows).
fn leading_columns(m: &[f32], batch: usize, cols: usize) -> Vec<f32> {
    let w = m.len() / batch;
    m.chunks(w)
        .flat_map(|r| r[..cols].iter().copied())
        .collect()
}

/// ½‖p − q‖² summed over columns and averaged over `batch` rows, and `weight` times its
/// gradient with respect to p, (p − q)·weight/B.
pub(super) fn half_squared_error(
    p: &[f32],
    q: &[f32],
    batch: usize,
    weight: f32,
) -> (f64, Vec<f32>) {
    let k = weight / batch as f32;
    let mut sum = 0.0f64;
    let grad = p
        .iter()
        .zip(q)
        .map(|(p, q)| {
            let d = p - q;
            sum += (d * d) as f64;
            k * d
        })
        .collect();
    (0.5 * sum / batch as f64, grad)
}

/// A Gaussian encoder's pass on a batch (outputs [mean, raw log-variance]) and its
/// reparameterised sample, as `ReprModel::encode_*` and `Gaussian::sample` compute them.
pub(crate) struct Posterior {
    trace: Trace,
    dim: usize,
    eps: Vec<f32>,
    /// The sample mean + exp(½ logvar)·ε, `[B, dim]`; logvar clamped to [−10, 10].
    pub z: Vec<f32>,
}

impl Posterior {
    /// Φ(x, c) on `batch` rows and a sample, ε drawn from `rng` in `Gaussian::sample`'s order.
    pub(crate) fn encode(
        enc: &Mlp,
        (x, c): (&[f32], &[f32]),
        batch: usize,
        dim: usize,
        rng: &mut impl Rng,
    ) -> Result<Self> {
        let trace = enc.forward_traced(rows_with(x, c, batch), batch)?;
        let eps: Vec<f32> = (0..batch * dim)
            .map(|_| rng.sample(StandardNormal))
            .collect();
        let mut z = Vec::with_capacity(batch * dim);
        for (row, e) in trace.output().chunks(2 * dim).zip(eps.chunks(dim)) {
            for j in 0..dim {
                let logvar = row[dim + j].clamp(-10.0, 10.0);
                z.push(row[j] + (logvar * 0.5).exp() * e[j]);
            }
        }
        Ok(Self { trace, dim, eps, z })
    }

    fn rows(&self) -> usize {
        self.z.len() / self.dim
    }

    /// The posterior means, `[B, dim]`.
    pub(crate) fn means(&self) -> Vec<f32> {
        leading_columns(self.trace.output(), self.rows(), self.dim)
    }

    /// The means when `means`, else the sample (moved out, not copied).
    pub(crate) fn into_code(self, means: bool) -> Vec<f32> {
        if means {
            self.means()
        } else {
            self.z
        }
    }

    /// KL(q ‖ N(0, I)) averaged over rows: ½Σ(μ² + σ² − 1 − log σ²).
    pub(crate) fn kl(&self) -> f64 {
        let d = self.dim;
        let total: f64 = self
            .trace
            .output()
            .chunks(2 * d)
            .flat_map(|row| (0..d).map(move |j| (row[j], row[d + j].clamp(-10.0, 10.0))))
            .map(|(m, lv)| kl_element(m, lv))
            .sum();
        total / self.rows() as f64
    }

    /// [`Posterior::kl`], the KL term with a free-bits floor of `floor` nats on each dimension,
    /// and each dimension's weight in the term's gradient: without a floor (`floor` ≤ 0) the KL
    /// itself and 1 everywhere; with one Σ_d max(`floor`, KL_d), KL_d the dimension's KL
    /// averaged over rows, and 1 where KL_d ≥ `floor`, 0 elsewhere.
    pub(crate) fn kl_term(&self, floor: f64) -> (f64, f64, Vec<f32>) {
        let (d, kl) = (self.dim, self.kl());
        if floor <= 0.0 {
            return (kl, kl, vec![1.0; d]);
        }
        let mut per_dim = vec![0.0f64; d];
        for row in self.trace.output().chunks(2 * d) {
            for (j, kl) in per_dim.iter_mut().enumerate() {
                *kl += kl_element(row[j], row[d + j].clamp(-10.0, 10.0));
            }
        }
        let n = self.rows() as f64;
        let (floored, on): (Vec<f64>, Vec<f32>) = per_dim
            .into_iter()
            .map(|k| k / n)
            .map(|k| (k.max(floor), if k >= floor { 1.0 } else { 0.0 }))
            .unzip();
        (kl, floored.iter().sum(), on)
    }

    /// Back-propagates `dz` (∂loss/∂z), `dmu` (a loss's gradient on the means themselves, where
    /// one reads them) and, per dimension j, `kl_weights[j]`·∂KL_j into the encoder's parameter
    /// gradients (no KL gradient where `kl_weights` is empty): ∂z/∂μ = 1, ∂z/∂logvar = ½σε
    /// (zero where the clamp is active); ∂KL/∂μ = μ/B, ∂KL/∂logvar = ½(σ² − 1)/B.
    pub(crate) fn backward(
        &self,
        enc: &Mlp,
        dz: &[f32],
        dmu: Option<&[f32]>,
        kl_weights: &[f32],
        grads: &mut GradStore,
    ) -> Result<()> {
        let d = self.dim;
        let rows = self.rows() as f32;
        let k: Vec<f32> = (0..d)
            .map(|j| kl_weights.get(j).map_or(0.0, |w| w / rows))
            .collect();
        let out = self.trace.output();
        let mut dout = vec![0.0f32; out.len()];
        for (i, (row, drow)) in out.chunks(2 * d).zip(dout.chunks_mut(2 * d)).enumerate() {
            for j in 0..d {
                let (g, m, raw) = (dz[i * d + j], row[j], row[d + j]);
                drow[j] = g + k[j] * m + dmu.map_or(0.0, |mu| mu[i * d + j]);
                if raw > -10.0 && raw < 10.0 {
                    let sigma = (raw * 0.5).exp();
                    drow[d + j] =
                        0.5 * g * sigma * self.eps[i * d + j] + k[j] * 0.5 * (raw.exp() - 1.0);
                }
            }
        }
        enc.backward_traced(&self.trace, dout, Some(grads), false)?;
        Ok(())
    }
}

/// One coordinate's KL(N(m, e^lv) ‖ N(0, 1)) = ½(m² + e^lv − 1 − lv) (lv already clamped).
fn kl_element(m: f32, lv: f32) -> f64 {
    0.5 * (m * m + lv.exp() - 1.0 - lv) as f64
}

/// ½‖Γ(z, c) − y‖² summed over dimensions and averaged over rows, and `weight`·∂/∂z; Γ's
/// parameter gradients (of `weight` times the term) go into `grads`.
pub(crate) fn reconstruction(
    dec: &Mlp,
    (z, c): (&[f32], &[f32]),
    y: &[f32],
    batch: usize,
    weight: f32,
    grads: &mut GradStore,
) -> Result<(f64, Vec<f32>)> {
    let trace = dec.forward_traced(rows_with(z, c, batch), batch)?;
    let (rec, dy) = half_squared_error(trace.output(), y, batch, weight);
    let dx = dec
        .backward_traced(&trace, dy, Some(grads), true)?
        .expect("the input gradient was asked for");
    Ok((rec, leading_columns(&dx, batch, z.len() / batch)))
}

/// The three codes of a main-step batch, or anything per code (their gradients).
#[derive(Debug, Clone)]
pub(crate) struct Codes<T> {
    /// z_s, the code of s.
    pub state: T,
    /// z_a, the code of a.
    pub action: T,
    /// z_s', the code of s'.
    pub next_state: T,
}

/// The coupling term λ2·½‖F(z_s, z_a) − z_s'‖² (rows averaged) + wd·½‖W_F‖² on the codes.
pub(crate) struct Coupling {
    /// ½‖F(z_s, z_a) − z_s'‖², rows averaged.
    pub dynamics: f64,
    /// The whole term's value.
    pub value: f64,
    /// Its gradients with respect to the three codes.
    pub dz: Codes<Vec<f32>>,
    /// F's parameter gradients.
    pub grads: GradStore,
}

impl Coupling {
    /// The term and its gradients for codes of `batch` rows.
    pub(crate) fn new(
        model: &ReprModel,
        codes: Codes<&[f32]>,
        batch: usize,
        lambda_dyn: f32,
        weight_decay: f32,
    ) -> Result<Self> {
        let (zs, za, zs2) = (codes.state, codes.action, codes.next_state);
        let (w, b) = (&model.dyn_w, &model.dyn_b);
        let (ds, da) = (zs.len() / batch, za.len() / batch);
        let x = rows_with(zs, za, batch);
        let dims = (batch, ds + da, ds);
        let (pred, wv) = with_slice(w, |wv| {
            with_slice(b, |bv| {
                (
                    linear_op::forward(&x, wv, bv, dims, Fused::Identity),
                    wv.to_vec(),
                )
            })
        })??;
        let (dynamics, dpred) = half_squared_error(&pred, zs2, batch, lambda_dyn);
        let l2 = 0.5 * wv.iter().map(|&v| (v * v) as f64).sum::<f64>();
        let (dx, params) = linear_op::backward(
            &x,
            &wv,
            &pred,
            dpred.clone(),
            dims,
            Fused::Identity,
            true,
            true,
        );
        let (mut dw, db) = params.expect("parameter gradients were asked for");
        dw.iter_mut()
            .zip(&wv)
            .for_each(|(g, &v)| *g += weight_decay * v);
        let mut grads = GradStore::default();
        grads.insert(w, Tensor::from_vec(dw, w.dims(), w.device())?);
        grads.insert(b, Tensor::from_vec(db, b.dims(), b.device())?);
        let dx = dx.expect("the input gradient was asked for");
        let dz_a = dx
            .chunks(ds + da)
            .flat_map(|r| r[ds..].iter().copied())
            .collect();
        Ok(Self {
            dynamics,
            value: lambda_dyn as f64 * dynamics + weight_decay as f64 * l2,
            dz: Codes {
                state: leading_columns(&dx, batch, ds),
                action: dz_a,
                next_state: dpred.iter().map(|g| -g).collect(),
            },
            grads,
        })
    }
}

//! Multi-layer perceptrons with orthogonal initialisation (as CleanRL and SB3 initialise PPO).
use crate::linear_op::{with_slice, Fused};
use crate::Result;
use candle_core::backprop::GradStore;
use candle_core::{DType, Device, Tensor, Var};
use candle_nn::VarMap;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Hidden-layer activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// tanh (CleanRL's and SB3's PPO default).
    Tanh,
    /// max(0, x).
    Relu,
    /// exp(x) − 1 below zero, x above.
    Elu,
}

/// A `rows × cols` matrix with orthonormal rows (rows ≤ cols) or columns (rows > cols), times
/// `gain`, from a Gaussian matrix by Gram–Schmidt (the Q of its QR decomposition).
pub fn orthogonal(rows: usize, cols: usize, gain: f64, rng: &mut impl Rng) -> Vec<f32> {
    let (n, m) = if rows <= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    // n vectors of length m, made orthonormal.
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..m).map(|_| rng.sample(StandardNormal)).collect())
        .collect();
    for i in 0..n {
        for j in 0..i {
            let d: f64 = v[i].iter().zip(&v[j]).map(|(a, b)| a * b).sum();
            let vj = v[j].clone();
            v[i].iter_mut().zip(&vj).for_each(|(a, b)| *a -= d * b);
        }
        let norm = v[i].iter().map(|a| a * a).sum::<f64>().sqrt();
        v[i].iter_mut().for_each(|a| *a /= norm);
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let x = if rows <= cols { v[r][c] } else { v[c][r] };
            out[r * cols + c] = (gain * x) as f32;
        }
    }
    out
}

/// Registers a new variable `name` in `vars` with the given values.
pub(crate) fn new_var(
    vars: &VarMap,
    name: &str,
    data: Vec<f32>,
    shape: &[usize],
    dev: &Device,
) -> Result<Tensor> {
    let var = Var::from_tensor(&Tensor::from_vec(data, shape, dev)?.to_dtype(DType::F32)?)?;
    let t = var.as_tensor().clone();
    vars.data()
        .lock()
        .expect("var map lock")
        .insert(name.to_string(), var);
    Ok(t)
}

/// A fully connected network: `sizes[0]` inputs, hidden layers with `act`, linear output.
pub struct Mlp {
    layers: Vec<(Tensor, Tensor)>,
    act: Activation,
}

impl Mlp {
    /// Layers `prefix.{i}.weight` `[out, in]` and `prefix.{i}.bias` in `vars`; hidden weights are
    /// orthogonal with gain √2, the last layer's with `out_gain`; biases start at 0.
    pub fn new(
        vars: &VarMap,
        prefix: &str,
        sizes: &[usize],
        act: Activation,
        out_gain: f64,
        rng: &mut impl Rng,
        dev: &Device,
    ) -> Result<Self> {
        let mut layers = Vec::new();
        for (i, w) in sizes.windows(2).enumerate() {
            let (fan_in, fan_out) = (w[0], w[1]);
            let gain = if i + 2 == sizes.len() {
                out_gain
            } else {
                2f64.sqrt()
            };
            let weight = new_var(
                vars,
                &format!("{prefix}.{i}.weight"),
                orthogonal(fan_out, fan_in, gain, rng),
                &[fan_out, fan_in],
                dev,
            )?;
            let bias = new_var(
                vars,
                &format!("{prefix}.{i}.bias"),
                vec![0.0; fan_out],
                &[fan_out],
                dev,
            )?;
            layers.push((weight, bias));
        }
        Ok(Self { layers, act })
    }

    /// The fused activation of layer `i` (hidden layers `act`, the last one none).
    fn layer_act(&self, i: usize) -> Fused {
        if i + 1 < self.layers.len() {
            match self.act {
                Activation::Tanh => Fused::Tanh,
                Activation::Relu => Fused::Relu,
                Activation::Elu => Fused::Elu,
            }
        } else {
            Fused::Identity
        }
    }

    /// The layers' `(weight [out, in], bias [out])` tensors, first layer first.
    pub(crate) fn layers(&self) -> &[(Tensor, Tensor)] {
        &self.layers
    }

    /// `[B, in] → [B, out]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            h = crate::linear_op::linear_act(&h, w, b, self.layer_act(i))?;
        }
        Ok(h)
    }

    /// [`Mlp::forward`] on a row-major `[batch, in]` slice, without a candle graph: the same
    /// kernels (so the same numbers, bit for bit) without a tensor per layer, for inference in
    /// rollouts (CPU f32 parameters).
    pub fn forward_slice(&self, x: &[f32], batch: usize) -> Result<Vec<f32>> {
        let mut h: Option<Vec<f32>> = None;
        for i in 0..self.layers.len() {
            h = Some(self.layer_slice(i, h.as_deref().unwrap_or(x), batch)?);
        }
        Ok(h.unwrap_or_else(|| x.to_vec()))
    }

    /// [`Mlp::forward`] on a row-major `[batch, in]` slice without a candle graph, keeping every
    /// layer's output for [`Mlp::backward_traced`] (CPU f32 parameters).
    pub(crate) fn forward_traced(&self, x: Vec<f32>, batch: usize) -> Result<Trace> {
        let mut outs: Vec<Vec<f32>> = Vec::with_capacity(self.layers.len());
        for i in 0..self.layers.len() {
            let y = self.layer_slice(i, outs.last().unwrap_or(&x), batch)?;
            outs.push(y);
        }
        Ok(Trace {
            batch,
            input: x,
            outs,
        })
    }

    /// Layer `i` (with its activation) on a row-major `[batch, in]` slice, on the kernels of the
    /// candle op; an error naming the sizes unless `h` holds `batch` whole rows of its input.
    fn layer_slice(&self, i: usize, h: &[f32], batch: usize) -> Result<Vec<f32>> {
        let (w, b) = &self.layers[i];
        let (out, inp) = w.dims2()?;
        if h.len() != batch * inp {
            return Err(candle_core::Error::Msg(format!(
                "layer {i} takes {inp} inputs per row, got {} values for {batch} rows",
                h.len()
            ))
            .into());
        }
        Ok(with_slice(w, |w| {
            with_slice(b, |b| {
                crate::linear_op::forward(h, w, b, (batch, inp, out), self.layer_act(i))
            })
        })??)
    }

    /// Back-propagates `dy` (the gradient with respect to the output of `trace`'s pass),
    /// inserting each weight's and bias's gradient into `grads` if given; returns the gradient
    /// with respect to the input if `want_dx`.
    pub(crate) fn backward_traced(
        &self,
        trace: &Trace,
        mut dy: Vec<f32>,
        mut grads: Option<&mut GradStore>,
        want_dx: bool,
    ) -> Result<Option<Vec<f32>>> {
        for i in (0..self.layers.len()).rev() {
            let (w, b) = &self.layers[i];
            let (out, inp) = w.dims2()?;
            let x = if i == 0 {
                &trace.input
            } else {
                &trace.outs[i - 1]
            };
            let (dx, params) = with_slice(w, |wv| {
                crate::linear_op::backward(
                    x,
                    wv,
                    &trace.outs[i],
                    dy,
                    (trace.batch, inp, out),
                    self.layer_act(i),
                    i > 0 || want_dx,
                    grads.is_some(),
                )
            })?;
            if let (Some(g), Some((dw, db))) = (grads.as_deref_mut(), params) {
                g.insert(w, Tensor::from_vec(dw, (out, inp), w.device())?);
                g.insert(b, Tensor::from_vec(db, out, b.device())?);
            }
            match dx {
                Some(dx) => dy = dx,
                None => return Ok(None),
            }
        }
        Ok(Some(dy))
    }
}

/// The layer outputs of a graph-free forward pass ([`Mlp::forward_traced`]).
pub(crate) struct Trace {
    batch: usize,
    input: Vec<f32>,
    outs: Vec<Vec<f32>>,
}

impl Trace {
    /// The network's output, row-major `[batch, out]`.
    pub(crate) fn output(&self) -> &[f32] {
        self.outs.last().expect("an MLP has at least one layer")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn orthogonal_rows_or_columns() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        for (r, c) in [(4, 7), (7, 4), (5, 5)] {
            let w = orthogonal(r, c, 2.0, &mut rng);
            // W Wᵀ = 4 I (rows ≤ cols) or Wᵀ W = 4 I (rows > cols).
            let (n, m) = if r <= c { (r, c) } else { (c, r) };
            let at = |i: usize, k: usize| if r <= c { w[i * c + k] } else { w[k * c + i] };
            for i in 0..n {
                for j in 0..n {
                    let d: f32 = (0..m).map(|k| at(i, k) * at(j, k)).sum();
                    let want = if i == j { 4.0 } else { 0.0 };
                    assert!((d - want).abs() < 1e-4, "{r}x{c}: ({i},{j}) = {d}");
                }
            }
        }
    }

    #[test]
    fn forward_computes_the_affine_layers() {
        let vars = VarMap::new();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        let mlp = Mlp::new(
            &vars,
            "m",
            &[2, 3, 1],
            Activation::Relu,
            1.0,
            &mut rng,
            &Device::Cpu,
        )
        .unwrap();
        let x = Tensor::new(&[[1.0f32, -2.0]], &Device::Cpu).unwrap();
        let y: f32 = mlp
            .forward(&x)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()[0];
        let (w0, w1) = (
            &mlp.layers[0].0.to_vec2::<f32>().unwrap(),
            &mlp.layers[1].0.to_vec2::<f32>().unwrap(),
        );
        let h: Vec<f32> = (0..3)
            .map(|j| (w0[j][0] * 1.0 + w0[j][1] * -2.0).max(0.0))
            .collect();
        let want: f32 = (0..3).map(|j| w1[0][j] * h[j]).sum();
        assert!((y - want).abs() < 1e-6);
    }

    /// The graph-free pass gives the candle pass's numbers bit for bit (every activation, 1 and
    /// 7 rows), and a buffer that is not whole rows is an error naming its length.
    #[test]
    fn forward_slice_equals_forward_exactly() {
        for act in [Activation::Tanh, Activation::Relu, Activation::Elu] {
            let vars = VarMap::new();
            let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
            let mlp = Mlp::new(
                &vars,
                "m",
                &[5, 16, 16, 2],
                act,
                1.0,
                &mut rng,
                &Device::Cpu,
            )
            .unwrap();
            for rows in [1, 7] {
                let x: Vec<f32> = (0..rows * 5)
                    .map(|k| ((k * 37 % 11) as f32 - 5.0) * 0.3)
                    .collect();
                let t = Tensor::from_slice(&x, (rows, 5), &Device::Cpu).unwrap();
                let want = mlp
                    .forward(&t)
                    .unwrap()
                    .flatten_all()
                    .unwrap()
                    .to_vec1::<f32>()
                    .unwrap();
                let got = mlp.forward_slice(&x, rows).unwrap();
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "{act:?}, {rows} rows");
                assert!(want.iter().any(|&y| y != 0.0));
            }
            let err = mlp.forward_slice(&[0.0; 9], 2).unwrap_err().to_string();
            assert!(err.contains("9 values for 2 rows"), "{err}");
        }
    }
}

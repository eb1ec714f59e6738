//! Adam (Kingma & Ba) with bias correction, over candle variables, with a state that can be
//! saved and restored (for resumable training).
use crate::Result;
use candle_core::{backprop::GradStore, Tensor, Var};

/// Adam with learning rate `lr`, β = (0.9, 0.999) and `eps`, plus global gradient-norm clipping.
pub struct Adam {
    vars: Vec<(String, Var)>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    /// Steps taken (for bias correction).
    pub step: usize,
    /// Learning rate.
    pub lr: f64,
    eps: f64,
    beta1: f64,
    beta2: f64,
}

impl Adam {
    /// An optimiser for `vars` (sorted by name, so its state has a stable layout).
    pub fn new(mut vars: Vec<(String, Var)>, lr: f64, eps: f64) -> Result<Self> {
        vars.sort_by(|a, b| a.0.cmp(&b.0));
        let zeros = |v: &Var| v.as_tensor().zeros_like();
        let m = vars
            .iter()
            .map(|(_, v)| zeros(v))
            .collect::<candle_core::Result<Vec<_>>>()?;
        let v = vars
            .iter()
            .map(|(_, v)| zeros(v))
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            vars,
            m,
            v,
            step: 0,
            lr,
            eps,
            beta1: 0.9,
            beta2: 0.999,
        })
    }

    /// Global L2 norm of the gradients of the optimised variables.
    pub fn grad_norm(&self, grads: &GradStore) -> Result<f64> {
        let mut sq = 0.0f64;
        for (_, var) in &self.vars {
            if let Some(g) = grads.get(var.as_tensor()) {
                sq += g.sqr()?.sum_all()?.to_scalar::<f32>()? as f64;
            }
        }
        Ok(sq.sqrt())
    }

    /// One step; gradients are scaled so their global norm is at most `max_norm` (if given).
    /// Returns the gradient norm before clipping.
    pub fn step(&mut self, grads: &GradStore, max_norm: Option<f64>) -> Result<f64> {
        let norm = self.grad_norm(grads)?;
        let scale = match max_norm {
            Some(c) if norm > c => c / (norm + 1e-6),
            _ => 1.0,
        };
        self.step += 1;
        let (b1, b2) = (self.beta1, self.beta2);
        let c1 = 1.0 - b1.powi(self.step as i32);
        let c2 = 1.0 - b2.powi(self.step as i32);
        for (i, (_, var)) in self.vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            let g = (g * scale)?;
            self.m[i] = ((&self.m[i] * b1)? + (&g * (1.0 - b1))?)?;
            self.v[i] = ((&self.v[i] * b2)? + (g.sqr()? * (1.0 - b2))?)?;
            let m_hat = (&self.m[i] / c1)?;
            let v_hat = (&self.v[i] / c2)?;
            let update = (m_hat / (v_hat.sqrt()? + self.eps)?)?;
            var.set(&(var.as_tensor() - (update * self.lr)?)?)?;
        }
        Ok(norm)
    }

    /// The moment tensors by name (`adam.m.<var>`, `adam.v.<var>`), for checkpoints.
    pub fn state(&self) -> Vec<(String, Tensor)> {
        let mut out = Vec::new();
        for (i, (name, _)) in self.vars.iter().enumerate() {
            out.push((format!("adam.m.{name}"), self.m[i].clone()));
            out.push((format!("adam.v.{name}"), self.v[i].clone()));
        }
        out
    }

    /// Restores moments saved by [`Adam::state`]; `lookup` returns a saved tensor by name.
    pub fn restore(
        &mut self,
        step: usize,
        lookup: impl Fn(&str) -> Option<Tensor>,
    ) -> std::result::Result<(), String> {
        for (i, (name, var)) in self.vars.iter().enumerate() {
            for (which, slot) in [("m", &mut self.m[i]), ("v", &mut self.v[i])] {
                let key = format!("adam.{which}.{name}");
                let t = lookup(&key).ok_or_else(|| format!("missing optimiser state '{key}'"))?;
                if t.dims() != var.as_tensor().dims() {
                    return Err(format!(
                        "optimiser state '{key}' has shape {:?}, expected {:?}",
                        t.dims(),
                        var.as_tensor().dims()
                    ));
                }
                *slot = t;
            }
        }
        self.step = step;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    /// The first Adam step moves every parameter by lr·sign(g) (m̂ = g, v̂ = g², eps negligible).
    #[test]
    fn first_step_is_lr_times_sign() {
        let w = Var::from_tensor(&Tensor::new(&[1.0f32, -2.0], &Device::Cpu).unwrap()).unwrap();
        let mut opt = Adam::new(vec![("w".into(), w.clone())], 0.1, 1e-8).unwrap();
        // loss = 3·w0 − 5·w1 → g = (3, −5).
        let loss = (w.as_tensor().get(0).unwrap() * 3.0)
            .unwrap()
            .sub(&(w.as_tensor().get(1).unwrap() * 5.0).unwrap())
            .unwrap();
        let norm = opt.step(&loss.backward().unwrap(), None).unwrap();
        assert!((norm - 34f64.sqrt()).abs() < 1e-5);
        let after = w.as_tensor().to_vec1::<f32>().unwrap();
        assert!(
            (after[0] - 0.9).abs() < 1e-6 && (after[1] - -1.9).abs() < 1e-6,
            "{after:?}"
        );
    }

    #[test]
    fn clipping_scales_the_gradient_norm() {
        let w = Var::from_tensor(&Tensor::new(&[0.0f32, 0.0], &Device::Cpu).unwrap()).unwrap();
        let mut opt = Adam::new(vec![("w".into(), w.clone())], 0.1, 1e-8).unwrap();
        let loss = (w.as_tensor().get(0).unwrap() * 30.0)
            .unwrap()
            .add(&(w.as_tensor().get(1).unwrap() * 40.0).unwrap())
            .unwrap();
        let grads = loss.backward().unwrap();
        // Norm 50 clipped to 0.5: the first step is still lr·sign(g) (Adam is scale-free) —
        // check the clip through the second moment instead.
        opt.step(&grads, Some(0.5)).unwrap();
        let v = opt.v[0].to_vec1::<f32>().unwrap();
        // v = (1 − β2)·(g·0.5/50)² = 0.001·(0.3², 0.4²).
        assert!(
            (v[0] - 0.001 * 0.09).abs() < 1e-7 && (v[1] - 0.001 * 0.16).abs() < 1e-7,
            "{v:?}"
        );
    }
}

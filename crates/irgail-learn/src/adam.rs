//! Adam (Kingma & Ba) with bias correction, over candle variables, with a state that can be
//! saved and restored (for resumable training).
use crate::Result;
use candle_core::{backprop::GradStore, Tensor, Var};
use candle_nn::VarMap;

/// The variables of a var map with their names.
pub(crate) fn named_vars(v: &VarMap) -> Vec<(String, candle_core::Var)> {
    v.data()
        .lock()
        .expect("var map lock")
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// Adam with learning rate `lr`, β = (0.9, 0.999) and `eps`, plus global gradient-norm clipping.
///
/// The arithmetic runs on plain `f32` slices (one pass per variable) rather than as a dozen small
/// tensor operations per variable: for PPO's small networks that is most of an update's cost.
pub struct Adam {
    vars: Vec<(String, Var)>,
    /// The parameters' values, kept here so that a step needs no copy out of the tensors. Only
    /// this optimiser may change the variables (or `restore` must be called after a change).
    params: Vec<Vec<f32>>,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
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
        let m: Vec<Vec<f32>> = vars
            .iter()
            .map(|(_, v)| vec![0.0; v.as_tensor().elem_count()])
            .collect();
        let params = read_params(&vars)?;
        Ok(Self {
            params,
            v: m.clone(),
            m,
            vars,
            step: 0,
            lr,
            eps,
            beta1: 0.9,
            beta2: 0.999,
        })
    }

    /// Each variable's gradient: the sum of its gradients in `stores` (none if in none).
    pub(crate) fn grads(&self, stores: &[&GradStore]) -> Result<Vec<Option<Vec<f32>>>> {
        let mut out = Vec::with_capacity(self.vars.len());
        for (_, var) in &self.vars {
            let mut sum: Option<Vec<f32>> = None;
            for g in stores.iter().filter_map(|s| s.get(var.as_tensor())) {
                let g = g.flatten_all()?.to_vec1::<f32>()?;
                match &mut sum {
                    None => sum = Some(g),
                    Some(acc) => acc.iter_mut().zip(&g).for_each(|(a, b)| *a += b),
                }
            }
            out.push(sum);
        }
        Ok(out)
    }

    /// Global L2 norm of the gradients of the optimised variables.
    pub fn grad_norm(&self, grads: &GradStore) -> Result<f64> {
        Ok(norm(&self.grads(&[grads])?))
    }

    /// One step; gradients are scaled so their global norm is at most `max_norm` (if given).
    /// Returns the gradient norm before clipping.
    pub fn step(&mut self, grads: &GradStore, max_norm: Option<f64>) -> Result<f64> {
        self.step_sum(&[grads], max_norm)
    }

    /// [`Adam::step`] on the sum of several losses' gradients, each back-propagated on its own
    /// (e.g. on different threads).
    pub fn step_sum(&mut self, stores: &[&GradStore], max_norm: Option<f64>) -> Result<f64> {
        let gs = self.grads(stores)?;
        let total = norm(&gs);
        let scale = match max_norm {
            Some(c) if total > c => c / (total + 1e-6),
            _ => 1.0,
        } as f32;
        self.step += 1;
        let (b1, b2) = (self.beta1 as f32, self.beta2 as f32);
        let c1 = 1.0 - self.beta1.powi(self.step as i32);
        let c2 = 1.0 - self.beta2.powi(self.step as i32);
        // θ −= lr·m̂/(√v̂ + ε), with m̂ = m/c1, v̂ = v/c2.
        let (step_size, eps) = ((self.lr / c1) as f32, self.eps as f32);
        let inv_sqrt_c2 = (1.0 / c2.sqrt()) as f32;
        for (i, g) in gs.iter().enumerate() {
            let Some(g) = g else { continue };
            let var = &self.vars[i].1;
            let (p, m, v) = (&mut self.params[i], &mut self.m[i], &mut self.v[i]);
            // Zipped iterators (no bounds checks) let the compiler vectorise this loop.
            for (((pk, mk), vk), &gk) in p
                .iter_mut()
                .zip(m.iter_mut())
                .zip(v.iter_mut())
                .zip(g.iter())
            {
                let gk = gk * scale;
                *mk = b1 * *mk + (1.0 - b1) * gk;
                *vk = b2 * *vk + (1.0 - b2) * gk * gk;
                *pk -= step_size * *mk / (vk.sqrt() * inv_sqrt_c2 + eps);
            }
            var.set(&Tensor::from_vec(
                p.clone(),
                var.as_tensor().shape(),
                var.as_tensor().device(),
            )?)?;
        }
        Ok(total)
    }

    /// The moment tensors by name (`adam.m.<var>`, `adam.v.<var>`), for checkpoints.
    pub fn state(&self) -> Result<Vec<(String, Tensor)>> {
        let mut out = Vec::new();
        for (i, (name, var)) in self.vars.iter().enumerate() {
            let (shape, dev) = (var.as_tensor().shape(), var.as_tensor().device());
            out.push((
                format!("adam.m.{name}"),
                Tensor::from_vec(self.m[i].clone(), shape, dev)?,
            ));
            out.push((
                format!("adam.v.{name}"),
                Tensor::from_vec(self.v[i].clone(), shape, dev)?,
            ));
        }
        Ok(out)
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
                *slot = t
                    .flatten_all()
                    .and_then(|t| t.to_vec1::<f32>())
                    .map_err(|e| e.to_string())?;
            }
        }
        self.step = step;
        // The variables were (re)loaded: take their values.
        self.params = read_params(&self.vars).map_err(|e| e.to_string())?;
        Ok(())
    }
}

fn read_params(vars: &[(String, Var)]) -> Result<Vec<Vec<f32>>> {
    vars.iter()
        .map(|(_, v)| Ok(v.as_tensor().flatten_all()?.to_vec1::<f32>()?))
        .collect()
}

fn norm(gs: &[Option<Vec<f32>>]) -> f64 {
    gs.iter()
        .flatten()
        .flat_map(|g| g.iter())
        .map(|&x| (x as f64) * (x as f64))
        .sum::<f64>()
        .sqrt()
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
        let v = opt.v[0].clone();
        // v = (1 − β2)·(g·0.5/50)² = 0.001·(0.3², 0.4²).
        assert!(
            (v[0] - 0.001 * 0.09).abs() < 1e-7 && (v[1] - 0.001 * 0.16).abs() < 1e-7,
            "{v:?}"
        );
    }
}

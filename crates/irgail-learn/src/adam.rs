//! Adam (Kingma & Ba) with bias correction, over candle variables, with a state that can be
//! saved and restored (for resumable training).
use crate::Result;
use candle_core::{backprop::GradStore, Tensor, Var};
use candle_nn::VarMap;
use irgail_core::fork_join::{both, ForkJoin};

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
        Ok(sum_parts(self.read_all(stores)?, self.vars.len()))
    }

    fn read_all(&self, stores: &[&GradStore]) -> Result<Vec<GradPart>> {
        stores.iter().map(|s| self.read_grads(s)).collect()
    }

    /// The gradients in one loss's `store`, read out for [`Adam::step_parts`], together with the
    /// sum of squares of the leading variables it holds. Takes `&self`, so each loss's thread can
    /// read its own gradients (and start the norm) while another thread is still
    /// back-propagating.
    pub fn read_grads(&self, store: &GradStore) -> Result<GradPart> {
        let mut grads = Vec::with_capacity(self.vars.len());
        for (_, var) in &self.vars {
            grads.push(match store.get(var.as_tensor()) {
                Some(g) => Some(g.flatten_all()?.to_vec1::<f32>()?),
                None => None,
            });
        }
        let lead = grads.iter().take_while(|g| g.is_some()).count();
        let lead_sq = sum_squares(grads[..lead].iter().flatten(), -0.0);
        Ok(GradPart {
            grads,
            lead,
            lead_sq,
        })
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
        let parts = self.read_all(stores)?;
        self.step_parts(parts, max_norm, None)
    }

    /// [`Adam::step_sum`] on gradients already read out with [`Adam::read_grads`]; the result is
    /// the same, bit for bit. With a `pool` of two threads, the variables whose gradient comes
    /// from `parts[1]` are updated on the pool's worker and the rest on the calling thread, so
    /// put the loss computed on the worker second: its variables then stay in that core's cache.
    pub fn step_parts(
        &mut self,
        parts: Vec<GradPart>,
        max_norm: Option<f64>,
        pool: Option<&ForkJoin>,
    ) -> Result<f64> {
        let nvars = self.vars.len();
        if let Some(p) = parts.iter().find(|p| p.grads.len() != nvars) {
            return Err(candle_core::Error::Msg(format!(
                "a gradient part read for {} variables was given to an optimiser of {nvars}",
                p.grads.len()
            ))
            .into());
        }
        // The norm is one sequential sum in variable order. Part 0's sum over its leading
        // variables is that sum's first stretch when no other part adds to those variables.
        let (start, mut sq) = match parts.first() {
            Some(p0)
                if parts[1..]
                    .iter()
                    .all(|p| p.grads[..p0.lead].iter().all(Option::is_none)) =>
            {
                (p0.lead, p0.lead_sq)
            }
            _ => (0, -0.0),
        };
        let worker_vars: Vec<bool> = (0..nvars)
            .map(|i| {
                parts.first().is_some_and(|p| p.grads[i].is_none())
                    && parts.get(1).is_some_and(|p| p.grads[i].is_some())
            })
            .collect();
        let gs = sum_parts(parts, nvars);
        sq = sum_squares(gs[start..].iter().flatten(), sq);
        let total = sq.sqrt();
        let scale = match max_norm {
            Some(c) if total > c => c / (total + 1e-6),
            _ => 1.0,
        } as f32;
        self.step += 1;
        let c1 = 1.0 - self.beta1.powi(self.step as i32);
        let c2 = 1.0 - self.beta2.powi(self.step as i32);
        // θ −= lr·m̂/(√v̂ + ε), with m̂ = m/c1, v̂ = v/c2.
        let k = Constants {
            scale,
            b1: self.beta1 as f32,
            b2: self.beta2 as f32,
            step_size: (self.lr / c1) as f32,
            eps: self.eps as f32,
            inv_sqrt_c2: (1.0 / c2.sqrt()) as f32,
        };
        let (mut here, mut there) = (Vec::new(), Vec::new());
        let slots = self
            .vars
            .iter()
            .zip(self.params.iter_mut())
            .zip(self.m.iter_mut().zip(self.v.iter_mut()))
            .zip(gs.iter().zip(&worker_vars));
        for ((((_, var), p), (m, v)), (g, &on_worker)) in slots {
            if let Some(g) = g {
                let slot = Slot { var, p, m, v, g };
                if on_worker {
                    there.push(slot)
                } else {
                    here.push(slot)
                }
            }
        }
        let update = |slots: Vec<Slot<'_>>| -> Result<()> {
            slots.into_iter().try_for_each(|s| s.update(&k))
        };
        let (a, b) = both(pool, || update(there), || update(here));
        a?;
        b?;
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
    sum_squares(gs.iter().flatten(), -0.0).sqrt()
}

/// `init` plus the squares of every element, added one at a time in order (in f64: the order
/// is part of the result, which is why [`Adam::step_parts`] keeps it).
fn sum_squares<'a>(gs: impl Iterator<Item = &'a Vec<f32>>, init: f64) -> f64 {
    gs.flat_map(|g| g.iter())
        .fold(init, |acc, &x| acc + (x as f64) * (x as f64))
}

/// Per variable, the sum of its gradients over `parts`, in part order.
fn sum_parts(parts: Vec<GradPart>, nvars: usize) -> Vec<Option<Vec<f32>>> {
    let mut out: Vec<Option<Vec<f32>>> = vec![None; nvars];
    for part in parts {
        for (acc, g) in out.iter_mut().zip(part.grads) {
            match (acc.as_mut(), g) {
                (_, None) => {}
                (None, Some(g)) => *acc = Some(g),
                (Some(a), Some(g)) => a.iter_mut().zip(&g).for_each(|(a, b)| *a += b),
            }
        }
    }
    out
}

/// One loss's gradients, as [`Adam::read_grads`] reads them.
pub struct GradPart {
    /// Per optimised variable (in the optimiser's order), its gradient in this loss.
    grads: Vec<Option<Vec<f32>>>,
    /// How many leading variables have a gradient here.
    lead: usize,
    /// The sum of squares of those leading variables' gradients.
    lead_sq: f64,
}

/// The per-step numbers of one Adam update.
struct Constants {
    scale: f32,
    b1: f32,
    b2: f32,
    step_size: f32,
    eps: f32,
    inv_sqrt_c2: f32,
}

/// One variable's share of a step: the variable, its values, moments and gradient.
struct Slot<'a> {
    var: &'a Var,
    p: &'a mut Vec<f32>,
    m: &'a mut Vec<f32>,
    v: &'a mut Vec<f32>,
    g: &'a [f32],
}

impl Slot<'_> {
    fn update(self, k: &Constants) -> Result<()> {
        let Constants {
            scale,
            b1,
            b2,
            step_size,
            eps,
            inv_sqrt_c2,
        } = *k;
        // Zipped iterators (no bounds checks) let the compiler vectorise this loop.
        for (((pk, mk), vk), &gk) in self
            .p
            .iter_mut()
            .zip(self.m.iter_mut())
            .zip(self.v.iter_mut())
            .zip(self.g.iter())
        {
            let gk = gk * scale;
            *mk = b1 * *mk + (1.0 - b1) * gk;
            *vk = b2 * *vk + (1.0 - b2) * gk * gk;
            *pk -= step_size * *mk / (vk.sqrt() * inv_sqrt_c2 + eps);
        }
        let t = self.var.as_tensor();
        self.var
            .set(&Tensor::from_vec(self.p.clone(), t.shape(), t.device())?)?;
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
        let v = opt.v[0].clone();
        // v = (1 − β2)·(g·0.5/50)² = 0.001·(0.3², 0.4²).
        assert!(
            (v[0] - 0.001 * 0.09).abs() < 1e-7 && (v[1] - 0.001 * 0.16).abs() < 1e-7,
            "{v:?}"
        );
    }

    /// The reference step, written out plainly: per variable the sum of its gradients, the
    /// norm as one sequential f64 sum in variable order, then the element-wise update.
    fn reference_step(
        state: &mut [(Vec<f32>, Vec<f32>, Vec<f32>)],
        grads: &[Vec<f32>],
        step: i32,
        clip: f64,
    ) {
        let total = grads
            .iter()
            .flatten()
            .map(|&x| (x as f64) * (x as f64))
            .sum::<f64>()
            .sqrt();
        let scale = if total > clip {
            clip / (total + 1e-6)
        } else {
            1.0
        } as f32;
        let (b1, b2) = (0.9f32, 0.999f32);
        let c1 = 1.0 - 0.9f64.powi(step);
        let c2 = 1.0 - 0.999f64.powi(step);
        let (step_size, eps, inv) = ((0.05 / c1) as f32, 1e-8f32, (1.0 / c2.sqrt()) as f32);
        for ((p, m, v), g) in state.iter_mut().zip(grads) {
            for k in 0..p.len() {
                let gk = g[k] * scale;
                m[k] = b1 * m[k] + (1.0 - b1) * gk;
                v[k] = b2 * v[k] + (1.0 - b2) * gk * gk;
                p[k] -= step_size * m[k] / (v[k].sqrt() * inv + eps);
            }
        }
    }

    /// Variables "a", "b", "c" (given out of order); one loss on a and c, one on b and
    /// (optionally) a as well. Three steps of the optimiser, the split path (gradients read per
    /// loss, the update on two threads) or the serial one, against the reference. Returns the
    /// optimiser's parameters, moments and the variables' values, and the reference's.
    fn split_run(shared_a: bool, parallel: bool, clip: f64) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
        let dev = Device::Cpu;
        let init = [
            vec![0.3f32, -1.2, 2.5],
            vec![1.0, 0.5],
            vec![-0.7, 0.1, 0.9, 1.4],
        ];
        let var = |x: &[f32]| Var::from_tensor(&Tensor::new(x, &dev).unwrap()).unwrap();
        let (a, b, c) = (var(&init[0]), var(&init[1]), var(&init[2]));
        let vars = vec![
            ("c".into(), c.clone()),
            ("a".into(), a.clone()),
            ("b".into(), b.clone()),
        ];
        let mut opt = Adam::new(vars, 0.05, 1e-8).unwrap();
        let mut reference: Vec<_> = init
            .iter()
            .map(|p| (p.clone(), vec![0.0; p.len()], vec![0.0; p.len()]))
            .collect();
        let pool = ForkJoin::new(2).unwrap();
        for step in 1..=3 {
            let l1 = (a.as_tensor().sqr().unwrap().sum_all().unwrap()
                + c.as_tensor().exp().unwrap().sum_all().unwrap())
            .unwrap();
            let mut l2 = (b.as_tensor() * 3.0)
                .unwrap()
                .sqr()
                .unwrap()
                .sum_all()
                .unwrap();
            if shared_a {
                l2 = (l2 + a.as_tensor().sin().unwrap().sum_all().unwrap()).unwrap();
            }
            let (g1, g2) = (l1.backward().unwrap(), l2.backward().unwrap());
            // The reference's gradients: part 1's then part 2's, summed per variable.
            let read =
                |g: &GradStore, v: &Var| g.get(v.as_tensor()).map(|t| t.to_vec1::<f32>().unwrap());
            let summed: Vec<Vec<f32>> = [&a, &b, &c]
                .iter()
                .map(|v| match (read(&g1, v), read(&g2, v)) {
                    (Some(x), Some(y)) => x.iter().zip(&y).map(|(x, y)| x + y).collect(),
                    (Some(x), None) | (None, Some(x)) => x,
                    (None, None) => unreachable!("every variable has a gradient"),
                })
                .collect();
            reference_step(&mut reference, &summed, step, clip);
            if parallel {
                let parts = vec![opt.read_grads(&g1).unwrap(), opt.read_grads(&g2).unwrap()];
                opt.step_parts(parts, Some(clip), Some(&pool)).unwrap();
            } else {
                opt.step_sum(&[&g1, &g2], Some(clip)).unwrap();
            }
        }
        let mut ours = opt.params.clone();
        ours.extend(opt.m.clone());
        ours.extend(opt.v.clone());
        for x in [&a, &b, &c] {
            ours.push(x.as_tensor().to_vec1::<f32>().unwrap());
        }
        let mut theirs: Vec<Vec<f32>> = reference.iter().map(|r| r.0.clone()).collect();
        theirs.extend(reference.iter().map(|r| r.1.clone()));
        theirs.extend(reference.iter().map(|r| r.2.clone()));
        theirs.extend(reference.iter().map(|r| r.0.clone()));
        (ours, theirs)
    }

    /// The serial and the split step (the norm started in the first part, the update shared
    /// between two threads) both give the reference's numbers bit for bit, with and without
    /// clipping, and when both losses reach the leading variable (so part 0's partial norm
    /// cannot be used).
    #[test]
    fn split_and_serial_steps_equal_the_reference_exactly() {
        let bits = |v: &Vec<Vec<f32>>| -> Vec<Vec<u32>> {
            v.iter()
                .map(|x| x.iter().map(|f| f.to_bits()).collect())
                .collect()
        };
        for shared_a in [false, true] {
            for clip in [0.1, 1e9] {
                for parallel in [false, true] {
                    let (ours, reference) = split_run(shared_a, parallel, clip);
                    assert_eq!(
                        bits(&ours),
                        bits(&reference),
                        "shared_a {shared_a}, clip {clip}, parallel {parallel}"
                    );
                    // The runs moved the parameters (the comparison is not of untouched values).
                    assert_ne!(ours[0], vec![0.3, -1.2, 2.5]);
                }
            }
        }
    }

    /// Part 0's partial norm covers only its leading run of variables, and the total norm is the
    /// square root of the sum of all squares whichever part holds which variable.
    #[test]
    fn read_grads_records_the_leading_run() {
        let dev = Device::Cpu;
        let a = Var::from_tensor(&Tensor::new(&[1.0f32, 2.0], &dev).unwrap()).unwrap();
        let b = Var::from_tensor(&Tensor::new(&[4.0f32], &dev).unwrap()).unwrap();
        let opt = Adam::new(
            vec![("a".into(), a.clone()), ("b".into(), b.clone())],
            0.1,
            1e-8,
        )
        .unwrap();
        // d/da (3a0 + 4a1) = (3, 4); b has no gradient in this loss.
        let l = (a.as_tensor() * 1.0).unwrap();
        let l = ((l.get(0).unwrap() * 3.0).unwrap() + (l.get(1).unwrap() * 4.0).unwrap()).unwrap();
        let part = opt.read_grads(&l.backward().unwrap()).unwrap();
        assert_eq!((part.lead, part.lead_sq), (1, 25.0));
        // 12·b: gradient 12, not leading (a comes first).
        let part_b = linear_part(&opt, &b, 12.0);
        assert_eq!(part_b.lead, 0);
        let mut opt = opt;
        let total = opt.step_parts(vec![part, part_b], None, None).unwrap();
        assert_eq!(total, 13.0);
    }

    /// `opt`'s reading of the gradients of k·Σx.
    fn linear_part(opt: &Adam, x: &Var, k: f64) -> GradPart {
        let loss = (x.as_tensor() * k).unwrap().sum_all().unwrap();
        opt.read_grads(&loss.backward().unwrap()).unwrap()
    }

    /// Gradients read by one optimiser given to another of a different size: an error naming
    /// both sizes, and nothing changed.
    #[test]
    fn parts_of_another_optimiser_are_an_error() {
        let dev = Device::Cpu;
        let a = Var::from_tensor(&Tensor::new(&[1.0f32], &dev).unwrap()).unwrap();
        let b = Var::from_tensor(&Tensor::new(&[2.0f32], &dev).unwrap()).unwrap();
        let one = Adam::new(vec![("a".into(), a.clone())], 0.1, 1e-8).unwrap();
        let mut two = Adam::new(vec![("a".into(), a.clone()), ("b".into(), b)], 0.1, 1e-8).unwrap();
        let part = linear_part(&one, &a, 3.0);
        let err = two
            .step_parts(vec![part], None, None)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("read for 1 variables") && err.contains("of 2"),
            "{err}"
        );
        assert_eq!(two.step, 0);
        assert_eq!(a.as_tensor().to_vec1::<f32>().unwrap(), vec![1.0]);
    }
}

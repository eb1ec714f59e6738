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
use candle_core::{backprop::GradStore, Device, Tensor, D};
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

/// The bound on one batch computed by hand ([`Mine::descent_terms`]).
pub struct MineTerms {
    /// The bound's value (the MI estimate).
    pub estimate: f64,
    /// The surrogate's value.
    pub surrogate: f64,
    /// ∂surrogate/∂z `[B, dz]` (when asked for).
    pub dz: Option<Vec<f32>>,
}

impl Mine {
    /// T's scores on the joint rows (z_i, c_i) and, after them, the marginal rows (z_i, c_π(i)),
    /// π drawn from `rng` as in [`Mine::eval`]: one graph-free pass over 2B rows.
    fn traced_scores(
        &self,
        z: &[f32],
        c: &[f32],
        batch: usize,
        rng: &mut impl Rng,
    ) -> Result<crate::mlp::Trace> {
        if batch == 0 || !z.len().is_multiple_of(batch) || !c.len().is_multiple_of(batch) {
            return Err(candle_core::Error::Msg(format!(
                "MINE batch of {batch} rows: z has {} values, c {}",
                z.len(),
                c.len()
            ))
            .into());
        }
        let (dz, dc) = (z.len() / batch, c.len() / batch);
        let mut perm: Vec<u32> = (0..batch as u32).collect();
        perm.shuffle(rng);
        let mut x = Vec::with_capacity(2 * batch * (dz + dc));
        for half in 0..2 {
            for i in 0..batch {
                let j = if half == 0 { i } else { perm[i] as usize };
                x.extend_from_slice(&z[i * dz..(i + 1) * dz]);
                x.extend_from_slice(&c[j * dc..(j + 1) * dc]);
            }
        }
        self.t.forward_traced(x, 2 * batch)
    }

    /// The bound, the surrogate and ∂surrogate/∂T on the 2B scores of [`Mine::traced_scores`],
    /// moving the average as [`Mine::eval`] does. ∂/∂T is 1/B on every joint row and, on
    /// marginal row i, −e^{T_i}/(B·ma) (DV) or −e^{T_i − 1}/B (f-divergence).
    fn bound(&mut self, t: &[f32], update_average: bool) -> (f64, f64, Vec<f32>) {
        let batch = t.len() / 2;
        let (joint, marg) = t.split_at(batch);
        let inv_b = 1.0 / batch as f32;
        let mean_joint = joint.iter().map(|&v| v as f64).sum::<f64>() / batch as f64;
        let mut dt = vec![inv_b; 2 * batch];
        match self.bound {
            MineBound::DonskerVaradhan => {
                let exps: Vec<f32> = marg.iter().map(|t| t.exp()).collect();
                let e = exps.iter().map(|&v| v as f64).sum::<f64>() / batch as f64;
                let ma = match self.ma {
                    None => e,
                    Some(m) => (1.0 - self.ma_rate) * m + self.ma_rate * e,
                };
                if update_average || self.ma.is_none() {
                    self.ma = Some(ma);
                }
                let k = inv_b / ma as f32;
                for (d, v) in dt[batch..].iter_mut().zip(&exps) {
                    *d = -v * k;
                }
                (mean_joint - e.ln(), mean_joint - e / ma, dt)
            }
            MineBound::FDivergence => {
                let mut e = 0.0f64;
                for (d, t) in dt[batch..].iter_mut().zip(marg) {
                    let v = (t - 1.0).exp();
                    e += v as f64;
                    *d = -v * inv_b;
                }
                let est = mean_joint - e / batch as f64;
                (est, est, dt)
            }
        }
    }

    /// The gradient of −surrogate with respect to T's parameters on a batch (`z [B, dz]`, `c
    /// [B, dc]`, row-major), as [`Mine::eval`] with `update_average` followed by a candle
    /// backward pass would give it (same permutation from `rng`, same moving-average update),
    /// but computed by hand on slices: joint and marginal rows go through T as one batch, and
    /// no graph is built. The T steps are four of every five passes of representation training.
    pub fn ascent_gradient(
        &mut self,
        z: &[f32],
        c: &[f32],
        batch: usize,
        rng: &mut impl Rng,
    ) -> Result<GradStore> {
        let trace = self.traced_scores(z, c, batch, rng)?;
        let (_, _, mut dt) = self.bound(trace.output(), true);
        dt.iter_mut().for_each(|d| *d = -*d);
        let mut grads = GradStore::default();
        self.t
            .backward_traced(&trace, dt, Some(&mut grads), false)?;
        Ok(grads)
    }

    /// The bound and surrogate on a batch for the encoders' step, as [`Mine::eval`] without
    /// `update_average`, by hand; with `want_dz`, also ∂surrogate/∂z through T (frozen: no
    /// parameter gradients), each z_i getting its joint and its marginal row's share.
    pub fn descent_terms(
        &mut self,
        z: &[f32],
        c: &[f32],
        batch: usize,
        rng: &mut impl Rng,
        want_dz: bool,
    ) -> Result<MineTerms> {
        let trace = self.traced_scores(z, c, batch, rng)?;
        let (estimate, surrogate, dt) = self.bound(trace.output(), false);
        let dz = if want_dz {
            let dx = self
                .t
                .backward_traced(&trace, dt, None, true)?
                .expect("the input gradient was asked for");
            let (zd, w) = (z.len() / batch, dx.len() / (2 * batch));
            let mut dz = Vec::with_capacity(z.len());
            for i in 0..batch {
                let (joint, marg) = (&dx[i * w..i * w + zd], &dx[(batch + i) * w..]);
                dz.extend(joint.iter().zip(&marg[..zd]).map(|(p, q)| p + q));
            }
            Some(dz)
        } else {
            None
        };
        Ok(MineTerms {
            estimate,
            surrogate,
            dz,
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

    /// A small T (z of 3, c of 2, hidden 16-8 ELU) with the given bound, initialised from `seed`
    /// (so that two calls give the same network).
    fn twin(bound: MineBound, seed: u64) -> Mine {
        let spec = MineSpec {
            hidden: &[16, 8],
            activation: Activation::Elu,
            bound,
            ma_rate: 0.01,
        };
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        Mine::new(3, 2, &spec, &mut rng, &Device::Cpu).unwrap()
    }

    fn normals(rng: &mut rand_pcg::Pcg64, n: usize) -> Vec<f32> {
        (0..n)
            .map(|_| rng.sample::<f32, _>(StandardNormal))
            .collect()
    }

    /// The hand-written T gradient equals candle's gradient of −surrogate (same permutation,
    /// same moving average), for both bounds and over consecutive steps (the average moves).
    #[test]
    fn the_hand_written_ascent_gradient_is_candles() {
        for bound in [MineBound::DonskerVaradhan, MineBound::FDivergence] {
            let (mut by_graph, mut by_hand) = (twin(bound, 4), twin(bound, 4));
            let (dev, mut data_rng) = (Device::Cpu, rand_pcg::Pcg64::seed_from_u64(9));
            let b = 37;
            for step in 0..3 {
                let (z, c) = (normals(&mut data_rng, b * 3), normals(&mut data_rng, b * 2));
                let (zt, ct) = (
                    Tensor::from_vec(z.clone(), (b, 3), &dev).unwrap(),
                    Tensor::from_vec(c.clone(), (b, 2), &dev).unwrap(),
                );
                let mut rng1 = rand_pcg::Pcg64::seed_from_u64(step);
                let mut rng2 = rand_pcg::Pcg64::seed_from_u64(step);
                let e = by_graph.eval(&zt, &ct, &mut rng1, true).unwrap();
                let g1 = e.surrogate.neg().unwrap().backward().unwrap();
                let g2 = by_hand.ascent_gradient(&z, &c, b, &mut rng2).unwrap();
                let (ma1, ma2) = (by_graph.moving_average(), by_hand.moving_average());
                match bound {
                    MineBound::DonskerVaradhan => {
                        let (a, h) = (ma1.unwrap(), ma2.unwrap());
                        assert!((a - h).abs() < 1e-5 * a, "moving average {a} vs {h}");
                    }
                    MineBound::FDivergence => assert_eq!((ma1, ma2), (None, None)),
                }
                let vars1 = by_graph.vars.data().lock().unwrap().clone();
                let vars2 = by_hand.vars.data().lock().unwrap().clone();
                assert_eq!(vars1.len(), 6);
                for (name, v1) in &vars1 {
                    let flat = |g: &Tensor| g.flatten_all().unwrap().to_vec1::<f32>().unwrap();
                    let a = flat(g1.get(v1.as_tensor()).unwrap());
                    let h = flat(g2.get(vars2[name].as_tensor()).unwrap());
                    let scale = a.iter().map(|v| v.abs()).fold(0.0, f32::max);
                    let gap = a
                        .iter()
                        .zip(&h)
                        .map(|(p, q)| (p - q).abs())
                        .fold(0.0, f32::max);
                    eprintln!("{bound:?} {name} step {step}: largest {scale:.3e}, gap {gap:.1e}");
                    // f32 sums of 2B terms of size ~1/B: agreement to ~1e-7 absolute.
                    assert!(
                        a.len() == h.len() && gap < 1e-4 * scale + 1e-7,
                        "{bound:?} {name} step {step}: largest {scale}, gap {gap}"
                    );
                }
            }
        }
    }

    /// The encoders' side by hand: values of the bound and surrogate and ∂surrogate/∂z equal
    /// candle's (z a variable, T frozen), for both bounds; the moving average stays put after
    /// its first batch, as in `eval` without `update_average`.
    #[test]
    fn the_hand_written_code_gradient_is_candles() {
        for bound in [MineBound::DonskerVaradhan, MineBound::FDivergence] {
            let (mut by_graph, mut by_hand) = (twin(bound, 5), twin(bound, 5));
            let (dev, mut data_rng) = (Device::Cpu, rand_pcg::Pcg64::seed_from_u64(10));
            let b = 29;
            for step in 0..3 {
                let (z, c) = (normals(&mut data_rng, b * 3), normals(&mut data_rng, b * 2));
                let zv = candle_core::Var::from_tensor(
                    &Tensor::from_vec(z.clone(), (b, 3), &dev).unwrap(),
                )
                .unwrap();
                let ct = Tensor::from_vec(c.clone(), (b, 2), &dev).unwrap();
                let mut rng1 = rand_pcg::Pcg64::seed_from_u64(step);
                let mut rng2 = rand_pcg::Pcg64::seed_from_u64(step);
                let e = by_graph
                    .eval(zv.as_tensor(), &ct, &mut rng1, false)
                    .unwrap();
                let h = by_hand.descent_terms(&z, &c, b, &mut rng2, true).unwrap();
                let val = |t: &Tensor| t.to_scalar::<f32>().unwrap() as f64;
                assert!(
                    (val(&e.estimate) - h.estimate).abs() < 1e-5,
                    "{bound:?} estimate"
                );
                assert!(
                    (val(&e.surrogate) - h.surrogate).abs() < 1e-5,
                    "{bound:?} surrogate"
                );
                match (by_graph.moving_average(), by_hand.moving_average()) {
                    // Set from the first batch only: the same up to the f32 sum's rounding.
                    (Some(a), Some(m)) => assert!((a - m).abs() < 1e-5 * a, "{a} vs {m}"),
                    (None, None) => assert_eq!(bound, MineBound::FDivergence),
                    other => panic!("moving averages {other:?}"),
                }
                let g = e.surrogate.backward().unwrap();
                let want = g.get(zv.as_tensor()).unwrap().flatten_all().unwrap();
                let want = want.to_vec1::<f32>().unwrap();
                let got = h.dz.unwrap();
                let scale = want.iter().map(|v| v.abs()).fold(0.0, f32::max);
                let gap = want
                    .iter()
                    .zip(&got)
                    .map(|(p, q)| (p - q).abs())
                    .fold(0.0, f32::max);
                assert!(scale > 1e-4, "a gradient worth comparing");
                assert!(
                    want.len() == got.len() && gap < 1e-4 * scale + 1e-7,
                    "{bound:?} step {step}: largest {scale}, gap {gap}"
                );
            }
        }
    }
}

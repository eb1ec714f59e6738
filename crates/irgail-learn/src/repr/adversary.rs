//! An adversarial c-probe on the posterior means (`c_adversary > 0`; a labelled deviation from
//! the paper, issue 12). A network P(μ) → ĉ is trained, beside MINE's T, to read the
//! standardised configuration c from the detached means; the encoders' loss gets
//! λ_adv·½‖P(μ) − c̄‖² (P frozen, c̄ the batch rows' mean configuration), which pushes P's reading
//! towards the one that knows nothing of the robot. At the equilibrium no P does better than
//! predicting c̄, i.e. the means carry no c a probe of P's shape can read: the quantity the
//! invariance report's R²(c | μ) measures. Why beside MINE: on 24 rows per robot MINE's estimate
//! of I(μ_s; c) stayed at 0.03–0.08 nats while the report's probe read c from μ_s with R² ≈ 0.5
//! (docs/results.md, "MINE on the means at a higher weight").
//!
//! Measured (docs/results.md, "An adversarial c-probe on the means"): on both codes it empties
//! them (action reconstruction at the variance) before the means turn invariant, and on the
//! state means alone it moves R²(c | μ_s) inside the seeds' spread; P is fooled (its error at
//! chance) by codes a probe fitted after training still reads. Hence off by default.
use super::model::Standardizer;
use crate::adam::{named_vars, Adam};
use crate::mlp::{Activation, Mlp};
use crate::Result;
use candle_core::{backprop::GradStore, Device, Tensor};
use candle_nn::VarMap;
use rand::Rng;

/// P, a ReLU MLP from a code to c, with its optimiser.
pub struct Adversary {
    /// P's parameters.
    pub vars: VarMap,
    net: Mlp,
    pub(super) opt: Adam,
}

/// The rows of `mu` standardised with their own column statistics ([`Standardizer`]: held
/// constant, no gradient flows through them), and 1/deviation per column. P reads the codes at
/// unit scale whatever their magnitude, as the invariance report's probe does; without it,
/// means that carry c at a small scale (beside posterior noise of unit scale) look constant to
/// P and the term is satisfied without removing anything (seen on a toy family during
/// development: R²(c | μ_s) 0.94 with the term at λ 10, as without it).
fn standardised(mu: &[f32], batch: usize) -> (Vec<f32>, Vec<f32>) {
    let norm = Standardizer::fit(mu, mu.len() / batch);
    let inv = norm.std.iter().map(|s| 1.0 / s).collect();
    (norm.apply(mu), inv)
}

/// The column means of `batch` rows of `c`.
fn column_means(c: &[f32], batch: usize) -> Vec<f32> {
    let d = c.len() / batch;
    let mut m = vec![0.0f32; d];
    for row in c.chunks(d) {
        m.iter_mut().zip(row).for_each(|(m, v)| *m += v);
    }
    m.iter_mut().for_each(|v| *v /= batch as f32);
    m
}

impl Adversary {
    /// P: `z_dim` inputs, `hidden` ReLU layers, `c_dim` outputs (PyTorch's default
    /// initialisation), Adam at `lr`.
    pub fn new(
        (z_dim, c_dim): (usize, usize),
        hidden: &[usize],
        lr: f64,
        rng: &mut impl Rng,
        dev: &Device,
    ) -> Result<Self> {
        let vars = VarMap::new();
        let sizes = [&[z_dim][..], hidden, &[c_dim]].concat();
        let net = Mlp::new_default_init(&vars, "p", &sizes, Activation::Relu, rng, dev)?;
        let opt = Adam::new(named_vars(&vars), lr, 1e-8)?;
        Ok(Self { vars, net, opt })
    }

    /// One Adam step of P on `batch` rows (means `mu`, configurations `c`) minimising
    /// ½‖P(μ) − c‖² (rows averaged; μ standardised over the batch); returns that error before
    /// the step.
    pub fn fit_step(&mut self, mu: &[f32], c: &[f32], batch: usize) -> Result<f64> {
        let trace = self.net.forward_traced(standardised(mu, batch).0, batch)?;
        let (err, dy) = super::by_hand::half_squared_error(trace.output(), c, batch, 1.0);
        let mut grads = GradStore::default();
        self.net
            .backward_traced(&trace, dy, Some(&mut grads), false)?;
        self.opt.step(&grads, None)?;
        Ok(err)
    }

    /// The encoders' term on `batch` rows: ½‖P(μ) − c̄‖² rows averaged (c̄ the rows' mean c, μ
    /// standardised over the batch), and `weight`·∂/∂μ through P (frozen: no parameter
    /// gradients) and the standardisation (its statistics held constant).
    pub(super) fn confusion_terms(
        &self,
        mu: &[f32],
        c: &[f32],
        batch: usize,
        weight: f32,
    ) -> Result<(f64, Vec<f32>)> {
        let mean = column_means(c, batch);
        let target: Vec<f32> = (0..batch).flat_map(|_| mean.iter().copied()).collect();
        let (x, inv) = standardised(mu, batch);
        let trace = self.net.forward_traced(x, batch)?;
        let (value, dy) =
            super::by_hand::half_squared_error(trace.output(), &target, batch, weight);
        let mut dmu = self
            .net
            .backward_traced(&trace, dy, None, true)?
            .expect("the input gradient was asked for");
        for row in dmu.chunks_mut(inv.len()) {
            row.iter_mut().zip(&inv).for_each(|(g, k)| *g *= k);
        }
        Ok((value, dmu))
    }

    /// [`Adversary::confusion_terms`]'s value as a candle graph (the reference of the tests, and
    /// the path for non-CPU devices): `mu [B, dz]`, `c [B, dc]`.
    pub(super) fn confusion(&self, mu: &Tensor, c: &Tensor) -> Result<Tensor> {
        let mean = c.mean_keepdim(0)?;
        let x = super::model::standardised_graph(mu)?;
        let d = self.net.forward(&x)?.broadcast_sub(&mean)?;
        Ok((d.sqr()?.sum(1)?.mean_all()? * 0.5)?)
    }

    /// P's prediction of c from `batch` rows of codes (standardised over those rows).
    pub fn predict(&self, mu: &[f32], batch: usize) -> Result<Vec<f32>> {
        self.net.forward_slice(&standardised(mu, batch).0, batch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The hand-computed confusion gradient equals candle's on the same network and rows, and
    /// its value is ½‖P(μ) − c̄‖² worked out from P's predictions.
    #[test]
    fn the_confusion_gradient_is_the_graphs() {
        let dev = Device::Cpu;
        let mut rng = rand_pcg::Pcg32::seed_from_u64(5);
        let adv = Adversary::new((3, 2), &[16, 8], 1e-3, &mut rng, &dev).unwrap();
        let b = 7;
        let mu: Vec<f32> = (0..b * 3).map(|_| rng.random_range(-2.0..2.0)).collect();
        let c: Vec<f32> = (0..b * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (value, dmu) = adv.confusion_terms(&mu, &c, b, 3.0).unwrap();
        let p = adv.predict(&mu, b).unwrap();
        let cbar = column_means(&c, b);
        let want: f64 = p
            .chunks(2)
            .map(|r| {
                r.iter()
                    .zip(&cbar)
                    .map(|(p, m)| 0.5 * ((p - m) as f64).powi(2))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / b as f64;
        assert!((value - want).abs() < 1e-6, "{value} vs {want}");
        let mu_t =
            candle_core::Var::from_tensor(&Tensor::from_vec(mu, (b, 3), &dev).unwrap()).unwrap();
        let c_t = Tensor::from_vec(c, (b, 2), &dev).unwrap();
        let loss = (adv.confusion(mu_t.as_tensor(), &c_t).unwrap() * 3.0).unwrap();
        let g = loss.backward().unwrap();
        let g = g.get(mu_t.as_tensor()).unwrap();
        let g = g.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        for (x, y) in dmu.iter().zip(&g) {
            assert!((x - y).abs() < 1e-5 * (1.0 + y.abs()), "{dmu:?} vs {g:?}");
        }
    }

    /// P learns to read c where the codes carry it: c = the code's first coordinate, and
    /// after a few hundred fit steps its error is a small fraction of the 0.5·Var(c) that
    /// predicting the mean gives; where the codes are noise unrelated to c it stays near that.
    #[test]
    fn the_probe_reads_c_only_where_the_codes_carry_it() {
        let dev = Device::Cpu;
        let fit = |carries: bool| -> f64 {
            let mut rng = rand_pcg::Pcg32::seed_from_u64(9);
            let mut adv = Adversary::new((2, 1), &[32, 32], 1e-3, &mut rng, &dev).unwrap();
            let b = 128;
            let mut last = 0.0;
            for _ in 0..600 {
                let mu: Vec<f32> = (0..b * 2).map(|_| rng.random_range(-1.0..1.0)).collect();
                let c: Vec<f32> = if carries {
                    mu.chunks(2).map(|r| r[0]).collect()
                } else {
                    (0..b).map(|_| rng.random_range(-1.0..1.0)).collect()
                };
                last = adv.fit_step(&mu, &c, b).unwrap();
            }
            last
        };
        // U(−1, 1): Var = 1/3, so predicting the mean gives ½·⅓ ≈ 0.167.
        let (carried, noise) = (fit(true), fit(false));
        assert!(carried < 0.02, "error {carried} where c is in the codes");
        assert!(noise > 0.12, "error {noise} where the codes are noise");
    }
}

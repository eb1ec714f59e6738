//! Pruning inactive code dimensions after training (`ReprConfig::prune_snr`; a labelled
//! deviation, not in the paper).
//!
//! With the KL term pulling every posterior towards N(0, 1), dimensions the decoders do not need
//! end with σ ≈ 1 and means that barely move (Var(μ_d) ≈ 10⁻⁴ on IDPend's action code): their
//! samples carry (almost) nothing, but the means still wiggle with c by a fraction of the noise,
//! and a probe on standardised means reads c from those wiggles (R²(c | μ_a) 0.97 there, with
//! the one active dimension's mean at a linear R² of 0.00). The signal-to-noise ratio
//! Var(μ_d) / E[σ_d²] over the training rows tells them apart (Burda et al.'s "active units",
//! scaled by the posterior's own spread): below the threshold a dimension's posterior becomes
//! N(0, 1) exactly, which changes its samples' distribution by as little as its mean moved.
use super::train::ReprTrainer;
use crate::Result;
use serde::{Deserialize, Serialize};

/// Rows of the training data the ratios are measured on (evenly spaced; all when fewer).
const MEASURED_ROWS: usize = 20_000;

/// The pruning of a representation: the threshold and the ratios that decide which code
/// dimensions are kept ([`ActiveDims::kept`]; the masks are derived, not stored).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActiveDims {
    /// The threshold.
    pub threshold: f64,
    /// Var(μ_d) / E[σ_d²] of each state-code dimension on the training rows.
    pub state_snr: Vec<f64>,
    /// The same of each action-code dimension.
    pub action_snr: Vec<f64>,
}

impl ActiveDims {
    /// The pruning at `threshold` of codes with these ratios.
    pub fn from_ratios(threshold: f64, state_snr: Vec<f64>, action_snr: Vec<f64>) -> Self {
        Self {
            threshold,
            state_snr,
            action_snr,
        }
    }

    /// The kept dimensions of the state code (`state`) or the action code: those whose ratio
    /// reaches the threshold, and of a code where none does, the one with the largest ratio (a
    /// code keeps at least one dimension).
    pub fn kept(&self, state: bool) -> Vec<bool> {
        let r = if state {
            &self.state_snr
        } else {
            &self.action_snr
        };
        let mut k: Vec<bool> = r.iter().map(|&x| x >= self.threshold).collect();
        if !k.contains(&true) {
            if let Some(b) = (0..r.len()).max_by(|&i, &j| r[i].total_cmp(&r[j])) {
                k[b] = true;
            }
        }
        k
    }

    /// Kept state and action dimensions.
    pub fn counts(&self) -> (usize, usize) {
        let n = |state| self.kept(state).iter().filter(|&&x| x).count();
        (n(true), n(false))
    }

    /// That the ratios fit codes of `z` (state, action) dimensions.
    pub fn check(&self, z: (usize, usize)) -> std::result::Result<(), String> {
        let have = (self.state_snr.len(), self.action_snr.len());
        if have != z {
            return Err(format!(
                "ratios of {} state and {} action dimensions for codes of {} and {}",
                have.0, have.1, z.0, z.1
            ));
        }
        Ok(())
    }
}

/// Per dimension of posteriors given as rows of `dim` means and standard deviations: the mean
/// of the means, their population variance Var(μ_d) and the mean variance E[σ_d²].
pub(crate) fn posterior_columns(mean: &[f32], sd: &[f32], dim: usize) -> Vec<(f64, f64, f64)> {
    let n = (mean.len() / dim.max(1)).max(1) as f64;
    (0..dim)
        .map(|d| {
            let col = |v: &[f32]| -> Vec<f64> {
                v.iter().skip(d).step_by(dim).map(|&x| x as f64).collect()
            };
            let (m, s) = (col(mean), col(sd));
            let mu = m.iter().sum::<f64>() / n;
            let var = m.iter().map(|v| (v - mu).powi(2)).sum::<f64>() / n;
            let noise = s.iter().map(|v| v * v).sum::<f64>() / n;
            (mu, var, noise)
        })
        .collect()
}

/// Var(μ_d) / E[σ_d²] of each dimension of posteriors given as rows of `dim` means and standard
/// deviations (population variance over the rows; a dimension with E[σ²] = 0 and moving means
/// gets +∞).
pub fn snr(mean: &[f32], sd: &[f32], dim: usize) -> Vec<f64> {
    posterior_columns(mean, sd, dim)
        .into_iter()
        .map(|(_, var, noise)| var / noise)
        .collect()
}

/// [`snr`] of a batch of posteriors with `z` dimensions.
pub(crate) fn posterior_snr(g: &super::model::Gaussian, z: usize) -> Result<Vec<f64>> {
    let (mean, sd) = g.to_vecs()?;
    Ok(snr(&mean, &sd, z))
}

impl ReprTrainer {
    /// Measures every code dimension's ratio on the training rows and, with
    /// `cfg.prune_snr > 0`, prunes those below it (`model.active`); without, leaves every
    /// dimension as trained. Deterministic: the same weights give the same masks.
    pub fn prune_inactive(&mut self) -> Result<()> {
        let threshold = self.model.cfg.prune_snr;
        self.model.active = None;
        if threshold <= 0.0 {
            return Ok(());
        }
        let (od, ad, cd) = self.train.dims;
        let n = self.train.c.len() / cd;
        let stride = n.div_ceil(MEASURED_ROWS).max(1);
        let rows: Vec<usize> = (0..n).step_by(stride).collect();
        let pick = |v: &[f32], w: usize| super::data::gather(v, w, &rows);
        let (s, a, c) = (
            pick(&self.train.s, od),
            pick(&self.train.a, ad),
            pick(&self.train.c, cd),
        );
        let m = &self.model;
        let dev = m.device().clone();
        let k = rows.len();
        let st = candle_core::Tensor::from_vec(s, (k, od), &dev)?;
        let at = candle_core::Tensor::from_vec(a, (k, ad), &dev)?;
        let ct = candle_core::Tensor::from_vec(c, (k, cd), &dev)?;
        let state = posterior_snr(&m.encode_state(&st, &ct)?, m.cfg.z_state)?;
        let action = posterior_snr(&m.encode_action(&at, &ct)?, m.cfg.z_action)?;
        self.model.active = Some(ActiveDims::from_ratios(threshold, state, action));
        Ok(())
    }
}

impl ReprTrainer {
    /// `cfg.prune_refit_steps` steps on the decoders and the latent dynamics alone (a fresh Adam
    /// over Γ_s, Γ_a and F at `learning_rate`), on the training loss's terms without the
    /// encoders' (KL, MI): λ_recon·(‖Γ_s(z_s) − s‖² + ‖Γ_s(z_s') − s'‖²)/2 + ‖Γ_a(z_a) − a‖²/2 +
    /// λ_dyn·‖F(z_s, z_a) − z_s'‖²/2 + F's weight decay, with samples of the (pruned) encoders,
    /// which receive no gradient; a no-op without pruning. Deterministic: batches and noise come
    /// from the trainer's generator.
    pub fn refit_decoders(&mut self) -> Result<()> {
        let steps = self.model.cfg.prune_refit_steps;
        if self.model.active.is_none() || steps == 0 {
            return Ok(());
        }
        let decoders: Vec<_> = crate::adam::named_vars(&self.model.vars)
            .into_iter()
            .filter(|(k, _)| k.starts_with("dec_") || k.starts_with("dyn."))
            .collect();
        let mut opt = crate::adam::Adam::new(decoders, self.model.cfg.learning_rate, 1e-8)?;
        let dev = self.model.device().clone();
        let sq =
            |x: &candle_core::Tensor, y: &candle_core::Tensor| -> Result<candle_core::Tensor> {
                Ok((x.sub(y)?.sqr()?.sum(1)?.mean_all()? * 0.5)?)
            };
        for _ in 0..steps {
            let (rows, seeds) = self.draw_batch(self.model.cfg.batch_per_robot);
            let super::data::Rows { s, a, s_next, c } = self.train.batch(&rows, &dev)?;
            let m = &self.model;
            let code = |g: super::model::Gaussian, seed: u64| -> Result<candle_core::Tensor> {
                let mut rng = <rand_pcg::Pcg32 as rand::SeedableRng>::seed_from_u64(seed);
                Ok(g.sample(&mut rng)?.detach())
            };
            let z_s = code(m.encode_state(&s, &c)?, seeds[0])?;
            let z_s2 = code(m.encode_state(&s_next, &c)?, seeds[1])?;
            let z_a = code(m.encode_action(&a, &c)?, seeds[2])?;
            let rec =
                (sq(&m.decode_state(&z_s, &c)?, &s)? + sq(&m.decode_state(&z_s2, &c)?, &s_next)?)?;
            let loss = ((rec * m.cfg.lambda_recon)? + sq(&m.decode_action(&z_a, &c)?, &a)?)?;
            let dynamics = (sq(&m.dynamics(&z_s, &z_a)?, &z_s2)? * m.cfg.lambda_dyn)?;
            let decay = (m.dynamics_l2()? * m.cfg.dyn_weight_decay)?;
            let loss = ((loss + dynamics)? + decay)?;
            self.check_finite(loss.to_scalar::<f32>()? as f64)?;
            opt.step(&loss.backward()?, None)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::repr::{ReprConfig, ReprModel};
    use candle_core::Device;
    use irgail_core::dataset::Transitions;

    fn three_robots() -> Transitions {
        crate::repr::train::tests::robots(3)
    }

    /// After a short training run: a threshold at the action code's median ratio prunes exactly
    /// the dimensions below it; their posteriors are N(0, 1) for every input (mean 0, standard
    /// deviation 1) while the kept ones are bit-for-bit the unpruned model's; the masks survive
    /// the checkpoint (`from_checkpoint` encodes the same); `prune_snr = 0` prunes nothing.
    #[test]
    fn pruned_dimensions_become_the_prior_and_the_rest_stay() {
        let cfg = ReprConfig {
            steps: 150,
            ..ReprConfig::default()
        };
        let mut tr = ReprTrainer::new(cfg, &three_robots(), 2, &Device::Cpu).unwrap();
        for _ in 0..150 {
            tr.step().unwrap();
        }
        tr.prune_inactive().unwrap();
        assert!(
            tr.model.active.is_none(),
            "prune_snr = 0 keeps every dimension"
        );
        let (s, a, c) = ([0.3f32, -0.2, 1.4, 0.9], [0.5f32, -0.7], [0.0f32, 2.0]);
        let (mu0, sd0) = tr.model.action_posteriors(&a, &c).unwrap();
        let (ms0, _) = tr.model.state_posteriors(&s, &c).unwrap();

        tr.model.cfg.prune_snr = 1e-30;
        tr.prune_inactive().unwrap();
        let ratios = tr.model.active.clone().unwrap().action_snr;
        let mut sorted = ratios.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        tr.model.cfg.prune_snr = median;
        tr.prune_inactive().unwrap();
        let active = tr.model.active.clone().unwrap();
        assert_eq!(
            active.action_snr, ratios,
            "the ratios of the unpruned codes"
        );
        let expect: Vec<bool> = ratios.iter().map(|&r| r >= median).collect();
        assert_eq!(active.kept(false), expect);
        assert!(
            expect.contains(&false) && expect.contains(&true),
            "{ratios:?}"
        );

        let (mu, sd) = tr.model.action_posteriors(&a, &c).unwrap();
        let z = tr.model.cfg.z_action;
        for (i, (&m, &d)) in mu.iter().zip(&sd).enumerate() {
            if expect[i % z] {
                assert_eq!((m, d), (mu0[i], sd0[i]), "kept dimension {}", i % z);
            } else {
                assert_eq!((m, d), (0.0, 1.0), "pruned dimension {}", i % z);
            }
        }
        let (ms, _) = tr.model.state_posteriors(&s, &c).unwrap();
        for (i, (&m, &m0)) in ms.iter().zip(&ms0).enumerate() {
            let kept = active.kept(true)[i % tr.model.cfg.z_state];
            assert_eq!(m, if kept { m0 } else { 0.0 });
        }

        let tensors: std::collections::HashMap<_, _> = tr.tensors().unwrap().into_iter().collect();
        let frozen = ReprModel::from_checkpoint(&tensors, &tr.state_json(), &Device::Cpu).unwrap();
        assert_eq!(frozen.active, Some(active));
        assert_eq!(frozen.action_posteriors(&a, &c).unwrap(), (mu, sd));
    }

    /// The state reconstruction from mean codes on the training rows, ½‖Γ_s(μ_s, c) − s‖².
    fn rec_state(tr: &ReprTrainer) -> f64 {
        let rows: Vec<usize> = (0..tr.train.c.len()).collect();
        let r = tr.train.batch(&rows, &Device::Cpu).unwrap();
        let m = &tr.model;
        let mu = m.encode_state(&r.s, &r.c).unwrap().mean;
        let d = m.decode_state(&mu, &r.c).unwrap().sub(&r.s).unwrap();
        let v = d.sqr().unwrap().sum(1).unwrap().mean_all().unwrap();
        v.to_scalar::<f32>().unwrap() as f64 * 0.5
    }

    /// ½‖F(μ_s, μ_a) − μ_s'‖² on the training rows.
    fn dynamics_error(tr: &ReprTrainer) -> f64 {
        let rows: Vec<usize> = (0..tr.train.c.len()).collect();
        let r = tr.train.batch(&rows, &Device::Cpu).unwrap();
        let m = &tr.model;
        let mu = |s: &candle_core::Tensor| m.encode_state(s, &r.c).unwrap().mean;
        let pred = m
            .dynamics(&mu(&r.s), &m.encode_action(&r.a, &r.c).unwrap().mean)
            .unwrap();
        let v = pred
            .sub(&mu(&r.s_next))
            .unwrap()
            .sqr()
            .unwrap()
            .sum(1)
            .unwrap();
        v.mean_all().unwrap().to_scalar::<f32>().unwrap() as f64 * 0.5
    }

    /// Refitting after pruning moves the decoders and F only: the encoders' posteriors are
    /// bit-for-bit the pruned ones, and the decoders and F, which had learnt to read the pruned
    /// dimensions, reconstruct the states and predict the next codes better from the kept ones
    /// than before the refit. Without pruning it changes nothing.
    #[test]
    fn refitting_moves_the_decoders_and_dynamics_and_lowers_their_errors() {
        let cfg = ReprConfig {
            steps: 300,
            prune_refit_steps: 300,
            ..ReprConfig::default()
        };
        let mut tr = ReprTrainer::new(cfg, &three_robots(), 4, &Device::Cpu).unwrap();
        for _ in 0..300 {
            tr.step().unwrap();
        }
        let before_any = rec_state(&tr);
        tr.refit_decoders().unwrap();
        assert_eq!(rec_state(&tr), before_any, "no pruning, no refit");
        tr.model.cfg.prune_snr = 1e-30;
        tr.prune_inactive().unwrap();
        let mut ratios = tr.model.active.clone().unwrap().state_snr;
        ratios.sort_by(f64::total_cmp);
        tr.model.cfg.prune_snr = ratios[ratios.len() / 2];
        tr.prune_inactive().unwrap();
        let (s, c) = ([0.3f32, -0.2, 1.4, 0.9], [0.0f32, 2.0]);
        let posterior = tr.model.state_posteriors(&s, &c).unwrap();
        let (pruned, pruned_dyn) = (rec_state(&tr), dynamics_error(&tr));
        tr.refit_decoders().unwrap();
        assert_eq!(tr.model.state_posteriors(&s, &c).unwrap(), posterior);
        let refit = rec_state(&tr);
        assert!(
            refit < pruned,
            "refit {refit} vs pruned {pruned} (trained {before_any})"
        );
        let refit_dyn = dynamics_error(&tr);
        assert!(
            refit_dyn < pruned_dyn,
            "F: refit {refit_dyn} vs pruned {pruned_dyn}"
        );
    }

    /// Two dimensions over three rows. d0: means 1, 2, 3 (population variance 2/3), σ 1, 1, 1
    /// (E[σ²] = 1): 2/3. d1: means 0, 0, 0.3 (mean 0.1, variance (0.01 + 0.01 + 0.04)/3 = 0.02),
    /// σ 0.1, 0.2, 0.2 (E[σ²] = 0.09 / 3 = 0.03): 2/3 as well; d1 with σ doubled: 1/6.
    #[test]
    fn snr_by_hand() {
        let mean = [1.0, 0.0, 2.0, 0.0, 3.0, 0.3];
        let r = snr(&mean, &[1.0, 0.1, 1.0, 0.2, 1.0, 0.2], 2);
        assert!(
            (r[0] - 2.0 / 3.0).abs() < 1e-6 && (r[1] - 2.0 / 3.0).abs() < 1e-6,
            "{r:?}"
        );
        let r = snr(&mean, &[1.0, 0.2, 1.0, 0.4, 1.0, 0.4], 2);
        assert!((r[1] - 1.0 / 6.0).abs() < 1e-6, "{r:?}");
    }

    #[test]
    fn the_threshold_keeps_what_reaches_it() {
        let a = ActiveDims::from_ratios(0.01, vec![0.5, 0.01, 0.0099], vec![1e-4, 3.0]);
        assert_eq!(a.kept(true), vec![true, true, false]);
        assert_eq!(a.kept(false), vec![false, true]);
        assert_eq!(a.counts(), (2, 1));
        let none_reach = ActiveDims::from_ratios(1.0, vec![0.2, 0.7, 0.1], vec![0.5]);
        assert_eq!(
            none_reach.kept(true),
            vec![false, true, false],
            "the largest stays"
        );
        assert_eq!(none_reach.kept(false), vec![true]);
        assert!(a.check((3, 2)).is_ok());
        let e = a.check((3, 8)).unwrap_err();
        assert!(
            e.contains("2 action dimensions for codes of 3 and 8"),
            "{e}"
        );
    }
}

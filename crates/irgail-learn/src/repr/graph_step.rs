//! The main step as one candle graph (any device): the reference the hand-computed step is
//! tested against.
use super::adversary::Adversary;
use super::config::MineInput;
use super::data::Rows;
use super::train::ReprTrainer;
use super::ReprLosses;
use crate::Result;
use candle_core::{backprop::GradStore, Tensor};
use rand::SeedableRng;
use rand_pcg::Pcg32;

impl ReprTrainer {
    /// The main step's losses and gradient as one candle graph (any device): the reference
    /// for [`ReprTrainer::hand_step`]. Same batch, same noise, same loss.
    pub(super) fn graph_step(&mut self) -> Result<(ReprLosses, Vec<GradStore>)> {
        let cfg = self.model.cfg.clone();
        let dev = self.model.device().clone();
        let (rows, seeds) = self.draw_batch(cfg.batch_per_robot);
        let Rows {
            s,
            a,
            s_next: s2,
            c,
        } = self.train.batch(&rows, &dev)?;
        let m = &self.model;
        let sq = |x: &Tensor, y: &Tensor| -> Result<Tensor> {
            Ok((x.sub(y)?.sqr()?.sum(1)?.mean_all()? * 0.5)?)
        };
        let positions = self.mine_positions(cfg.batch_per_robot);
        let mi_rows = |x: &Tensor| -> Result<Tensor> {
            match &positions {
                None => Ok(x.clone()),
                Some(p) => {
                    let idx: Vec<u32> = p.iter().map(|&i| i as u32).collect();
                    Ok(x.contiguous()?
                        .index_select(&Tensor::from_vec(idx, p.len(), &dev)?, 0)?)
                }
            }
        };
        // What MINE measures of a posterior: its sample or its mean, on the MINE rows.
        let mi_input = |z: &Tensor, mean: &Tensor| -> Result<Tensor> {
            let code = if cfg.mine_input == MineInput::Mean {
                mean
            } else {
                z
            };
            let code = mi_rows(code)?;
            Ok(if cfg.mi_gradient { code } else { code.detach() })
        };
        let c_mi = mi_rows(&c)?;
        // s: Φ_s, Γ_s, KL_s, I(z_s; c); s': Φ_s, Γ_s; a: Φ_a, Γ_a, KL_a, I(z_a; c).
        let mut rng = Pcg32::seed_from_u64(seeds[0]);
        let g = m.encode_state(&s, &c)?;
        let z_s = g.sample(&mut rng)?;
        let rec_s = sq(&m.decode_state(&z_s, &c)?, &s)?;
        let (kl_s, kl_term_s) = g.kl_term(cfg.kl_free_bits_state)?;
        let mi_s = self
            .mine_s
            .eval(&mi_input(&z_s, &g.mean)?, &c_mi, &mut rng, false)?;
        // The adversarial probes' confusion terms on the means' MINE rows (0 when off).
        let confusion = |adv: &Option<Adversary>, mean: &Tensor| -> Result<Tensor> {
            match adv {
                Some(adv) => adv.confusion(&mi_rows(mean)?, &c_mi),
                None => Ok(Tensor::zeros((), candle_core::DType::F32, &dev)?),
            }
        };
        let adv_s = confusion(&self.adv_s, &g.mean)?;
        // HSIC(μ, c) on the MINE rows (`None` when off for this code).
        let hsic = |state: bool, mean: &Tensor| -> Result<Option<Tensor>> {
            cfg.hsic_on(state)
                .map(|(_, kernel)| super::hsic::graph(&mi_rows(mean)?, &c_mi, kernel))
                .transpose()
        };
        let hsic_s = hsic(true, &g.mean)?;
        let mut rng = Pcg32::seed_from_u64(seeds[1]);
        let z_s2 = m.encode_state(&s2, &c)?.sample(&mut rng)?;
        let rec_s2 = sq(&m.decode_state(&z_s2, &c)?, &s2)?;
        let mut rng = Pcg32::seed_from_u64(seeds[2]);
        let g = m.encode_action(&a, &c)?;
        let z_a = g.sample(&mut rng)?;
        let rec_a = sq(&m.decode_action(&z_a, &c)?, &a)?;
        let (kl_a, kl_term_a) = g.kl_term(cfg.kl_free_bits_action)?;
        let mi_a = self
            .mine_a
            .eval(&mi_input(&z_a, &g.mean)?, &c_mi, &mut rng, false)?;
        let adv_a = confusion(&self.adv_a, &g.mean)?;
        let hsic_a = hsic(false, &g.mean)?;
        let dynamics = sq(&m.dynamics(&z_s, &z_a)?, &z_s2)?;
        let total = (((rec_s.clone() + &rec_s2)? * cfg.lambda_recon)?
            + ((&rec_a + ((kl_term_s + kl_term_a)? * cfg.lambda_kl_at(self.step))?)?
                + ((&mi_s.surrogate + &mi_a.surrogate)? * cfg.lambda_disent)?)?)?;
        let total = ((total + (&dynamics * cfg.lambda_dyn)?)?
            + (m.dynamics_l2()? * cfg.dyn_weight_decay)?)?;
        let mut total = (total + ((adv_s + adv_a)? * cfg.c_adversary)?)?;
        for h in [&hsic_s, &hsic_a].into_iter().flatten() {
            total = (total + (h * cfg.hsic)?)?;
        }
        let scalar = |t: &Tensor| -> Result<f64> { Ok(t.to_scalar::<f32>()? as f64) };
        let hsic_value = |h: &Option<Tensor>| h.as_ref().map_or(Ok(f64::NAN), scalar);
        let value = scalar(&total)?;
        self.check_finite(value)?;
        let out = ReprLosses {
            step: self.step + 1,
            total: value
                + cfg.lambda_disent
                    * (scalar(&mi_s.estimate)? + scalar(&mi_a.estimate)?
                        - scalar(&mi_s.surrogate)?
                        - scalar(&mi_a.surrogate)?),
            rec_state: scalar(&rec_s)?,
            rec_next_state: scalar(&rec_s2)?,
            rec_action: scalar(&rec_a)?,
            dynamics: scalar(&dynamics)?,
            kl_state: scalar(&kl_s)?,
            kl_action: scalar(&kl_a)?,
            mi_state: scalar(&mi_s.estimate)?,
            mi_action: scalar(&mi_a.estimate)?,
            // The probes' readings come from the T steps after this one.
            probe_state: f64::NAN,
            probe_action: f64::NAN,
            hsic_state: hsic_value(&hsic_s)?,
            hsic_action: hsic_value(&hsic_a)?,
        };
        Ok((out, vec![total.backward()?]))
    }
}

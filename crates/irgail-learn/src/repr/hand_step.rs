//! The main step computed by hand on the CPU (three branches that share nothing, and the
//! coupling term), on two threads when the trainer has two.
use super::adversary::Adversary;
use super::by_hand::{reconstruction, Codes, Coupling, Posterior};
use super::config::{HsicKernel, MineInput};
use super::data::{gather, Rows};
use super::mine::{Mine, MineTerms};
use super::train::ReprTrainer;
use super::ReprLosses;
use crate::mlp::Mlp;
use crate::Result;
use candle_core::backprop::GradStore;
use irgail_core::fork_join::both;
use rand::SeedableRng;
use rand_pcg::Pcg32;

impl ReprTrainer {
    /// The main step by hand. The loss splits into three branches that share no computation
    /// (s: Φ_s, Γ_s, KL_s and I(z_s; c); s': Φ_s, Γ_s; a: Φ_a, Γ_a, KL_a and I(z_a; c)) and the
    /// coupling term λ2·L_dyn(z_s, z_a, z_s') plus F's weight decay. The branches run forward,
    /// and back through their decoders and T (on two threads when `threads` ≥ 2: s on one, s'
    /// and a on the other); the coupling term's gradients with respect to the three codes are
    /// added to each branch's, which then back-propagates through its encoder. Adam sums the
    /// four gradient stores. Each branch draws its noise from its own generator, seeded here,
    /// so results do not depend on the thread count.
    pub(super) fn hand_step(&mut self) -> Result<(ReprLosses, Vec<GradStore>)> {
        let cfg = self.model.cfg.clone();
        let (rows, seeds) = self.draw_batch(cfg.batch_per_robot);
        let Rows {
            s,
            a,
            s_next: s2,
            c,
        } = self.train.rows(&rows);
        let (b, c) = (rows.len(), &c[..]);
        let m = &self.model;
        let l_rec = cfg.lambda_recon;
        let positions = self.mine_positions(cfg.batch_per_robot);
        let reg = |mine, adversary, hsic, kl_free_bits| Regularisers {
            mine,
            adversary,
            hsic,
            lambda_kl: cfg.lambda_kl_at(self.step),
            kl_free_bits,
            lambda_mi: cfg.lambda_disent,
            mi_gradient: cfg.mi_gradient,
            on_means: cfg.mine_input == MineInput::Mean,
            rows: positions.as_deref(),
        };
        let l_adv = cfg.c_adversary;
        let (adv_s, adv_a) = (
            self.adv_s.as_ref().map(|a| (a, l_adv)),
            self.adv_a.as_ref().map(|a| (a, l_adv)),
        );
        let (reg_s, reg_a) = (
            reg(
                &mut self.mine_s,
                adv_s,
                cfg.hsic_on(true),
                cfg.kl_free_bits(true),
            ),
            reg(
                &mut self.mine_a,
                adv_a,
                cfg.hsic_on(false),
                cfg.kl_free_bits(false),
            ),
        );
        let (st, act) = (
            (&m.enc_s, &m.dec_s, cfg.z_state),
            (&m.enc_a, &m.dec_a, cfg.z_action),
        );
        let state = move || HandBranch::forward(st, (&s, c), b, l_rec, Some(reg_s), seeds[0]);
        let next_state = move || HandBranch::forward(st, (&s2, c), b, l_rec, None, seeds[1]);
        let action = move || HandBranch::forward(act, (&a, c), b, 1.0, Some(reg_a), seeds[2]);
        let pool = self.pool.as_ref().filter(|_| self.threads >= 2);
        let (bs, rest) = both(pool, state, || -> Result<_> {
            Ok((next_state()?, action()?))
        });
        let (mut bs, (mut bs2, mut ba)) = (bs?, rest?);
        let coupling = Coupling::new(
            m,
            Codes {
                state: &bs.post.z,
                action: &ba.post.z,
                next_state: &bs2.post.z,
            },
            b,
            cfg.lambda_dyn as f32,
            cfg.dyn_weight_decay as f32,
        )?;
        let value = bs.value + bs2.value + ba.value + coupling.value;
        self.check_finite(value)?;
        let dz = &coupling.dz;
        let (state, rest) = both(
            pool,
            || bs.finish(&m.enc_s, &dz.state),
            || -> Result<_> {
                Ok((
                    bs2.finish(&m.enc_s, &dz.next_state)?,
                    ba.finish(&m.enc_a, &dz.action)?,
                ))
            },
        );
        state?;
        rest?;
        let ((kl_s, mi_s), (kl_a, mi_a)) = (bs.regularisers(), ba.regularisers());
        let out = ReprLosses {
            step: self.step + 1,
            // MINE's estimates in place of its surrogates (which, for DV, are offset by about
            // −1 each and only there for their gradient).
            total: value
                + cfg.lambda_disent
                    * (mi_s.estimate + mi_a.estimate - mi_s.surrogate - mi_a.surrogate),
            rec_state: bs.rec,
            rec_next_state: bs2.rec,
            rec_action: ba.rec,
            dynamics: coupling.dynamics,
            kl_state: kl_s,
            kl_action: kl_a,
            mi_state: mi_s.estimate,
            mi_action: mi_a.estimate,
            // The probes' readings come from the T steps after this one.
            probe_state: f64::NAN,
            probe_action: f64::NAN,
            hsic_state: bs.hsic,
            hsic_action: ba.hsic,
        };
        Ok((out, vec![bs.grads, bs2.grads, ba.grads, coupling.grads]))
    }
}

/// One branch of the hand-computed main step: its code's pass, ∂loss/∂z so far (decoder and
/// MINE), the decoder's gradients, and the terms reported.
struct HandBranch {
    post: Posterior,
    dz: Vec<f32>,
    /// ∂loss/∂μ beyond what reaches μ through z (MINE on the means).
    dmu: Option<Vec<f32>>,
    grads: GradStore,
    value: f64,
    rec: f64,
    /// Each code dimension's weight in the KL term's gradient (empty for the s' branch, which
    /// has none).
    kl_weights: Vec<f32>,
    /// KL and MINE terms (state and action branches).
    reg: Option<(f64, MineTerms)>,
    /// HSIC(μ, c) on MINE's rows (NaN without the penalty).
    hsic: f64,
}

/// The KL and MINE terms of a branch (state and action): T, the weights, and whether MINE's
/// gradient reaches the code.
struct Regularisers<'a> {
    mine: &'a mut Mine,
    /// The adversarial c-probe on the means and its weight λ_adv (`None`: off).
    adversary: Option<(&'a Adversary, f64)>,
    /// The weight λ_hsic of HSIC(μ, c) and its kernel (`None`: off).
    hsic: Option<(f64, HsicKernel)>,
    lambda_kl: f64,
    /// The free-bits floor on each dimension's KL (0: none).
    kl_free_bits: f64,
    lambda_mi: f64,
    mi_gradient: bool,
    /// MINE measures the posterior means (else the samples).
    on_means: bool,
    /// The batch positions MINE sees (`None`: all).
    rows: Option<&'a [usize]>,
}

impl HandBranch {
    /// A branch's forward pass and its backward pass through the decoder (and T): the code of
    /// `b` rows `(x, c)` from `enc` (`dim` wide, noise seeded by `seed`), ½‖Γ(z, c) − x‖²
    /// weighted by `rec_weight`, and with `reg` the KL term and MINE's surrogate.
    fn forward(
        (enc, dec, dim): (&Mlp, &Mlp, usize),
        (x, c): (&[f32], &[f32]),
        b: usize,
        rec_weight: f64,
        reg: Option<Regularisers>,
        seed: u64,
    ) -> Result<Self> {
        let mut rng = Pcg32::seed_from_u64(seed);
        let post = Posterior::encode(enc, (x, c), b, dim, &mut rng)?;
        let mut grads = GradStore::default();
        let (rec, mut dz) = reconstruction(dec, (&post.z, c), x, b, rec_weight as f32, &mut grads)?;
        let mut value = rec_weight * rec;
        let (mut kl_weights, mut terms, mut dmu, mut hsic) = (vec![], None, None, f64::NAN);
        if let Some(r) = reg {
            let (kl, kl_term, on) = post.kl_term(r.kl_free_bits);
            // MINE's input: the sample (borrowed) or the means, on every row or on `r.rows`
            // (copied out only then): the default costs no copy on this per-step path.
            let on_mu = r.adversary.is_some() || r.hsic.is_some();
            let means = (r.on_means || on_mu).then(|| post.means());
            let code = match &means {
                Some(m) if r.on_means => m,
                _ => &post.z,
            };
            let pick = |v: &[f32]| r.rows.map(|p| gather(v, v.len() / b, p));
            let (picked, c_picked) = (pick(code), pick(c));
            let (zm, cm) = (
                picked.as_deref().unwrap_or(code),
                c_picked.as_deref().unwrap_or(c),
            );
            let n = zm.len() / dim;
            let mi = r.mine.descent_terms(zm, cm, n, &mut rng, r.mi_gradient)?;
            if let Some(d) = &mi.dz {
                let target = if r.on_means {
                    dmu.get_or_insert_with(|| vec![0.0f32; b * dim])
                } else {
                    &mut dz
                };
                scatter_add(target, d, r.rows, dim, r.lambda_mi as f32);
            }
            if let (true, Some(mu)) = (on_mu, &means) {
                // The means on MINE's rows: MINE's own input when it reads the means.
                let picked = (!r.on_means).then(|| pick(mu)).flatten();
                let mu = if r.on_means {
                    zm
                } else {
                    picked.as_deref().unwrap_or(mu)
                };
                let target = dmu.get_or_insert_with(|| vec![0.0f32; b * dim]);
                if let Some((adv, weight)) = r.adversary {
                    let (v, d) = adv.confusion_terms(mu, cm, n, weight as f32)?;
                    scatter_add(target, &d, r.rows, dim, 1.0);
                    value += weight * v;
                }
                if let Some((weight, kernel)) = r.hsic {
                    let (v, d) = super::hsic::terms(mu, cm, n, kernel, weight as f32);
                    scatter_add(target, &d, r.rows, dim, 1.0);
                    value += weight * v;
                    hsic = v;
                }
            }
            value += r.lambda_kl * kl_term + r.lambda_mi * mi.surrogate;
            kl_weights = on.iter().map(|w| w * r.lambda_kl as f32).collect();
            terms = Some((kl, mi));
        }
        Ok(Self {
            post,
            dz,
            dmu,
            grads,
            value,
            rec,
            kl_weights,
            reg: terms,
            hsic,
        })
    }

    /// Adds the coupling term's `dz` and back-propagates through the encoder `enc` (with the
    /// KL term's gradient where the branch has one).
    fn finish(&mut self, enc: &Mlp, dz: &[f32]) -> Result<()> {
        self.dz.iter_mut().zip(dz).for_each(|(g, d)| *g += d);
        self.post.backward(
            enc,
            &self.dz,
            self.dmu.as_deref(),
            &self.kl_weights,
            &mut self.grads,
        )
    }

    fn regularisers(&self) -> (f64, &MineTerms) {
        let (kl, mi) = self.reg.as_ref().expect("a branch with KL and MINE terms");
        (*kl, mi)
    }
}

/// Adds `scale`·`d` (one row of `dim` per entry of `rows`, or every row) to the rows of `target`.
fn scatter_add(target: &mut [f32], d: &[f32], rows: Option<&[usize]>, dim: usize, scale: f32) {
    let add = |t: &mut [f32], d: &[f32]| t.iter_mut().zip(d).for_each(|(g, d)| *g += scale * d);
    match rows {
        None => add(target, d),
        Some(p) => {
            for (&i, d) in p.iter().zip(d.chunks(dim)) {
                add(&mut target[i * dim..(i + 1) * dim], d);
            }
        }
    }
}

//! Training the representation module: alternating updates of (encoders, decoders, dynamics) and
//! of the MINE statistics networks, on batches stratified across training robots.
//!
//! One step: (1) a batch of `batch_per_robot` transitions from every robot; the loss
//! L = λ_rec·(‖ŝ − s‖² + ‖ŝ' − s'‖²)/2 + ‖â − a‖²/2 + λ1·(I_Ts(z_s; c) + I_Ta(z_a; c))
//!     + λ2·‖F(z_s, z_a) − z_s'‖²/2 + λ3·(KL_s + KL_a)
//! (squared errors summed over dimensions, averaged over the batch; z_s' is the sampled encoding of
//! s', not detached) updates encoders, decoders and F, with T_s and T_a frozen; the MI terms are
//! MINE's bias-corrected surrogate, through the encoders (or detached when `mi_gradient` is off,
//! as in the authors' code); (2) `mine_steps` steps of T_s and T_a maximising their bounds on
//! fresh small stratified batches, with the encoders frozen (their samples detached).
use super::config::{ReprConfig, MINE_ACTIVATION};
use super::mine::{Mine, MineSpec};
use super::model::{ReprModel, Standardizer};
use crate::adam::Adam;
use crate::{LearnError, Result};
use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use irgail_core::dataset::Transitions;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::Serialize;

/// Loss terms of one step (one CSV row).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct ReprLosses {
    /// Step index (1-based).
    pub step: usize,
    /// Total loss.
    pub total: f64,
    /// State reconstruction, ½‖ŝ − s‖².
    pub rec_state: f64,
    /// Next-state reconstruction, ½‖ŝ' − s'‖².
    pub rec_next_state: f64,
    /// Action reconstruction, ½‖â − a‖².
    pub rec_action: f64,
    /// Latent dynamics, ½‖F(z_s, z_a) − z_s'‖².
    pub dynamics: f64,
    /// KL of the state encoder to N(0, I).
    pub kl_state: f64,
    /// KL of the action encoder to N(0, I).
    pub kl_action: f64,
    /// MINE estimate of I(z_s; c) (nats).
    pub mi_state: f64,
    /// MINE estimate of I(z_a; c) (nats).
    pub mi_action: f64,
}

/// Standardised training data grouped by robot, as tensors-to-be.
pub struct ReprData {
    /// Standardised s, a, s', c, row-major.
    pub s: Vec<f32>,
    /// Actions.
    pub a: Vec<f32>,
    /// Next states.
    pub s_next: Vec<f32>,
    /// Configurations.
    pub c: Vec<f32>,
    /// Row indices of each robot.
    pub by_robot: Vec<Vec<usize>>,
    /// (obs, act, cfg) dimensions.
    pub dims: (usize, usize, usize),
}

impl ReprData {
    /// Standardises the rows `rows` of `t` with `norm`.
    pub fn new(
        t: &Transitions,
        rows: &[usize],
        norm: &(Standardizer, Standardizer, Standardizer),
    ) -> Self {
        let (od, ad, cd) = (t.obs_dim, t.act_dim, t.cfg_dim);
        let pick = |v: &[f32], w: usize| -> Vec<f32> {
            rows.iter()
                .flat_map(|&i| v[i * w..(i + 1) * w].iter().copied())
                .collect()
        };
        let robots = rows
            .iter()
            .map(|&i| t.robot[i] as usize)
            .max()
            .map_or(0, |m| m + 1);
        let mut by_robot = vec![Vec::new(); robots];
        for (k, &i) in rows.iter().enumerate() {
            by_robot[t.robot[i] as usize].push(k);
        }
        by_robot.retain(|r| !r.is_empty());
        Self {
            s: norm.0.apply(&pick(&t.s, od)),
            a: norm.1.apply(&pick(&t.a, ad)),
            s_next: norm.0.apply(&pick(&t.s_next, od)),
            c: norm.2.apply(&pick(&t.c, cd)),
            by_robot,
            dims: (od, ad, cd),
        }
    }

    /// Tensors (s, a, s', c) of the given rows.
    pub fn batch(&self, rows: &[usize], dev: &Device) -> Result<(Tensor, Tensor, Tensor, Tensor)> {
        let (od, ad, cd) = self.dims;
        let g = |v: &[f32], w: usize| -> Result<Tensor> {
            Ok(Tensor::from_vec(
                rows.iter()
                    .flat_map(|&i| v[i * w..(i + 1) * w].iter().copied())
                    .collect::<Vec<_>>(),
                (rows.len(), w),
                dev,
            )?)
        };
        Ok((
            g(&self.s, od)?,
            g(&self.a, ad)?,
            g(&self.s_next, od)?,
            g(&self.c, cd)?,
        ))
    }

    /// `per` rows from every robot, with replacement.
    pub fn stratified(&self, per: usize, rng: &mut impl Rng) -> Vec<usize> {
        self.by_robot
            .iter()
            .flat_map(|rows| {
                (0..per)
                    .map(|_| rows[rng.random_range(0..rows.len())])
                    .collect::<Vec<_>>()
            })
            .collect()
    }
}

/// Splits each robot's rows: the last `fraction` of them (in file order) are held out.
pub fn split_holdout(t: &Transitions, fraction: f64) -> (Vec<usize>, Vec<usize>) {
    let robots = t.robot.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut by = vec![Vec::new(); robots];
    for (i, &r) in t.robot.iter().enumerate() {
        by[r as usize].push(i);
    }
    let (mut train, mut held) = (Vec::new(), Vec::new());
    for rows in by {
        let k = ((rows.len() as f64) * fraction).ceil() as usize;
        let cut = rows
            .len()
            .saturating_sub(k.min(rows.len().saturating_sub(1)));
        train.extend_from_slice(&rows[..cut]);
        held.extend_from_slice(&rows[cut..]);
    }
    (train, held)
}

/// The variables of a var map with their names.
pub(crate) fn named_vars(v: &VarMap) -> Vec<(String, candle_core::Var)> {
    v.data()
        .lock()
        .expect("var map lock")
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect()
}

/// The representation module with its MINE networks, optimisers and data.
pub struct ReprTrainer {
    /// The networks being trained.
    pub model: ReprModel,
    /// T_s.
    pub mine_s: Mine,
    /// T_a.
    pub mine_a: Mine,
    opt: Adam,
    opt_ts: Adam,
    opt_ta: Adam,
    /// Steps done.
    pub step: usize,
    rng: Pcg32,
    /// Training rows, standardised.
    pub train: ReprData,
    /// Held-out rows, standardised.
    pub holdout: ReprData,
    /// Threads for the MINE steps (1 or 2; results are the same either way). Default: 2 where
    /// the machine has two cores or more.
    pub threads: usize,
}

impl ReprTrainer {
    /// A trainer on dataset `t` (at least two robots), seeded.
    pub fn new(cfg: ReprConfig, t: &Transitions, seed: u64, dev: &Device) -> Result<Self> {
        cfg.validate()?;
        if t.is_empty() {
            return Err(LearnError::config("dataset", "empty", "needs transitions"));
        }
        let (train_rows, held_rows) = split_holdout(t, cfg.holdout_fraction);
        let pick = |v: &[f32], w: usize| -> Vec<f32> {
            train_rows
                .iter()
                .flat_map(|&i| v[i * w..(i + 1) * w].iter().copied())
                .collect()
        };
        let norm = (
            Standardizer::fit(&pick(&t.s, t.obs_dim), t.obs_dim),
            Standardizer::fit(&pick(&t.a, t.act_dim), t.act_dim),
            Standardizer::fit(&pick(&t.c, t.cfg_dim), t.cfg_dim),
        );
        let train = ReprData::new(t, &train_rows, &norm);
        if train.by_robot.len() < 2 {
            return Err(LearnError::config(
                "dataset",
                format!("{} robot(s)", train.by_robot.len()),
                "invariance needs data from at least two robots",
            ));
        }
        let holdout = ReprData::new(t, &held_rows, &norm);
        let mut rng = Pcg32::seed_from_u64(seed);
        let dims = (t.obs_dim, t.act_dim, t.cfg_dim);
        let model = ReprModel::new(cfg.clone(), dims, norm, &mut rng, dev)?;
        let spec = MineSpec {
            hidden: &cfg.mine_hidden,
            activation: MINE_ACTIVATION,
            bound: cfg.mine_bound,
            ma_rate: cfg.mine_ma_rate,
        };
        let mine_s = Mine::new(cfg.z_state, t.cfg_dim, &spec, &mut rng, dev)?;
        let mine_a = Mine::new(cfg.z_action, t.cfg_dim, &spec, &mut rng, dev)?;
        let opt = Adam::new(named_vars(&model.vars), cfg.learning_rate, 1e-8)?;
        let opt_ts = Adam::new(named_vars(&mine_s.vars), cfg.mine_learning_rate, 1e-8)?;
        let opt_ta = Adam::new(named_vars(&mine_a.vars), cfg.mine_learning_rate, 1e-8)?;
        Ok(Self {
            model,
            mine_s,
            mine_a,
            opt,
            opt_ts,
            opt_ta,
            step: 0,
            rng,
            train,
            holdout,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(2)),
        })
    }

    /// All tensors of a checkpoint: networks (`model.*`, `mine_s.*`, `mine_a.*`) and the three
    /// optimisers' moments (`opt.*`, `opt_ts.*`, `opt_ta.*`).
    pub fn tensors(&self) -> Result<Vec<(String, Tensor)>> {
        let mut out = Vec::new();
        for (prefix, vars) in [
            ("model", &self.model.vars),
            ("mine_s", &self.mine_s.vars),
            ("mine_a", &self.mine_a.vars),
        ] {
            for (k, v) in named_vars(vars) {
                out.push((format!("{prefix}.{k}"), v.as_tensor().clone()));
            }
        }
        for (prefix, opt) in [
            ("opt", &self.opt),
            ("opt_ts", &self.opt_ts),
            ("opt_ta", &self.opt_ta),
        ] {
            out.extend(
                opt.state()?
                    .into_iter()
                    .map(|(k, t)| (format!("{prefix}.{k}"), t)),
            );
        }
        Ok(out)
    }

    /// Everything else a resumed run needs, as JSON.
    pub fn state_json(&self) -> serde_json::Value {
        serde_json::json!({
            "cfg": self.model.cfg,
            "dims": self.model.dims,
            "norm": [self.model.norm.0, self.model.norm.1, self.model.norm.2],
            "step": self.step,
            "adam_steps": [self.opt.step, self.opt_ts.step, self.opt_ta.step],
            "mine_ma": [self.mine_s.moving_average(), self.mine_a.moving_average()],
            "rng": self.rng,
        })
    }

    /// Restores a checkpoint written from [`ReprTrainer::tensors`] and [`ReprTrainer::state_json`]
    /// onto a trainer built on the same data and settings.
    pub fn restore(
        &mut self,
        tensors: &std::collections::HashMap<String, Tensor>,
        state: &serde_json::Value,
    ) -> Result<()> {
        let bad = |why: String| LearnError::Checkpoint {
            path: "(representation checkpoint)".into(),
            why,
        };
        for (prefix, vars) in [
            ("model", &self.model.vars),
            ("mine_s", &self.mine_s.vars),
            ("mine_a", &self.mine_a.vars),
        ] {
            for (k, v) in named_vars(vars) {
                let key = format!("{prefix}.{k}");
                let t = tensors
                    .get(&key)
                    .ok_or_else(|| bad(format!("missing tensor '{key}'")))?;
                if t.dims() != v.as_tensor().dims() {
                    return Err(bad(format!(
                        "tensor '{key}' has shape {:?}, expected {:?}",
                        t.dims(),
                        v.as_tensor().dims()
                    )));
                }
                v.set(t)?;
            }
        }
        let steps: Vec<usize> = serde_json::from_value(state["adam_steps"].clone())
            .map_err(|e| bad(format!("adam_steps: {e}")))?;
        for ((prefix, opt), step) in [
            ("opt", &mut self.opt),
            ("opt_ts", &mut self.opt_ts),
            ("opt_ta", &mut self.opt_ta),
        ]
        .into_iter()
        .zip(steps)
        {
            opt.restore(step, |k| tensors.get(&format!("{prefix}.{k}")).cloned())
                .map_err(bad)?;
        }
        let ma: Vec<Option<f64>> = serde_json::from_value(state["mine_ma"].clone())
            .map_err(|e| bad(format!("mine_ma: {e}")))?;
        self.mine_s
            .set_moving_average(ma.first().copied().flatten());
        self.mine_a.set_moving_average(ma.get(1).copied().flatten());
        self.rng =
            serde_json::from_value(state["rng"].clone()).map_err(|e| bad(format!("rng: {e}")))?;
        self.step = state["step"]
            .as_u64()
            .ok_or_else(|| bad("no step".into()))? as usize;
        Ok(())
    }

    /// One encoder/decoder/dynamics step followed by the MINE steps.
    ///
    /// The loss splits into three branches that share no computation (s: Φ_s, Γ_s, KL_s and
    /// I(z_s; c); s': Φ_s, Γ_s; a: Φ_a, Γ_a, KL_a and I(z_a; c)) and the coupling term
    /// λ2·L_dyn(z_s, z_a, z_s') plus F's weight decay. The branches run forward (on two threads
    /// when `threads` ≥ 2: s on one, s' and a on the other); the coupling term is differentiated
    /// with respect to the three codes; each branch then back-propagates its own loss plus
    /// ⟨code, ∂coupling/∂code⟩, and Adam sums the four gradient stores. That is exactly the
    /// gradient of the whole loss. Each branch draws its noise from its own generator, seeded
    /// here, so results do not depend on the thread count.
    pub fn step(&mut self) -> Result<ReprLosses> {
        let (out, grads) = self.main_step(false)?;
        // Encoders, decoders and dynamics only: T's gradients from this loss are discarded.
        self.opt.step_sum(&grads.iter().collect::<Vec<_>>(), None)?;
        for _ in 0..self.model.cfg.mine_steps {
            self.mine_step()?;
        }
        self.step += 1;
        Ok(out)
    }

    /// The main step's losses and gradient stores (summed by Adam); with `one_graph`, the same
    /// gradient from the whole loss as one graph (the reference for the split, in tests).
    fn main_step(
        &mut self,
        one_graph: bool,
    ) -> Result<(ReprLosses, Vec<candle_core::backprop::GradStore>)> {
        let cfg = self.model.cfg.clone();
        let dev = self.model.device().clone();
        let rows = self.train.stratified(cfg.batch_per_robot, &mut self.rng);
        let (s, a, s2, c) = self.train.batch(&rows, &dev)?;
        let seeds: [u64; 3] = [self.rng.random(), self.rng.random(), self.rng.random()];
        let m = &self.model;
        let c = &c;
        let sq = |x: &Tensor, y: &Tensor| -> Result<Tensor> {
            Ok((x.sub(y)?.sqr()?.sum(1)?.mean_all()? * 0.5)?)
        };
        let mi_input = |z: &Tensor| {
            if cfg.mi_gradient {
                z.clone()
            } else {
                z.detach()
            }
        };
        let (mine_s, mine_a) = (&mut self.mine_s, &mut self.mine_a);
        let state = move || -> Result<Branch> {
            let mut rng = Pcg32::seed_from_u64(seeds[0]);
            let g = m.encode_state(&s, c)?;
            let z = g.sample(&mut rng)?;
            let rec = sq(&m.decode_state(&z, c)?, &s)?;
            let kl = g.kl_to_standard_normal()?.mean_all()?;
            let mi = mine_s.eval(&mi_input(&z), c, &mut rng, false)?;
            let loss = (((&rec * cfg.lambda_recon)? + (&kl * cfg.lambda_kl)?)?
                + (&mi.surrogate * cfg.lambda_disent)?)?;
            Branch::new(z, loss, rec, Some((kl, mi)))
        };
        let next_state = move || -> Result<Branch> {
            let mut rng = Pcg32::seed_from_u64(seeds[1]);
            let z = m.encode_state(&s2, c)?.sample(&mut rng)?;
            let rec = sq(&m.decode_state(&z, c)?, &s2)?;
            let loss = (&rec * cfg.lambda_recon)?;
            Branch::new(z, loss, rec, None)
        };
        let mut action = move || -> Result<Branch> {
            let mut rng = Pcg32::seed_from_u64(seeds[2]);
            let g = m.encode_action(&a, c)?;
            let z = g.sample(&mut rng)?;
            let rec = sq(&m.decode_action(&z, c)?, &a)?;
            let kl = g.kl_to_standard_normal()?.mean_all()?;
            let mi = mine_a.eval(&mi_input(&z), c, &mut rng, false)?;
            let loss = ((&rec + (&kl * cfg.lambda_kl)?)? + (&mi.surrogate * cfg.lambda_disent)?)?;
            Branch::new(z, loss, rec, Some((kl, mi)))
        };
        let threads = self.threads;
        let (bs, (bs2, ba)) = both(threads, state, || Ok((next_state()?, action()?)))?;
        // The coupling term on leaf copies of the codes, for its gradient with respect to them.
        let leaf = |b: &Branch| -> Result<candle_core::Var> {
            Ok(candle_core::Var::from_tensor(&b.z.detach())?)
        };
        let (ls, la, ls2) = (leaf(&bs)?, leaf(&ba)?, leaf(&bs2)?);
        let dynamics = sq(
            &m.dynamics(ls.as_tensor(), la.as_tensor())?,
            ls2.as_tensor(),
        )?;
        let coupling =
            ((&dynamics * cfg.lambda_dyn)? + (m.dynamics_l2()? * cfg.dyn_weight_decay)?)?;
        let value = bs.value + bs2.value + ba.value + coupling.to_scalar::<f32>()?;
        if !value.is_finite() {
            return Err(LearnError::Diverged {
                update: self.step + 1,
                what: format!("the representation loss ({value})"),
            });
        }
        let grads = if one_graph {
            // The reference: the whole loss as one graph on the codes themselves.
            let dynamics = sq(&m.dynamics(&bs.z, &ba.z)?, &bs2.z)?;
            let total = ((((&bs.loss + &bs2.loss)? + &ba.loss)? + (&dynamics * cfg.lambda_dyn)?)?
                + (m.dynamics_l2()? * cfg.dyn_weight_decay)?)?;
            vec![total.backward()?]
        } else {
            let coupling_grads = coupling.backward()?;
            // No entry (λ2 = 0: candle prunes the zero-weighted branch) means a zero gradient.
            let code_grad =
                |l: &candle_core::Var| coupling_grads.get(l.as_tensor()).map(|g| g.detach());
            let (gs, ga, gs2) = (code_grad(&ls), code_grad(&la), code_grad(&ls2));
            let (state_grads, (next_grads, action_grads)) = both(
                threads,
                || bs.backward(gs.as_ref()),
                || Ok((bs2.backward(gs2.as_ref())?, ba.backward(ga.as_ref())?)),
            )?;
            vec![state_grads, next_grads, action_grads, coupling_grads]
        };
        let scalar = |t: &Tensor| -> Result<f64> { Ok(t.to_scalar::<f32>()? as f64) };
        let (kl_s, mi_s) = bs.regularisers();
        let (kl_a, mi_a) = ba.regularisers();
        // Report the loss with MINE's estimates in place of its surrogates (which, for DV, are
        // offset by about −1 each and only there for their gradient).
        let reported = value as f64
            + cfg.lambda_disent
                * (scalar(&mi_s.estimate)? + scalar(&mi_a.estimate)?
                    - scalar(&mi_s.surrogate)?
                    - scalar(&mi_a.surrogate)?);
        let out = ReprLosses {
            step: self.step + 1,
            total: reported,
            rec_state: scalar(&bs.rec)?,
            rec_next_state: scalar(&bs2.rec)?,
            rec_action: scalar(&ba.rec)?,
            dynamics: scalar(&dynamics)?,
            kl_state: scalar(kl_s)?,
            kl_action: scalar(kl_a)?,
            mi_state: scalar(&mi_s.estimate)?,
            mi_action: scalar(&mi_a.estimate)?,
        };
        Ok((out, grads))
    }

    /// One step of T_s and T_a maximising their bounds, encoders frozen. The two halves share
    /// nothing but the batch, so they run on two threads when `threads` ≥ 2; each draws its
    /// noise and permutation from its own generator seeded here, so the result does not depend
    /// on the thread count.
    fn mine_step(&mut self) -> Result<()> {
        let dev = self.model.device().clone();
        let rows = self
            .train
            .stratified(self.model.cfg.mine_batch_per_robot, &mut self.rng);
        let (s, a, _, c) = self.train.batch(&rows, &dev)?;
        let mut rng_s = Pcg32::seed_from_u64(self.rng.random());
        let mut rng_a = Pcg32::seed_from_u64(self.rng.random());
        let model = &self.model;
        let (b, c) = (rows.len(), &c);
        let cv = &c.flatten_all()?.to_vec1::<f32>()?;
        // T's gradients by hand (Mine::ascent_gradient): no graph for a step that needs none.
        let (mine_s, opt_ts) = (&mut self.mine_s, &mut self.opt_ts);
        let state_half = move || -> Result<()> {
            let z = model.encode_state(&s, c)?.sample(&mut rng_s)?;
            let z = z.flatten_all()?.to_vec1::<f32>()?;
            opt_ts.step(&mine_s.ascent_gradient(&z, cv, b, &mut rng_s)?, None)?;
            Ok(())
        };
        let (mine_a, opt_ta) = (&mut self.mine_a, &mut self.opt_ta);
        let action_half = move || -> Result<()> {
            let z = model.encode_action(&a, c)?.sample(&mut rng_a)?;
            let z = z.flatten_all()?.to_vec1::<f32>()?;
            opt_ta.step(&mine_a.ascent_gradient(&z, cv, b, &mut rng_a)?, None)?;
            Ok(())
        };
        both(self.threads, state_half, action_half)?;
        Ok(())
    }
}

/// Runs `first` and `second`, on two threads when `threads` ≥ 2.
fn both<A: Send, B>(
    threads: usize,
    first: impl FnOnce() -> Result<A> + Send,
    second: impl FnOnce() -> Result<B>,
) -> Result<(A, B)> {
    if threads < 2 {
        return Ok((first()?, second()?));
    }
    std::thread::scope(|scope| {
        let a = scope.spawn(first);
        let b = second();
        let a = a.join().expect("representation worker panicked")?;
        Ok((a, b?))
    })
}

/// One forward branch of the main step: its code, its weighted loss and the terms reported.
struct Branch {
    z: Tensor,
    loss: Tensor,
    value: f32,
    rec: Tensor,
    /// KL and MINE evaluation (state and action branches).
    reg: Option<(Tensor, crate::repr::mine::MineEval)>,
}

impl Branch {
    fn new(
        z: Tensor,
        loss: Tensor,
        rec: Tensor,
        reg: Option<(Tensor, crate::repr::mine::MineEval)>,
    ) -> Result<Self> {
        let value = loss.to_scalar::<f32>()?;
        Ok(Self {
            z,
            loss,
            value,
            rec,
            reg,
        })
    }

    /// Gradients of this branch's loss plus ⟨z, dz⟩, `dz` the coupling term's gradient (none:
    /// zero).
    fn backward(&self, dz: Option<&Tensor>) -> Result<candle_core::backprop::GradStore> {
        Ok(match dz {
            Some(dz) => (&self.loss + (&self.z * dz)?.sum_all()?)?.backward()?,
            None => self.loss.backward()?,
        })
    }

    fn regularisers(&self) -> (&Tensor, &crate::repr::mine::MineEval) {
        let (kl, mi) = self.reg.as_ref().expect("a branch with KL and MINE terms");
        (kl, mi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two robots whose states are a shifted copy of each other, for short trainer runs.
    fn two_robots() -> Transitions {
        let mut t = Transitions::new(2, 1, 1);
        let mut rng = Pcg32::seed_from_u64(3);
        for r in 0..2u32 {
            for k in 0..200 {
                let s = [
                    rng.random_range(-1.0..1.0) + r as f64,
                    rng.random_range(-1.0..1.0),
                ];
                let a = [rng.random_range(-1.0..1.0)];
                let s2 = [s[0] + 0.1 * a[0], s[1]];
                t.push(
                    &s,
                    &a,
                    &s2,
                    &[r as f64],
                    0.0,
                    false,
                    k % 50 == 49,
                    k / 50,
                    r,
                );
            }
        }
        t
    }

    fn run(seed: u64, threads: usize) -> Vec<f64> {
        let mut tr =
            ReprTrainer::new(ReprConfig::default(), &two_robots(), seed, &Device::Cpu).unwrap();
        tr.threads = threads;
        (0..5)
            .map(|_| {
                let l = tr.step().unwrap();
                l.total + l.mi_state + l.mi_action
            })
            .collect()
    }

    /// The split main step (three branches + the coupling term, Adam summing four stores)
    /// gives the gradient of the whole loss built as one graph, with and without the MI
    /// gradient, on one thread and on two.
    #[test]
    fn the_split_gradient_is_the_whole_loss_gradient() {
        for (mi_gradient, threads, lambda_dyn) in [
            (true, 1, 5.0),
            (true, 2, 5.0),
            (false, 2, 5.0),
            (true, 2, 0.0),
        ] {
            let cfg = ReprConfig {
                mi_gradient,
                lambda_dyn,
                ..ReprConfig::default()
            };
            let mut split = ReprTrainer::new(cfg.clone(), &two_robots(), 4, &Device::Cpu).unwrap();
            let mut whole = ReprTrainer::new(cfg, &two_robots(), 4, &Device::Cpu).unwrap();
            split.threads = threads;
            for _ in 0..3 {
                // A few ordinary steps first, so that T and F are not at their initial values.
                split.step().unwrap();
                whole.step().unwrap();
            }
            let (ls, gs) = split.main_step(false).unwrap();
            let (lw, gw) = whole.main_step(true).unwrap();
            assert_eq!(ls.total, lw.total);
            let (gs, gw) = (
                split.opt.grads(&gs.iter().collect::<Vec<_>>()).unwrap(),
                whole.opt.grads(&gw.iter().collect::<Vec<_>>()).unwrap(),
            );
            let mut worst = 0.0f32;
            for (a, b) in gs.iter().zip(&gw) {
                // A variable outside the loss (F's bias when λ2 = 0) has no gradient in either.
                let (a, b) = match (a, b) {
                    (None, None) => continue,
                    (Some(a), Some(b)) => (a, b),
                    _ => panic!("a gradient in one of the two only"),
                };
                for (x, y) in a.iter().zip(b) {
                    worst = worst.max((x - y).abs() / (1e-3 + y.abs()));
                }
            }
            assert!(
                worst < 1e-4,
                "mi_gradient {mi_gradient}: worst relative gap {worst}"
            );
        }
    }

    #[test]
    fn a_seed_fixes_the_run_whatever_the_thread_count() {
        let one = run(7, 1);
        assert_eq!(one, run(7, 1), "same seed, same losses");
        assert_eq!(
            one,
            run(7, 2),
            "two threads for the MINE steps change nothing"
        );
        assert_ne!(one, run(8, 1), "another seed, other losses");
    }
}

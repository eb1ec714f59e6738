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
use super::by_hand::{reconstruction, Coupling, Posterior};
use super::config::{CScaling, MineInput, MineRows, ReprConfig, MINE_ACTIVATION};
use super::mine::{Mine, MineSpec, MineTerms};
use super::model::{ReprModel, Standardizer};
use crate::adam::Adam;
use crate::mlp::Mlp;
use crate::{LearnError, Result};
use candle_core::{backprop::GradStore, Device, Tensor};
use candle_nn::VarMap;
use irgail_core::dataset::Transitions;
use irgail_core::fork_join::ForkJoin;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg32;
use serde::Serialize;
use std::sync::Mutex;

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

impl ReprLosses {
    /// The terms after the step, in the field order (`losses.csv`'s columns after `step`).
    pub fn terms(&self) -> [f64; 9] {
        [
            self.total,
            self.rec_state,
            self.rec_next_state,
            self.rec_action,
            self.dynamics,
            self.kl_state,
            self.kl_action,
            self.mi_state,
            self.mi_action,
        ]
    }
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
    /// The dataset's robot id of each entry of `by_robot`.
    pub robot_ids: Vec<u32>,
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
        let pick = |v: &[f32], w: usize| gather(v, w, rows);
        let robots = rows
            .iter()
            .map(|&i| t.robot[i] as usize)
            .max()
            .map_or(0, |m| m + 1);
        let mut by_robot = vec![Vec::new(); robots];
        for (k, &i) in rows.iter().enumerate() {
            by_robot[t.robot[i] as usize].push(k);
        }
        let robot_ids = (0..robots as u32)
            .filter(|&r| !by_robot[r as usize].is_empty())
            .collect();
        by_robot.retain(|r| !r.is_empty());
        Self {
            s: norm.0.apply(&pick(&t.s, od)),
            a: norm.1.apply(&pick(&t.a, ad)),
            s_next: norm.0.apply(&pick(&t.s_next, od)),
            c: norm.2.apply(&pick(&t.c, cd)),
            by_robot,
            robot_ids,
            dims: (od, ad, cd),
        }
    }

    /// (s, a, s', c) of the given rows, row-major.
    pub fn rows(&self, rows: &[usize]) -> (Vec<f32>, Vec<f32>, Vec<f32>, Vec<f32>) {
        let (od, ad, cd) = self.dims;
        (
            gather(&self.s, od, rows),
            gather(&self.a, ad, rows),
            gather(&self.s_next, od, rows),
            gather(&self.c, cd, rows),
        )
    }

    /// Tensors (s, a, s', c) of the given rows.
    pub fn batch(&self, rows: &[usize], dev: &Device) -> Result<(Tensor, Tensor, Tensor, Tensor)> {
        let (od, ad, cd) = self.dims;
        let (s, a, s2, c) = self.rows(rows);
        let n = rows.len();
        Ok((
            Tensor::from_vec(s, (n, od), dev)?,
            Tensor::from_vec(a, (n, ad), dev)?,
            Tensor::from_vec(s2, (n, od), dev)?,
            Tensor::from_vec(c, (n, cd), dev)?,
        ))
    }

    /// `per` rows from every robot, with replacement.
    pub fn stratified(&self, per: usize, rng: &mut impl Rng) -> Vec<usize> {
        self.stratified_among(per, None, rng)
    }

    /// `per` rows from every robot whose entry of `among` (indexed like `by_robot`) is true,
    /// or from every robot when `among` is `None`; with replacement, in robot order.
    pub fn stratified_among(
        &self,
        per: usize,
        among: Option<&[bool]>,
        rng: &mut impl Rng,
    ) -> Vec<usize> {
        self.by_robot
            .iter()
            .enumerate()
            .filter(|(k, _)| among.is_none_or(|m| m[*k]))
            .flat_map(|(_, rows)| {
                (0..per)
                    .map(|_| rows[rng.random_range(0..rows.len())])
                    .collect::<Vec<_>>()
            })
            .collect()
    }
}

/// Rows `rows` of a row-major matrix `v` of width `w`, in that order.
fn gather(v: &[f32], w: usize, rows: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(rows.len() * w);
    for &i in rows {
        out.extend_from_slice(&v[i * w..(i + 1) * w]);
    }
    out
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

/// What the trainer knows of a dataset beyond its rows (from the dataset's header).
#[derive(Debug, Clone, Default)]
pub struct DataInfo {
    /// The family's configuration space, lower and upper bound of each factor (needed by
    /// `c_scaling = space`).
    pub c_bounds: Option<(Vec<f64>, Vec<f64>)>,
    /// Per robot id of the dataset: whether its rows come from a random policy (needed by
    /// `mine_rows = random`).
    pub random_robot: Option<Vec<bool>>,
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
    /// Which robots of `train.by_robot` the disentangle term sees (`None`: all).
    pub mine_robots: Option<Vec<bool>>,
    /// Threads for the steps' two halves (1 or 2; results are the same either way). Default:
    /// 2 where the machine has two cores or more.
    pub threads: usize,
    /// The second thread, started at the first step with `threads` ≥ 2 and kept: the same
    /// half of each step runs on it every time, so its networks stay in its core's cache.
    pool: Option<ForkJoin>,
}

impl ReprTrainer {
    /// A trainer on dataset `t` (at least two robots), seeded, for settings that need nothing
    /// beyond the rows (`c_scaling = batch`, `mine_rows = all`).
    pub fn new(cfg: ReprConfig, t: &Transitions, seed: u64, dev: &Device) -> Result<Self> {
        Self::with_info(cfg, t, &DataInfo::default(), seed, dev)
    }

    /// A trainer on dataset `t` (at least two robots) described by `info`, seeded.
    pub fn with_info(
        cfg: ReprConfig,
        t: &Transitions,
        info: &DataInfo,
        seed: u64,
        dev: &Device,
    ) -> Result<Self> {
        cfg.validate()?;
        if t.is_empty() {
            return Err(LearnError::config("dataset", "empty", "needs transitions"));
        }
        let (train_rows, held_rows) = split_holdout(t, cfg.holdout_fraction);
        let pick = |v: &[f32], w: usize| gather(v, w, &train_rows);
        let c_norm = match cfg.c_scaling {
            CScaling::Batch => Standardizer::fit(&pick(&t.c, t.cfg_dim), t.cfg_dim),
            CScaling::Space => space_scaling(info, t.cfg_dim)?,
        };
        let norm = (
            Standardizer::fit(&pick(&t.s, t.obs_dim), t.obs_dim),
            Standardizer::fit(&pick(&t.a, t.act_dim), t.act_dim),
            c_norm,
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
        let mine_robots = mine_robots(cfg.mine_rows, info, &train)?;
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
            mine_robots,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(2)),
            pool: None,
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
    /// On the CPU the step is computed by hand ([`super::by_hand`]); elsewhere as one candle
    /// graph ([`ReprTrainer::graph_step`], also the reference the tests compare against).
    pub fn step(&mut self) -> Result<ReprLosses> {
        if self.threads >= 2 && self.pool.is_none() {
            self.pool = Some(ForkJoin::new(2).map_err(|source| LearnError::Io {
                context: "starting the representation trainer's second thread".into(),
                source,
            })?);
        }
        let (out, grads) = if self.model.device().is_cpu() {
            self.hand_step()?
        } else {
            self.graph_step()?
        };
        // Encoders, decoders and dynamics only: T's gradients from this loss are discarded.
        self.opt.step_sum(&grads.iter().collect::<Vec<_>>(), None)?;
        self.mine_steps()?;
        self.step += 1;
        Ok(out)
    }

    /// The main step's batch and the seeds of its three branches' noise (s, s', a).
    fn draw_batch(&mut self, per_robot: usize) -> (Vec<usize>, [u64; 3]) {
        let rows = self.train.stratified(per_robot, &mut self.rng);
        let seeds = [self.rng.random(), self.rng.random(), self.rng.random()];
        (rows, seeds)
    }

    fn check_finite(&self, value: f64) -> Result<()> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(LearnError::Diverged {
                update: self.step + 1,
                what: format!("the representation loss ({value})"),
            })
        }
    }

    /// The main step by hand. The loss splits into three branches that share no computation
    /// (s: Φ_s, Γ_s, KL_s and I(z_s; c); s': Φ_s, Γ_s; a: Φ_a, Γ_a, KL_a and I(z_a; c)) and the
    /// coupling term λ2·L_dyn(z_s, z_a, z_s') plus F's weight decay. The branches run forward,
    /// and back through their decoders and T (on two threads when `threads` ≥ 2: s on one, s'
    /// and a on the other); the coupling term's gradients with respect to the three codes are
    /// added to each branch's, which then back-propagates through its encoder. Adam sums the
    /// four gradient stores. Each branch draws its noise from its own generator, seeded here,
    /// so results do not depend on the thread count.
    fn hand_step(&mut self) -> Result<(ReprLosses, Vec<GradStore>)> {
        let cfg = self.model.cfg.clone();
        let (rows, seeds) = self.draw_batch(cfg.batch_per_robot);
        let (s, a, s2, c) = self.train.rows(&rows);
        let (b, c) = (rows.len(), &c[..]);
        let m = &self.model;
        let l_rec = cfg.lambda_recon;
        let positions = self.mine_positions(cfg.batch_per_robot);
        let reg = |mine| Regularisers {
            mine,
            lambda_kl: cfg.lambda_kl,
            lambda_mi: cfg.lambda_disent,
            mi_gradient: cfg.mi_gradient,
            on_means: cfg.mine_input == MineInput::Mean,
            rows: positions.as_deref(),
        };
        let (reg_s, reg_a) = (reg(&mut self.mine_s), reg(&mut self.mine_a));
        let (st, act) = (
            (&m.enc_s, &m.dec_s, cfg.z_state),
            (&m.enc_a, &m.dec_a, cfg.z_action),
        );
        let state = move || HandBranch::forward(st, (&s, c), b, l_rec, Some(reg_s), seeds[0]);
        let next_state = move || HandBranch::forward(st, (&s2, c), b, l_rec, None, seeds[1]);
        let action = move || HandBranch::forward(act, (&a, c), b, 1.0, Some(reg_a), seeds[2]);
        let pool = self.pool.as_ref().filter(|_| self.threads >= 2);
        let (mut bs, (mut bs2, mut ba)) = both(pool, state, || Ok((next_state()?, action()?)))?;
        let coupling = Coupling::new(
            m,
            (&bs.post.z, &ba.post.z, &bs2.post.z),
            b,
            cfg.lambda_dyn as f32,
            cfg.dyn_weight_decay as f32,
        )?;
        let value = bs.value + bs2.value + ba.value + coupling.value;
        self.check_finite(value)?;
        let (gs, ga, gs2) = &coupling.dz;
        both(
            pool,
            || bs.finish(&m.enc_s, gs),
            || Ok((bs2.finish(&m.enc_s, gs2)?, ba.finish(&m.enc_a, ga)?)),
        )?;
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
        };
        Ok((out, vec![bs.grads, bs2.grads, ba.grads, coupling.grads]))
    }

    /// The main step's losses and gradient as one candle graph (any device): the reference
    /// for [`ReprTrainer::hand_step`]. Same batch, same noise, same loss.
    fn graph_step(&mut self) -> Result<(ReprLosses, Vec<GradStore>)> {
        let cfg = self.model.cfg.clone();
        let dev = self.model.device().clone();
        let (rows, seeds) = self.draw_batch(cfg.batch_per_robot);
        let (s, a, s2, c) = self.train.batch(&rows, &dev)?;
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
        let kl_s = g.kl_to_standard_normal()?.mean_all()?;
        let mi_s = self
            .mine_s
            .eval(&mi_input(&z_s, &g.mean)?, &c_mi, &mut rng, false)?;
        let mut rng = Pcg32::seed_from_u64(seeds[1]);
        let z_s2 = m.encode_state(&s2, &c)?.sample(&mut rng)?;
        let rec_s2 = sq(&m.decode_state(&z_s2, &c)?, &s2)?;
        let mut rng = Pcg32::seed_from_u64(seeds[2]);
        let g = m.encode_action(&a, &c)?;
        let z_a = g.sample(&mut rng)?;
        let rec_a = sq(&m.decode_action(&z_a, &c)?, &a)?;
        let kl_a = g.kl_to_standard_normal()?.mean_all()?;
        let mi_a = self
            .mine_a
            .eval(&mi_input(&z_a, &g.mean)?, &c_mi, &mut rng, false)?;
        let dynamics = sq(&m.dynamics(&z_s, &z_a)?, &z_s2)?;
        let total = (((rec_s.clone() + &rec_s2)? * cfg.lambda_recon)?
            + ((&rec_a + ((&kl_s + &kl_a)? * cfg.lambda_kl)?)?
                + ((&mi_s.surrogate + &mi_a.surrogate)? * cfg.lambda_disent)?)?)?;
        let total = ((total + (&dynamics * cfg.lambda_dyn)?)?
            + (m.dynamics_l2()? * cfg.dyn_weight_decay)?)?;
        let scalar = |t: &Tensor| -> Result<f64> { Ok(t.to_scalar::<f32>()? as f64) };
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
        };
        Ok((out, vec![total.backward()?]))
    }

    /// The `mine_steps` steps of T_s and T_a maximising their bounds, encoders frozen (by
    /// hand: the codes' forward pass and T's gradient, no graph), each on a fresh stratified
    /// batch. As the encoders do not change during them, each half encodes all its batches in
    /// one pass first. T_s's steps need nothing from T_a's, so the state half (all its steps)
    /// and the action half run on two threads when `threads` ≥ 2, meeting once; each draws its
    /// noise and permutations from its own generator seeded here, so the result does not
    /// depend on the thread count.
    fn mine_steps(&mut self) -> Result<()> {
        let steps = self.model.cfg.mine_steps;
        if steps == 0 {
            return Ok(());
        }
        let among = self.mine_robots.as_deref();
        let rows: Vec<usize> = (0..steps)
            .flat_map(|_| {
                self.train.stratified_among(
                    self.model.cfg.mine_batch_per_robot,
                    among,
                    &mut self.rng,
                )
            })
            .collect();
        let on_means = self.model.cfg.mine_input == MineInput::Mean;
        let (s, a, _, c) = self.train.rows(&rows);
        let seeds: [u64; 2] = [self.rng.random(), self.rng.random()];
        let (model, n, c) = (&self.model, rows.len(), &c[..]);
        let (b, cd) = (n / steps, model.dims.2);
        // T's steps on consecutive batches of b rows of the codes z (dim columns).
        let ascend = |mine: &mut Mine, opt: &mut Adam, z: &[f32], dim: usize, rng: &mut Pcg32| {
            for k in 0..steps {
                let (zk, ck) = (
                    &z[k * b * dim..(k + 1) * b * dim],
                    &c[k * b * cd..(k + 1) * b * cd],
                );
                opt.step(&mine.ascent_gradient(zk, ck, b, rng)?, None)?;
            }
            Ok(())
        };
        let (zs, za) = (model.cfg.z_state, model.cfg.z_action);
        let (mine_s, opt_ts) = (&mut self.mine_s, &mut self.opt_ts);
        let state_half = move || -> Result<()> {
            let mut rng = Pcg32::seed_from_u64(seeds[0]);
            let z = Posterior::encode(&model.enc_s, (&s, c), n, zs, &mut rng)?.into_code(on_means);
            ascend(mine_s, opt_ts, &z, zs, &mut rng)
        };
        let (mine_a, opt_ta) = (&mut self.mine_a, &mut self.opt_ta);
        let action_half = move || -> Result<()> {
            let mut rng = Pcg32::seed_from_u64(seeds[1]);
            let z = Posterior::encode(&model.enc_a, (&a, c), n, za, &mut rng)?.into_code(on_means);
            ascend(mine_a, opt_ta, &z, za, &mut rng)
        };
        let pool = self.pool.as_ref().filter(|_| self.threads >= 2);
        both(pool, state_half, action_half)?;
        Ok(())
    }
}

impl ReprTrainer {
    /// The positions, in a main-step batch of `per` rows from every robot, of the rows the
    /// disentangle term sees (`None`: every row).
    fn mine_positions(&self, per: usize) -> Option<Vec<usize>> {
        let mask = self.mine_robots.as_ref()?;
        Some(
            mask.iter()
                .enumerate()
                .filter(|(_, &m)| m)
                .flat_map(|(k, _)| k * per..(k + 1) * per)
                .collect(),
        )
    }
}

/// `c_scaling = space`: c's lower bounds map to 0 and its upper bounds to 1.
fn space_scaling(info: &DataInfo, cfg_dim: usize) -> Result<Standardizer> {
    let (lo, hi) = info.c_bounds.as_ref().ok_or_else(|| {
        LearnError::config(
            "c_scaling",
            "space",
            "needs the family's configuration space (the dataset's header names the family)",
        )
    })?;
    if lo.len() != cfg_dim
        || hi.len() != cfg_dim
        || lo
            .iter()
            .zip(hi)
            .any(|(l, h)| h.partial_cmp(l) != Some(std::cmp::Ordering::Greater))
    {
        return Err(LearnError::config(
            "configuration space",
            format!("{lo:?} to {hi:?}"),
            format!("{cfg_dim} factors, each upper bound above its lower bound"),
        ));
    }
    Ok(Standardizer {
        mean: lo.iter().map(|&l| l as f32).collect(),
        std: lo.iter().zip(hi).map(|(l, h)| (h - l) as f32).collect(),
    })
}

/// `mine_rows`: which entries of `train.by_robot` the disentangle term sees (`None`: all).
fn mine_robots(rows: MineRows, info: &DataInfo, train: &ReprData) -> Result<Option<Vec<bool>>> {
    if rows == MineRows::All {
        return Ok(None);
    }
    let random = info.random_robot.as_ref().ok_or_else(|| {
        LearnError::config(
            "mine_rows",
            "random",
            "needs to know which robots are random-policy rollouts (the dataset's header)",
        )
    })?;
    let mask: Vec<bool> = train
        .robot_ids
        .iter()
        .map(|&r| random.get(r as usize).copied().unwrap_or(false))
        .collect();
    let n = mask.iter().filter(|&&m| m).count();
    if n < 2 {
        return Err(LearnError::config(
            "mine_rows",
            format!("random ({n} random-policy robot(s) in the data)"),
            "at least two random-policy robots, or mine_rows = all",
        ));
    }
    Ok(Some(mask))
}

/// Runs `first` and `second`: on the pool's worker and the calling thread when there is a
/// pool, else one after the other. A panic in either is passed on to the caller.
fn both<A: Send, B: Send>(
    pool: Option<&ForkJoin>,
    first: impl FnOnce() -> Result<A> + Send,
    second: impl FnOnce() -> Result<B> + Send,
) -> Result<(A, B)> {
    let Some(pool) = pool.filter(|p| p.threads() >= 2) else {
        return Ok((first()?, second()?));
    };
    type Slot<R> = Mutex<Option<std::thread::Result<Result<R>>>>;
    let (jobs, a, b): (_, Slot<A>, Slot<B>) = (
        Mutex::new((Some(first), Some(second))),
        Mutex::new(None),
        Mutex::new(None),
    );
    fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
        m.lock().expect("representation job slot")
    }
    pool.run(&|i| match i {
        1 => {
            let f = lock(&jobs).0.take();
            *lock(&a) = f.map(|f| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        }
        0 => {
            let f = lock(&jobs).1.take();
            *lock(&b) = f.map(|f| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        }
        _ => {}
    });
    let done = "both halves ran";
    let (a, b) = (a.into_inner(), b.into_inner());
    let (a, b) = (
        a.expect("job slot").expect(done),
        b.expect("job slot").expect(done),
    );
    let a = a.unwrap_or_else(|p| std::panic::resume_unwind(p));
    let b = b.unwrap_or_else(|p| std::panic::resume_unwind(p));
    Ok((a?, b?))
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
    /// The weight of the KL term (0 for the s' branch, which has none).
    kl_weight: f32,
    /// KL and MINE terms (state and action branches).
    reg: Option<(f64, MineTerms)>,
}

/// The KL and MINE terms of a branch (state and action): T, the weights, and whether MINE's
/// gradient reaches the code.
struct Regularisers<'a> {
    mine: &'a mut Mine,
    lambda_kl: f64,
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
        let (mut kl_weight, mut terms, mut dmu) = (0.0, None, None);
        if let Some(r) = reg {
            let kl = post.kl();
            // MINE's input: the sample (borrowed) or the means, on every row or on `r.rows`
            // (copied out only then): the default costs no copy on this per-step path.
            let means = r.on_means.then(|| post.means());
            let code = means.as_deref().unwrap_or(&post.z);
            let picked = r
                .rows
                .map(|p| (gather(code, dim, p), gather(c, c.len() / b, p)));
            let (zm, cm) = picked.as_ref().map_or((code, c), |(z, c)| (&z[..], &c[..]));
            let mi = r
                .mine
                .descent_terms(zm, cm, zm.len() / dim, &mut rng, r.mi_gradient)?;
            if let Some(d) = &mi.dz {
                let l = r.lambda_mi as f32;
                let target = if r.on_means {
                    dmu.insert(vec![0.0f32; b * dim])
                } else {
                    &mut dz
                };
                let add =
                    |t: &mut [f32], d: &[f32]| t.iter_mut().zip(d).for_each(|(g, d)| *g += l * d);
                match r.rows {
                    None => add(target, d),
                    Some(p) => {
                        for (&i, d) in p.iter().zip(d.chunks(dim)) {
                            add(&mut target[i * dim..(i + 1) * dim], d);
                        }
                    }
                }
            }
            value += r.lambda_kl * kl + r.lambda_mi * mi.surrogate;
            kl_weight = r.lambda_kl as f32;
            terms = Some((kl, mi));
        }
        Ok(Self {
            post,
            dz,
            dmu,
            grads,
            value,
            rec,
            kl_weight,
            reg: terms,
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
            self.kl_weight,
            &mut self.grads,
        )
    }

    fn regularisers(&self) -> (f64, &MineTerms) {
        let (kl, mi) = self.reg.as_ref().expect("a branch with KL and MINE terms");
        (*kl, mi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two robots whose states are a shifted copy of each other, for short trainer runs.
    fn two_robots() -> Transitions {
        robots(2)
    }

    /// `n` robots (c = 0, 1, …) whose states are shifted copies of each other.
    fn robots(n: u32) -> Transitions {
        let mut t = Transitions::new(2, 1, 1);
        let mut rng = Pcg32::seed_from_u64(3);
        for r in 0..n {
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

    /// Three robots, the last an expert: what `mine_rows = random` and `c_scaling = space` need.
    fn three_robots_info() -> DataInfo {
        DataInfo {
            c_bounds: Some((vec![-1.0], vec![3.0])),
            random_robot: Some(vec![true, true, false]),
        }
    }

    /// The hand-computed main step (three branches + the coupling term, Adam summing four
    /// stores) gives the loss and the gradient of the whole loss built as one candle graph,
    /// with and without the MI gradient, on one thread and on two, without L_dyn, with MINE
    /// on the random robots' rows only, on the means, and with c scaled to its space.
    #[test]
    fn the_hand_step_is_the_graph_step() {
        let (all, rand) = (MineRows::All, MineRows::Random);
        let (sample, mean) = (MineInput::Sample, MineInput::Mean);
        for (mi_gradient, threads, lambda_dyn, mine_rows, mine_input, c_scaling) in [
            (true, 1, 5.0, all, sample, CScaling::Batch),
            (true, 2, 5.0, all, sample, CScaling::Batch),
            (false, 2, 5.0, all, sample, CScaling::Batch),
            (true, 2, 0.0, all, sample, CScaling::Batch),
            (true, 2, 5.0, rand, sample, CScaling::Batch),
            (true, 1, 5.0, all, mean, CScaling::Space),
            (true, 2, 5.0, rand, mean, CScaling::Space),
        ] {
            let cfg = ReprConfig {
                mi_gradient,
                lambda_dyn,
                mine_rows,
                mine_input,
                c_scaling,
                ..ReprConfig::default()
            };
            let (data, info) = (robots(3), three_robots_info());
            let new = |cfg: ReprConfig| {
                ReprTrainer::with_info(cfg, &data, &info, 4, &Device::Cpu).unwrap()
            };
            let mut hand = new(cfg.clone());
            let mut graph = new(cfg);
            hand.threads = threads;
            for _ in 0..3 {
                // A few ordinary steps first, so that T and F are not at their initial values.
                hand.step().unwrap();
                graph.step().unwrap();
            }
            let (lh, gh) = hand.hand_step().unwrap();
            let (lg, gg) = graph.graph_step().unwrap();
            for (h, g) in lh.terms().into_iter().zip(lg.terms()) {
                assert!(
                    (h - g).abs() < 1e-5 * (1.0 + g.abs()),
                    "loss terms {lh:?} vs {lg:?}"
                );
            }
            let (gh, gg) = (
                hand.opt.grads(&gh.iter().collect::<Vec<_>>()).unwrap(),
                graph.opt.grads(&gg.iter().collect::<Vec<_>>()).unwrap(),
            );
            let mut worst = 0.0f32;
            for (a, b) in gh.iter().zip(&gg) {
                // F's bias is outside the graph's loss when λ2 = 0 (no entry): a zero gradient.
                let (a, b) = match (a, b) {
                    (Some(a), Some(b)) => (a.clone(), b.clone()),
                    (Some(a), None) => (a.clone(), vec![0.0; a.len()]),
                    _ => panic!("a gradient missing from the hand step"),
                };
                assert_eq!(a.len(), b.len());
                for (x, y) in a.iter().zip(&b) {
                    worst = worst.max((x - y).abs() / (1e-3 + y.abs()));
                }
            }
            assert!(
                worst < 1e-4,
                "mi_gradient {mi_gradient}, λ2 {lambda_dyn}, {mine_rows:?}, {mine_input:?}: worst relative gap {worst}"
            );
        }
    }

    /// With `mine_rows = random` every MINE batch (the T steps' and the main step's rows) is
    /// drawn from the random-policy robots only; with `all` from every robot.
    #[test]
    fn mine_batches_hold_only_random_policy_rows_when_asked() {
        let (data, info) = (robots(3), three_robots_info());
        let cfg = ReprConfig {
            mine_rows: MineRows::Random,
            ..ReprConfig::default()
        };
        let mut tr = ReprTrainer::with_info(cfg, &data, &info, 2, &Device::Cpu).unwrap();
        assert_eq!(tr.mine_robots, Some(vec![true, true, false]));
        let mask = tr.mine_robots.clone();
        let rows = tr.train.stratified_among(24, mask.as_deref(), &mut tr.rng);
        assert_eq!(rows.len(), 48);
        let expert_rows = &tr.train.by_robot[2];
        assert!(rows.iter().all(|r| !expert_rows.contains(r)));
        assert!(rows.iter().any(|r| tr.train.by_robot[0].contains(r)));
        assert!(rows.iter().any(|r| tr.train.by_robot[1].contains(r)));
        // The main step's batch: 24 rows per robot in robot order; MINE sees the first 48.
        assert_eq!(tr.mine_positions(24), Some((0..48).collect()));
        let all = ReprTrainer::with_info(ReprConfig::default(), &data, &info, 2, &Device::Cpu);
        assert_eq!(all.unwrap().mine_positions(24), None);
        // Without the header's policy kinds, or with one random robot, it is an error.
        let err = ReprTrainer::new(
            ReprConfig {
                mine_rows: MineRows::Random,
                ..ReprConfig::default()
            },
            &data,
            2,
            &Device::Cpu,
        )
        .err()
        .unwrap();
        assert!(err.to_string().contains("mine_rows"), "{err}");
        let one = DataInfo {
            random_robot: Some(vec![true, false, false]),
            ..three_robots_info()
        };
        let cfg = ReprConfig {
            mine_rows: MineRows::Random,
            ..ReprConfig::default()
        };
        let err = ReprTrainer::with_info(cfg, &data, &one, 2, &Device::Cpu)
            .err()
            .unwrap();
        assert!(err.to_string().contains("1 random-policy robot"), "{err}");
    }

    /// `c_scaling = space` maps the space's corners to 0 and 1 (and B's statistics play no
    /// part); `batch` z-scores with the training rows' mean and deviation.
    #[test]
    fn space_scaling_maps_the_corners_to_0_and_1() {
        let (data, info) = (robots(3), three_robots_info());
        let cfg = ReprConfig {
            c_scaling: CScaling::Space,
            ..ReprConfig::default()
        };
        let tr = ReprTrainer::with_info(cfg.clone(), &data, &info, 2, &Device::Cpu).unwrap();
        assert_eq!(
            tr.model.norm.2.apply(&[-1.0, 3.0, 1.0]),
            vec![0.0, 1.0, 0.5]
        );
        let batch = ReprTrainer::with_info(ReprConfig::default(), &data, &info, 2, &Device::Cpu);
        // c = 0, 1, 2 in equal numbers: mean 1, deviation sqrt(2/3).
        let z = batch.unwrap().model.norm.2.apply(&[1.0, 2.0]);
        assert!(
            z[0].abs() < 1e-5 && (z[1] - 1.5f32.sqrt()).abs() < 1e-4,
            "{z:?}"
        );
        let err = ReprTrainer::new(cfg, &data, 2, &Device::Cpu).err().unwrap();
        assert!(err.to_string().contains("c_scaling"), "{err}");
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

    /// A non-finite loss (here from a poisoned decoder weight) stops the step with a
    /// `Diverged` error naming the update, before any parameter moves: the caller keeps its
    /// last good checkpoint (`irgail train-repr` does).
    #[test]
    fn a_non_finite_loss_stops_the_step_before_any_update() {
        for threads in [1, 2] {
            let mut tr =
                ReprTrainer::new(ReprConfig::default(), &two_robots(), 1, &Device::Cpu).unwrap();
            tr.threads = threads;
            tr.step().unwrap();
            let vars = named_vars(&tr.model.vars);
            let (_, w) = vars.iter().find(|(k, _)| k == "dec_s.0.weight").unwrap();
            let mut poisoned = w
                .as_tensor()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            poisoned[0] = f32::NAN;
            w.set(&Tensor::from_vec(poisoned, w.as_tensor().dims(), &Device::Cpu).unwrap())
                .unwrap();
            let snapshot = |tr: &ReprTrainer| -> Vec<(String, Vec<f32>)> {
                let mut v: Vec<_> = tr
                    .tensors()
                    .unwrap()
                    .into_iter()
                    .map(|(k, t)| (k, t.flatten_all().unwrap().to_vec1::<f32>().unwrap()))
                    .collect();
                v.sort_by(|a, b| a.0.cmp(&b.0));
                v
            };
            let before = snapshot(&tr);
            let err = tr.step().unwrap_err();
            assert!(
                matches!(err, LearnError::Diverged { update: 2, .. }),
                "{err}"
            );
            assert!(err.to_string().contains("representation loss"), "{err}");
            assert_eq!(tr.step, 1);
            let after = snapshot(&tr);
            assert_eq!(before.len(), after.len());
            for ((k, a), (_, b)) in before.iter().zip(&after) {
                let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "{k} changed after the failed step");
            }
        }
    }
}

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
use super::adversary::Adversary;
use super::by_hand::Posterior;
use super::config::{CScaling, MineInput, MineRows, ReprConfig, ReprInit, MINE_ACTIVATION};
use super::data::{gather, split_holdout, ReprData, Rows};
use super::mine::{Mine, MineSpec};
use super::model::{ReprModel, Standardizer};
use crate::adam::{named_vars, Adam};
use crate::{LearnError, Result};
use candle_core::Device;
use irgail_core::dataset::Transitions;
use irgail_core::fork_join::{both, ForkJoin};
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
    /// The adversarial probe's own reading of c from μ_s: ½‖P(μ_s) − c‖² on its fit batches
    /// (mean over the step's fit steps, each before its update; ½ per dimension of c is what
    /// predicting the mean gives). NaN without the probe. Not a term of the loss.
    pub probe_state: f64,
    /// The same for μ_a.
    pub probe_action: f64,
    /// HSIC(μ_s, c) on the main step's MINE rows (`hsic > 0`; NaN without the penalty). Its
    /// λ_hsic-weighted value is in `total`.
    pub hsic_state: f64,
    /// HSIC(μ_a, c), the same.
    pub hsic_action: f64,
}

impl ReprLosses {
    /// The main step's terms, in the field order (`losses.csv`'s columns after `step`, up to
    /// the probes' readings).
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
    pub(super) opt: Adam,
    pub(super) opt_ts: Adam,
    pub(super) opt_ta: Adam,
    /// Steps done.
    pub step: usize,
    pub(super) rng: Pcg32,
    /// Training rows, standardised.
    pub train: ReprData,
    /// Held-out rows, standardised.
    pub holdout: ReprData,
    /// The adversarial c-probes on μ_s and μ_a (`c_adversary > 0`, else `None`).
    pub adv_s: Option<Adversary>,
    /// The probe on μ_a.
    pub adv_a: Option<Adversary>,
    /// Which robots of `train.by_robot` the disentangle term sees (`None`: all).
    pub mine_robots: Option<Vec<bool>>,
    /// Threads for the steps' two halves (1 or 2; results are the same either way). Default:
    /// 2 where the machine has two cores or more.
    pub threads: usize,
    /// The second thread, started at the first step with `threads` ≥ 2 and kept: the same
    /// half of each step runs on it every time, so its networks stay in its core's cache.
    pub(super) pool: Option<ForkJoin>,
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
        // The default initialisation always draws from `rng`, so that what follows it (MINE's
        // networks, the batches, the noise) is the seed's whatever `init` and the offset say.
        let torch = ReprConfig {
            init: ReprInit::Torch,
            ..cfg.clone()
        };
        let mut model = ReprModel::new(torch, dims, norm.clone(), &mut rng, dev)?;
        if cfg.init_seed_offset != 0 || cfg.init != ReprInit::Torch {
            let from = |s: u64| {
                let mut init = Pcg32::seed_from_u64(s);
                ReprModel::new(cfg.clone(), dims, norm.clone(), &mut init, dev)
            };
            model = from(seed)?;
            if cfg.init_seed_offset != 0 {
                let other = from(seed.wrapping_add_signed(cfg.init_seed_offset))?;
                model.take_weights(&other, &cfg.init_offset_nets)?;
            }
        }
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
        // From their own generator: every other network's initial values and every batch stay
        // those of the same run without the probes.
        let mut arng = Pcg32::seed_from_u64(seed ^ ADVERSARY_SEED);
        let (h, lr, cd) = (&cfg.adversary_hidden, cfg.mine_learning_rate, t.cfg_dim);
        let mut probe = |state: bool, z: usize| -> Result<Option<Adversary>> {
            if cfg.c_adversary > 0.0 && cfg.adversary_codes.covers(state) {
                Ok(Some(Adversary::new((z, cd), h, lr, &mut arng, dev)?))
            } else {
                Ok(None)
            }
        };
        let (adv_s, adv_a) = (probe(true, cfg.z_state)?, probe(false, cfg.z_action)?);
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
            adv_s,
            adv_a,
            mine_robots,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get().min(2)),
            pool: None,
        })
    }
}

impl ReprTrainer {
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
        let (probe_state, probe_action) = self.mine_steps()?;
        self.step += 1;
        Ok(ReprLosses {
            probe_state,
            probe_action,
            ..out
        })
    }

    /// The main step's batch and the seeds of its three branches' noise (s, s', a).
    pub(super) fn draw_batch(&mut self, per_robot: usize) -> (Vec<usize>, [u64; 3]) {
        let rows = self.train.stratified(per_robot, &mut self.rng);
        let seeds = [self.rng.random(), self.rng.random(), self.rng.random()];
        (rows, seeds)
    }

    pub(super) fn check_finite(&self, value: f64) -> Result<()> {
        if value.is_finite() {
            Ok(())
        } else {
            Err(LearnError::Diverged {
                update: self.step + 1,
                what: format!("the representation loss ({value})"),
            })
        }
    }

    /// The `mine_steps` steps of T_s and T_a maximising their bounds, encoders frozen (by
    /// hand: the codes' forward pass and T's gradient, no graph), each on a fresh stratified
    /// batch. As the encoders do not change during them, each half encodes all its batches in
    /// one pass first. T_s's steps need nothing from T_a's, so the state half (all its steps)
    /// and the action half run on two threads when `threads` ≥ 2, meeting once; each draws its
    /// noise and permutations from its own generator seeded here, so the result does not
    /// depend on the thread count.
    ///
    /// Returns the adversarial probes' mean errors on their fit batches (NaN without them).
    fn mine_steps(&mut self) -> Result<(f64, f64)> {
        let steps = self.model.cfg.mine_steps;
        if steps == 0 {
            return Ok((f64::NAN, f64::NAN));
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
        let Rows { s, a, c, .. } = self.train.rows(&rows);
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
            Ok::<_, LearnError>(())
        };
        // The adversarial probe's fit steps on the same batches' means (no random draw), and
        // its mean error before them.
        let fit = |adv: Option<&mut Adversary>, post: &Posterior, dim: usize| -> Result<f64> {
            let Some(adv) = adv else {
                return Ok(f64::NAN);
            };
            let mu = post.means();
            let mut sum = 0.0;
            for k in 0..steps {
                let (mk, ck) = (
                    &mu[k * b * dim..(k + 1) * b * dim],
                    &c[k * b * cd..(k + 1) * b * cd],
                );
                sum += adv.fit_step(mk, ck, b)?;
            }
            Ok(sum / steps as f64)
        };
        let (zs, za) = (model.cfg.z_state, model.cfg.z_action);
        let (mine_s, opt_ts, adv_s) = (&mut self.mine_s, &mut self.opt_ts, self.adv_s.as_mut());
        let state_half = move || -> Result<f64> {
            let mut rng = Pcg32::seed_from_u64(seeds[0]);
            let post = Posterior::encode(&model.enc_s, (&s, c), n, zs, &mut rng)?;
            let probe = fit(adv_s, &post, zs)?;
            ascend(mine_s, opt_ts, &post.into_code(on_means), zs, &mut rng)?;
            Ok(probe)
        };
        let (mine_a, opt_ta, adv_a) = (&mut self.mine_a, &mut self.opt_ta, self.adv_a.as_mut());
        let action_half = move || -> Result<f64> {
            let mut rng = Pcg32::seed_from_u64(seeds[1]);
            let post = Posterior::encode(&model.enc_a, (&a, c), n, za, &mut rng)?;
            let probe = fit(adv_a, &post, za)?;
            ascend(mine_a, opt_ta, &post.into_code(on_means), za, &mut rng)?;
            Ok(probe)
        };
        let pool = self.pool.as_ref().filter(|_| self.threads >= 2);
        let (state, action) = both(pool, state_half, action_half);
        Ok((state?, action?))
    }
}

impl ReprTrainer {
    /// The positions, in a main-step batch of `per` rows from every robot, of the rows the
    /// disentangle term sees (`None`: every row).
    pub(super) fn mine_positions(&self, per: usize) -> Option<Vec<usize>> {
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

/// Mixed into the trainer's seed for the adversarial probes' own generator.
const ADVERSARY_SEED: u64 = 0xad5e_0c0b_e000_0001;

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

#[cfg(test)]
pub(crate) mod tests {
    use super::super::config::{AdversaryCodes, HsicKernel, ReprNet};
    use super::*;
    use candle_core::Tensor;

    /// Two robots whose states are a shifted copy of each other, for short trainer runs.
    fn two_robots() -> Transitions {
        robots(2)
    }

    /// `n` robots (c = 0, 1, …) whose states are shifted copies of each other.
    pub(crate) fn robots(n: u32) -> Transitions {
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

    /// Every variable of `vars` by name, as numbers.
    fn weights(vars: &candle_nn::VarMap) -> std::collections::BTreeMap<String, Vec<f32>> {
        let data = vars.data().lock().unwrap();
        data.iter()
            .map(|(k, v)| {
                (
                    k.clone(),
                    v.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                )
            })
            .collect()
    }

    /// `init_seed_offset = 1` on seed 1: the encoders', decoders' and dynamics model's initial
    /// weights are seed 2's, MINE's networks and the batches seed 1's.
    #[test]
    fn init_seed_offset_takes_another_seeds_weights_and_keeps_the_batches() {
        let trainer = |seed, offset| {
            let cfg = ReprConfig {
                init_seed_offset: offset,
                ..ReprConfig::default()
            };
            ReprTrainer::new(cfg, &two_robots(), seed, &Device::Cpu).unwrap()
        };
        let (mut mixed, mut one, two) = (trainer(1, 1), trainer(1, 0), trainer(2, 0));
        let model = weights(&mixed.model.vars);
        assert!(!model.is_empty());
        assert_eq!(model, weights(&two.model.vars), "seed 2's initial weights");
        assert_ne!(model, weights(&one.model.vars), "not seed 1's");
        assert_eq!(weights(&mixed.mine_s.vars), weights(&one.mine_s.vars));
        assert_eq!(weights(&mixed.mine_a.vars), weights(&one.mine_a.vars));
        assert_eq!(mixed.draw_batch(8), one.draw_batch(8), "seed 1's batches");
        assert_ne!(trainer(1, 1).draw_batch(8), trainer(2, 0).draw_batch(8));
        // And back: seed 2 from seed 1's weights.
        assert_eq!(
            weights(&trainer(2, -1).model.vars),
            weights(&one.model.vars)
        );
    }

    /// `init_offset_nets = [dec_s]` with `init_seed_offset = 1` on seed 1: the state decoder
    /// starts from seed 2's weights, the other four networks from seed 1's, and MINE's
    /// networks and the batches stay seed 1's; with no network named the settings are refused.
    #[test]
    fn init_offset_nets_swap_only_the_named_networks() {
        let trainer = |seed, offset, nets: Vec<ReprNet>| {
            let cfg = ReprConfig {
                init_seed_offset: offset,
                init_offset_nets: nets,
                ..ReprConfig::default()
            };
            ReprTrainer::new(cfg, &two_robots(), seed, &Device::Cpu)
        };
        let mut mixed = trainer(1, 1, vec![ReprNet::DecS]).unwrap();
        let mut one = trainer(1, 0, vec![]).unwrap();
        let two = trainer(2, 0, ReprNet::ALL.to_vec()).unwrap();
        let (w, w1, w2) = (
            weights(&mixed.model.vars),
            weights(&one.model.vars),
            weights(&two.model.vars),
        );
        assert!(
            w.keys().any(|k| k.starts_with("dec_s.")) && w.keys().any(|k| k.starts_with("dyn."))
        );
        for (name, value) in &w {
            let (want, other) = if name.starts_with("dec_s.") {
                (&w2, &w1)
            } else {
                (&w1, &w2)
            };
            assert_eq!(value, &want[name], "{name}");
            // Every parameter but the dynamics' zero bias starts differently in the two seeds.
            if name != "dyn.bias" {
                assert_ne!(value, &other[name], "{name} differs between the seeds");
            }
        }
        assert_eq!(weights(&mixed.mine_s.vars), weights(&one.mine_s.vars));
        assert_eq!(mixed.draw_batch(8), one.draw_batch(8), "seed 1's batches");
        // Naming all five is the whole offset.
        let all = trainer(1, 1, ReprNet::ALL.to_vec()).unwrap();
        assert_eq!(weights(&all.model.vars), w2);
        let err = trainer(1, 1, vec![])
            .err()
            .expect("no network named")
            .to_string();
        assert!(err.contains("init_offset_nets"), "{err}");
    }

    /// `init = orthogonal`: the networks' weight matrices start with orthogonal rows or columns
    /// (here the state encoder's first layer, 64 × 3: orthonormal columns times √2, so WᵀW =
    /// 2I) and zero biases, while MINE's networks and the batches stay the seed's.
    #[test]
    fn orthogonal_init_starts_the_networks_orthogonal_and_keeps_the_batches() {
        let trainer = |init| {
            let cfg = ReprConfig {
                init,
                ..ReprConfig::default()
            };
            ReprTrainer::new(cfg, &two_robots(), 1, &Device::Cpu).unwrap()
        };
        let (mut ortho, mut torch) = (trainer(ReprInit::Orthogonal), trainer(ReprInit::Torch));
        let w = weights(&ortho.model.vars);
        let first = &w["enc_s.0.weight"];
        assert_eq!(
            first.len(),
            64 * 3,
            "64 units on 2 state + 1 configuration inputs"
        );
        for i in 0..3 {
            for j in 0..3 {
                let dot: f32 = (0..64).map(|r| first[r * 3 + i] * first[r * 3 + j]).sum();
                let want = if i == j { 2.0 } else { 0.0 };
                assert!((dot - want).abs() < 1e-4, "column {i}·{j} = {dot}");
            }
        }
        assert!(w["enc_s.0.bias"].iter().all(|&b| b == 0.0));
        assert!(weights(&torch.model.vars)["enc_s.0.bias"]
            .iter()
            .any(|&b| b != 0.0));
        assert_eq!(weights(&ortho.mine_s.vars), weights(&torch.mine_s.vars));
        assert_eq!(
            ortho.draw_batch(8),
            torch.draw_batch(8),
            "the seed's batches"
        );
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
    /// on the random robots' rows only, on the means, with c scaled to its space, and with the
    /// adversarial c-probes (on every row and on the random robots' rows), and with the HSIC
    /// penalty on the means.
    #[test]
    fn the_hand_step_is_the_graph_step() {
        let (all, rand) = (MineRows::All, MineRows::Random);
        let (sample, mean) = (MineInput::Sample, MineInput::Mean);
        let (batch, space) = (CScaling::Batch, CScaling::Space);
        let (both, st) = (AdversaryCodes::Both, AdversaryCodes::State);
        // The HSIC kernels: additive (per coordinate) and joint.
        let (ad, jt) = (HsicKernel::Coordinates, HsicKernel::Joint);
        for (mi_gradient, threads, lambda_dyn, mine_rows, mine_input, c_scaling, adversary) in [
            (true, 1, 5.0, all, sample, batch, (0.0, both, 0.0, ad)),
            (true, 2, 5.0, all, sample, batch, (0.0, both, 0.0, ad)),
            (false, 2, 5.0, all, sample, batch, (0.0, both, 0.0, ad)),
            (true, 2, 0.0, all, sample, batch, (0.0, both, 0.0, ad)),
            (true, 2, 5.0, rand, sample, batch, (0.0, both, 0.0, ad)),
            (true, 1, 5.0, all, mean, space, (0.0, both, 0.0, ad)),
            (true, 2, 5.0, rand, mean, space, (0.0, both, 0.0, ad)),
            (true, 2, 5.0, all, sample, batch, (3.0, both, 0.0, ad)),
            (false, 1, 5.0, rand, mean, batch, (3.0, both, 0.0, ad)),
            (true, 2, 5.0, rand, mean, batch, (3.0, st, 0.0, ad)),
            (true, 2, 5.0, all, sample, batch, (0.0, both, 2.0, ad)),
            (true, 1, 5.0, rand, mean, batch, (0.0, st, 2.0, ad)),
            (false, 2, 5.0, rand, sample, space, (0.0, both, 2.0, ad)),
            (true, 2, 5.0, all, mean, batch, (0.0, both, 2.0, jt)),
        ] {
            let (c_adversary, adversary_codes, hsic, hsic_kernel) = adversary;
            let cfg = ReprConfig {
                mi_gradient,
                lambda_dyn,
                mine_rows,
                mine_input,
                c_scaling,
                c_adversary,
                adversary_codes,
                hsic,
                hsic_codes: adversary_codes,
                hsic_kernel,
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
            for (h, g) in [
                (lh.hsic_state, lg.hsic_state),
                (lh.hsic_action, lg.hsic_action),
            ] {
                assert!(
                    (h.is_nan() && g.is_nan()) || (h - g).abs() < 1e-5 * (1.0 + g.abs()),
                    "HSIC {h} vs {g}"
                );
            }
            assert_eq!(lh.hsic_state.is_nan(), hsic == 0.0);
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
                "mi_gradient {mi_gradient}, λ2 {lambda_dyn}, {mine_rows:?}, {mine_input:?}, λ_adv {c_adversary}, λ_hsic {hsic}: worst relative gap {worst}"
            );
        }
    }

    /// The KL warm-up: at the first step the KL terms weigh λ3/W, so the total loss of two
    /// trainers that differ only in `kl_warmup` = W differs by (λ3/W − λ3)·(KL_s + KL_a), in the
    /// hand step and in the graph step; from step W on the weight is λ3.
    #[test]
    fn kl_warmup_scales_the_kl_terms() {
        let base = ReprConfig::default();
        let warm = ReprConfig {
            kl_warmup: 4,
            ..base.clone()
        };
        let weights: Vec<f64> = (0..6).map(|t| warm.lambda_kl_at(t)).collect();
        let l = base.lambda_kl;
        let expect = [0.25 * l, 0.5 * l, 0.75 * l, l, l, l];
        for (w, e) in weights.iter().zip(expect) {
            assert!((w - e).abs() < 1e-15, "{weights:?}");
        }
        assert_eq!(base.lambda_kl_at(0), l);
        let (data, info) = (robots(3), three_robots_info());
        let new = |cfg: &ReprConfig| {
            ReprTrainer::with_info(cfg.clone(), &data, &info, 4, &Device::Cpu).unwrap()
        };
        for by_hand in [true, false] {
            let (mut a, mut b) = (new(&base), new(&warm));
            let (la, lb) = if by_hand {
                (a.hand_step().unwrap().0, b.hand_step().unwrap().0)
            } else {
                (a.graph_step().unwrap().0, b.graph_step().unwrap().0)
            };
            assert_eq!(la.kl_state, lb.kl_state);
            assert_eq!(la.rec_state, lb.rec_state);
            let want = (0.25 * l - l) * (la.kl_state + la.kl_action);
            let got = lb.total - la.total;
            assert!(
                want < 0.0 && (got - want).abs() < 1e-4 * (1.0 + want.abs()),
                "hand {by_hand}: {got} vs {want}"
            );
        }
        let err = ReprConfig {
            kl_warmup: 11,
            steps: 10,
            ..base
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("kl_warmup"), "{err}");
    }

    /// Free bits: floors above every dimension's KL make the KL terms λ3·dim·F with no gradient
    /// (the gradient of λ3 = 0); a floor at the mean dimension's KL raises the total, changes
    /// the gradient but keeps part of the KL's, and agrees between the hand and the graph step;
    /// a floor below every dimension gives the unfloored term and gradient.
    #[test]
    fn free_bits_floor_each_dimensions_kl() {
        let base = ReprConfig::default();
        let (data, info) = (robots(3), three_robots_info());
        let new = |cfg: &ReprConfig| {
            ReprTrainer::with_info(cfg.clone(), &data, &info, 4, &Device::Cpu).unwrap()
        };
        let grads = |t: &mut ReprTrainer, by_hand: bool| {
            let (l, g) = if by_hand {
                t.hand_step().unwrap()
            } else {
                t.graph_step().unwrap()
            };
            let g = t.opt.grads(&g.iter().collect::<Vec<_>>()).unwrap();
            let g: Vec<f32> = g.into_iter().flat_map(|g| g.unwrap_or_default()).collect();
            (l, g)
        };
        let l = base.lambda_kl;
        let (z_s, z_a) = (base.z_state as f64, base.z_action as f64);
        for by_hand in [true, false] {
            let (l0, g0) = grads(&mut new(&base), by_hand);
            // Above every dimension: the KL terms' gradient vanishes, their value is λ3·dim·F.
            let high = ReprConfig {
                kl_free_bits_state: 100.0,
                kl_free_bits_action: 50.0,
                ..base.clone()
            };
            let (lh, gh) = grads(&mut new(&high), by_hand);
            let (_, g_nokl) = grads(
                &mut new(&ReprConfig {
                    lambda_kl: 0.0,
                    ..base.clone()
                }),
                by_hand,
            );
            assert_eq!((lh.kl_state, lh.kl_action), (l0.kl_state, l0.kl_action));
            let want = l * (z_s * 100.0 + z_a * 50.0 - l0.kl_state - l0.kl_action);
            let got = lh.total - l0.total;
            assert!(
                (got - want).abs() < 1e-4 * want,
                "hand {by_hand}: {got} vs {want}"
            );
            let gap = gh.iter().zip(&g_nokl).map(|(a, b)| (a - b).abs());
            assert!(gap.fold(0.0f32, f32::max) < 1e-6, "hand {by_hand}");
            assert!(g0.iter().zip(&gh).any(|(a, b)| (a - b).abs() > 1e-4));
            // At the mean dimension's KL: some dimensions floored, some not.
            let f = l0.kl_state / z_s;
            let mid = ReprConfig {
                kl_free_bits_state: f,
                ..base.clone()
            };
            let (lm, gm) = grads(&mut new(&mid), by_hand);
            let raised = lm.total - l0.total;
            assert!(raised > 1e-9 && raised < l * z_s * f, "{raised}");
            // Its gradient is neither the unfloored one nor the one without the state's KL.
            let differs = |g: &[f32]| g.iter().zip(&gm).any(|(a, b)| (a - b).abs() > 1e-5);
            let (_, g_nokl_s) = grads(
                &mut new(&ReprConfig {
                    kl_free_bits_state: 100.0,
                    ..base.clone()
                }),
                by_hand,
            );
            assert!(differs(&g0) && differs(&g_nokl_s), "hand {by_hand}");
            // Below every dimension: the per-dimension path gives the unfloored KL term.
            let low = ReprConfig {
                kl_free_bits_state: 1e-30,
                kl_free_bits_action: 1e-30,
                ..base.clone()
            };
            let (lo, go) = grads(&mut new(&low), by_hand);
            assert!(
                (lo.total - l0.total).abs() < 1e-6 * l0.total.abs(),
                "hand {by_hand}"
            );
            let gap = go
                .iter()
                .zip(&g0)
                .map(|(a, b)| (a - b).abs() / (1e-3 + b.abs()));
            assert!(gap.fold(0.0f32, f32::max) < 1e-5, "hand {by_hand}");
        }
        // Floors at the mean dimension's KL of both codes: the hand step is the graph step.
        let (l0, _) = grads(&mut new(&base), true);
        let mid = ReprConfig {
            kl_free_bits_state: l0.kl_state / z_s,
            kl_free_bits_action: l0.kl_action / z_a,
            ..base.clone()
        };
        let ((lh, gh), (lg, gg)) = (grads(&mut new(&mid), true), grads(&mut new(&mid), false));
        assert!((lh.total - lg.total).abs() < 1e-5 * (1.0 + lg.total.abs()));
        for (x, y) in gh.iter().zip(&gg) {
            assert!((x - y).abs() / (1e-3 + y.abs()) < 1e-4, "{x} vs {y}");
        }
        let err = ReprConfig {
            kl_free_bits_action: -0.5,
            ..base
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("kl_free_bits_action"), "{err}");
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

    /// A checkpoint holds the probes and their optimisers: a run restored from it after three
    /// steps goes on exactly as the uninterrupted one; a checkpoint without probes does not
    /// restore onto settings with them.
    #[test]
    fn a_checkpoint_restores_the_adversaries() {
        let data = two_robots();
        let cfg = ReprConfig {
            c_adversary: 5.0,
            ..ReprConfig::default()
        };
        let new = |cfg: &ReprConfig| ReprTrainer::new(cfg.clone(), &data, 6, &Device::Cpu).unwrap();
        let mut a = new(&cfg);
        for _ in 0..3 {
            a.step().unwrap();
        }
        let tensors: std::collections::HashMap<_, _> = a.tensors().unwrap().into_iter().collect();
        assert!(tensors.keys().any(|k| k.starts_with("adv_a.")));
        assert!(tensors.keys().any(|k| k.starts_with("opt_adv_s.")));
        let state = a.state_json();
        let mut b = new(&cfg);
        b.restore(&tensors, &state).unwrap();
        for _ in 0..3 {
            let (la, lb) = (a.step().unwrap(), b.step().unwrap());
            assert_eq!(la.terms(), lb.terms());
            assert_eq!(
                (la.probe_state, la.probe_action),
                (lb.probe_state, lb.probe_action)
            );
            // c standardised over two robots: ½ per dimension at most for a useful probe.
            assert!(la.probe_state >= 0.0 && la.probe_state < 5.0, "{la:?}");
        }
        let state_only = new(&ReprConfig {
            adversary_codes: AdversaryCodes::State,
            ..cfg.clone()
        });
        assert!(state_only.adv_s.is_some() && state_only.adv_a.is_none());
        let mut plain = new(&ReprConfig::default());
        let l = plain.step().unwrap();
        assert!(l.probe_state.is_nan() && l.probe_action.is_nan(), "{l:?}");
        let err = b.restore(
            &plain.tensors().unwrap().into_iter().collect(),
            &plain.state_json(),
        );
        assert!(err.unwrap_err().to_string().contains("adversarial"));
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

//! Settings of the representation module. Defaults are the authors' example code's
//! (InvertedDoublePendulum; `shared/reference/method_notes.md` §1); where the paper and that code
//! are silent, the choice is marked.
use crate::mlp::Activation;
use crate::repr::mine::MineBound;
use crate::{LearnError, Result};
use serde::{Deserialize, Serialize};

/// Every setting of representation training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReprConfig {
    /// Dimension of the state representation z_s (authors: 12).
    pub z_state: usize,
    /// Dimension of the action representation z_a (authors: 8).
    pub z_action: usize,
    /// Hidden sizes of both encoders, ReLU (authors: 64-128-32).
    pub encoder_hidden: Vec<usize>,
    /// Hidden sizes of the state decoder, ReLU (authors: 128-128-128).
    pub state_decoder_hidden: Vec<usize>,
    /// Hidden sizes of the action decoder, ReLU (authors: 64-128-32).
    pub action_decoder_hidden: Vec<usize>,
    /// Hidden sizes of the MINE statistics networks, ELU (authors: 64-128-32).
    pub mine_hidden: Vec<usize>,
    /// λ1, weight of I(z_s; c) + I(z_a; c). Default 10, not the authors' c_conf 300: in their
    /// code it multiplied a constant (no gradient); with the gradient reaching the encoders, 300
    /// made MINE's noisy gradients dominate and collapsed the action code (action
    /// reconstruction error 0.5 of a variance of 1, on the synthetic family of the tests).
    pub lambda_disent: f64,
    /// λ2, weight of the latent dynamics loss (authors' c_f: 5).
    pub lambda_dyn: f64,
    /// λ3, weight of the KL prior terms (authors' c_kl: 0.1).
    pub lambda_kl: f64,
    /// Weight of the state reconstruction terms (authors' c_recon: 1).
    pub lambda_recon: f64,
    /// Adam learning rate of encoders, decoders and dynamics (authors: 3e-4).
    pub learning_rate: f64,
    /// L2 weight decay of the linear dynamics model (authors: 1e-3).
    pub dyn_weight_decay: f64,
    /// Training steps (authors: 10 000).
    pub steps: usize,
    /// Transitions per training robot in each batch, stratified (authors: 24).
    pub batch_per_robot: usize,
    /// MINE steps after each encoder step (authors: 4).
    pub mine_steps: usize,
    /// MINE Adam learning rate. Default 1e-3 (authors: 1e-4, with which T learned nothing in
    /// our tests: estimates stayed at 0 while a probe read c from z).
    pub mine_learning_rate: f64,
    /// Transitions per robot in each MINE batch. Default 24, like the encoder batch (authors: 2,
    /// too few for a usable estimate with our robot counts).
    pub mine_batch_per_robot: usize,
    /// Moving-average rate of the DV bias correction (authors: 0.01).
    pub mine_ma_rate: f64,
    /// Which MINE bound.
    pub mine_bound: MineBound,
    /// Let the disentangle loss's gradient reach the encoders (the paper). `false` reproduces the
    /// authors' code, where it is computed without gradient.
    pub mi_gradient: bool,
    /// Fraction of each robot's transitions held out for the invariance report (choice: 0.1).
    pub holdout_fraction: f64,
    /// How c is scaled before it enters the networks. Missing in a checkpoint: `batch` (what
    /// every representation before this setting used).
    #[serde(default = "CScaling::paper")]
    pub c_scaling: CScaling,
    /// Which rows the disentangle term (and MINE's T steps) sees. Missing in a checkpoint: `all`.
    #[serde(default = "MineRows::paper")]
    pub mine_rows: MineRows,
    /// What of the posterior MINE measures. Missing in a checkpoint: `sample`.
    #[serde(default = "MineInput::paper")]
    pub mine_input: MineInput,
    /// λ_adv, weight of the adversarial c-probe on the posterior means (`repr::adversary`; a
    /// labelled deviation, not in the paper). 0 (the default, and what a checkpoint without it
    /// means) turns it off: no probe is built and nothing else changes.
    #[serde(default)]
    pub c_adversary: f64,
    /// Which means the adversarial probes read (`both` when missing).
    #[serde(default = "AdversaryCodes::both")]
    pub adversary_codes: AdversaryCodes,
    /// Hidden sizes of the adversarial probe, ReLU (choice: 64-64, the invariance report's
    /// probe's shape).
    #[serde(default = "adversary_hidden")]
    pub adversary_hidden: Vec<usize>,
    /// λ_hsic, weight of the kernel independence penalty HSIC(μ, c) on the posterior means, on
    /// the main step's rows that the disentangle term sees (`batch_per_robot` from each of
    /// those robots; `repr::hsic`; a labelled deviation, not in the paper). 0 (the default, and
    /// what a checkpoint without it means) turns it off.
    #[serde(default)]
    pub hsic: f64,
    /// Which means the HSIC penalty reads (`both` when missing).
    #[serde(default = "AdversaryCodes::both")]
    pub hsic_codes: AdversaryCodes,
    /// The HSIC penalty's kernel on the codes (`coordinates` when missing).
    #[serde(default = "HsicKernel::coordinates")]
    pub hsic_kernel: HsicKernel,
    /// Prune inactive code dimensions after training (`repr::active`; a labelled deviation, not
    /// in the paper): a dimension whose signal-to-noise ratio Var(μ_d) / E[σ_d²] over the
    /// training rows is below this carries (almost) nothing in its samples, its posterior being
    /// the prior's, and from then on its posterior *is* N(0, 1): mean 0, standard deviation 1.
    /// 0 (the default, and what a checkpoint without it means) prunes nothing.
    #[serde(default)]
    pub prune_snr: f64,
    /// Steps that refit the decoders and the latent dynamics (Adam, `learning_rate`,
    /// `batch_per_robot`) to the pruned codes after pruning, the encoders frozen, so that they
    /// stop relying on what the pruned dimensions carried (choice; 0, the default and what a
    /// checkpoint without it means: none). The imitation reads the encoders only.
    #[serde(default)]
    pub prune_refit_steps: usize,
    /// Align the codes to each robot after training (`repr::align`; a labelled deviation, not
    /// in the paper): every robot's codes shifted and scaled by their moments on its
    /// random-policy rows (the representation data's random robots, and the experts' robots
    /// from the data's TPIL negatives), so that no robot's codes sit apart from another's in
    /// mean or spread. Encoding a robot without such rows is then an error. Off by default (and
    /// in a checkpoint without it).
    #[serde(default)]
    pub align_robots: bool,
    /// With `align_robots`, also divide by each robot's spread (true, the default and what a
    /// checkpoint without it means); false: shift only (the stored scales are 1).
    #[serde(default = "yes")]
    pub align_scale: bool,
    /// With `align_robots`, map every robot's codes onto the robots' average location and
    /// spread instead of onto mean 0 and spread 1 (`RobotAlignment::keep_pooled`): the
    /// alignment then removes the differences between robots and leaves the codes' overall
    /// scale, which the discriminator reads, as trained. False (the default, and what a
    /// checkpoint without it means): mean 0, spread 1.
    #[serde(default)]
    pub align_keep_pooled: bool,
    /// KL warm-up (a labelled deviation, not in the paper or the authors' code): the KL terms'
    /// weight rises linearly from λ3/W at the first step to λ3 at step W and stays there, the
    /// usual remedy for code dimensions the prior switches off before the decoders can use them
    /// (posterior collapse). 0 (the default, and what a checkpoint without it means): λ3 from
    /// the first step.
    #[serde(default)]
    pub kl_warmup: usize,
    /// Free bits on the state code (Kingma et al. 2016; a labelled deviation, not in the paper
    /// or the authors' code): a floor of F nats under each state-code dimension's KL term,
    /// averaged over the batch, so the term is Σ_d max(F, KL_d) and a dimension whose KL is
    /// below F feels no pull towards the prior (the usual guard against the prior switching
    /// dimensions off). 0 (the default, and what a checkpoint without it means): off.
    #[serde(default)]
    pub kl_free_bits_state: f64,
    /// The same floor on each action-code dimension's KL term. 0 (the default): off.
    #[serde(default)]
    pub kl_free_bits_action: f64,
    /// A diagnostic that tells the initialisation from the rest of a seed's randomness: with
    /// K ≠ 0 the encoders', decoders' and dynamics model's initial weights are those of seed
    /// `seed + K`, while MINE's networks, every batch and every noise draw stay seed `seed`'s
    /// (seed 1 with K = 1 starts from seed 2's weights and sees seed 1's batches; seed 2 with
    /// K = −1 the other way round). 0 (the default, and what a checkpoint without it means):
    /// everything from `seed`.
    #[serde(default)]
    pub init_seed_offset: i64,
    /// With `init_seed_offset` ≠ 0, the networks that take seed `seed + K`'s initial weights;
    /// the others keep seed `seed`'s (a finer diagnostic: which network's start decides). The
    /// default, and what a checkpoint without it means: all five (`enc_s`, `enc_a`, `dec_s`,
    /// `dec_a`, `dyn`).
    #[serde(default = "all_nets")]
    pub init_offset_nets: Vec<ReprNet>,
    /// How the encoders', decoders' and dynamics model's weights start: `torch` (the default,
    /// the authors' PyTorch `Linear` default, U(±1/√fan_in), and what a checkpoint without it
    /// means) or `orthogonal` (a labelled deviation: orthogonal weights with gain √2 on the
    /// hidden layers and 1 on the last, biases 0, as this crate's PPO networks start). Either
    /// way MINE's networks, the batches and the noise are those of the run's seed.
    #[serde(default)]
    pub init: ReprInit,
}

/// The initialisation of the representation's networks ([`ReprConfig::init`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReprInit {
    /// PyTorch's `Linear` default: weights and biases U(−1/√fan_in, 1/√fan_in).
    #[default]
    Torch,
    /// Orthogonal weights (gain √2, the last layer 1), biases 0.
    Orthogonal,
}

/// One of the representation's five networks, by the prefix of its parameters' names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReprNet {
    /// The state encoder Φ_s.
    EncS,
    /// The action encoder Φ_a.
    EncA,
    /// The state decoder Γ_s.
    DecS,
    /// The action decoder Γ_a.
    DecA,
    /// The latent dynamics F.
    Dyn,
}

impl ReprNet {
    /// Every network.
    pub const ALL: [ReprNet; 5] = [Self::EncS, Self::EncA, Self::DecS, Self::DecA, Self::Dyn];

    /// Whether the parameter called `name` is this network's.
    pub fn owns(self, name: &str) -> bool {
        let prefix = match self {
            Self::EncS => "enc_s.",
            Self::EncA => "enc_a.",
            Self::DecS => "dec_s.",
            Self::DecA => "dec_a.",
            Self::Dyn => "dyn.",
        };
        name.starts_with(prefix)
    }
}

fn all_nets() -> Vec<ReprNet> {
    ReprNet::ALL.to_vec()
}

fn yes() -> bool {
    true
}

/// The kernel on the codes of the HSIC penalty (`repr::hsic`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HsicKernel {
    /// One Gaussian on the whole standardised code, bandwidth 2·dim.
    Joint,
    /// The mean over the code's coordinates of 1-d Gaussians, bandwidth 2 each.
    Coordinates,
}

impl HsicKernel {
    fn coordinates() -> Self {
        HsicKernel::Coordinates
    }
}

/// Which posterior means a penalty on the means (the adversarial c-probes, HSIC) reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AdversaryCodes {
    /// μ_s and μ_a, each with its own probe.
    Both,
    /// μ_s only.
    State,
    /// μ_a only.
    Action,
}

impl AdversaryCodes {
    fn both() -> Self {
        AdversaryCodes::Both
    }

    /// Whether the state (`true`) or the action (`false`) means get a probe.
    pub fn covers(self, state: bool) -> bool {
        match self {
            AdversaryCodes::Both => true,
            AdversaryCodes::State => state,
            AdversaryCodes::Action => !state,
        }
    }
}

fn adversary_hidden() -> Vec<usize> {
    vec![64, 64]
}

/// How the configuration c is scaled for the networks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CScaling {
    /// z-scored with the training set's statistics (robots in B): the paper's and the
    /// authors' (whose code feeds raw factors) scale is B's, so a target outside B lands several
    /// standard deviations out.
    Batch,
    /// Mapped to the family's configuration space, its lower bound to 0 and its upper bound to
    /// 1 in every dimension (needs the family's bounds: [`super::ReprTrainer::with_info`]).
    Space,
}

impl CScaling {
    fn paper() -> Self {
        CScaling::Batch
    }
}

/// The rows the disentangle term is estimated on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MineRows {
    /// Every training robot's rows (the paper: random rollouts and expert rollouts alike).
    All,
    /// Only random-policy robots' rows. The expert rollouts' c never occurs with random
    /// behaviour, so on every row I(z; c) also measures "expert vs random behaviour", and
    /// minimising it pushes expert codes towards random ones.
    Random,
}

impl MineRows {
    fn paper() -> Self {
        MineRows::All
    }
}

/// What of the encoders' posteriors MINE measures (and the disentangle gradient moves).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MineInput {
    /// Reparameterised samples (the paper): the means may still carry c under the noise.
    Sample,
    /// The posterior means: makes the means themselves invariant.
    Mean,
}

impl MineInput {
    fn paper() -> Self {
        MineInput::Sample
    }
}

impl Default for ReprConfig {
    fn default() -> Self {
        Self {
            z_state: 12,
            z_action: 8,
            encoder_hidden: vec![64, 128, 32],
            state_decoder_hidden: vec![128, 128, 128],
            action_decoder_hidden: vec![64, 128, 32],
            mine_hidden: vec![64, 128, 32],
            lambda_disent: 10.0,
            lambda_dyn: 5.0,
            lambda_kl: 0.1,
            lambda_recon: 1.0,
            learning_rate: 3e-4,
            dyn_weight_decay: 1e-3,
            steps: 10_000,
            batch_per_robot: 24,
            mine_steps: 4,
            mine_learning_rate: 1e-3,
            mine_batch_per_robot: 24,
            mine_ma_rate: 0.01,
            mine_bound: MineBound::DonskerVaradhan,
            mi_gradient: true,
            holdout_fraction: 0.1,
            c_scaling: CScaling::Batch,
            mine_rows: MineRows::All,
            mine_input: MineInput::Sample,
            c_adversary: 0.0,
            adversary_codes: AdversaryCodes::Both,
            adversary_hidden: adversary_hidden(),
            hsic: 0.0,
            hsic_codes: AdversaryCodes::Both,
            hsic_kernel: HsicKernel::Coordinates,
            prune_snr: 0.0,
            prune_refit_steps: 0,
            align_robots: false,
            align_scale: true,
            align_keep_pooled: false,
            kl_warmup: 0,
            kl_free_bits_state: 0.0,
            kl_free_bits_action: 0.0,
            init_seed_offset: 0,
            init_offset_nets: all_nets(),
            init: ReprInit::Torch,
        }
    }
}

/// MINE's activation (authors: ELU).
pub const MINE_ACTIVATION: Activation = Activation::Elu;

impl ReprConfig {
    /// The HSIC penalty's weight and kernel on the state (`true`) or action code, where it is on.
    pub fn hsic_on(&self, state: bool) -> Option<(f64, HsicKernel)> {
        (self.hsic > 0.0 && self.hsic_codes.covers(state)).then_some((self.hsic, self.hsic_kernel))
    }

    /// The KL terms' weight at training step `step` (0 for the first): λ3, or during the
    /// warm-up λ3·(step + 1)/`kl_warmup`.
    pub fn lambda_kl_at(&self, step: usize) -> f64 {
        if step >= self.kl_warmup {
            self.lambda_kl
        } else {
            self.lambda_kl * (step + 1) as f64 / self.kl_warmup as f64
        }
    }

    /// The free-bits floor F on each dimension's KL term of the state (`true`) or action code
    /// (0: none).
    pub fn kl_free_bits(&self, state: bool) -> f64 {
        if state {
            self.kl_free_bits_state
        } else {
            self.kl_free_bits_action
        }
    }

    /// These settings without those that act only after the last training step (the pruning,
    /// its refit, the per-robot alignment), set to their defaults: two configurations with the
    /// same training part train the same networks, so a finished run's checkpoint serves both.
    pub fn training_part(&self) -> ReprConfig {
        ReprConfig {
            prune_snr: 0.0,
            prune_refit_steps: 0,
            align_robots: false,
            align_scale: true,
            align_keep_pooled: false,
            ..self.clone()
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        let at_least_one = [
            ("z_state", self.z_state),
            ("z_action", self.z_action),
            ("steps", self.steps),
            ("batch_per_robot", self.batch_per_robot),
            ("mine_batch_per_robot", self.mine_batch_per_robot),
        ];
        for (f, v) in at_least_one {
            if v == 0 {
                return Err(LearnError::config(f, v, "must be at least 1"));
            }
        }
        for (f, v) in [
            ("lambda_disent", self.lambda_disent),
            ("lambda_dyn", self.lambda_dyn),
            ("lambda_kl", self.lambda_kl),
            ("lambda_recon", self.lambda_recon),
            ("dyn_weight_decay", self.dyn_weight_decay),
            ("c_adversary", self.c_adversary),
            ("hsic", self.hsic),
            ("prune_snr", self.prune_snr),
            ("kl_free_bits_state", self.kl_free_bits_state),
            ("kl_free_bits_action", self.kl_free_bits_action),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return Err(LearnError::config(f, v, "must be ≥ 0"));
            }
        }
        for (f, v) in [
            ("learning_rate", self.learning_rate),
            ("mine_learning_rate", self.mine_learning_rate),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(LearnError::config(f, v, "must be positive"));
            }
        }
        if !(self.mine_ma_rate > 0.0 && self.mine_ma_rate <= 1.0) {
            return Err(LearnError::config(
                "mine_ma_rate",
                self.mine_ma_rate,
                "must be in (0, 1]",
            ));
        }
        if self.kl_warmup > self.steps {
            return Err(LearnError::config(
                "kl_warmup",
                self.kl_warmup,
                format!("must be at most steps ({})", self.steps),
            ));
        }
        if self.init_seed_offset != 0 && self.init_offset_nets.is_empty() {
            return Err(LearnError::config(
                "init_offset_nets",
                "[]",
                "must name at least one of enc_s, enc_a, dec_s, dec_a, dyn",
            ));
        }
        if !(self.holdout_fraction > 0.0 && self.holdout_fraction < 0.5) {
            return Err(LearnError::config(
                "holdout_fraction",
                self.holdout_fraction,
                "must be in (0, 0.5)",
            ));
        }
        Ok(())
    }
}

//! What the discriminator sees of a transition: raw (s, a) for GAIL and TPIL, the frozen
//! representation module's (z_s, z_a) for IR-GAIL.
use crate::repr::ReprModel;
use crate::{LearnError, Result};
use rand::Rng;
use rand_distr::StandardNormal;

/// Maps (s, a, c) rows to discriminator feature rows.
pub enum Featurizer {
    /// (s, a) as they are (GAIL, TPIL).
    Raw {
        /// Observation dimension.
        obs_dim: usize,
        /// Action dimension.
        act_dim: usize,
    },
    /// (z_s, z_a) from a frozen representation module's encoders Φ_s(s, c), Φ_a(a, c) (IR-GAIL):
    /// samples of the posteriors when `sample`, their means otherwise.
    ///
    /// Choice: samples by default. The invariance is trained and measured on samples (MINE and
    /// the probe see reparameterised z); the means still carry c (a probe reads c from them, see
    /// docs/representation.md), and a discriminator on means told the target's encodings from the
    /// experts' with accuracy ≈ 1 (reward → 0) in our first IDP experiment.
    Latent {
        /// The module.
        model: Box<ReprModel>,
        /// Draw z from the posteriors (fresh noise on every call).
        sample: bool,
    },
}

impl Featurizer {
    /// Observation and action dimensions the featurizer takes.
    pub fn input_dims(&self) -> (usize, usize) {
        match self {
            Featurizer::Raw { obs_dim, act_dim } => (*obs_dim, *act_dim),
            Featurizer::Latent { model: m, .. } => (m.dims.0, m.dims.1),
        }
    }

    /// Width of a feature row.
    pub fn dim(&self) -> usize {
        match self {
            Featurizer::Raw { obs_dim, act_dim } => obs_dim + act_dim,
            Featurizer::Latent { model: m, .. } => m.cfg.z_state + m.cfg.z_action,
        }
    }

    /// Whether rows are random (sampled latents): then they are drawn anew for every use.
    pub fn is_stochastic(&self) -> bool {
        matches!(self, Featurizer::Latent { sample: true, .. })
    }

    /// Feature rows of `n` transitions: states `s [n, obs]`, actions `a [n, act]`, the
    /// configuration of each row's robot `c [n, cfg]` (ignored by `Raw`); `rng` draws the
    /// latent samples.
    pub fn rows(&self, s: &[f32], a: &[f32], c: &[f32], rng: &mut impl Rng) -> Result<Vec<f32>> {
        let (od, ad) = self.input_dims();
        let n = s.len() / od.max(1);
        if s.len() != n * od || a.len() != n * ad {
            return Err(LearnError::config(
                "transitions",
                format!("{} state and {} action numbers", s.len(), a.len()),
                format!("rows of {od} state and {ad} action numbers, the same count of each"),
            ));
        }
        match self {
            Featurizer::Raw { .. } => Ok(s
                .chunks(od)
                .zip(a.chunks(ad))
                .flat_map(|(s, a)| s.iter().chain(a).copied())
                .collect()),
            Featurizer::Latent { model: m, sample } => {
                let (mut zs, ss) = m.state_posteriors(s, c)?;
                let (mut za, sa) = m.action_posteriors(a, c)?;
                if *sample {
                    for (z, sd) in zs.iter_mut().zip(&ss).chain(za.iter_mut().zip(&sa)) {
                        *z += sd * rng.sample::<f32, _>(StandardNormal);
                    }
                }
                let (ds, da) = (m.cfg.z_state, m.cfg.z_action);
                Ok(zs
                    .chunks(ds)
                    .zip(za.chunks(da))
                    .flat_map(|(s, a)| s.iter().chain(a).copied())
                    .collect())
            }
        }
    }
}

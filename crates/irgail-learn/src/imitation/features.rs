//! What the discriminator sees of a transition: raw (s, a) for GAIL and TPIL, the frozen
//! representation module's (z_s, z_a) for IR-GAIL.
use crate::repr::ReprModel;
use crate::{LearnError, Result};

/// Maps (s, a, c) rows to discriminator feature rows.
pub enum Featurizer {
    /// (s, a) as they are (GAIL, TPIL).
    Raw {
        /// Observation dimension.
        obs_dim: usize,
        /// Action dimension.
        act_dim: usize,
    },
    /// (mean of Φ_s(s, c), mean of Φ_a(a, c)) of a frozen representation module (IR-GAIL).
    /// Choice: the encoders' means, not samples, so that a transition's reward is deterministic.
    Latent(Box<ReprModel>),
}

impl Featurizer {
    /// Observation and action dimensions the featurizer takes.
    pub fn input_dims(&self) -> (usize, usize) {
        match self {
            Featurizer::Raw { obs_dim, act_dim } => (*obs_dim, *act_dim),
            Featurizer::Latent(m) => (m.dims.0, m.dims.1),
        }
    }

    /// Width of a feature row.
    pub fn dim(&self) -> usize {
        match self {
            Featurizer::Raw { obs_dim, act_dim } => obs_dim + act_dim,
            Featurizer::Latent(m) => m.cfg.z_state + m.cfg.z_action,
        }
    }

    /// Feature rows of `n` transitions: states `s [n, obs]`, actions `a [n, act]`, the
    /// configuration of each row's robot `c [n, cfg]` (ignored by `Raw`).
    pub fn rows(&self, s: &[f32], a: &[f32], c: &[f32]) -> Result<Vec<f32>> {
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
            Featurizer::Latent(m) => {
                let zs = m.encode_states(s, c)?;
                let za = m.encode_actions(a, c)?;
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

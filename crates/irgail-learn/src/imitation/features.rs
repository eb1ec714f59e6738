//! What the discriminator sees of a transition: raw (s, a) for GAIL and TPIL, the frozen
//! representation module's (z_s, z_a) for IR-GAIL.
use crate::repr::ReprModel;
use crate::{LearnError, Result};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Which half of an IR-GAIL feature row comes from the encoders; a diagnostic split of what the
/// discriminator loses in the representation (the paper encodes both).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EncodedParts {
    /// (z_s, z_a): the paper's.
    #[default]
    Both,
    /// (z_s, raw a).
    State,
    /// (raw s, z_a).
    Action,
}

impl std::str::FromStr for EncodedParts {
    type Err = LearnError;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "both" => Ok(EncodedParts::Both),
            "state" => Ok(EncodedParts::State),
            "action" => Ok(EncodedParts::Action),
            _ => Err(LearnError::config(
                "encoded parts",
                s,
                "both, state (z_s with the raw action) or action (the raw state with z_a)",
            )),
        }
    }
}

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
    /// samples of the posteriors when `sample`, their means otherwise. A pruned dimension
    /// (`repr.prune_snr`) is still there, its posterior the prior: a standard normal draw, or 0
    /// with the means. Choice, measured: leaving the pruned dimensions out made the
    /// discriminator stronger and a Swimmer (K) run fail (docs/results.md, "Pruning the codes'
    /// dead dimensions").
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
        /// Which of s and a are encoded (the other is passed as it is).
        parts: EncodedParts,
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
            Featurizer::Latent {
                model: m, parts, ..
            } => {
                let (s, a) = match parts {
                    EncodedParts::Both => (m.cfg.z_state, m.cfg.z_action),
                    EncodedParts::State => (m.cfg.z_state, m.dims.1),
                    EncodedParts::Action => (m.dims.0, m.cfg.z_action),
                };
                s + a
            }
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
        Ok(self.encode(s, a, c)?.draw(rng))
    }

    /// The transitions run through the encoders once (their posteriors), from which
    /// [`Encoded::draw`] makes feature rows: several draws of the same transitions cost one
    /// encoder pass.
    pub fn encode<'a>(&'a self, s: &'a [f32], a: &'a [f32], c: &[f32]) -> Result<Encoded<'a>> {
        let (od, ad) = self.input_dims();
        let n = s.len() / od.max(1);
        if s.len() != n * od || a.len() != n * ad {
            return Err(LearnError::config(
                "transitions",
                format!("{} state and {} action numbers", s.len(), a.len()),
                format!("rows of {od} state and {ad} action numbers, the same count of each"),
            ));
        }
        let posteriors = match self {
            Featurizer::Raw { .. } => None,
            Featurizer::Latent { model: m, .. } => {
                let (zs, ss) = m.state_posteriors(s, c)?;
                let (za, sa) = m.action_posteriors(a, c)?;
                Some([zs, ss, za, sa])
            }
        };
        Ok(Encoded {
            featurizer: self,
            s,
            a,
            posteriors,
        })
    }
}

/// Transitions through the encoders: the posteriors' means and standard deviations
/// `[z_s, σ_s, z_a, σ_a]` (`None` for raw features), and the raw rows for the halves a split
/// leaves unencoded.
pub struct Encoded<'a> {
    featurizer: &'a Featurizer,
    s: &'a [f32],
    a: &'a [f32],
    posteriors: Option<[Vec<f32>; 4]>,
}

impl Encoded<'_> {
    /// Whether [`Encoded::draw`] gives new rows on every call.
    pub fn is_stochastic(&self) -> bool {
        self.featurizer.is_stochastic()
    }

    /// Feature rows: raw (s, a), or the codes (a fresh posterior sample of each when the
    /// featurizer samples, the means otherwise) in the order (state part, action part).
    pub fn draw(&self, rng: &mut impl Rng) -> Vec<f32> {
        let (od, ad) = self.featurizer.input_dims();
        let (
            Featurizer::Latent {
                model: m,
                sample,
                parts,
            },
            Some([zs, ss, za, sa]),
        ) = (self.featurizer, &self.posteriors)
        else {
            return self
                .s
                .chunks(od)
                .zip(self.a.chunks(ad))
                .flat_map(|(s, a)| s.iter().chain(a).copied())
                .collect();
        };
        let (mut zs, mut za) = (zs.clone(), za.clone());
        if *sample {
            for (z, sd) in zs.iter_mut().zip(ss).chain(za.iter_mut().zip(sa)) {
                *z += sd * rng.sample::<f32, _>(StandardNormal);
            }
        }
        // The noise is drawn for both halves whatever `parts` says, so that a split run's
        // encoded half sees the same draws as the paper's.
        let (mut ds, mut da) = (m.cfg.z_state, m.cfg.z_action);
        match parts {
            EncodedParts::Both => {}
            EncodedParts::State => (za, da) = (self.a.to_vec(), ad),
            EncodedParts::Action => (zs, ds) = (self.s.to_vec(), od),
        }
        zs.chunks(ds)
            .zip(za.chunks(da))
            .flat_map(|(s, a)| s.iter().chain(a).copied())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::repr::model::untrained;
    use rand::SeedableRng;

    fn model() -> ReprModel {
        untrained((4, 1, 2), (2, 3))
    }
    /// Each split passes its raw half through unchanged and puts the encoders' means (no
    /// sampling) in the other, in the order (state part, action part).
    #[test]
    fn the_encoded_parts_choose_which_half_is_a_code() {
        let s = [0.1, -0.2, 0.3, 0.4, 1.0, 0.5, -0.5, 0.0];
        let a = [0.7, -0.9];
        let c = [1.0, 1.2, 0.8, 1.1];
        let m = model();
        let (zs, _) = m.state_posteriors(&s, &c).unwrap();
        let (za, _) = m.action_posteriors(&a, &c).unwrap();
        let rows = |parts| {
            let f = Featurizer::Latent {
                model: Box::new(model()),
                sample: false,
                parts,
            };
            let mut rng = rand_pcg::Pcg32::seed_from_u64(1);
            (f.dim(), f.rows(&s, &a, &c, &mut rng).unwrap())
        };
        let both: Vec<f32> = [&zs[..2], &za[..3], &zs[2..], &za[3..]].concat();
        assert_eq!(rows(EncodedParts::Both), (5, both));
        let state: Vec<f32> = [&zs[..2], &a[..1], &zs[2..], &a[1..]].concat();
        assert_eq!(rows(EncodedParts::State), (3, state));
        let action: Vec<f32> = [&s[..4], &za[..3], &s[4..], &za[3..]].concat();
        assert_eq!(rows(EncodedParts::Action), (7, action));
        let mut pruned = model();
        pruned.active = Some(crate::repr::active::ActiveDims::from_ratios(
            1.0,
            vec![2.0, 0.5],
            vec![0.1, 3.0, 1.5],
        ));
        let f = Featurizer::Latent {
            model: Box::new(pruned),
            sample: false,
            parts: EncodedParts::Both,
        };
        let rows = f.rows(&s, &a, &c, &mut rand_pcg::Pcg32::seed_from_u64(1));
        let zero_pruned: Vec<f32> = [
            &[zs[0], 0.0, 0.0][..],
            &za[1..3],
            &[zs[2], 0.0, 0.0],
            &za[4..6],
        ]
        .concat();
        assert_eq!(
            (f.dim(), rows.unwrap()),
            (5, zero_pruned),
            "pruned dimensions stay, their means 0"
        );
        assert!("Action".parse::<EncodedParts>().unwrap() == EncodedParts::Action);
        let e = "posture".parse::<EncodedParts>().unwrap_err().to_string();
        assert!(e.contains("posture") && e.contains("both, state"), "{e}");
    }
}

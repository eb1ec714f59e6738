//! The imitation methods and what each needs: one place to read (or add) a method.
use crate::LearnError;
use serde::{Deserialize, Serialize};

/// The imitation methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// GAIL on raw (s, a), demonstrations pooled from all robots.
    Gail,
    /// Third-person imitation: domain-confused features (gradient reversal), random-policy
    /// negatives from the expert robots.
    Tpil,
    /// IR-GAIL: a discriminator on (z_s, z_a) from a frozen representation module.
    Irgail,
}

/// What the discriminator reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Features {
    /// Raw (s, a) ([`crate::imitation::Featurizer::Raw`]).
    Raw,
    /// The representation module's codes ([`crate::imitation::Featurizer::Latent`]).
    Latent,
}

/// What a method needs from the pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodSpec {
    /// The discriminator's input.
    pub features: Features,
    /// A domain head on the discriminator's features, trained through gradient reversal: one
    /// class per expert robot and one for the learner's.
    pub domain_head: bool,
    /// Random-policy rows of the expert robots, labelled non-expert.
    pub negatives: bool,
}

impl MethodSpec {
    /// The same features with TPIL's discriminator: a domain head behind gradient reversal and
    /// random-policy negatives of the expert robots (so that a robot's domain does not tell
    /// expert from agent rows). On IR-GAIL's codes this is a deviation from the paper
    /// (`irgail imitate --confuse-domains`): the discriminator can then not separate the sides
    /// by what the codes keep of the robot, only by behaviour.
    pub fn with_domain_confusion(self) -> Self {
        Self {
            domain_head: true,
            negatives: true,
            ..self
        }
    }

    /// Classes of the domain head for demonstrations from `experts` robots (0: no head): one
    /// per expert robot and one for the learner's.
    pub fn domains(&self, experts: usize) -> usize {
        if self.domain_head {
            experts + 1
        } else {
            0
        }
    }
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 3] = [Method::Gail, Method::Tpil, Method::Irgail];

    /// Its name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Gail => "gail",
            Method::Tpil => "tpil",
            Method::Irgail => "irgail",
        }
    }

    /// What it needs.
    pub fn spec(self) -> MethodSpec {
        match self {
            Method::Gail => MethodSpec {
                features: Features::Raw,
                domain_head: false,
                negatives: false,
            },
            Method::Tpil => MethodSpec {
                features: Features::Raw,
                domain_head: true,
                negatives: true,
            },
            Method::Irgail => MethodSpec {
                features: Features::Latent,
                domain_head: false,
                negatives: false,
            },
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = LearnError;
    fn from_str(s: &str) -> Result<Self, LearnError> {
        let t = s.trim().to_ascii_lowercase().replace('-', "");
        Method::ALL
            .into_iter()
            .find(|m| m.name() == t)
            .ok_or_else(|| LearnError::config("method", s, "gail, tpil or irgail"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_specs_differ_where_the_methods_do() {
        for m in Method::ALL {
            assert_eq!(m.name().parse::<Method>().unwrap(), m);
        }
        assert_eq!("IR-GAIL".parse::<Method>().unwrap(), Method::Irgail);
        assert!("bc".parse::<Method>().is_err());
        assert_eq!(Method::Tpil.spec().domains(4), 5);
        assert_eq!(Method::Gail.spec().domains(4), 0);
        assert_eq!(Method::Irgail.spec().features, Features::Latent);
        assert!(Method::Tpil.spec().negatives && !Method::Gail.spec().negatives);
        let confused = Method::Irgail.spec().with_domain_confusion();
        assert_eq!(confused.features, Features::Latent);
        assert!(confused.domain_head && confused.negatives);
        assert_eq!(confused.domains(4), 5);
        assert_eq!(
            Method::Tpil.spec().with_domain_confusion(),
            Method::Tpil.spec()
        );
    }
}

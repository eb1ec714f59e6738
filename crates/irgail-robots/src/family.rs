//! The six robot families and their configuration spaces (the paper's Section V-A).
use crate::RobotError;
use serde::{Deserialize, Serialize};

/// One dimension of a family's configuration space: a factor relative to Gymnasium's model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Name used in `--config name=value`.
    pub name: &'static str,
    /// Smallest allowed factor.
    pub low: f64,
    /// Largest allowed factor.
    pub high: f64,
    /// What the factor scales.
    pub doc: &'static str,
}

const fn p(name: &'static str, low: f64, high: f64, doc: &'static str) -> ParamSpec {
    ParamSpec {
        name,
        low,
        high,
        doc,
    }
}

/// A robot family: one of Gymnasium's six v5 MuJoCo robots with configurable physics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// InvertedPendulum-v5: cart with one pole.
    InvertedPendulum,
    /// InvertedDoublePendulum-v5: cart with two poles.
    InvertedDoublePendulum,
    /// Hopper-v5: one-legged hopper.
    Hopper,
    /// Walker2d-v5: planar biped.
    Walker2d,
    /// Swimmer-v5: three-link swimmer in a viscous fluid.
    Swimmer,
    /// HalfCheetah-v5: planar quadruped-like runner.
    HalfCheetah,
}

const IP: &[ParamSpec] = &[
    p("pole_length", 0.75, 5.0, "pole length (0.6 m at 1)"),
    p(
        "gear",
        0.5,
        2.0,
        "slider motor gear, i.e. maximum force (100 at 1)",
    ),
];
const IDP: &[ParamSpec] = &[
    p("pole1_length", 1.0, 3.0, "bottom pole length (0.6 m at 1)"),
    p("pole2_length", 1.0, 3.0, "top pole length (0.6 m at 1)"),
    p(
        "pole2_mass",
        0.5,
        1.5,
        "top pole density, i.e. its mass at a given length (1000 kg/m^3 at 1)",
    ),
];
const HOPPER: &[ParamSpec] = &[
    p("torso_length", 0.5, 3.0, "torso length (0.4 m at 1)"),
    p("thigh_length", 0.5, 3.0, "thigh length (0.45 m at 1)"),
];
const WALKER: &[ParamSpec] = &[
    p(
        "thigh_length",
        0.5,
        2.0,
        "thigh length of both legs (0.45 m at 1)",
    ),
    p(
        "shank_length",
        0.5,
        2.0,
        "shank (leg) length of both legs (0.5 m at 1)",
    ),
];
const SWIMMER: &[ParamSpec] = &[
    p("head_length", 0.5, 2.0, "head segment length (1 m at 1)"),
    p("body_length", 0.5, 2.0, "middle segment length (1 m at 1)"),
    p("tail_length", 0.5, 2.0, "tail segment length (1 m at 1)"),
];
const CHEETAH: &[ParamSpec] = &[
    p(
        "torso_length",
        0.5,
        2.5,
        "torso length (1 m at 1); the head stays at its front end",
    ),
    p(
        "back_leg_length",
        0.5,
        2.0,
        "all three back-leg links (thigh, shin, foot)",
    ),
    p(
        "back_leg_gear",
        0.5,
        2.0,
        "back-leg motor gears (120, 90, 60 at 1)",
    ),
];

impl Family {
    /// All families, in the order of the paper's Table 1.
    pub const ALL: [Family; 6] = [
        Family::InvertedPendulum,
        Family::InvertedDoublePendulum,
        Family::Swimmer,
        Family::Hopper,
        Family::Walker2d,
        Family::HalfCheetah,
    ];

    /// The snake_case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Family::InvertedPendulum => "inverted_pendulum",
            Family::InvertedDoublePendulum => "inverted_double_pendulum",
            Family::Hopper => "hopper",
            Family::Walker2d => "walker2d",
            Family::Swimmer => "swimmer",
            Family::HalfCheetah => "half_cheetah",
        }
    }

    /// Gymnasium's id of the default robot.
    pub fn gym_id(self) -> &'static str {
        match self {
            Family::InvertedPendulum => "InvertedPendulum-v5",
            Family::InvertedDoublePendulum => "InvertedDoublePendulum-v5",
            Family::Hopper => "Hopper-v5",
            Family::Walker2d => "Walker2d-v5",
            Family::Swimmer => "Swimmer-v5",
            Family::HalfCheetah => "HalfCheetah-v5",
        }
    }

    /// The family's configuration space.
    pub fn params(self) -> &'static [ParamSpec] {
        match self {
            Family::InvertedPendulum => IP,
            Family::InvertedDoublePendulum => IDP,
            Family::Hopper => HOPPER,
            Family::Walker2d => WALKER,
            Family::Swimmer => SWIMMER,
            Family::HalfCheetah => CHEETAH,
        }
    }

    /// MuJoCo steps per environment step.
    pub fn frame_skip(self) -> usize {
        match self {
            Family::InvertedPendulum => 2,
            Family::InvertedDoublePendulum => 5,
            Family::Hopper | Family::Walker2d | Family::Swimmer => 4,
            Family::HalfCheetah => 5,
        }
    }

    /// Comma-separated parameter names.
    pub fn param_names(self) -> String {
        self.params()
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Family {
    type Err = RobotError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let norm = s.trim().to_ascii_lowercase().replace('-', "_");
        Family::ALL
            .into_iter()
            .find(|f| f.name() == norm || f.gym_id().to_ascii_lowercase().replace('-', "_") == norm)
            .ok_or_else(|| RobotError::UnknownFamily {
                name: s.to_string(),
                valid: Family::ALL
                    .iter()
                    .map(|f| f.name())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}

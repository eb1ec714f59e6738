//! MJCF generation: one robot instance's model, written from its configuration.
//!
//! At the default configuration every generator reproduces Gymnasium's compiled v5 model (the
//! same literals, frames and options; lights, textures and cameras are left out because they do
//! not touch the physics). Scaled instances follow `shared/reference/mujoco_envs.md` §9: a child
//! body hangs off its parent link's length, start heights and the `rootz` reference follow the
//! geometry, and masses follow the geometry at a constant density. Every robot also carries one
//! site per keypoint (`kp_*`), which has no effect on the physics.
mod cheetah;
mod legged;
mod pendulums;
mod swimmer;

use crate::{Family, RobotConfig};

/// A generated model and the configuration-dependent constants the environment needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Mjcf {
    /// The MJCF document.
    pub xml: String,
    /// Constants that depend on the configuration (termination thresholds, mass scaling).
    pub derived: Derived,
}

/// Configuration-dependent constants, scaled with the robot as documented per family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Derived {
    /// InvertedPendulum: nothing (termination is an angle; there is no floor).
    InvertedPendulum,
    /// InvertedDoublePendulum: `height_scale` = (l1 + l2) / 1.2 m. The termination height
    /// (1.0 m at default) and the target height (2.0 m) are multiplied by it, and the distance
    /// penalty is measured in units of it, so that an upright pole pays the same at every size.
    InvertedDoublePendulum {
        /// Robot height relative to the default.
        height_scale: f64,
    },
    /// Hopper: healthy torso heights `(z_min, inf)`, z_min = 0.7 · z0 / 1.25.
    Hopper {
        /// Lower healthy height bound (strict).
        z_min: f64,
    },
    /// Walker2d: healthy torso heights `(0.8 · z0 / 1.25, 2.0 · z0 / 1.25)`.
    Walker2d {
        /// Lower healthy height bound (strict).
        z_min: f64,
        /// Upper healthy height bound (strict).
        z_max: f64,
    },
    /// Swimmer: nothing (no floor, no termination).
    Swimmer,
    /// HalfCheetah: after compiling at density 1000, masses and inertias are multiplied by
    /// `mass_scale` = 14 kg / (the default robot's mass at density 1000), i.e. every instance has
    /// the uniform density that gives Gymnasium's 14 kg at the default (≈ 660.885 kg/m³).
    HalfCheetah {
        /// Factor applied to body masses and inertias after compilation.
        mass_scale: f64,
    },
}

/// Formats a number so that MuJoCo parses back exactly the same double.
pub(crate) fn num(x: f64) -> String {
    format!("{x:?}")
}

/// The model of one robot instance. HalfCheetah's start height needs forward kinematics, so its
/// generator compiles a probe model (see [`cheetah`]).
pub fn generate(config: &RobotConfig) -> Result<Mjcf, crate::RobotError> {
    let c = config.values();
    Ok(match config.family() {
        Family::InvertedPendulum => pendulums::inverted_pendulum(c[0], c[1]),
        Family::InvertedDoublePendulum => pendulums::inverted_double_pendulum(c[0], c[1], c[2]),
        Family::Hopper => legged::hopper(c[0], c[1]),
        Family::Walker2d => legged::walker2d(c[0], c[1]),
        Family::Swimmer => swimmer::swimmer(c[0], c[1], c[2]),
        Family::HalfCheetah => cheetah::half_cheetah(c[0], c[1], c[2])?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        for x in [
            0.19999999999999996,
            -0.7000000000000001,
            1.25,
            1e-5,
            0.001 * 1.7,
        ] {
            assert_eq!(num(x).parse::<f64>().unwrap(), x);
        }
    }
}

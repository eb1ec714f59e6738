//! Robot families on MuJoCo 3.17 with Gymnasium-v5 semantics.
//!
//! A [`Family`] is one of Gymnasium's six planar MuJoCo robots; a [`RobotConfig`] picks one
//! instance by factors relative to Gymnasium's model (1.0 everywhere is Gymnasium's robot). The
//! MJCF of an instance is generated in code ([`mjcf`]), following the scaling rules of
//! `shared/reference/mujoco_envs.md` §9, and [`RobotEnv`] steps it with v5's observations,
//! rewards, terminations and reset noise, in the joint-angle or the keypoint observation mode.
//!
//! What it does **not** do: learning, rendering to images, anything with GPU or display.
#![warn(missing_docs)]

pub mod config;
pub mod env;
pub mod error;
pub mod family;
pub mod keypoints;
pub mod mjcf;
pub mod render;
pub mod sampling;
mod task;

pub use config::RobotConfig;
pub use env::{ObsMode, ResetNoise, RobotEnv, RobotState};
pub use error::RobotError;
pub use family::{Family, ParamSpec};

/// Vectorised robot environments: see [`irgail_core::vec_env`] for the auto-reset semantics.
pub type RobotVecEnv = irgail_core::ThreadedVecEnv<RobotEnv>;

//! Environment traits, spaces and seeding for irgail, with Gymnasium semantics.
//!
//! This crate knows nothing about MuJoCo or neural networks: robot families implement [`Env`] in
//! `irgail-robots`, and learners in `irgail-learn` work against these traits only.
//!
//! What it does **not** do: physics, rendering, learning.
#![warn(missing_docs)]

pub mod dataset;
pub mod env;
pub mod error;
pub mod fork_join;
pub mod space;
pub mod toy;
pub mod vec_env;

pub use env::{Env, RewardTerm, Step, StepInfo, TIME_LIMIT};
pub use error::EnvError;
pub use space::BoxSpace;
pub use vec_env::{ThreadedVecEnv, VecStep};

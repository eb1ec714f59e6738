//! Learners for irgail, on candle: networks, PPO with GAE, running normalisation, checkpoints.
//!
//! Everything here works against `irgail_core::Env`, never against MuJoCo; the tests use the
//! pure-Rust `irgail_core::toy::PointMass`.
//!
//! What it does **not** do: simulate robots, read datasets from disk, draw pictures.
#![warn(missing_docs)]

pub mod adam;
pub mod checkpoint;
pub mod error;
pub mod fast_exp;
pub mod fast_tanh;
pub mod gae;
pub mod linear_op;
pub mod mlp;
pub mod normalize;
pub mod policy;
pub mod ppo;
pub mod repr;
mod simd;

pub use error::{LearnError, Result};

/// Makes candle's CPU kernels single-threaded unless the user chose otherwise.
///
/// The networks here are small (64-64 MLPs): a batch-1 forward was measured (in issue #3) at
/// ~6.5 µs on one thread and ~100 µs with candle's default multi-threaded matmul. The
/// physics gets the cores instead (the vectorised env's threads). Call it before the first
/// tensor operation; it only sets `RAYON_NUM_THREADS`/`CANDLE_NUM_THREADS` when they are unset.
pub fn single_threaded_numerics() {
    for var in ["RAYON_NUM_THREADS", "CANDLE_NUM_THREADS"] {
        if std::env::var_os(var).is_none() {
            // SAFETY (edition 2021: safe fn): called at start-up, before worker threads read the
            // environment.
            std::env::set_var(var, "1");
        }
    }
}
pub mod imitation;

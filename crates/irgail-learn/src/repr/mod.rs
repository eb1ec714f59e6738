//! The invariant representation module (the paper's Section IV-B): state and action encoders
//! conditioned on the robot's configuration, decoders, a latent dynamics model, and MINE
//! estimates of I(z_s; c) and I(z_a; c) that the encoders minimise.
pub mod active;
pub mod adversary;
pub mod align;
mod by_hand;
mod checkpoint;
pub mod config;
pub mod data;
mod graph_step;
mod hand_step;
pub mod hsic;
pub mod mine;
pub mod model;
pub mod probe;
pub mod train;

pub use config::ReprConfig;
pub use model::ReprModel;
pub use train::{DataInfo, ReprLosses, ReprTrainer};

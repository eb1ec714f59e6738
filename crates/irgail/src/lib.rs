//! The `irgail` program as a library: every stage of the pipeline (experts, data, representation,
//! imitation, experiment, table, figures) behind the command-line front end in `main.rs`, and the
//! policy loader the Python package (`crates/irgail-py`) uses.
pub mod bench_env;
pub mod bench_repr;
pub mod best_of;
pub mod collect;
pub mod csv_log;
pub mod demo;
pub mod evaluate;
pub mod experiment;
pub mod expert;
pub mod figures;
pub mod imitate;
pub mod imitation_tries;
pub mod overrides;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod repr_tries;
pub mod separate;
pub mod table;
pub mod train_expert;
pub mod train_repr;
pub mod tries;

use anyhow::Result;
use irgail_robots::{Family, ObsMode, RobotConfig};

/// A robot instance on the command line.
#[derive(clap::Args, Clone)]
pub struct RobotArgs {
    /// Robot family: inverted_pendulum, inverted_double_pendulum, hopper, walker2d, swimmer, half_cheetah.
    #[arg(long)]
    pub robot: Family,
    /// Configuration as name=value factors relative to Gymnasium's robot, e.g. thigh_length=1.5.
    #[arg(long, default_value = "")]
    pub config: String,
    /// Observation mode: angle (Gymnasium v5) or keypoint.
    #[arg(long, default_value = "angle")]
    pub obs: ObsMode,
}

impl RobotArgs {
    /// The validated configuration.
    pub fn robot_config(&self) -> Result<RobotConfig> {
        Ok(RobotConfig::parse(self.robot, &self.config)?)
    }
}

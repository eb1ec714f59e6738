//! An expert as the best of several PPO seeds: PPO on Swimmer ends in one of two gaits
//! (returns near 110–150 or near 330–350 at 1M steps; docs/results.md, Swimmer (A)), and a
//! weak expert's demonstrations are a different behaviour, not a noisier one. Each try trains
//! in `DIR/try_K` with seed `seed + 1000 K` (try 0 is the single-seed expert), each finished
//! policy is evaluated deterministically on its robot, and the best one's files are copied
//! into `DIR`, `policy.json` last (so `DIR/policy.json` means "chosen"), with `DIR/tries.json`
//! recording every try. Selecting by the true reward on the expert's own robot is what a
//! researcher does by hand; it changes the experts, not the method.
use crate::train_expert::{self, TrainExpertArgs};
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The reset seed of the selection episodes (apart from every evaluation's, so the chosen
/// expert's reported return is not the maximum of the same noisy numbers).
pub const SELECTION_SEED: u64 = 2_000_000;

pub use crate::tries::try_seed;

/// One try's record in `tries.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Try {
    /// Its PPO seed.
    pub seed: u64,
    /// Mean deterministic return over the selection episodes.
    pub selection_return: f64,
}

/// `tries.json`: every try and the one chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tries {
    /// In the order trained.
    pub tries: Vec<Try>,
    /// Index of the chosen try (the highest selection return; the first of equals).
    pub chosen: usize,
    /// Deterministic episodes per try.
    pub episodes: usize,
}

/// The files of a finished run that make it an expert directory, `policy.json` (the marker of
/// a finished expert) written last of all, after `tries.json`.
const COPIED: [&str; 4] = [
    "policy.safetensors",
    "run.json",
    "progress.csv",
    "learning_curve.png",
];

/// Mean deterministic return of the finished policy in `dir` on its own robot, over the
/// selection episodes.
pub fn selection_return(dir: &Path, obs: irgail_robots::ObsMode, episodes: usize) -> Result<f64> {
    crate::expert::own_robot_return(dir, obs, episodes, SELECTION_SEED)
}

/// Trains `tries` seeds of `args` (each resumable) and leaves the best in `args.out`.
/// With one try this is `train_expert::train` in `args.out` itself, as before, and returns
/// `None`.
pub fn train(
    args: &TrainExpertArgs,
    tries: usize,
    episodes: usize,
    parent: Option<&indicatif::ProgressBar>,
) -> Result<Option<Tries>> {
    if tries == 0 || episodes == 0 {
        bail!("an expert needs at least one try and one selection episode (got tries {tries}, episodes {episodes})");
    }
    if tries == 1 {
        train_expert::train(args, parent)?;
        return Ok(None);
    }
    let mut record = Vec::with_capacity(tries);
    for k in 0..tries {
        let a = TrainExpertArgs {
            seed: try_seed(args.seed, k),
            out: args.out.join(format!("try_{k}")),
            ..args.clone()
        };
        train_expert::train(&a, parent)?;
        record.push(Try {
            seed: a.seed,
            selection_return: selection_return(&a.out, args.robot.obs, episodes)?,
        });
    }
    let chosen = (0..tries).fold(0, |best, k| {
        if record[k].selection_return > record[best].selection_return {
            k
        } else {
            best
        }
    });
    let t = Tries {
        tries: record,
        chosen,
        episodes,
    };
    let from = args.out.join(format!("try_{chosen}"));
    crate::tries::keep_chosen(&from, &args.out, &COPIED, &t, "policy.json")?;
    Ok(Some(t))
}

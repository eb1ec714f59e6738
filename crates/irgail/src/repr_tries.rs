//! A representation as the most invariant of several seeds, chosen **without any reward and
//! without the imitation runs**: by how much of c a probe still reads from its mean codes on the
//! held-out rows of the representation data.
//!
//! Why: on IDPend one representation seed of three carried c on 9 of 10 AVX2 draws (R²(c |
//! μ_s) 0.20 on average against 0.11–0.12 for the others over the first nine, every miss of
//! issue 12's 0.2 goal; docs/results.md, "Seed 1's representation carries c"), and how much c
//! a code carries is visible from the representation data alone. Measured with two tries on
//! IDPend's held-out draws 1–5 it moved the misses between draws without reducing them
//! (docs/results.md, "The more invariant of two representation seeds"): an option, not a
//! default.
//!
//! Each try trains in `DIR/try_K` with seed `seed + 1000 K` (try 0 is the single-seed
//! representation, so one try is the representation itself, in `DIR`). Each finished try is
//! scored on a second held-out report ([`SELECTION_SEED`]: the probes' own fit/test halves and
//! initialisations, so the reported R² in `invariance.json` is not the number minimised), and
//! [`choose`] keeps, among the tries whose reconstruction is within [`REC_TOLERANCE`] of the
//! best try's, the one with the lowest max(R²(c | μ_s), R²(c | μ_a)), the first of equals. Its
//! files are copied into `DIR`, `invariance.json` last (so `DIR/invariance.json` means
//! "chosen"), with `DIR/tries.json` recording every try. It multiplies the representation's
//! cost by the number of tries and leaves the imitation runs' cost alone.
use crate::train_repr::{self, TrainReprArgs};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use crate::tries::{try_seed, MAX_TRIES};

/// Added to a try's seed for the probes of its selection report (apart from the reported
/// report's `seed + 17`).
pub const SELECTION_SEED: u64 = 3_000_000;

/// A try is eligible when its reconstruction error (state + action) is at most this fraction
/// above the best try's: issue 12's "reconstruction no worse than 10 %".
pub const REC_TOLERANCE: f64 = 0.10;

/// One try's record in `tries.json` (the numbers of its selection report).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Try {
    /// Its seed.
    pub seed: u64,
    /// R²(c | μ_s).
    pub r2_c_from_mean_z_state: f64,
    /// R²(c | μ_a).
    pub r2_c_from_mean_z_action: f64,
    /// Held-out reconstruction error, state + action.
    pub reconstruction: f64,
}

impl Try {
    /// What [`choose`] minimises: the larger of the two mean codes' R² for c (NaN when either
    /// is: `f64::max` would drop it).
    pub fn score(&self) -> f64 {
        let (s, a) = (self.r2_c_from_mean_z_state, self.r2_c_from_mean_z_action);
        if s.is_nan() || a.is_nan() {
            f64::NAN
        } else {
            s.max(a)
        }
    }
}

/// `tries.json`: every try and the one chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tries {
    /// In the order trained.
    pub tries: Vec<Try>,
    /// Index of the chosen try.
    pub chosen: usize,
}

/// The chosen try: among those with a finite score and a reconstruction within
/// [`REC_TOLERANCE`] of the lowest, the lowest score, the first of equals; try 0 when no try
/// has a finite score.
pub fn choose(tries: &[Try]) -> usize {
    let finite = |t: &Try| t.score().is_finite() && t.reconstruction.is_finite();
    let best_rec = tries
        .iter()
        .filter(|t| finite(t))
        .map(|t| t.reconstruction)
        .fold(f64::INFINITY, f64::min);
    let mut chosen: Option<usize> = None;
    for (k, t) in tries.iter().enumerate() {
        if !finite(t) || t.reconstruction > best_rec * (1.0 + REC_TOLERANCE) {
            continue;
        }
        if chosen.is_none_or(|c| t.score() < tries[c].score()) {
            chosen = Some(k);
        }
    }
    chosen.unwrap_or(0)
}

/// The files of a finished representation that the rest of the pipeline reads, copied from
/// the chosen try; `invariance.json` (the marker) is written last of all, after `tries.json`.
const COPIED: [&str; 4] = [
    "repr.safetensors",
    "repr.json",
    "losses.csv",
    "selection.json",
];

/// The selection numbers of a finished try's `selection.json`.
fn read_try(dir: &Path, seed: u64) -> Result<Try> {
    let path = dir.join("selection.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    // A NaN is written as null.
    let num = |k: &str| -> Result<f64> {
        match &v[k] {
            serde_json::Value::Null => Ok(f64::NAN),
            x => x
                .as_f64()
                .with_context(|| format!("{}: '{k}' is not a number", path.display())),
        }
    };
    Ok(Try {
        seed,
        r2_c_from_mean_z_state: num("r2_c_from_mean_z_state")?,
        r2_c_from_mean_z_action: num("r2_c_from_mean_z_action")?,
        reconstruction: num("rec_state")? + num("rec_action")?,
    })
}

/// Trains `tries` seeds of `args` (each resumable; a finished try is not retrained) and leaves
/// the chosen one in `args.out`. With one try this is `train_repr::train` in `args.out` itself,
/// as before, and returns `None`.
pub fn train(args: &TrainReprArgs, tries: usize) -> Result<Option<Tries>> {
    if !(1..=MAX_TRIES).contains(&tries) {
        bail!("a representation takes 1 to {MAX_TRIES} tries (got {tries})");
    }
    if tries == 1 {
        train_repr::train(args)?;
        return Ok(None);
    }
    let mut record = Vec::with_capacity(tries);
    for k in 0..tries {
        let a = TrainReprArgs {
            data: args.data.clone(),
            out: args.out.join(format!("try_{k}")),
            sets: args.sets.clone(),
            seed: try_seed(args.seed, k),
            checkpoint_every: args.checkpoint_every,
            quiet: args.quiet,
        };
        let finished =
            a.out.join("invariance.json").exists() && a.out.join("selection.json").exists();
        if !finished {
            train_repr::train_with_selection(&a, a.seed + SELECTION_SEED)?;
        }
        record.push(read_try(&a.out, a.seed)?);
    }
    let chosen = choose(&record);
    let t = Tries {
        tries: record,
        chosen,
    };
    let from = args.out.join(format!("try_{chosen}"));
    crate::tries::keep_chosen(&from, &args.out, &COPIED, &t, "invariance.json")?;
    Ok(Some(t))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: f64, a: f64, rec: f64) -> Try {
        Try {
            seed: 0,
            r2_c_from_mean_z_state: s,
            r2_c_from_mean_z_action: a,
            reconstruction: rec,
        }
    }

    #[test]
    fn the_lowest_larger_r2_among_good_reconstructions_is_chosen() {
        // Scores 0.30, 0.25, 0.12: the third is the most invariant.
        assert_eq!(
            choose(&[t(0.3, 0.0, 1.0), t(0.1, 0.25, 1.0), t(0.12, 0.01, 1.05)]),
            2
        );
        // The same, but the third reconstructs 1.2 / 1.0 − 1 = 20 % worse than the best: out.
        assert_eq!(
            choose(&[t(0.3, 0.0, 1.0), t(0.1, 0.25, 1.0), t(0.12, 0.01, 1.2)]),
            1
        );
        // 10 % exactly is still in (1.1 ≤ 1.0 × 1.1).
        assert_eq!(choose(&[t(0.3, 0.0, 1.0), t(0.1, 0.0, 1.1)]), 1);
        // Equal scores: the first.
        assert_eq!(choose(&[t(0.2, 0.0, 1.0), t(0.0, 0.2, 1.0)]), 0);
        // A NaN score is never chosen, and does not set the reconstruction bar.
        assert_eq!(choose(&[t(f64::NAN, 0.0, 0.1), t(0.4, 0.0, 1.0)]), 1);
        assert_eq!(choose(&[t(f64::NAN, 0.0, 1.0)]), 0);
    }
}

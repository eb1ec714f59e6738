//! An imitation run as the best of several seeds, chosen **without the target's reward**: by how
//! well the run's own discriminator still tells the learner from the demonstrations at the end.
//!
//! Why: on Swimmer a fixed representation gives interpolation runs from a return near 0 to 345
//! depending on the imitation seed alone (docs/results.md, "Which seed decides it" and "Which
//! runs fail"), and a failed run is visible without any reward: its discriminator ends at
//! accuracy ≈ 1 (every learner row told apart), a successful one near ½.
//!
//! Each try trains in `DIR/try_K` with seed `seed + 1000 K` (try 0 is the single-seed run, so
//! one try is the run itself, in `DIR`). The chosen try is the one with the lowest
//! [`confusion_score`]: the mean over its last [`SCORE_ITERATIONS`] logged iterations of
//! ½(expert accuracy + learner accuracy) of the discriminator, the first of equals. Its files
//! are copied into `DIR`, `result.json` last (so `DIR/result.json` means "chosen"), with
//! `DIR/tries.json` recording every try's score and, for the record only, its return.
//! The same rule applies to every method, so a comparison stays fair; it multiplies the
//! imitation cost by the number of tries.
use crate::imitate::{self, ImitateArgs, RunResult};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Logged iterations at the end of a try whose discriminator accuracy is averaged.
pub const SCORE_ITERATIONS: usize = 10;

pub use crate::tries::{try_seed, MAX_TRIES};

/// One try's record in `tries.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Try {
    /// Its seed.
    pub seed: u64,
    /// Its [`confusion_score`] (lower: the discriminator is more confused).
    pub score: f64,
    /// Its evaluation return on the target (recorded, never used to choose).
    pub return_mean: f64,
}

/// `tries.json`: every try and the one chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tries {
    /// In the order trained.
    pub tries: Vec<Try>,
    /// Index of the chosen try.
    pub chosen: usize,
    /// What chose it.
    pub rule: String,
}

/// Mean of ½(disc_expert_accuracy + disc_agent_accuracy) over the last [`SCORE_ITERATIONS`]
/// rows of the `progress.csv` at `path`; an error naming the file if it has no such rows.
pub fn confusion_score(path: &Path) -> Result<f64> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{} has no column {name}", path.display()))
    };
    let (e, a) = (col("disc_expert_accuracy")?, col("disc_agent_accuracy")?);
    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    if rows.is_empty() {
        bail!("{} has no logged iterations to score", path.display());
    }
    let last = &rows[rows.len().saturating_sub(SCORE_ITERATIONS)..];
    let mut sum = 0.0;
    for (i, row) in last.iter().enumerate() {
        let v: Vec<&str> = row.split(',').collect();
        let get = |c: usize| -> Result<f64> {
            let x: f64 = v
                .get(c)
                .with_context(|| format!("{}: a short row", path.display()))?
                .parse()
                .with_context(|| format!("{}: row {} is not numeric", path.display(), i + 1))?;
            if !x.is_finite() {
                bail!("{}: a non-finite accuracy ({x})", path.display());
            }
            Ok(x)
        };
        sum += 0.5 * (get(e)? + get(a)?);
    }
    Ok(sum / last.len() as f64)
}

/// The files of a finished try copied into the run's directory; `result.json` (the marker of
/// a finished run) is written after them and after `tries.json`.
const COPIED: [&str; 4] = [
    "policy.safetensors",
    "policy.json",
    "progress.csv",
    "learning_curve.png",
];

/// Trains `tries` seeds of `args` (each resumable) and leaves the chosen one in `args.out`.
/// With one try this is [`imitate::train`] in `args.out` itself.
pub fn train(
    args: &ImitateArgs,
    tries: usize,
    parent: Option<&indicatif::ProgressBar>,
) -> Result<RunResult> {
    if !(1..=MAX_TRIES).contains(&tries) {
        bail!("an imitation run takes 1 to {MAX_TRIES} tries (got {tries})");
    }
    if tries == 1 {
        return imitate::train(args, parent);
    }
    if let Some(r) = imitate::finished(&args.out) {
        if let Some(p) = parent {
            p.inc(r.steps * tries as u64);
        }
        return Ok(r);
    }
    let mut record = Vec::with_capacity(tries);
    let mut results = Vec::with_capacity(tries);
    for k in 0..tries {
        let a = ImitateArgs {
            seed: try_seed(args.seed, k),
            out: args.out.join(format!("try_{k}")),
            ..args.clone()
        };
        let r = imitate::train(&a, parent)?;
        record.push(Try {
            seed: a.seed,
            score: confusion_score(&a.out.join("progress.csv"))?,
            return_mean: r.return_mean,
        });
        results.push(r);
    }
    let chosen = (0..tries).fold(0, |best, k| {
        if record[k].score < record[best].score {
            k
        } else {
            best
        }
    });
    let from = args.out.join(format!("try_{chosen}"));
    for f in COPIED {
        let bytes = std::fs::read(from.join(f))
            .with_context(|| format!("cannot read {}", from.join(f).display()))?;
        irgail_learn::checkpoint::write_atomic(&args.out.join(f), &bytes)?;
    }
    let t = Tries {
        tries: record,
        chosen,
        rule: format!(
            "lowest mean discriminator accuracy ½(expert + learner) over the last {SCORE_ITERATIONS} iterations"
        ),
    };
    irgail_learn::checkpoint::write_atomic(
        &args.out.join("tries.json"),
        serde_json::to_string_pretty(&t)?.as_bytes(),
    )?;
    let result = results.swap_remove(chosen);
    irgail_learn::checkpoint::write_atomic(
        &args.out.join("result.json"),
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn log(dir: &Path, rows: &[(f64, f64)]) -> std::path::PathBuf {
        let p = dir.join("progress.csv");
        let mut s =
            String::from("update,disc_expert_accuracy,disc_agent_accuracy,steps_per_second\n");
        for (i, (e, a)) in rows.iter().enumerate() {
            s.push_str(&format!("{},{e},{a},1000.0\n", i + 1));
        }
        std::fs::write(&p, s).unwrap();
        p
    }

    /// 12 rows: the first two (1, 1) fall outside the last 10, whose ½(e + a) are 0.6 (five
    /// rows of (0.7, 0.5)) and 0.8 (five of (0.9, 0.7)): mean 0.7.
    #[test]
    fn the_score_is_the_mean_accuracy_of_the_last_iterations() {
        let dir = std::env::temp_dir().join(format!("irgail-tries-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut rows = vec![(1.0, 1.0); 2];
        rows.extend([(0.7, 0.5); 5]);
        rows.extend([(0.9, 0.7); 5]);
        let s = confusion_score(&log(&dir, &rows)).unwrap();
        assert!((s - 0.7).abs() < 1e-12, "{s}");
        // Fewer rows than the window: all of them.
        let s = confusion_score(&log(&dir, &[(0.5, 0.5), (1.0, 0.0), (1.0, 1.0)])).unwrap();
        assert!((s - 2.0 / 3.0).abs() < 1e-12, "{s}");
        let e = confusion_score(&log(&dir, &[])).unwrap_err().to_string();
        assert!(e.contains("no logged iterations"), "{e}");
        let e = confusion_score(&log(&dir, &[(f64::NAN, 0.5)]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-finite"), "{e}");
        std::fs::write(dir.join("bad.csv"), "update,loss\n1,0.5\n").unwrap();
        let e = confusion_score(&dir.join("bad.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column disc_expert_accuracy"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! What the several-seed stages share: experts (`best_of`), representations (`repr_tries`) and
//! imitation runs (`imitation_tries`). Each try `k` trains in `DIR/try_k` with [`try_seed`], and
//! the chosen try's files are copied into `DIR` with [`keep_chosen`].
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;

/// The most tries a stage may take.
pub const MAX_TRIES: usize = 8;

/// The seed of try `k` of a stage whose own seed is `seed` (try 0 is the one-seed stage).
pub fn try_seed(seed: u64, k: usize) -> u64 {
    seed + 1000 * k as u64
}

/// Copies `files` from the chosen try's directory `from` into `to`, then writes `record` as
/// `to/tries.json`, then copies `marker` (the stage's completion marker) last, each atomically:
/// a run killed in between leaves no marker, and is redone from the finished tries.
pub fn keep_chosen(
    from: &Path,
    to: &Path,
    files: &[&str],
    record: &impl Serialize,
    marker: &str,
) -> Result<()> {
    let copy = |f: &str| -> Result<()> {
        let bytes = std::fs::read(from.join(f))
            .with_context(|| format!("cannot read {}", from.join(f).display()))?;
        irgail_learn::checkpoint::write_atomic(&to.join(f), &bytes)?;
        Ok(())
    };
    files.iter().try_for_each(|f| copy(f))?;
    irgail_learn::checkpoint::write_atomic(
        &to.join("tries.json"),
        serde_json::to_string_pretty(record)?.as_bytes(),
    )?;
    copy(marker)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn try_seeds_step_by_a_thousand_from_the_stage_seed() {
        assert_eq!(
            (0..3).map(|k| try_seed(4, k)).collect::<Vec<_>>(),
            [4, 1004, 2004]
        );
    }

    #[test]
    fn the_chosen_files_then_the_record_then_the_marker_are_kept() {
        let root = std::env::temp_dir().join(format!("irgail-keep-{}", std::process::id()));
        let (from, to) = (root.join("try_1"), root.join("dir"));
        std::fs::create_dir_all(&from).unwrap();
        std::fs::create_dir_all(&to).unwrap();
        std::fs::write(from.join("a.bin"), b"weights").unwrap();
        std::fs::write(from.join("done.json"), b"{}").unwrap();
        keep_chosen(
            &from,
            &to,
            &["a.bin"],
            &serde_json::json!({"chosen": 1}),
            "done.json",
        )
        .unwrap();
        assert_eq!(std::fs::read(to.join("a.bin")).unwrap(), b"weights");
        assert_eq!(std::fs::read(to.join("done.json")).unwrap(), b"{}");
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(to.join("tries.json")).unwrap()).unwrap();
        assert_eq!(rec["chosen"], 1);
        // A missing file is an error naming it, and the marker is not written.
        let to2 = root.join("dir2");
        std::fs::create_dir_all(&to2).unwrap();
        let e = keep_chosen(&from, &to2, &["missing.bin"], &1, "done.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.bin"), "{e}");
        assert!(!to2.join("done.json").exists());
        let _ = std::fs::remove_dir_all(&root);
    }
}

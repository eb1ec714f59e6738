//! Per-update CSV logs of resumable runs.
use anyhow::Result;
use std::path::Path;

/// Rewrites the log at `path` as `header` plus the rows whose first column (the update or step
/// number) is ≤ `last`: what a run resumed from a checkpoint at `last` keeps.
pub fn truncate(path: &Path, header: &str, last: usize) -> Result<()> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut out = format!("{header}\n");
    for line in text.lines().skip(1) {
        if let Some(u) = line.split(',').next().and_then(|u| u.parse::<usize>().ok()) {
            if u <= last {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    irgail_learn::checkpoint::write_atomic(path, out.as_bytes())?;
    Ok(())
}

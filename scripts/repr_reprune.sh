#!/usr/bin/env bash
# Experiment DIR's representation SEED, pruned and refitted again from its saved pre-pruning
# checkpoint (no encoder step is retrained): OUT starts as a copy of the finished checkpoint,
# and `scripts/repr_diag.sh` resumes it with DIR's settings plus the settings under test
# (only post-training ones such as `prune_snr`, `prune_refit_steps` make sense here).
#
#   scripts/repr_reprune.sh DIR SEED OUT [k=v ...]   (IRGAIL_BIN: target/release/irgail)
#
# e.g. `scripts/repr_reprune.sh runs/heldout/idp_d4_600k 1 runs/diag/d4s1_p02 prune_snr=0.2`;
# `prune_snr=0 prune_refit_steps=0` gives the representation as trained. With no k=v OUT's
# `invariance.json` is the same as DIR's own. The copied checkpoint names DIR's data file
# (`ab_checkpoint`), so a moved or copied DIR resumes too.
set -euo pipefail
dir=$1 seed=$2 out=$3
shift 3
src="$dir/repr/full/seed_$seed"
for f in checkpoint.json checkpoint.safetensors; do
  [[ -f "$src/$f" ]] || { echo "no $src/$f: nothing to resume" >&2; exit 1; }
done
source "$(dirname "$0")/ab_inputs.sh"
mkdir -p "$out"
cp "$src/checkpoint.safetensors" "$out/"
ab_checkpoint "$src/checkpoint.json" "$out/checkpoint.json" "$dir/data/repr.safetensors"
exec "$(dirname "$0")/repr_diag.sh" "$dir" "$seed" "$out" "$@"

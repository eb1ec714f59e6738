#!/usr/bin/env bash
# One IDPend representation trained alone on a held-out draw's data, with the experiment's
# representation settings (the `ours` protocol at the small budget: 5000 steps, c scaled by the
# batch, MINE on random-policy rows and samples, codes shifted per robot, pruned at 0.1 and
# refitted 2000 steps), plus any further settings under test; log in OUT.log.
#
#   scripts/idp_repr_diag.sh DRAW SEED OUT [k=v ...]   (IRGAIL_BIN: target/release/irgail)
#
# e.g. `scripts/idp_repr_diag.sh 4 1 runs/diag/d4s1_ortho init=orthogonal` reads
# runs/heldout/idp_d4_600k/data (an `irgail experiment --target-draw 4` folder's data).
set -euo pipefail
draw=$1 seed=$2 out=$3
shift 3
sets=()
for kv in "$@"; do sets+=(--set "$kv"); done
"${IRGAIL_BIN:-target/release/irgail}" train-repr --data "runs/heldout/idp_d${draw}_600k/data" \
  --out "$out" --seed "$seed" --set c_scaling=batch --set mine_rows=random \
  --set mine_input=sample --set align_robots=true --set align_scale=false --set prune_snr=0.1 \
  --set prune_refit_steps=2000 --set steps=5000 "${sets[@]}" > "$out.log" 2>&1

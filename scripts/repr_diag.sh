#!/usr/bin/env bash
# One representation of experiment DIR trained alone with `irgail train-repr`: on DIR's data,
# with exactly the settings DIR's own representations were trained with (read from its
# experiment.json: the budget's steps and code sizes, then the protocol's and the run's
# `repr.…` settings), plus the settings under test; its log in OUT.log.
#
#   scripts/repr_diag.sh DIR SEED OUT [k=v ...]   (IRGAIL_BIN: target/release/irgail)
#
# e.g. `scripts/repr_diag.sh runs/heldout/idp_d4_600k 1 runs/diag/d4s1_ortho init=orthogonal`.
# With no k=v it retrains DIR's representation SEED (`DIR/repr/full/seed_SEED`) to the same
# bytes on the same instruction set.
set -euo pipefail
dir=$1 seed=$2 out=$3
shift 3
mapfile -t sets < <(python3 - "$dir/experiment.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))
z_state, z_action = e["plan"]["latent"]
print(f"steps={e['plan']['repr_steps']}")
print(f"z_state={z_state}")
print(f"z_action={z_action}")
for kv in e["settings"]["repr"]:
    print(kv)
PY
)
args=()
for kv in "${sets[@]}" "$@"; do args+=(--set "$kv"); done
"${IRGAIL_BIN:-target/release/irgail}" train-repr --data "$dir/data" --out "$out" \
  --seed "$seed" "${args[@]}" > "$out.log" 2>&1

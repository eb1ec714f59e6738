#!/bin/bash
# One IR-GAIL run of an IDPend experiment again, outside it, with other seeds or settings:
# the representation of seed R, imitation seed S, on the experiment's target MODE_T
# (e.g. ext_0), with the experiment's IR-GAIL settings (600k steps, 200-step training cut,
# 40 discriminator steps, 8 reward samples, 100 evaluation episodes) and EXTRA arguments of
# `irgail imitate` after them (later ones win, e.g. --disc updates=10, --encode action).
# With R = S and no EXTRA it reproduces the experiment's own run to every digit.
#
#   scripts/imitate_one.sh EXPERIMENT MODE_T R S OUT [EXTRA ...]
#   e.g. scripts/imitate_one.sh runs/heldout/idp_d12_e1 ext_0 1 12 runs/diag/r1s12
# Prints OUT, the mean evaluation return and the discriminator's confusion score (mean of
# ½(expert + learner accuracy) over the last 10 logged iterations, `imitate.tries`' rule).
set -euo pipefail
[ $# -ge 5 ] || { sed -n 2,12p "$0"; exit 2; }
exp=$1; target=$2; r=$3; s=$4; out=$5; shift 5
bin=${IRGAIL_BIN:-target/release/irgail}
config=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['robot'])" \
    "$exp/runs/$target/irgail/seed_1/result.json")
mkdir -p "$(dirname "$out")"
"$bin" imitate --method irgail --robot inverted_double_pendulum --config "$config" --obs angle \
    --data "$exp/data" --repr "$exp/repr/full/seed_$r" --steps 600000 --seed "$s" --out "$out" \
    --set train_horizon=200 --disc updates=40 --disc reward_samples=8 --eval-episodes 100 \
    --quiet "$@" > "$out.log" 2>&1
PYTHONPATH="$(dirname "$0")" python3 - "$out" <<'PY'
import json, statistics, sys
from pathlib import Path
from disc_accuracy_vs_return import final_accuracy
out = Path(sys.argv[1])
returns = json.loads((out / "result.json").read_text())["returns"]
print(f"{out} return {statistics.mean(returns):.1f} confusion {final_accuracy(out):.3f}")
PY

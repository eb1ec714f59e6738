#!/usr/bin/env bash
# What representation settings cost per training step, side by side: `irgail bench repr` on one
# dataset with a baseline group of settings and each further group added to it, interleaved for
# ROUNDS rounds (the machine's speed drifts between rounds); per group the median steps/s over
# the rounds and the median of each round's ratio to that round's baseline.
# Usage: bench/repr_settings_cost.sh DATA.safetensors STEPS ROUNDS 'BASE k=v ...' ['ARM k=v ...' ...]
# e.g. the README default's representation against HSIC on its means:
#   bench/repr_settings_cost.sh runs/experiment/default/data/repr.safetensors 100 5 \
#     'z_state=17 z_action=8 c_scaling=batch mine_rows=random mine_input=sample' \
#     'hsic=100' 'hsic=1000 hsic_kernel=joint'
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage="usage: bench/repr_settings_cost.sh DATA.safetensors STEPS ROUNDS 'BASE k=v ...' ['ARM k=v ...' ...]"
data=${1:?$usage}
steps=${2:?$usage}
rounds=${3:?$usage}
base=${4:?$usage}
shift 4
arms=("" "$@")
data="$(cd "$(dirname "$data")" && pwd)/$(basename "$data")"
cd "$root"
./scripts/setup_mujoco.sh
cargo build --release -q -p irgail
bin=${IRGAIL_BIN:-./target/release/irgail}
echo "Representation step cost on $(basename "$(dirname "$data")")/$(basename "$data"), $steps steps," \
  "$rounds interleaved rounds: commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores," \
  "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
  "AVX-512F $(grep -qw avx512f /proc/cpuinfo && echo yes || echo no); baseline: $base"
results=$(mktemp)
trap 'rm -f "$results"' EXIT
for r in $(seq 1 "$rounds"); do
  for i in "${!arms[@]}"; do
    sets=()
    for kv in $base ${arms[$i]}; do sets+=(--set "$kv"); done
    out=$("$bin" bench repr --data "$data" --steps "$steps" --repeats 1 "${sets[@]}")
    echo "$out"
    rate=$(printf '%s\n' "$out" | python3 -c 'import json, sys; print(json.load(sys.stdin)["steps_per_second"])')
    echo "$r $i $rate" >>"$results"
  done
done
echo
python3 - "$results" "${arms[@]}" <<'EOF'
import statistics as st
import sys

rows = [line.split() for line in open(sys.argv[1])]
arms = sys.argv[2:]
rate = {(int(r), int(i)): float(x) for r, i, x in rows}
rounds = sorted({r for r, _ in rate})
print("| settings added to the baseline | steps/s (median) | ratio to the baseline (median over rounds) | min – max |")
print("|---|---|---|---|")
for i, arm in enumerate(arms):
    rates = [rate[(r, i)] for r in rounds]
    ratios = [rate[(r, i)] / rate[(r, 0)] for r in rounds]
    print(f"| {arm or '(baseline)'} | {st.median(rates):.1f} | {st.median(ratios):.2f} | {min(ratios):.2f} – {max(ratios):.2f} |")
EOF

#!/usr/bin/env bash
# Representation training speed, side by side: irgail's trainer (`irgail bench repr`, its
# branches on two threads) against the same step in PyTorch (bench/torch_repr.py) on the same
# dataset, torch with 1 and 2 threads. The three run interleaved for ROUNDS rounds (default 5);
# each round's ratio is irgail over that round's faster PyTorch, and the summary is the median
# of those ratios (the machine's speed drifts between rounds, PyTorch's most).
# Usage: bench/repr_throughput.sh DATA.safetensors [STEPS] [ROUNDS]
# (DATA: a repr.safetensors from `irgail collect`, e.g. an experiment's data/repr.safetensors.)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data=${1:?usage: bench/repr_throughput.sh DATA.safetensors [STEPS] [ROUNDS]}
steps=${2:-200}
rounds=${3:-5}
data="$(cd "$(dirname "$data")" && pwd)/$(basename "$data")"
cd "$root"
venv="$root/bench/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! cmp -s bench/sb3_requirements.txt "$venv/.sb3_requirements.txt"; then
  "$venv/bin/pip" install --quiet -r bench/sb3_requirements.txt
  cp bench/sb3_requirements.txt "$venv/.sb3_requirements.txt"
fi
"$venv/bin/python" -c 'import safetensors' 2>/dev/null || "$venv/bin/pip" install --quiet safetensors==0.8.0
./scripts/setup_mujoco.sh
cargo build --release -q -p irgail
rate() { printf '%s\n' "$1" | "$venv/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["steps_per_second"])'; }
echo "Representation training on $(basename "$(dirname "$data")")/$(basename "$data"), $steps steps," \
  "$rounds interleaved rounds: commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores," \
  "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)," \
  "AVX-512F $(grep -qw avx512f /proc/cpuinfo && echo yes || echo no)"
table="| round | irgail steps/s | PyTorch 1 thread | PyTorch 2 threads | ratio to PyTorch's best |
|---|---|---|---|---|"
ratios=()
for r in $(seq 1 "$rounds"); do
  ours=$(./target/release/irgail bench repr --data "$data" --steps "$steps" --repeats 1)
  t1=$("$venv/bin/python" bench/torch_repr.py --data "$data" --steps "$steps" --threads 1)
  t2=$("$venv/bin/python" bench/torch_repr.py --data "$data" --steps "$steps" --threads 2)
  echo "$ours"; echo "$t1"; echo "$t2"
  o=$(rate "$ours"); a=$(rate "$t1"); b=$(rate "$t2")
  ratio=$(awk -v o="$o" -v a="$a" -v b="$b" 'BEGIN { printf "%.2f", o / (a > b ? a : b) }')
  ratios+=("$ratio")
  table+=$'\n'$(awk -v r="$r" -v o="$o" -v a="$a" -v b="$b" -v q="$ratio" \
    'BEGIN { printf "| %d | %.1f | %.1f | %.1f | %.2f |", r, o, a, b, q }')
done
echo
echo "$table"
median=$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{ v[NR] = $1 } END {
  print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }')
echo
echo "median ratio over $rounds rounds: ${median}x (min $(printf '%s\n' "${ratios[@]}" | sort -g | head -1)x," \
  "max $(printf '%s\n' "${ratios[@]}" | sort -g | tail -1)x)"

#!/usr/bin/env bash
# Representation training speed, in one run: irgail's trainer (`irgail bench repr`, candle, its
# branches on two threads) against the same step in PyTorch
# (bench/torch_repr.py) on the same dataset, torch with 1 and 2 threads. Usage: bench/repr_throughput.sh DATA.safetensors [STEPS]
# (DATA: a repr.safetensors from `irgail collect`, e.g. an experiment's data/repr.safetensors.)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data=${1:?usage: bench/repr_throughput.sh DATA.safetensors [STEPS]}
steps=${2:-200}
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
ours=$(./target/release/irgail bench repr --data "$data" --steps "$steps" --repeats 3)
t1=$("$venv/bin/python" bench/torch_repr.py --data "$data" --steps "$steps" --threads 1)
t2=$("$venv/bin/python" bench/torch_repr.py --data "$data" --steps "$steps" --threads 2)
rate() { printf '%s\n' "$1" | "$venv/bin/python" -c 'import json, sys; print(json.load(sys.stdin)["steps_per_second"])'; }
o=$(rate "$ours"); a=$(rate "$t1"); b=$(rate "$t2")
best=$(awk -v a="$a" -v b="$b" 'BEGIN { print (a > b ? a : b) }')
echo "Representation training on $(basename "$(dirname "$data")")/$(basename "$data"), $steps steps:" \
  "commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores"
echo "$ours"; echo "$t1"; echo "$t2"
echo
echo "| implementation | threads | steps/s | ratio to PyTorch's best |"
echo "|---|---|---|---|"
awk -v o="$o" -v a="$a" -v b="$b" -v m="$best" 'BEGIN {
  printf "| irgail (candle) | 2 | %.1f | %.2f |\n", o, o / m
  printf "| PyTorch | 1 | %.1f | %.2f |\n", a, a / m
  printf "| PyTorch | 2 | %.1f | %.2f |\n", b, b / m
}'

#!/usr/bin/env bash
# PPO returns at a fixed budget: every robot at c = 1, the default (CleanRL) and the tuned
# (rl-zoo) preset, several seeds. Runs JOBS trainings at a time (each uses one core), resumable:
# a finished run is skipped, a killed one resumes. Writes one line per run to
# bench/results/ppo_returns.csv (final training return = mean of the last 20 episodes, and a
# 10-episode deterministic evaluation), then prints a summary table.
# Usage: bench/ppo_returns.sh [STEPS] [SEEDS] [JOBS] [ROBOTS...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-1000000}
seeds=${2:-3}
jobs=${3:-2}
shift $(( $# > 3 ? 3 : $# )) || true
robots=${*:-inverted_pendulum inverted_double_pendulum swimmer hopper walker2d half_cheetah}
cd "$root"
./scripts/setup_mujoco.sh
cargo build --release --quiet -p irgail
runs="$root/runs/ppo_returns"
out="$root/bench/results/ppo_returns.csv"
mkdir -p "$runs"
[ -f "$out" ] || echo "robot,preset,seed,steps,train_return,eval_return_mean,eval_return_std,wall_seconds,commit" > "$out"
commit=$(git rev-parse --short HEAD)
# A private copy of the binary, so that rebuilding during the benchmark does not change it.
bin="$runs/irgail-$commit"
cp target/release/irgail "$bin"

one() {
  local robot=$1 preset=$2 seed=$3
  local dir="$runs/${robot}_${preset}_s${seed}_${steps}"
  local name="${robot},${preset},${seed},${steps},"
  grep -q "^${name}" "$out" && return 0
  local t0=$(date +%s)
  "$bin" train-expert --robot "$robot" --preset "$preset" --steps "$steps" --seed "$seed" \
    --out "$dir" --quiet --checkpoint-every 20 > "$dir.log" 2>&1 || { echo "FAILED: $robot $preset $seed (see $dir.log)"; return 0; }
  local t1=$(date +%s)
  local train=$(tail -n 1 "$dir/progress.csv" | cut -d, -f3)
  local eval=$("$bin" evaluate --policy "$dir" --episodes 10 --deterministic)
  local mean=$(echo "$eval" | sed -E 's/.*return ([-0-9.]+) ± ([0-9.]+).*/\1/')
  local std=$(echo "$eval" | sed -E 's/.*return ([-0-9.]+) ± ([0-9.]+).*/\2/')
  echo "${name}${train},${mean},${std},$((t1 - t0)),${commit}" >> "$out"
  echo "done: $robot $preset seed $seed: train $train, eval $mean ± $std ($((t1 - t0)) s)"
}
export -f one
export runs out steps commit bin

# Default presets first (cheaper), then the tuned ones.
{
  for preset in default tuned; do
    for seed in $(seq 1 "$seeds"); do
      for robot in $robots; do
        p=$preset; [ "$preset" = tuned ] && p=$robot
        echo "$robot $p $seed"
      done
    done
  done
} | xargs -P "$jobs" -L 1 bash -c 'one "$@"' _

echo
python3 "$root/bench/summarize_returns.py" "$out" "$steps"

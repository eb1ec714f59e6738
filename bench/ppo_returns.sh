#!/usr/bin/env bash
# PPO returns at a fixed budget: every robot at c = 1, the default (CleanRL) and the tuned
# (rl-zoo) preset, several seeds. Runs JOBS trainings at a time (each uses one core), resumable:
# a finished run is skipped, a killed one resumes. Writes one line per run to
# bench/results/ppo_returns.csv (final training return = mean of the last 20 episodes, and a
# 10-episode deterministic evaluation), then prints a summary table.
# Usage: bench/ppo_returns.sh [STEPS] [SEEDS] [JOBS] [ROBOTS...]
# VARIANTS (environment, default "default tuned") picks the configurations, in order:
#   default   CleanRL's preset (1 env x 2048 steps)
#   tuned     the robot's rl-zoo preset
#   envs8     CleanRL's preset with 8 envs x 256 steps (the same 2048-step batch; the fast
#             configuration of docs/ppo.md). Env threads do not change a run's result, so it
#             runs with one env thread: JOBS trainings stay one core each.
#   h200      CleanRL's preset with training episodes truncated after 200 steps
#             (`--set train_horizon=200`, bootstrapped as at the time limit); evaluation
#             keeps the environment's 1000.
# EVAL_EPISODES and EVAL_SEED (environment, default 10 and 1000) set the deterministic
# evaluation; every episode's return and length are kept beside the run as RUN.eval.json.
# OUT (environment) names the CSV, default bench/results/ppo_returns.csv.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-1000000}
seeds=${2:-3}
jobs=${3:-2}
shift $(( $# > 3 ? 3 : $# )) || true
cd "$root"
. bench/common.sh
robots=${*:-$ALL_ROBOTS}
build_irgail
runs="$root/runs/ppo_returns"
out="${OUT:-$root/bench/results/ppo_returns.csv}"
variants=${VARIANTS:-default tuned}
eval_episodes=${EVAL_EPISODES:-10}
eval_seed=${EVAL_SEED:-1000}
mkdir -p "$runs"
[ -f "$out" ] || echo "robot,preset,seed,steps,train_return,eval_return_mean,eval_return_std,wall_seconds,commit" > "$out"
commit=$(git rev-parse --short HEAD)
# A private copy of the binary, so that rebuilding during the benchmark does not change it.
bin="$runs/irgail-$commit"
cp target/release/irgail "$bin"

one() {
  local robot=$1 variant=$2 seed=$3
  local preset=$variant extra=()
  case "$variant" in
    envs8) preset=default; extra=(--set num_envs=8 --set num_steps=256) ;;
    h200) preset=default; extra=(--set train_horizon=200) ;;
  esac
  local dir="$runs/${robot}_${variant}_s${seed}_${steps}"
  local name="${robot},${variant},${seed},${steps},"
  grep -q "^${name}" "$out" && return 0
  local t0=$(date +%s)
  "$bin" train-expert --robot "$robot" --preset "$preset" "${extra[@]}" --steps "$steps" --seed "$seed" \
    --out "$dir" --quiet --checkpoint-every 20 > "$dir.log" 2>&1 || { echo "FAILED: $robot $variant $seed (see $dir.log)"; return 0; }
  local t1=$(date +%s)
  local train=$(tail -n 1 "$dir/progress.csv" | cut -d, -f3)
  "$bin" evaluate --policy "$dir" --episodes "$eval_episodes" --seed "$eval_seed" --deterministic \
    --json > "$dir.eval.json"
  local mean=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["return_mean"])' "$dir.eval.json")
  local std=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["return_std"])' "$dir.eval.json")
  echo "${name}${train},${mean},${std},$((t1 - t0)),${commit}" >> "$out"
  echo "done: $robot $variant seed $seed: train $train, eval $mean ± $std ($((t1 - t0)) s)"
}
export -f one
export runs out steps commit bin eval_episodes eval_seed

# In the order of VARIANTS (the default preset first: cheaper).
{
  for variant in $variants; do
    for seed in $(seq 1 "$seeds"); do
      for robot in $robots; do
        p=$variant; [ "$variant" = tuned ] && p=$robot
        echo "$robot $p $seed"
      done
    done
  done
} | xargs -P "$jobs" -L 1 bash -c 'one "$@"' _

echo
python3 "$root/bench/summarize_returns.py" "$out" "$steps"

#!/usr/bin/env bash
# PPO training throughput on Hopper, in one run: irgail's `train-expert` (CleanRL defaults) against
# Stable-Baselines3's PPO with the same settings (bench/sb3_ppo.py) on the same machine, plus the
# physics floor (raw mj_step on every core).
# Usage: bench/ppo_throughput.sh [STEPS]   (STEPS a multiple of 2048, default 61440)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-61440}
if ! [[ $steps =~ ^[0-9]+$ ]] || (( steps == 0 || steps % 2048 )); then
  echo "STEPS must be a positive multiple of 2048 (one rollout), got '$steps'" >&2
  exit 2
fi
cd "$root"

# SB3's environment, reinstalled whenever sb3_requirements.txt changes.
venv="$root/bench/.venv"
req="$root/bench/sb3_requirements.txt"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! cmp -s "$req" "$venv/.sb3_requirements.txt"; then
  "$venv/bin/pip" install --quiet -r "$req"
  cp "$req" "$venv/.sb3_requirements.txt"
fi
py="$venv/bin/python"

./scripts/setup_mujoco.sh
cargo build --release -q -p irgail
bin="$root/target/release/irgail"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cores=$(nproc)
rows=()      # impl|configuration|steps/s (wall)|in-loop steps/s
ours_sps=()  # label|steps/s, for the floor comparison

# irgail: the whole command, start-up and checkpoint writing included. The in-loop rate is STEPS
# over the summed rollout_seconds + update_seconds of progress.csv.
run_ours() {
  local label=$1 name=$2
  shift 2
  echo "ours: $label ..." >&2
  local t0 t1
  t0=$(date +%s.%N)
  if ! "$bin" train-expert --robot hopper --steps "$steps" --seed 1 --out "$tmp/$name" --quiet "$@" \
      >"$tmp/$name.log" 2>&1; then
    cat "$tmp/$name.log" >&2
    exit 1
  fi
  t1=$(date +%s.%N)
  local sps loop
  sps=$(awk -v n="$steps" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", n / (b - a) }')
  loop=$(awk -F, -v n="$steps" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; r = col["rollout_seconds"]; u = col["update_seconds"]; next }
    NF > 1 { s += $r + $u; last = $2 }
    END {
      if (last != n) { print "progress.csv ends at global_step " last ", not " n > "/dev/stderr"; exit 1 }
      printf "%.0f", n / s
    }' "$tmp/$name/progress.csv")
  rows+=("irgail|$label|$sps|$loop")
  ours_sps+=("$label|$sps")
}

# SB3: only model.learn() is timed (bench/sb3_ppo.py), so its wall and in-loop rates are one number.
sb3_versions=""
run_sb3() {
  local label=$1
  shift
  echo "sb3: $label ..." >&2
  local json
  if ! json=$("$py" "$root/bench/sb3_ppo.py" --env Hopper-v5 --steps "$steps" --seed 1 "$@" 2>"$tmp/sb3.err"); then
    cat "$tmp/sb3.err" >&2
    exit 1
  fi
  local sps
  sps=$(printf '%s\n' "$json" | tail -n 1 | "$py" -c 'import json, sys; print(round(json.load(sys.stdin)["steps_per_second"]))')
  sb3_versions=$(printf '%s\n' "$json" | tail -n 1 | "$py" -c \
    'import json, sys; print(", ".join(f"{k} {v}" for k, v in json.load(sys.stdin)["versions"].items()))')
  rows+=("SB3|$label|$sps|$sps")
}

run_ours "1 env, 2048 steps/rollout" ours_1 --set num_envs=1
run_ours "8 envs × 256 steps, env_threads=2" ours_8 --set num_envs=8 --set num_steps=256 --set env_threads=2
run_sb3 "1 env, DummyVecEnv, torch threads 1" --n-envs 1 --vec dummy --threads 1
run_sb3 "1 env, DummyVecEnv, torch threads 2" --n-envs 1 --vec dummy --threads 2
run_sb3 "4 envs × 512 steps, DummyVecEnv, torch threads 2" --n-envs 4 --vec dummy --threads 2
run_sb3 "4 envs × 512 steps, SubprocVecEnv, torch threads 2" --n-envs 4 --vec subproc --threads 2

echo "physics floor: irgail bench env ..." >&2
"$bin" bench env --robots hopper --steps 20000 --repeats 3 >"$tmp/bench_env.txt"
# First table: | robot | raw physics µs/step | env µs/step (angle) | ...
raw_us=$(awk -F'|' '$2 ~ /^ *hopper *$/ { gsub(/ /, "", $3); print $3; exit }' "$tmp/bench_env.txt")
if [ -z "$raw_us" ]; then
  echo "no hopper row in the output of irgail bench env:" >&2
  cat "$tmp/bench_env.txt" >&2
  exit 1
fi
floor=$(awk -v c="$cores" -v r="$raw_us" 'BEGIN { printf "%.0f", c * 1e6 / r }')

best=0
for row in "${rows[@]}"; do
  IFS='|' read -r impl _ sps _ <<<"$row"
  if [ "$impl" = SB3 ] && (( sps > best )); then best=$sps; fi
done

echo
echo "PPO throughput on Hopper (v5 model), $steps env steps, seed 1:" \
  "commit $(git rev-parse --short HEAD), $(date -u +%F), $cores cores"
echo "SB3 stack: $sb3_versions"
echo
echo "| implementation | configuration | steps/s | ratio to SB3's best | in-loop steps/s |"
echo "|---|---|---|---|---|"
for row in "${rows[@]}"; do
  IFS='|' read -r impl conf sps loop <<<"$row"
  ratio=$(awk -v a="$sps" -v b="$best" 'BEGIN { printf "%.2f", a / b }')
  echo "| $impl | $conf | $sps | $ratio | $loop |"
done
echo
echo "steps/s: irgail = STEPS over the whole train-expert command's wall time (start-up, checkpoints"
echo "and the learning-curve PNG included); SB3 = STEPS over model.learn() alone (imports, env and"
echo "model construction excluded). in-loop steps/s: irgail = STEPS over progress.csv's summed"
echo "rollout_seconds + update_seconds; SB3 = the same learn() rate."
echo
echo "Physics floor: raw mj_step $raw_us µs/step (irgail bench env) → $cores cores × 1e6 / $raw_us" \
  "= $floor steps/s."
for row in "${ours_sps[@]}"; do
  IFS='|' read -r conf sps <<<"$row"
  echo "- irgail, $conf: $sps steps/s = $(awk -v a="$sps" -v b="$floor" 'BEGIN { printf "%.3f", a / b }') of the floor"
done

#!/usr/bin/env bash
# GAIL training throughput on Hopper, in one run: irgail's `imitate --method gail` against the
# `imitation` library's GAIL (bench/imitation_gail.py) with matched settings, on the same
# demonstrations (a short collect from a tiny expert: their content does not change the cost).
# Usage: bench/gail_throughput.sh [OURS_STEPS [THEIR_STEPS]]   (multiples of 2048; 61440, 10240)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ours_steps=${1:-61440}
their_steps=${2:-10240}
for s in "$ours_steps" "$their_steps"; do
  if ! [[ $s =~ ^[0-9]+$ ]] || (( s == 0 || s % 2048 )); then
    echo "steps must be positive multiples of 2048 (one rollout), got '$s'" >&2
    exit 2
  fi
done
cd "$root"

venv="$root/bench/.venv"
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! cmp -s bench/sb3_requirements.txt "$venv/.sb3_requirements.txt"; then
  "$venv/bin/pip" install --quiet -r bench/sb3_requirements.txt
  cp bench/sb3_requirements.txt "$venv/.sb3_requirements.txt"
fi
if ! cmp -s bench/imitation_requirements.txt "$venv/.imitation_requirements.txt"; then
  "$venv/bin/pip" install --quiet --no-deps imitation==1.0.1
  "$venv/bin/pip" install --quiet -r bench/imitation_requirements.txt
  cp bench/imitation_requirements.txt "$venv/.imitation_requirements.txt"
fi
py="$venv/bin/python"

./scripts/setup_mujoco.sh
cargo build --release -q -p irgail
bin="$root/target/release/irgail"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

echo "demonstrations: a 4096-step expert, 32 episodes ..." >&2
"$bin" train-expert --robot hopper --steps 4096 --seed 1 --out "$tmp/expert" --quiet >/dev/null 2>&1
"$bin" collect --robot hopper --experts "$tmp/expert" --out "$tmp/data" --trajectories 32 \
  --random-robots 2 --random-steps 100 --expert-repr-steps 0 --negative-steps 0 >/dev/null
rows=()
run_ours() {
  local label=$1 name=$2
  shift 2
  echo "ours: $label ..." >&2
  local t0 t1
  t0=$(date +%s.%N)
  "$bin" imitate --method gail --robot hopper --data "$tmp/data" --steps "$ours_steps" --seed 1 \
    --eval-episodes 1 --out "$tmp/$name" --quiet "$@" >"$tmp/$name.log" 2>&1 || { cat "$tmp/$name.log" >&2; exit 1; }
  t1=$(date +%s.%N)
  local sps loop
  sps=$(awk -v n="$ours_steps" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.0f", n / (b - a) }')
  # In-loop: each row's steps_per_second is its batch over (rollout + discriminator + rewards + update).
  loop=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    NF > 1 { n = $2 - last; last = $2; s += n / $col["steps_per_second"] } END { printf "%.0f", last / s }' \
    "$tmp/$name/progress.csv")
  rows+=("irgail|$label|$sps|$loop")
}
versions=""
run_theirs() {
  local label=$1
  shift
  echo "imitation: $label ..." >&2
  local json
  json=$("$py" bench/imitation_gail.py --demos "$tmp/data/demos.safetensors" --steps "$their_steps" "$@" 2>"$tmp/py.err") \
    || { cat "$tmp/py.err" >&2; exit 1; }
  local sps
  sps=$(printf '%s\n' "$json" | tail -n 1 | "$py" -c 'import json, sys; print(round(json.load(sys.stdin)["steps_per_second"]))')
  versions=$(printf '%s\n' "$json" | tail -n 1 | "$py" -c \
    'import json, sys; print(", ".join(f"{k} {v}" for k, v in json.load(sys.stdin)["versions"].items()))')
  rows+=("imitation|$label|$sps|$sps")
}

run_ours "1 env, 2048 steps/round" ours_1 --set num_envs=1
run_ours "8 envs × 256 steps, env_threads=2" ours_8 --set num_envs=8 --set num_steps=256 --set env_threads=2
run_theirs "1 env, DummyVecEnv, torch threads 1" --n-envs 1 --vec dummy --threads 1
run_theirs "1 env, DummyVecEnv, torch threads 2" --n-envs 1 --vec dummy --threads 2
run_theirs "4 envs × 512 steps, DummyVecEnv, torch threads 2" --n-envs 4 --vec dummy --threads 2
run_theirs "4 envs × 512 steps, SubprocVecEnv, torch threads 2" --n-envs 4 --vec subproc --threads 2

best=0
for row in "${rows[@]}"; do
  IFS='|' read -r impl _ sps _ <<<"$row"
  if [ "$impl" = imitation ] && (( sps > best )); then best=$sps; fi
done
echo
echo "GAIL throughput on Hopper (v5 model): irgail $ours_steps steps, imitation $their_steps steps, seed 1:" \
  "commit $(git rev-parse --short HEAD), $(date -u +%F), $(nproc) cores"
echo "imitation stack: $versions"
echo
echo "| implementation | configuration | steps/s | ratio to imitation's best | in-loop steps/s |"
echo "|---|---|---|---|---|"
for row in "${rows[@]}"; do
  IFS='|' read -r impl conf sps loop <<<"$row"
  echo "| $impl | $conf | $sps | $(awk -v a="$sps" -v b="$best" 'BEGIN { printf "%.2f", a / b }') | $loop |"
done
echo
echo "steps/s: irgail = steps over the whole imitate command's wall time (start-up, checkpoints, the"
echo "PNG and a 1-episode evaluation included); imitation = steps over gail.train() alone."

#!/usr/bin/env bash
# Speed of `train-expert`'s presets on every family, side by side in one run: CleanRL's
# `default` (1 env, 1 env thread) against `fast` (8 envs x 256 steps, 2 env threads), the
# choice of `--preset auto` for the pendulums, Hopper and HalfCheetah. Each configuration trains
# STEPS steps at c = 1, REPEATS times, alternating; prints steps/s per run (whole process wall
# time) and the median ratio per family. Appends to bench/results/ppo_auto_speed.csv.
# Usage: bench/ppo_auto_speed.sh [STEPS] [REPEATS] [ROBOTS...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-204800}
repeats=${2:-3}
shift $(( $# > 2 ? 2 : $# )) || true
cd "$root"
. bench/common.sh
robots=${*:-$ALL_ROBOTS}
build_irgail
bin="$root/target/release/irgail"
out="$root/bench/results/ppo_auto_speed.csv"
[ -f "$out" ] || echo "robot,preset,repeat,steps,wall_seconds,steps_per_second,commit" > "$out"
commit=$(git rev-parse --short HEAD)
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for r in $(seq 1 "$repeats"); do
  for robot in $robots; do
    for preset in default fast; do
      t0=$(date +%s.%N)
      "$bin" train-expert --robot "$robot" --preset "$preset" --steps "$steps" --seed "$r" \
        --out "$tmp/$robot-$preset-$r" --quiet --checkpoint-every 1000 > /dev/null 2>&1
      t1=$(date +%s.%N)
      rm -rf "$tmp/$robot-$preset-$r"
      python3 -c "w=$t1-$t0; print(f'$robot,$preset,$r,$steps,{w:.2f},{$steps/w:.0f},$commit')" | tee -a "$out"
    done
  done
done
python3 - "$out" "$commit" <<'PY'
import csv, statistics, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["commit"] == sys.argv[2]]
print("| robot | default steps/s (median) | fast steps/s (median) | fast / default (median of per-repeat ratios) |")
print("|---|---|---|---|")
for robot in dict.fromkeys(r["robot"] for r in rows):
    sp = {p: {r["repeat"]: float(r["steps_per_second"]) for r in rows if r["robot"] == robot and r["preset"] == p} for p in ("default", "fast")}
    ratios = [sp["fast"][k] / sp["default"][k] for k in sp["fast"] if k in sp["default"]]
    print(f"| {robot} | {statistics.median(sp['default'].values()):.0f} | {statistics.median(sp['fast'].values()):.0f} | {statistics.median(ratios):.2f} |")
PY

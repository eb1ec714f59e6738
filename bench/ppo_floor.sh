#!/usr/bin/env bash
# The fraction of the physics floor that `train-expert` reaches on Hopper with the 8-env
# configuration (8 envs x 256 steps, 2 env threads), robust to a machine whose speed drifts:
# the floor (raw mj_step, `irgail bench env`, as in bench/ppo_throughput.sh: cores x 1e6 / µs
# per step) is measured before every training run, and each run is divided by the mean of the
# floors just before and just after it. With two binaries, A and B alternate between the same
# floor measurements. Appends to bench/results/ppo_floor.csv; prints the median fraction per
# binary and the median per-repeat ratio B / A.
#
# Usage: bench/ppo_floor.sh BIN_A [BIN_B] [STEPS] [REPEATS]
#   BIN_*: irgail binaries two directories below the repository (e.g. target/a/irgail).
#   Defaults: 61440 steps (bench/ppo_throughput.sh's), 6 repeats.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
(( $# >= 1 )) || { sed -n '2,13p' "$0" >&2; exit 2; }
bins=("$1")
shift
if (( $# )) && [[ ! $1 =~ ^[0-9]+$ ]]; then bins+=("$1"); shift; fi
steps=${1:-61440}
repeats=${2:-6}
for b in "${bins[@]}"; do [ -x "$b" ] || { echo "not an executable: $b" >&2; exit 2; }; done
cd "$root"
cores=$(nproc)
out="$root/bench/results/ppo_floor.csv"
[ -f "$out" ] || echo "label,binary,repeat,steps,steps_per_second,floor_before,floor_after,fraction" > "$out"
label="$(date -u +%FT%H:%M)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

floor() {  # steps/s of raw mj_step on every core
  local us
  us=$("${bins[0]}" bench env --robots hopper --steps 20000 --repeats 1 |
    awk -F'|' '$2 ~ /^ *hopper *$/ { gsub(/ /, "", $3); print $3; exit }')
  [ -n "$us" ] || { echo "no hopper row from irgail bench env" >&2; exit 1; }
  awk -v c="$cores" -v r="$us" 'BEGIN { printf "%.0f", c * 1e6 / r }'
}

names=(A B)
before=$(floor)
for r in $(seq 1 "$repeats"); do
  for k in "${!bins[@]}"; do
    dir="$tmp/${names[$k]}-$r"
    t0=$(date +%s.%N)
    "${bins[$k]}" train-expert --robot hopper --steps "$steps" --seed 1 --out "$dir" --quiet \
      --set num_envs=8 --set num_steps=256 --set env_threads=2 > "$dir.log" 2>&1 ||
      { cat "$dir.log" >&2; exit 1; }
    t1=$(date +%s.%N)
    after=$(floor)
    awk -v l="$label" -v w="${names[$k]}" -v r="$r" -v n="$steps" -v a="$t0" -v b="$t1" \
        -v f0="$before" -v f1="$after" 'BEGIN {
      s = n / (b - a)
      printf "%s,%s,%d,%d,%.0f,%s,%s,%.4f\n", l, w, r, n, s, f0, f1, s / ((f0 + f1) / 2)
    }' | tee -a "$out"
    before=$after
    rm -rf "$dir"
  done
done
python3 - "$out" "$label" <<'PY'
import csv, statistics as st, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["label"] == sys.argv[2]]
frac = {}
for r in rows:
    frac.setdefault(r["binary"], {})[r["repeat"]] = float(r["fraction"])
for b, f in frac.items():
    print(f"{b}: median fraction of the floor {st.median(f.values()):.3f} "
          f"(range {min(f.values()):.3f}-{max(f.values()):.3f}, {len(f)} runs)")
if len(frac) == 2:
    ratios = [frac["B"][k] / frac["A"][k] for k in frac["A"] if k in frac["B"]]
    print(f"B / A: median of per-repeat ratios {st.median(ratios):.3f}")
PY

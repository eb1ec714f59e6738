#!/usr/bin/env bash
# Two builds of irgail side by side on one `train-expert` command, for a speed change that must
# not change results: A and B alternate REPEATS times (seed 1 every time), each run's rollout
# and update seconds (progress.csv) and whole-process wall time are appended to
# bench/results/ppo_binary_ab.csv, and the medians and the median of the per-repeat ratios
# B / A are printed. Every B policy must equal A's byte for byte, or the script fails.
#
# Usage: bench/ppo_binary_ab.sh BIN_A BIN_B [STEPS] [REPEATS] [ROBOT] [-- train-expert options]
#   BIN_A, BIN_B: irgail binaries two directories below the repository (e.g. target/a/irgail,
#   copies of target/release/irgail built at the two commits; the MuJoCo library is found
#   relative to them). Defaults: 204800 steps, 5 repeats, hopper, `--preset fast`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,12p' "$0" >&2; exit 2; }
(( $# >= 2 )) || usage
bin_a=$1 bin_b=$2
shift 2
steps=204800 repeats=5 robot=hopper
for var in steps repeats robot; do
  if (( $# )) && [ "$1" != -- ]; then printf -v "$var" '%s' "$1"; shift; fi
done
[ "${1:-}" = -- ] && shift
opts=("$@")
(( ${#opts[@]} )) || opts=(--preset fast)
for b in "$bin_a" "$bin_b"; do
  [ -x "$b" ] || { echo "not an executable: $b" >&2; exit 2; }
done
[[ $steps =~ ^[0-9]+$ && $repeats =~ ^[0-9]+$ ]] || usage
cd "$root"
out="$root/bench/results/ppo_binary_ab.csv"
[ -f "$out" ] || echo "label,binary,robot,options,repeat,steps,rollout_seconds,update_seconds,in_loop_steps_per_second,wall_seconds" > "$out"
label="$(date -u +%FT%H:%M)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for r in $(seq 1 "$repeats"); do
  for which in A B; do
    bin=$bin_a; [ "$which" = B ] && bin=$bin_b
    dir="$tmp/$which-$r"
    t0=$(date +%s.%N)
    "$bin" train-expert --robot "$robot" --steps "$steps" --seed 1 --out "$dir" --quiet \
      --checkpoint-every 100000 "${opts[@]}" > "$dir.log" 2>&1 || { cat "$dir.log" >&2; exit 1; }
    t1=$(date +%s.%N)
    awk -F, -v l="$label" -v w="$which" -v rb="$robot" -v o="${opts[*]}" -v r="$r" -v n="$steps" \
        -v a="$t0" -v b="$t1" '
      NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
      { ro += $c["rollout_seconds"]; up += $c["update_seconds"] }
      END { printf "%s,%s,%s,%s,%d,%d,%.3f,%.3f,%.0f,%.3f\n", l, w, rb, o, r, n, ro, up, n / (ro + up), b - a }
    ' "$dir/progress.csv" | tee -a "$out"
  done
  cmp -s "$tmp/A-$r/policy.safetensors" "$tmp/B-$r/policy.safetensors" \
    || { echo "repeat $r: B's policy differs from A's" >&2; exit 1; }
  rm -rf "$tmp/A-$r" "$tmp/B-$r"
done
echo "every B policy equals A's, byte for byte"
python3 - "$out" "$label" <<'PY'
import csv, statistics as st, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["label"] == sys.argv[2]]
by = {w: {r["repeat"]: r for r in rows if r["binary"] == w} for w in "AB"}
print("| quantity | A (median) | B (median) | B / A (median of per-repeat ratios) |")
print("|---|---|---|---|")
for key in ("rollout_seconds", "update_seconds", "in_loop_steps_per_second", "wall_seconds"):
    a = {k: float(v[key]) for k, v in by["A"].items()}
    b = {k: float(v[key]) for k, v in by["B"].items()}
    ratio = st.median(b[k] / a[k] for k in a if k in b)
    print(f"| {key} | {st.median(a.values()):.3f} | {st.median(b.values()):.3f} | {ratio:.3f} |")
PY

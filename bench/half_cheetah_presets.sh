#!/usr/bin/env bash
# What a HalfCheetah expert costs and gives under each PPO preset (issue 14): `train-expert` for
# STEPS steps on an expert robot of the small experiment's ball B and on its largest
# extrapolation target, one seed, two runs at a time; then a deterministic 10-episode
# evaluation. Prints CSV: variant,robot,steps,wall_s,steps_per_s,return_mean,return_std.
#
#   [SEED=1] [VARIANTS=tuned,default,...] bench/half_cheetah_presets.sh [STEPS] [OUT_DIR]
#   (STEPS default 1000000, OUT_DIR default a temporary folder)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-1000000}
seed=${SEED:-1}
only=${VARIANTS:-}
out=${2:-$(mktemp -d)}
bin=${IRGAIL_BIN:-$root/target/release/irgail}
[ -x "$bin" ] || { echo "$bin missing: cargo build --release -p irgail" >&2; exit 1; }
mkdir -p "$out"

# name|preset|--set lines (space-separated)
variants=(
  "tuned|half_cheetah|"
  "tuned_128x10|half_cheetah|net.hidden=[128,128] update_epochs=10"
  "default|default|"
)
# Expert 1 of the small experiment (B) and its largest extrapolation target.
robots=(
  "b|torso_length=1.7224697071205388,back_leg_length=1.4233975103702732,back_leg_gear=1.3758479695063799"
  "ext|torso_length=2.4700464428350886,back_leg_length=1.91966692918218,back_leg_gear=1.7458828852370365"
)

one() {
  IFS='|' read -r name preset sets rname config <<<"$1"
  local dir="$out/${name}_${rname}_seed_$seed" args=()
  for s in $sets; do args+=(--set "$s"); done
  local t0 t1 ev
  t0=$(date +%s.%N)
  "$bin" train-expert --robot half_cheetah --config "$config" --preset "$preset" "${args[@]}" \
    --steps "$steps" --seed "$seed" --out "$dir" --quiet >"$dir.log" 2>&1
  t1=$(date +%s.%N)
  ev=$("$bin" evaluate --policy "$dir" --episodes 10 --deterministic 2>/dev/null |
    sed -n 's/.*return \([-0-9.]*\) ± \([0-9.]*\).*/\1,\2/p')
  awk -v n="$name" -v r="$rname" -v s="$steps" -v a="$t0" -v b="$t1" -v e="$ev" \
    'BEGIN { printf "%s,%s,%d,%.1f,%.0f,%s\n", n, r, s, b - a, s / (b - a), e }'
}
export -f one
export out steps bin seed

echo "variant,robot,steps,wall_s,steps_per_s,return_mean,return_std"
for v in "${variants[@]}"; do
  [ -z "$only" ] || [[ ",$only," == *",${v%%|*},"* ]] || continue
  for r in "${robots[@]}"; do
    echo "$v|$r"
  done
done | xargs -P 2 -d '\n' -I{} bash -c 'one "$1"' _ {}

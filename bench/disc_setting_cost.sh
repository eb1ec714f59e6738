#!/usr/bin/env bash
# Wall time of short IR-GAIL runs at several discriminator settings (`--disc KEY=VALUE`),
# interleaved (so every setting sees the same load), on the README default's data and
# representation 1 (Swimmer (K), its interpolation target): 10 iterations, 40 960 steps each run.
#   bench/disc_setting_cost.sh BIN EXPERIMENT_DIR "K=V1 K=V2 ..." [REPEATS [FIXED_K=V ...]]
# e.g. bench/disc_setting_cost.sh target/release/irgail runs/experiment/default \
#        "reward_samples=1 reward_samples=8" 3 updates=40
# FIXED settings are given to every run. Prints CSV: setting,repeat,seconds.
set -euo pipefail
bin=$1; exp=$2; values=$3; reps=${4:-3}
fixed=()
for f in "${@:5}"; do fixed+=(--disc "$f"); done
cfg="head_length=1.1542093748906783,body_length=1.3679846362906103,tail_length=1.0884661704741618"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "setting,repeat,seconds"
for r in $(seq 1 "$reps"); do
  for v in $values; do
    s=$(date +%s.%N)
    "$bin" imitate --method irgail --robot swimmer --config "$cfg" --obs keypoint --data "$exp/data" \
      --repr "$exp/repr/full/seed_1" --steps 40960 --seed 1 --preset swimmer --disc "$v" "${fixed[@]}" \
      --eval-episodes 1 --quiet --out "$tmp/${v//=/_}_r$r" > /dev/null
    echo "$v,$r,$(echo "$(date +%s.%N) - $s" | bc)"
  done
done

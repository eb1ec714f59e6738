#!/usr/bin/env bash
# Wall time of short IR-GAIL runs with 10 and with 40 discriminator steps per iteration,
# interleaved (so both see the same load), on the README default's data and representation.
#   bench/disc_steps_cost.sh BIN EXPERIMENT_DIR [REPEATS]
set -euo pipefail
bin=$1; exp=$2; reps=${3:-3}
cfg="head_length=1.1542093748906783,body_length=1.3679846362906103,tail_length=1.0884661704741618"
tmp=$(mktemp -d)
echo "updates,repeat,seconds"
for r in $(seq 1 "$reps"); do
  for u in 10 40; do
    s=$(date +%s.%N)
    "$bin" imitate --method irgail --robot swimmer --config "$cfg" --obs keypoint --data "$exp/data" \
      --repr "$exp/repr/full/seed_1" --steps 40960 --seed 1 --preset swimmer --disc updates=$u \
      --eval-episodes 1 --quiet --out "$tmp/u${u}_r$r" > /dev/null
    echo "$u,$r,$(echo "$(date +%s.%N) - $s" | bc)"
  done
done
rm -rf "$tmp"

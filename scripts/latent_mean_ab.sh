#!/usr/bin/env bash
# IR-GAIL of one Table 1 column rerun with the discriminator on the posterior means
# (`--set imitate.latent=mean`) instead of samples: an `irgail experiment` in
# runs/latent_mean/<column> with the column's own setup plus that setting, IR-GAIL only, its
# experts, references, data and representations copied in (the setting changes none of them),
# so only the 18 imitation runs are new and the experiment scores them against the same
# references. Compare with `scripts/ab_summary.py runs/table/<column> runs/latent_mean/<column>`.
#
#   scripts/latent_mean_ab.sh COLUMN      e.g. half_cheetah_keypoint_small (a folder of runs/table)
#   IRGAIL_BIN (target/release/irgail), IRGAIL_JOBS (2)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
column=$1
src=runs/table/$column
out=runs/latent_mean/$column
mkdir -p "$out"
for d in experts references data repr; do
    [ -d "$out/$d" ] || cp -r "$src/$d" "$out/$d"
done
# the column's own command line: robot, observations, budget, seeds, targets and --set options
mapfile -t setup < <(python3 -c "
import json
d = json.load(open('$src/experiment.json'))
print(d['family']); print(d['obs']); print(d['budget']); print(d['seeds'])
for s in d['sets']: print(s)")
sets=()
for s in "${setup[@]:4}"; do sets+=(--set "$s"); done
"${IRGAIL_BIN:-target/release/irgail}" experiment --robot "${setup[0]}" --obs "${setup[1]}" \
    --budget "${setup[2]}" --seeds "${setup[3]}" "${sets[@]}" --set imitate.latent=mean \
    --variants irgail --jobs "${IRGAIL_JOBS:-2}" --quiet --out "$out"

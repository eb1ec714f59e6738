#!/usr/bin/env bash
# IR-GAIL of one Table 1 column rerun with the discriminator on the posterior means
# (`irgail imitate --latent mean`) instead of samples: the column's own data, representations
# (seed s for imitation seed s), targets and seeds; only the imitation stage reruns. Results go
# to runs/latent_mean/<column>/<mode>_<t>_s<s>_mean; score them against the column with
#   scripts/rescore_runs.py runs/table/<column> irgail_latent_mean 'runs/latent_mean/<column>/{mode}_{t}_s{s}_mean'
#
#   scripts/latent_mean_ab.sh COLUMN      e.g. half_cheetah_keypoint_small (a folder of runs/table)
#   IRGAIL_BIN (target/release/irgail); 2 runs at a time
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
column=$1
R=runs/table/$column
B=${IRGAIL_BIN:-target/release/irgail}
read -r family obs seeds < <(python3 -c "
import json; d = json.load(open('$R/experiment.json')); print(d['family'], d['obs'], d['seeds'])")
out_dir=runs/latent_mean/$column
mkdir -p "$out_dir"
one() {
    local t=$1 s=$2 out=$out_dir/${1}_s${2}_mean
    [ -f "$out/result.json" ] && return
    # the target's configuration (`name=value,...`), as the column's own run records it
    local C
    C=$(python3 -c "import json; print(json.load(open('$R/runs/$t/irgail/seed_1/result.json'))['robot'])")
    "$B" imitate --method irgail --robot "$family" --config "$C" --obs "$obs" --data "$R/data" \
        --repr "$R/repr/full/seed_$s" --steps "$(python3 -c "import json; print(json.load(open('$R/experiment.json'))['plan']['imitation_steps'])")" \
        --preset "$(python3 -c "import json; print(json.load(open('$R/experiment.json'))['plan']['preset'])")" \
        --seed "$s" --out "$out" --disc reward=gail --latent mean --eval-episodes 10 --quiet >"$out.log" 2>&1
}
for dir in "$R"/runs/*/; do
    t=$(basename "$dir")
    for s in $(seq 1 "$seeds"); do
        one "$t" "$s" &
        [ "$(jobs -r | wc -l)" -ge 2 ] && wait -n
    done
done
wait

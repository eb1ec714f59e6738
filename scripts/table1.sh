#!/usr/bin/env bash
# Table 1's columns at one budget, one after another, each `irgail experiment` with all five
# methods, 3 seeds and --jobs 2, in runs/table/<robot>_<obs>_<budget>[_<tag>]. Resumable: run
# it again after any interruption and every finished job is kept. Commit a finished column with
# `scripts/keep_results.py runs/table/X docs/results/X`.
#
#   scripts/table1.sh [COLUMN ...]     COLUMN: robot:obs[:--set k=v ...] (default: all eight)
#   IRGAIL_BIN (target/release/irgail), IRGAIL_BUDGET (small), IRGAIL_JOBS (2), IRGAIL_TAG
#   In the background at low priority: setsid nohup bash -c 'echo 19 > /proc/self/autogroup;
#   exec scripts/table1.sh ...' (setsid starts a new autogroup, so its niceness is set inside).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=${IRGAIL_BIN:-target/release/irgail}
budget=${IRGAIL_BUDGET:-small}
columns=("$@")
[ ${#columns[@]} -gt 0 ] || columns=(inverted_pendulum:keypoint inverted_pendulum:angle
    inverted_double_pendulum:angle swimmer:angle hopper:angle walker2d:angle
    half_cheetah:keypoint half_cheetah:angle)
mkdir -p runs/table runs/logs
for column in "${columns[@]}"; do
    IFS=: read -r robot obs extra <<<"$column"
    out=runs/table/${robot}_${obs}_${budget}${IRGAIL_TAG:+_$IRGAIL_TAG}
    echo "$(date -u +%FT%TZ) start $out $extra" | tee -a runs/table/columns.times >&2
    rc=0
    # shellcheck disable=SC2086 # $extra is a list of --set options
    "$bin" experiment --robot "$robot" --obs "$obs" --budget "$budget" --seeds 3 \
        --jobs "${IRGAIL_JOBS:-2}" --quiet --out "$out" $extra \
        >>"runs/logs/table_${out#runs/table/}.log" 2>&1 || rc=$?
    echo "$(date -u +%FT%TZ) end $out rc=$rc" | tee -a runs/table/columns.times >&2
done

#!/usr/bin/env bash
# The exact A/B of settings that change the representation (or anything after it) on a
# finished experiment SRC, in DEST: the same experts, reference experts, data and
# reference.json (copied), GAIL's and TPIL's runs (copied: they read no representation), then
# the representations and IR-GAIL's runs trained anew with SRC's own arguments plus the
# settings, so that `scripts/paired_arms.py SRC:DEST` pairs every IR-GAIL run.
#
#   scripts/setting_ab.sh SRC DEST SETTING [SETTING...] -- EXPERIMENT_ARGS...   (IRGAIL_BIN, JOBS: 2)
#   e.g. scripts/setting_ab.sh runs/heldout/idp_d12 runs/ab/idp_d12_r5 repr.lambda_recon=5 -- \
#          --robot inverted_double_pendulum --obs angle --budget small --seeds 3 \
#          --variants gail,tpil,irgail --target-draw 12
#
# EXPERIMENT_ARGS are SRC's own `irgail experiment` arguments without --out and --jobs.
set -euo pipefail
src=$1 dest=$2
shift 2
sets=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do sets+=(--set "$1"); shift; done
[ "${1:-}" = "--" ] && shift
. "$(dirname "$0")/ab_inputs.sh"
ab_copy_inputs "$src" "$dest"
ab_copy_baselines "$src" "$dest"
"$bin" experiment "$@" "${sets[@]}" --out "$dest" --jobs "$jobs" --quiet

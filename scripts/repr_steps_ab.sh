#!/usr/bin/env bash
# The exact A/B of more representation steps on a finished experiment SRC, in DEST: the same
# experts, reference experts, data and reference.json (copied), GAIL's and TPIL's runs (copied:
# they read no representation), and each representation's pre-pruning checkpoint (copied, its
# data path DEST's and its step count STEPS), so that its job resumes training where SRC's
# stopped. The trainer has no step schedule, so the resumed run is the STEPS-step run. Then
# every IR-GAIL run is retrained, and the results.
#
#   scripts/repr_steps_ab.sh SRC DEST STEPS -- EXPERIMENT_ARGS...   (IRGAIL_BIN, JOBS: 2)
#
# EXPERIMENT_ARGS are SRC's own `irgail experiment` arguments without --out and --jobs.
set -euo pipefail
src=$1 dest=$2 steps=$3
shift 3
[ "${1:-}" = "--" ] && shift
. "$(dirname "$0")/ab_inputs.sh"
ab_copy_inputs "$src" "$dest"
for seed_dir in "$src"/repr/full/seed_*; do
  s=$(basename "$seed_dir")
  to="$dest/repr/full/$s"
  if [ ! -e "$to/checkpoint.json" ]; then
    mkdir -p "$to"
    cp "$seed_dir"/checkpoint.safetensors "$seed_dir"/losses.csv "$to/"
    ab_checkpoint "$seed_dir/checkpoint.json" "$to/checkpoint.json" "$dest/data/repr.safetensors" "$steps"
  fi
done
ab_copy_baselines "$src" "$dest"
"$bin" experiment "$@" --set "repr.steps=$steps" --out "$dest" --jobs "$jobs" --quiet

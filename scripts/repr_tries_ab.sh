#!/usr/bin/env bash
# The exact A/B of `--set repr.tries=K` on a finished one-try experiment SRC, in DEST: the same
# experts, reference experts, data and reference.json (copied), GAIL's and TPIL's runs (copied:
# they read no representation), and each old representation as try 0 (it is the single-seed
# one). Then the representation jobs train tries 1..K-1 and choose; an IR-GAIL run whose seed
# kept try 0 is copied too (same inputs, and the pipeline is bit-exact on one instruction set),
# and the others are retrained; then the results.
#
#   scripts/repr_tries_ab.sh SRC DEST K -- EXPERIMENT_ARGS...   (IRGAIL_BIN, JOBS: 2)
#
# EXPERIMENT_ARGS are SRC's own `irgail experiment` arguments without --out and --jobs.
set -euo pipefail
src=$1 dest=$2 k=$3
shift 3
[ "${1:-}" = "--" ] && shift
. "$(dirname "$0")/ab_inputs.sh"
ab_copy_inputs "$src" "$dest"
for seed_dir in "$src"/repr/full/seed_*; do
  s=$(basename "$seed_dir")
  if [ ! -e "$dest/repr/full/$s/try_0/invariance.json" ]; then
    mkdir -p "$dest/repr/full/$s/try_0"
    cp "$seed_dir"/* "$dest/repr/full/$s/try_0/"
    ab_checkpoint "$seed_dir/checkpoint.json" "$dest/repr/full/$s/try_0/checkpoint.json" "$dest/data/repr.safetensors"
  fi
done
ab_copy_baselines "$src" "$dest"
"$bin" experiment "$@" --set "repr.tries=$k" --out "$dest" --plan > /dev/null
ids=$(python3 -c "import json,sys; print(' '.join(j['id'] for j in json.load(open(sys.argv[1]))['jobs'] if j['id'].startswith('repr_')))" "$dest/plan.json")
printf '%s\n' $ids | xargs -P "$jobs" -I{} sh -c "\"$bin\" experiment --out \"$dest\" --job {} --quiet && echo \"\$(date +%T) done {}\""
for seed_dir in "$dest"/repr/full/seed_*; do
  s=$(basename "$seed_dir")
  chosen=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['chosen'])" "$seed_dir/tries.json")
  echo "$s: chose try $chosen"
  if [ "$chosen" = 0 ]; then
    for cell in "$src"/runs/*; do
      c=$(basename "$cell")
      [ -e "$dest/runs/$c/irgail/$s" ] || { mkdir -p "$dest/runs/$c/irgail"; cp -r "$cell/irgail/$s" "$dest/runs/$c/irgail/$s"; }
    done
  fi
done
"$bin" experiment "$@" --set "repr.tries=$k" --out "$dest" --jobs "$jobs" --quiet

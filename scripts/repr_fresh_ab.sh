#!/usr/bin/env bash
# The exact A/B of other representation settings on a finished experiment SRC, in DEST: the same
# experts, reference experts, data and reference.json (copied) and GAIL's and TPIL's runs
# (copied: they read no representation); every representation is trained anew with
# EXPERIMENT_ARGS' settings (nothing of SRC's is resumed), then every IR-GAIL run, then the
# results.
#
#   scripts/repr_fresh_ab.sh SRC DEST -- EXPERIMENT_ARGS...   (IRGAIL_BIN, JOBS: 2)
#
# EXPERIMENT_ARGS are SRC's own `irgail experiment` arguments without --out and --jobs, plus
# the `--set repr.…` settings under test.
set -euo pipefail
src=$1 dest=$2
shift 2
[ "${1:-}" = "--" ] && shift
. "$(dirname "$0")/ab_inputs.sh"
ab_copy_inputs "$src" "$dest"
ab_copy_baselines "$src" "$dest"
"$bin" experiment "$@" --out "$dest" --jobs "$jobs" --quiet

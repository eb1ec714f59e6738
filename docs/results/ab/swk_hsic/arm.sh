#!/usr/bin/env bash
# One arm of the HSIC screen (representation only, no imitation), from the repository root, on the
# README default's data (run `irgail` without arguments first):
#   docs/results/ab/swk_hsic/arm.sh NAME SEED [--set hsic=λ] [--set hsic_kernel=joint|coordinates]
# The settings below are the default protocol's for Swimmer (K) at the small budget.
set -euo pipefail
name=$1; seed=$2; shift 2
mkdir -p runs/screen
"${IRGAIL_BIN:-target/release/irgail}" train-repr --data runs/experiment/default/data --out "runs/screen/$name" --seed "$seed" \
  --set steps=5000 --set z_state=17 --set z_action=8 --set c_scaling=batch --set mine_rows=random "$@"

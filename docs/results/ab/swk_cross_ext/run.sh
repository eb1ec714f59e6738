#!/usr/bin/env bash
# IR-GAIL on the README default's extrapolation target with representation R and imitation seed S.
# Usage (from anywhere): docs/results/ab/swk_cross_ext/run.sh R S; needs runs/ab/swk_seeds12 (README default, 12 seeds).
cd "$(dirname "${BASH_SOURCE[0]}")/../../../.."
R=$1; S=$2
"${IRGAIL_BIN:-target/release/irgail}" imitate --method irgail --robot swimmer \
  --config head_length=1.9775348321263164,body_length=1.91966692918218,tail_length=1.7458828852370365 \
  --obs keypoint --data runs/ab/swk_seeds12/data --repr runs/ab/swk_seeds12/repr/full/seed_$R \
  --steps 500000 --seed $S --preset swimmer --disc reward=gail --disc updates=40 --eval-episodes 10 --quiet \
  --out runs/ab/swk_cross_ext/repr_${R}_seed_$S

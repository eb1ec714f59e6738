#!/usr/bin/env bash
# IR-GAIL on HalfCheetah (A) with the discriminator on the posterior means (--latent mean) instead
# of samples: the column's own data, representations (seed s for imitation seed s), targets, seeds.
cd "$(dirname "${BASH_SOURCE[0]}")/../../../.."  # the repository root; runs go to runs/hca_mean
R=runs/table/half_cheetah_angle_small  # the column's folder (docs/results/ holds its compact copy only)
mkdir -p runs/hca_mean
B=${IRGAIL_BIN:-target/release/irgail}
one() {
  local t=$1 s=$2 lat=$3 out=runs/hca_mean/${1}_s${2}_$3
  [ -f $out/result.json ] && return
  local C=$(python3 -c "
import json;d=json.load(open('$R/runs/$t/irgail/seed_1/checkpoint.json'));v=d['run']['robot']['values'];print(f'torso_length={v[0]!r},back_leg_length={v[1]!r},back_leg_gear={v[2]!r}')")
  $B imitate --method irgail --robot half_cheetah --config "$C" --obs angle --data $R/data \
    --repr $R/repr/full/seed_$s --steps 500000 --seed $s --out $out --disc reward=gail --latent $lat \
    --eval-episodes 10 --quiet > $out.log 2>&1
}
for t in int_0 int_1 int_2 ext_0 ext_1 ext_2; do for s in 1 2 3; do
  one $t $s mean &
  [ $(jobs -r | wc -l) -ge 2 ] && wait -n
done; done; wait

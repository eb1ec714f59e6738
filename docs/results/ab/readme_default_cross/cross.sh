#!/usr/bin/env bash
# Which seed decides IR-GAIL's interpolation outcome on the README default: the representation's
# or the imitation's? Repr seeds 1..3 x imitation seeds 1 (check), 11, 12.
cd "$(dirname "${BASH_SOURCE[0]}")/../../../.."  # the repository root
D=runs/experiment/default
mkdir -p runs/cross
C='head_length=1.1542093748906783,body_length=1.3679846362906103,tail_length=1.0884661704741618'
for s in 1 11 12; do for r in 1 2 3; do
  out=runs/cross/r${r}_s${s}
  [ -f $out/result.json ] && continue
  "${IRGAIL_BIN:-target/release/irgail}" imitate --method irgail --robot swimmer --config "$C" --obs keypoint \
    --data $D/data --repr $D/repr/full/seed_$r --steps 500000 --seed $s --out $out \
    --preset swimmer --disc reward=gail --eval-episodes 10 --quiet > $out.log 2>&1
  python3 -c "import json;r=json.load(open('$out/result.json'));print('repr $r seed $s', round(r['return_mean'],1))" >> runs/cross/summary.txt
done; done

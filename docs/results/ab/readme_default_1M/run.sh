#!/usr/bin/env bash
# The README default at twice the imitation steps. Copy runs/experiment/default/{experts,references,data,repr}
# into runs/ab/readme_1M first (the imitation budget changes none of them); run from the repository root.
T='int:head_length=1.1542093748906783,body_length=1.3679846362906103,tail_length=1.0884661704741618;ext:head_length=1.9775348321263164,body_length=1.91966692918218,tail_length=1.7458828852370365'
"${IRGAIL_BIN:-target/release/irgail}" experiment --robot swimmer --obs keypoint --budget small --seeds 3 \
  --variants gail,tpil,irgail --targets "$T" --set plan.imitation_steps=1000000 --jobs 2 --quiet --out runs/ab/readme_1M

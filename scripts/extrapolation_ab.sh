#!/usr/bin/env bash
# The extrapolation A/B of docs/results.md: each named arm is one `irgail experiment` at the
# `small` budget (3 seeds x 3 interpolation + 3 extrapolation targets), on one core
# (env_threads=1), in runs/ab/<family>_<arm>. Every arm starts from the paper's protocol and
# reuses the experts and the per-target reference experts of runs/ab/<family>_paper (copied in:
# same robots, same seeds, so the same policies), which must have run first.
#
#   scripts/extrapolation_ab.sh FAMILY ARM [ARM ...]
#   FAMILY: idp | hop   ARM: paper space region minerows mean meanmean logit ours ours2 ours_all ours_mm targets ours2_logit ours2_mean targets_mean targets_dyn1 targets_latmean
# Arms that change only the imitation stage (logit: paper's data and representations;
# ours2_logit: ours2's; targets_latmean: targets') reuse that arm's data and representations too (copied in); arms that
# change only the representation (ours2_mean, targets_mean, targets_dyn1) reuse that arm's data
# (copied in).
# IRGAIL_JOBS=N runs N jobs of an arm at once (--jobs N; results are the same).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=${IRGAIL_BIN:-target/release/irgail}
family=$1
shift
case $family in
idp) robot=inverted_double_pendulum ;;
hop) robot=hopper ;;
*) echo "unknown family $family (idp or hop)" >&2 && exit 2 ;;
esac
for arm in "$@"; do
    out=runs/ab/${family}_$arm
    variants=(--variants irgail)
    same=
    same_data=
    case $arm in
    paper) sets=() variants=(--variants gail,tpil,irgail) ;;
    space) sets=(--set repr.c_scaling=space) ;;
    region) sets=(--set data.random_region=ball_and_space) ;;
    minerows) sets=(--set repr.mine_rows=random) ;;
    mean) sets=(--set repr.mine_input=mean) ;;
    meanmean) sets=(--set repr.mine_input=mean --set imitate.latent=mean) ;;
    logit) sets=(--set disc.reward=logit) same=paper ;;
    ours2_logit) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set disc.reward=logit) same=ours2 ;;
    ours) sets=(--set repr.c_scaling=space --set data.random_region=ball_and_space --set repr.mine_rows=random) ;;
    ours_all) sets=(--set repr.c_scaling=space --set data.random_region=ball_and_space --set repr.mine_rows=random) variants=() ;;
    ours2_mean) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set repr.mine_input=mean) same_data=ours2 ;;
    targets_mean) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set data.target_rollouts=true --set repr.mine_input=mean) same_data=targets ;;
    targets_dyn1) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set data.target_rollouts=true --set repr.lambda_dyn=1) same_data=targets ;;
    ours2) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random) ;;
    targets) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set data.target_rollouts=true) ;;
    targets_latmean) sets=(--set data.random_region=ball_and_space --set repr.mine_rows=random --set data.target_rollouts=true --set imitate.latent=mean) same=targets ;;
    ours_mm) sets=(--set repr.c_scaling=space --set data.random_region=ball_and_space --set repr.mine_rows=random --set repr.mine_input=mean --set imitate.latent=mean) ;;
    *) echo "unknown arm $arm" >&2 && exit 2 ;;
    esac
    mkdir -p "$out"
    if [ "$arm" != paper ]; then
        for d in experts references; do
            [ -d "$out/$d" ] || cp -r "runs/ab/${family}_paper/$d" "$out/$d"
        done
    fi
    if [ -n "$same" ]; then
        for d in data repr; do
            [ -d "$out/$d" ] || cp -r "runs/ab/${family}_$same/$d" "$out/$d"
        done
    fi
    if [ -n "$same_data" ] && [ ! -d "$out/data" ]; then
        cp -r "runs/ab/${family}_$same_data/data" "$out/data"
    fi
    echo "$(date -u +%FT%TZ) start $out" >&2
    "$bin" experiment --robot "$robot" --obs angle --budget small --protocol paper \
        "${sets[@]}" "${variants[@]}" --set env_threads=1 --jobs "${IRGAIL_JOBS:-1}" --out "$out" --quiet
    echo "$(date -u +%FT%TZ) done $out" >&2
done

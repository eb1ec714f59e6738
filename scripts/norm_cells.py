#!/usr/bin/env python3
"""Normalised cells for run folders without results.json (live or compact), scored with a given
reference.json: per mode and normalisation (per target: the target's own expert; pooled: the
experts' demonstrations), mean ± std (population, as `irgail table`) over seeds × targets, and
each target's mean over seeds.

    scripts/norm_cells.py docs/results/ab/idp_d0_h200/reference.json \\
        gail=docs/results/ab/idp_d0_avx512:gail irgailB=docs/results/ab/idp_d0_prune02_avx512:irgail
"""
import json
import statistics
import sys
from pathlib import Path

from matched_returns import runs

MODES = {"int": "interpolation", "ext": "extrapolation"}


def score(ref, mode, t, r, per_target):
    """(R − R_random) / (R_ref − R_random), as `Reference::normalize[_target]`."""
    rnd = ref[f"random_{MODES[mode]}"][t]
    top = ref[f"target_expert_{MODES[mode]}"][t] if per_target else ref["expert_return"]
    return (r - rnd) / (top - rnd)


def main(argv):
    if len(argv) < 2 or any("=" not in a or ":" not in a for a in argv[1:]):
        sys.exit(__doc__)
    ref = json.loads(Path(argv[0]).read_text())
    arms = []
    for a in argv[1:]:
        label, rest = a.split("=", 1)
        folder, variant = rest.rsplit(":", 1)
        returns = {}
        for (mode, t, v, _), run in runs(Path(folder)).items():
            if v == variant:
                r = json.loads((run / "result.json").read_text())["return_mean"]
                returns.setdefault((mode, t), []).append(r)
        if not returns:
            sys.exit(f"{folder}: no runs of {variant}")
        arms.append((label, returns))
    for mode in MODES:
        for per_target in (True, False):
            print(f"{mode} {'per-target' if per_target else 'pooled'}:")
            for label, returns in arms:
                by_t = {t: [score(ref, mode, t, r, per_target) for r in rs]
                        for (m, t), rs in sorted(returns.items()) if m == mode}
                xs = [x for v in by_t.values() for x in v]
                per = " ".join(f"{statistics.fmean(v):.2f}" for v in by_t.values())
                print(f"   {label:10s} {statistics.fmean(xs):.3f} ± {statistics.pstdev(xs):.2f} (n={len(xs)})   targets: {per}")


if __name__ == "__main__":
    main(sys.argv[1:])

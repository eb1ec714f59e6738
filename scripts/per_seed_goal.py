#!/usr/bin/env python3
"""Issue 12's per-seed goal, "IR-GAIL at least as good as both baselines on every seed", read
cell by cell from an experiment folder (runs/<mode>_<t>/<variant>/seed_<s>/result.json) or its
compact copy (curves/...), e.g.

    scripts/per_seed_goal.py docs/results/readme_default_swimmer_avx512

For every (mode, target, seed) that IR-GAIL and both baselines have finished it prints each
method's evaluation return as mean ± standard error over its evaluation episodes (sample std /
sqrt(episodes)), IR-GAIL's margin over the better baseline, and two verdicts:

- `strict`: IR-GAIL's mean return ≥ the better baseline's (the goal as written);
- `within 2 se`: IR-GAIL is not below the better baseline by more than twice the standard error
  of the difference of the two means (sqrt(se_a² + se_b²)), i.e. the evaluation episodes cannot
  tell the two policies apart at that level. This is a reading aid, not the goal: it measures the
  evaluation's noise only, not the spread over training seeds.
"""
import argparse
import json
import math
import statistics as st
from pathlib import Path

from matched_returns import runs

BASELINES = ("gail", "tpil")


def cells(folder: Path):
    """{(mode, target, seed): {variant: [episode returns]}} of the finished runs."""
    out = {}
    for (mode, t, variant, seed), run in runs(folder).items():
        returns = json.load(open(run / "result.json"))["returns"]
        out.setdefault((mode, t, seed), {})[variant] = returns
    return out


def mean_se(xs):
    se = st.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else 0.0
    return st.mean(xs), se


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", type=Path)
    args = ap.parse_args()
    rows, strict, loose = [], 0, 0
    for (mode, t, seed), runs in sorted(cells(args.folder).items()):
        if "irgail" not in runs or any(b not in runs for b in BASELINES):
            continue
        ours = mean_se(runs["irgail"])
        best = max(BASELINES, key=lambda b: st.mean(runs[b]))
        theirs = mean_se(runs[best])
        margin = ours[0] - theirs[0]
        se_diff = math.hypot(ours[1], theirs[1])
        ok_strict = margin >= 0
        ok_loose = margin >= -2 * se_diff
        strict += ok_strict
        loose += ok_loose
        shown = "  ".join(f"{b} {mean_se(runs[b])[0]:7.1f} ± {mean_se(runs[b])[1]:4.1f}" for b in BASELINES)
        rows.append(
            f"{mode}_{t} seed {seed}:  irgail {ours[0]:7.1f} ± {ours[1]:4.1f}  {shown}  "
            f"margin {margin:+7.1f} (se {se_diff:.1f}, {best})  "
            f"strict {'yes' if ok_strict else 'no'}  within 2 se {'yes' if ok_loose else 'no'}"
        )
    if not rows:
        raise SystemExit(f"{args.folder}: no (mode, target, seed) cell with irgail, gail and tpil finished")
    print("\n".join(rows))
    print(f"strict: {strict} of {len(rows)} seed-cells; within 2 se of the evaluation: {loose} of {len(rows)}")


if __name__ == "__main__":
    main()

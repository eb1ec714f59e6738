#!/usr/bin/env python3
"""An A/B of one method's evaluation returns on the same targets and seeds: per mode, A's and
B's mean over runs, the difference B − A, its standard error unpaired (√(se_A² + se_B²)) and
paired (over the runs matched by draw, target and seed), and how many matched runs B raises,
lowers or leaves equal. The statistic of docs/results.md's non-inferiority rules.

    scripts/ab_returns.py VARIANT A_DIR [A_DIR ...] -- B_DIR [B_DIR ...]
    # e.g. irgail docs/results/ab/idp_d8_avx512 docs/results/ab/idp_d9_avx512 \\
    #        -- docs/results/ab/idp_d8_prune02_avx512 docs/results/ab/idp_d9_prune02_avx512

The i-th A folder is matched with the i-th B folder (the same targets); a run is matched by
its target and seed.
"""
import json
import statistics
import sys
from pathlib import Path

import matched_returns


def runs(d, variant):
    """{(mode_target, seed): return_mean} of `variant`'s runs in folder or compact copy `d`."""
    out = {
        (f"{mode}_{t}", f"seed_{s}"): json.loads((run / "result.json").read_text())["return_mean"]
        for (mode, t, v, s), run in matched_returns.runs(Path(d)).items()
        if v == variant
    }
    if not out:
        sys.exit(f"{d}: no runs of {variant}")
    return out


def se(x):
    return statistics.stdev(x) / len(x) ** 0.5 if len(x) > 1 else float("nan")


def main(argv):
    if len(argv) < 4 or "--" not in argv:
        sys.exit(__doc__)
    variant, rest = argv[0], argv[1:]
    cut = rest.index("--")
    a_dirs, b_dirs = rest[:cut], rest[cut + 1 :]
    if len(a_dirs) != len(b_dirs):
        sys.exit(f"{len(a_dirs)} A folders against {len(b_dirs)} B folders: they are matched in order")
    print(f"{variant}: B − A over {len(a_dirs)} pair(s) of folders")
    print("| mode | A mean ± se | B mean ± se | B − A | se unpaired | se paired | B higher / lower / equal | runs |")
    print("|---|---|---|---|---|---|---|---|")
    for mode in ("int", "ext"):
        a, b = [], []
        for da, db in zip(a_dirs, b_dirs):
            ra, rb = runs(da, variant), runs(db, variant)
            keys = sorted(k for k in ra if k[0].startswith(mode))
            missing = [k for k in keys if k not in rb]
            if missing or len(keys) != sum(k[0].startswith(mode) for k in rb):
                sys.exit(f"{da} and {db} do not hold the same {mode} runs of {variant}")
            a += [ra[k] for k in keys]
            b += [rb[k] for k in keys]
        d = [y - x for x, y in zip(a, b)]
        higher = sum(v > 0 for v in d)
        lower = sum(v < 0 for v in d)
        print(
            f"| {mode}. | {statistics.fmean(a):.0f} ± {se(a):.0f} | {statistics.fmean(b):.0f} ± {se(b):.0f} "
            f"| {statistics.fmean(d):+.0f} | {(se(a) ** 2 + se(b) ** 2) ** 0.5:.0f} | {se(d):.0f} "
            f"| {higher} / {lower} / {len(d) - higher - lower} | {len(d)} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])

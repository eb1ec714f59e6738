#!/usr/bin/env python3
"""Mean evaluation return per mode and variant, per folder and over all given folders (mean ±
standard error over runs): the statistic of docs/results.md's pre-registered IDPend rules.
Reads every run's `result.json` (its `return_mean`), so it works on experiment folders while
they are being extended (when results.json is absent) and on their compact copies.

    scripts/mean_returns.py DIR [DIR ...]   # e.g. docs/results/ab/idp_d8_h200 docs/results/ab/idp_d9_h200
"""
import statistics
import sys
from collections import defaultdict
from pathlib import Path

from falls import run_results


def load(d):
    cells = defaultdict(list)
    for mode, variant, result in run_results(d):
        cells[(mode, variant)].append(result["return_mean"])
    return cells


def mean_se(x):
    if len(x) < 2:
        return f"{x[0]:.0f}"
    return f"{statistics.fmean(x):.0f} ± {statistics.stdev(x) / len(x) ** 0.5:.0f}"


def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    exps = [load(d) for d in dirs]
    keys = sorted(set().union(*exps), key=lambda k: (k[0] != "int.", k[1]))
    head = ["mode", "variant"] + [Path(d).name for d in dirs] + ["all (mean ± se)", "runs"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for k in keys:
        row = list(k)
        every = []
        for e in exps:
            x = e.get(k, [])
            every += x
            row.append(f"{statistics.fmean(x):.0f} ({len(x)})" if x else "–")
        row += [mean_se(every), str(len(every))]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])

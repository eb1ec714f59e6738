#!/usr/bin/env python3
"""Pool the runs of several experiments of one column (e.g. the table's targets and a held-out
`--target-draw`): per mode and variant, the mean of each experiment and the mean ± standard
error over all their runs, normalised per target and pooled (the paper's), and the same over
both modes together (rows "both"), and the pooled score's mean ± std over all runs (the
convention of docs/table1.md's rows). Each run's score is
the one its own experiment's references give, so experiments with other targets pool fairly.

    scripts/pool_draws.py [--digits N] DIR [DIR ...]   # N decimals (default 2); e.g. docs/results/ab/idp_default_column docs/results/heldout/idp
"""
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

MODES = ["interpolation", "extrapolation", "both"]
LABELS = {"interpolation": "int.", "extrapolation": "ext.", "both": "both"}


def load(d):
    runs = json.loads((Path(d) / "results.json").read_text())["runs"]
    cells = defaultdict(lambda: ([], []))
    for r in runs:
        target, pooled = cells[(r["mode"], r["variant"])]
        target.append(r["normalized_target"])
        pooled.append(r["normalized"])
    # Both modes together per variant (the statistic of docs/results.md's draw-2 rule).
    for (mode, variant), (t, q) in list(cells.items()):
        both_t, both_p = cells[("both", variant)]
        both_t += t
        both_p += q
    return cells


def scored(x):
    """The runs with a score (experiments from before the per-target reference have none)."""
    return [v for v in x if v is not None]


DIGITS = 2


def mean(x):
    x = scored(x)
    return f"{statistics.fmean(x):.{DIGITS}f}" if x else "–"


def mean_se(x):
    x = scored(x)
    if len(x) < 2:
        return f"{x[0]:.{DIGITS}f}" if x else "–"
    se = statistics.stdev(x) / len(x) ** 0.5
    return f"{statistics.fmean(x):.{DIGITS}f} ± {se:.{DIGITS}f}"


def mean_std(x):
    """Mean ± population std over runs: the convention of `irgail table` and docs/table1.md."""
    x = scored(x)
    if not x:
        return "–"
    return f"{statistics.fmean(x):.{DIGITS}f} ± {statistics.pstdev(x):.{DIGITS}f}"


def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    exps = [load(d) for d in dirs]
    keys = sorted(set().union(*exps), key=lambda k: (MODES.index(k[0]), k[1]))
    names = [Path(d).name for d in dirs]
    head = ["mode", "variant"] + [f"{n} (target / pooled)" for n in names]
    head += ["all: per target (mean ± se)", "all: pooled (mean ± se)"]
    head += ["all: pooled (mean ± std, table1.md's)", "runs"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for k in keys:
        row = [LABELS[k[0]], k[1]]
        every_t, every_p = [], []
        for e in exps:
            if k not in e:
                row.append("–")
                continue
            t, p = e[k]
            every_t += t
            every_p += p
            row.append(f"{mean(t)} / {mean(p)} ({len(t)})")
        row += [mean_se(every_t), mean_se(every_p), mean_std(every_p), str(len(every_p))]
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--digits"]:
        if len(args) < 2 or not args[1].isdigit():
            sys.exit("--digits needs a whole number of decimals, e.g. --digits 3")
        DIGITS = int(args[1])
        args = args[2:]
    main(args)

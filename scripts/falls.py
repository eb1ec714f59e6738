#!/usr/bin/env python3
"""How the evaluation episodes of an IDPend experiment end, per mode and variant, pooled over
the given folders (experiment folders or their compact copies): the share of episodes that fall
early (return below EARLY, about the first 100 balanced steps), later (EARLY to FULL) or last
(above FULL, the 1000-step episodes). Reads every run's `result.json` (its `returns`).

    scripts/falls.py DIR [DIR ...]   # e.g. docs/results/ab/idp_d0_h500 docs/results/ab/idp_d1_h500
"""
import json
import sys
from collections import defaultdict
from pathlib import Path

from matched_returns import runs

EARLY = 935.0
FULL = 9000.0


def run_results(d):
    """(mode, variant, result.json) of every run of experiment folder or compact copy `d`."""
    found = runs(Path(d))
    if not found:
        sys.exit(f"{d}: no runs/*/*/seed_*/result.json or curves/*/*/seed_*/result.json")
    for (mode, _t, variant, _seed), run in sorted(found.items()):
        yield ("int." if mode == "int" else "ext."), variant, json.loads(
            (run / "result.json").read_text()
        )


def main(dirs):
    if not dirs:
        sys.exit(__doc__)
    counts = defaultdict(lambda: [0, 0, 0])
    for d in dirs:
        for mode, variant, result in run_results(d):
            c = counts[(mode, variant)]
            for r in result["returns"]:
                c[0 if r < EARLY else 1 if r <= FULL else 2] += 1
    print("| mode | variant | early | later | last | episodes |")
    print("|---|---|---|---|---|---|")
    for (mode, variant), c in sorted(counts.items(), key=lambda kv: (kv[0][0] != "int.", kv[0][1])):
        n = sum(c)
        print(f"| {mode} | {variant} | {100 * c[0] / n:.1f} % | {100 * c[1] / n:.1f} % "
              f"| {100 * c[2] / n:.1f} % | {n} |")


if __name__ == "__main__":
    main(sys.argv[1:])

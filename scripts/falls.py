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

EARLY = 935.0
FULL = 9000.0


def run_results(d):
    """(mode, variant, result.json) of every run of experiment folder or compact copy `d`."""
    # experiment folders keep runs under runs/, compact copies under curves/
    files = sorted(Path(d).glob("runs/*/*/seed_*/result.json")) + sorted(
        Path(d).glob("curves/*/*/seed_*/result.json")
    )
    if not files:
        sys.exit(f"{d}: no runs/*/*/seed_*/result.json or curves/*/*/seed_*/result.json")
    for f in files:
        target, variant = f.parts[-4], f.parts[-3]
        mode = "int." if target.startswith("int") else "ext."
        yield mode, variant, json.loads(f.read_text())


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

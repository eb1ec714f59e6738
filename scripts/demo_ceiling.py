#!/usr/bin/env python3
"""How much of a per-target score the demonstrations allow: for each target of an experiment,
its reference expert's return, the "ceiling" (the per-target score of a learner that returns
exactly the experts' pooled demonstration return R_demo on that robot,
(R_demo - R_random) / (R_target_expert - R_random)), and each variant's mean return and
per-target score there. A ceiling below the goal means the goal asks the learner to do better
on the target than the demonstrators did on their own robots; one far above it means the
target's own expert is weak.

    scripts/demo_ceiling.py DIR [DIR ...]   # experiment folders or their compact copies
"""
import json
import statistics
import sys
from pathlib import Path

MODES = ["interpolation", "extrapolation"]
ORDER = ["gail", "tpil", "irgail"]


def report(d):
    res = json.loads((Path(d) / "results.json").read_text())
    ref = res["reference"]
    r_demo = ref["expert_return"]
    present = {r["variant"] for r in res["runs"]}
    variants = [v for v in ORDER if v in present] + sorted(present - set(ORDER))
    print(f"## {d}: pooled demonstrations R_demo {r_demo:.0f}")
    print()
    head = " | ".join(f"{v} return (per target)" for v in variants)
    print(f"| mode | target | reference | ceiling | {head} |")
    print("|---|---|---|---|" + "---|" * len(variants))
    for mode in MODES:
        experts = ref[f"target_expert_{mode}"]
        randoms = ref[f"random_{mode}"]
        ceilings = []
        for t, (e, a) in enumerate(zip(experts, randoms)):
            ceiling = (r_demo - a) / (e - a)
            ceilings.append(ceiling)
            cells = []
            for v in variants:
                runs = [r for r in res["runs"] if r["mode"] == mode and r["target"] == t and r["variant"] == v]
                ret = statistics.mean(r["return_mean"] for r in runs)
                score = statistics.mean(r["normalized_target"] for r in runs)
                cells.append(f"{ret:.0f} ({score:.2f})")
            print(f"| {mode[:3]}. | {t} | {e:.0f} | {ceiling:.2f} | " + " | ".join(cells) + " |")
        means = []
        for v in variants:
            runs = [r for r in res["runs"] if r["mode"] == mode and r["variant"] == v]
            means.append(f"({statistics.mean(r['normalized_target'] for r in runs):.2f})")
        print(f"| {mode[:3]}. | mean | | {statistics.mean(ceilings):.2f} | " + " | ".join(means) + " |")
    print()


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for d in sys.argv[1:]:
        report(d)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""How much of a per-target score the demonstrations allow: for each target of an experiment,
its reference expert's return, the "ceiling" (the per-target score of a learner that returns
exactly the experts' pooled demonstration return R_demo on that robot,
(R_demo - R_random) / (R_target_expert - R_random)), and each variant's mean return and
per-target score there. A ceiling below the goal means the goal asks the learner to do better
on the target than the demonstrators did on their own robots; one far above it means the
target's own expert is weak.

    scripts/demo_ceiling.py DIR [DIR ...]   # experiment folders or their compact copies
    scripts/demo_ceiling.py --pool DIR[:v1,v2] ...   # pooled over folders (draws): per mode the
        mean ceiling, each variant's mean per-target score and the share of its runs above their
        target's ceiling; `:v1,v2` takes only those variants from that folder, so one draw's
        baselines and another arm's IR-GAIL can be pooled side by side
"""
import json
import statistics
import sys
from pathlib import Path

MODES = ["interpolation", "extrapolation"]
ORDER = ["gail", "tpil", "irgail"]


def ordered(present):
    """The variants in `present`, GAIL, TPIL and IR-GAIL first, the ablations after."""
    return [v for v in ORDER if v in present] + sorted(set(present) - set(ORDER))


def ceilings_of(ref, mode):
    """Each target's ceiling, (R_demo - R_random) / (R_target_expert - R_random)."""
    r_demo = ref["expert_return"]
    pairs = zip(ref[f"target_expert_{mode}"], ref[f"random_{mode}"])
    return [(r_demo - a) / (e - a) for e, a in pairs]


def report(d):
    res = json.loads((Path(d) / "results.json").read_text())
    ref = res["reference"]
    r_demo = ref["expert_return"]
    variants = ordered({r["variant"] for r in res["runs"]})
    print(f"## {d}: pooled demonstrations R_demo {r_demo:.0f}")
    print()
    head = " | ".join(f"{v} return (per target)" for v in variants)
    print(f"| mode | target | reference | ceiling | {head} |")
    print("|---|---|---|---|" + "---|" * len(variants))
    for mode in MODES:
        experts = ref[f"target_expert_{mode}"]
        ceilings = ceilings_of(ref, mode)
        for t, (e, ceiling) in enumerate(zip(experts, ceilings)):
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


def pool(args):
    ceil = {m: [] for m in MODES}
    scores = {}  # (variant, mode) -> [(score, ceiling)]
    demo_falls = set()
    for arg in args:
        d, _, only = arg.partition(":")
        res = json.loads((Path(d) / "results.json").read_text())
        ref = res["reference"]
        returns = ref.get("expert_returns", [])
        demo_falls.add((sum(r < 1000 for r in returns), len(returns), round(ref["expert_return"], 1)))
        wanted = set(only.split(",")) if only else None
        for mode in MODES:
            cs = ceilings_of(ref, mode)
            ceil[mode].append(cs)
            for r in res["runs"]:
                if r["mode"] != mode or (wanted and r["variant"] not in wanted):
                    continue
                scores.setdefault((r["variant"], mode), []).append((r["normalized_target"], cs[r["target"]]))
    for falls, n, r_demo in sorted(demo_falls):
        print(f"demonstrations: {falls} of {n} under 1000, pooled return {r_demo}")
    print()
    variants = ordered({v for v, _ in scores})
    print("| mode | mean ceiling (targets) | " + " | ".join(f"{v} per target (above ceiling)" for v in variants) + " |")
    print("|---|---|" + "---|" * len(variants))
    for mode in MODES:
        # one ceiling per target per distinct draw (folders of one draw share the reference)
        seen = {}
        for cs in ceil[mode]:
            seen.setdefault(tuple(round(c, 9) for c in cs), cs)
        flat = [c for cs in seen.values() for c in cs]
        cells = []
        for v in variants:
            xs = scores.get((v, mode), [])
            if not xs:
                cells.append("–")
                continue
            above = sum(s > c for s, c in xs)
            cells.append(f"{statistics.mean(s for s, _ in xs):.3f} ({above} of {len(xs)})")
        print(f"| {mode[:3]}. | {statistics.mean(flat):.3f} ({len(flat)}) | " + " | ".join(cells) + " |")


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    if sys.argv[1] == "--pool":
        pool(sys.argv[2:])
        return
    for d in sys.argv[1:]:
        report(d)


if __name__ == "__main__":
    main()

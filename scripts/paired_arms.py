#!/usr/bin/env python3
"""IR-GAIL's runs in two arms of an exact A/B, paired by (mode, target, seed): per pair of
experiments the per-target and pooled means of each arm (three decimals), the runs under 1000
(collapses on IDPend), and over all pairs the means and the paired return difference (B − A,
mean ± standard error).

    scripts/paired_arms.py A_DIR:B_DIR [A_DIR:B_DIR ...]
    e.g. scripts/paired_arms.py runs/heldout/idp_d12:runs/heldout/idp_d12_u20
"""
import json
import statistics as st
import sys

MODES = ["interpolation", "extrapolation"]


def irgail_runs(d):
    runs = json.load(open(f"{d}/results.json"))["runs"]
    return {(r["mode"], r["target"], r["seed"]): r for r in runs if r["variant"] == "irgail"}


def main(pairs):
    if not pairs:
        sys.exit(__doc__)
    keys = ["target_a", "target_b", "pooled_a", "pooled_b", "diff"]
    total = {m: {k: [] for k in keys} for m in MODES}
    low = [0, 0]
    for pair in pairs:
        a_dir, b_dir = pair.split(":")
        a, b = irgail_runs(a_dir), irgail_runs(b_dir)
        if set(a) != set(b):
            sys.exit(f"{pair}: the arms' runs differ ({len(a)} against {len(b)})")
        cells = []
        for m in MODES:
            ks = sorted(k for k in a if k[0] == m)
            t = total[m]
            for k in ks:
                t["target_a"].append(a[k]["normalized_target"])
                t["target_b"].append(b[k]["normalized_target"])
                t["pooled_a"].append(a[k]["normalized"])
                t["pooled_b"].append(b[k]["normalized"])
                t["diff"].append(b[k]["return_mean"] - a[k]["return_mean"])
            la = sum(a[k]["return_mean"] < 1000 for k in ks)
            lb = sum(b[k]["return_mean"] < 1000 for k in ks)
            low[0] += la
            low[1] += lb
            mean = lambda runs, f: st.mean(runs[k][f] for k in ks)
            cells.append(
                f"{m[:3]}. A {mean(a, 'normalized_target'):.3f} / {mean(a, 'normalized'):.3f}"
                f"  B {mean(b, 'normalized_target'):.3f} / {mean(b, 'normalized'):.3f}"
                f"  (under 1000: {la} / {lb})"
            )
        print(f"{pair}: " + " | ".join(cells))
    for m in MODES:
        t = total[m]
        d = t["diff"]
        se = st.stdev(d) / len(d) ** 0.5 if len(d) > 1 else float("nan")
        print(
            f"all {m[:3]}. ({len(d)} pairs): per target A {st.mean(t['target_a']):.3f} B "
            f"{st.mean(t['target_b']):.3f}; pooled A {st.mean(t['pooled_a']):.3f} B "
            f"{st.mean(t['pooled_b']):.3f}; return B − A {st.mean(d):+.0f} ± {se:.0f}"
        )
    print(f"runs under 1000: A {low[0]}, B {low[1]}")


if __name__ == "__main__":
    main(sys.argv[1:])

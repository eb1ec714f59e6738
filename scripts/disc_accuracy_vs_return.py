#!/usr/bin/env python3
"""How well a run's final discriminator accuracy predicts its true return, without a reward:
for every run of the named experiment folders and variant, the mean of
½(disc_expert_accuracy + disc_agent_accuracy) over the last 10 rows of its progress.csv against
its result.json return; prints Spearman's ρ (ties broken by order), the returns per
accuracy band and, over every pair of seeds on one target, what `imitate.tries` would do: how
often the run with the lower score (the one the rule keeps) has the higher return, and the mean
return of the kept run minus the pair's mean.

    scripts/disc_accuracy_vs_return.py runs/ab/swk_default_irgail runs/ab/swk_disc_upd40 ... [--variant irgail] [--mode int|ext]

First, per folder, the mean of that accuracy over its runs.

It needs full run folders: compact copies (scripts/keep_results.py) keep every 4th row.
"""
import argparse
import csv
import json
import statistics as st
from pathlib import Path


def final_accuracy(run: Path) -> float:
    """½(disc_expert_accuracy + disc_agent_accuracy) averaged over the last 10 rows of the run's
    progress.csv: the score `imitate.tries` keeps the lowest of (`imitation_tries.rs`)."""
    last = list(csv.DictReader(open(run / "progress.csv")))[-10:]
    return st.mean(
        (float(r["disc_expert_accuracy"]) + float(r["disc_agent_accuracy"])) / 2 for r in last
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--variant", default="irgail")
    ap.add_argument("--mode", choices=["int", "ext"], help="only that mode's runs")
    a = ap.parse_args()
    rows = []
    by_target = {}
    for folder in a.folders:
        accs = []
        for res in sorted(folder.glob(f"runs/{a.mode or ''}*/{a.variant}/seed_*/result.json")):
            ret = json.loads(res.read_text())["return_mean"]
            acc = final_accuracy(res.parent)
            rows.append((acc, ret))
            accs.append(acc)
            by_target.setdefault((folder, res.parent.parent.parent.name), []).append((acc, ret))
        if accs:
            print(f"{folder}: {len(accs)} runs, mean final accuracy {st.mean(accs):.4f}")

    def ranks(v):
        r = [0] * len(v)
        for k, i in enumerate(sorted(range(len(v)), key=lambda i: v[i])):
            r[i] = k
        return r

    ra, rr = ranks([x[0] for x in rows]), ranks([x[1] for x in rows])
    ma, mr = st.mean(ra), st.mean(rr)
    cov = sum((x - ma) * (y - mr) for x, y in zip(ra, rr))
    rho = cov / (sum((x - ma) ** 2 for x in ra) * sum((y - mr) ** 2 for y in rr)) ** 0.5
    print(f"{len(rows)} runs, Spearman rho {rho:.3f}")
    for lo, hi in [(0, 0.7), (0.7, 0.9), (0.9, 0.97), (0.97, 1.01)]:
        sel = [r for acc, r in rows if lo <= acc < hi]
        if sel:
            print(f"accuracy {lo}-{hi}: {len(sel)} runs, return {min(sel):.0f} to {max(sel):.0f}")
    right, gain = [], []
    for runs in by_target.values():
        for i in range(len(runs)):
            for j in range(i + 1, len(runs)):
                (score_i, ret_i), (score_j, ret_j) = runs[i], runs[j]
                kept = ret_i if score_i <= score_j else ret_j
                gain.append(kept - (ret_i + ret_j) / 2)
                if score_i != score_j and ret_i != ret_j:
                    right.append((score_i < score_j) == (ret_i > ret_j))
    if gain:
        print(
            f"{len(gain)} seed pairs on one target: the lower score has the higher return in "
            f"{sum(right)} of {len(right)}; kept minus pair mean {st.mean(gain):+.0f}"
        )


if __name__ == "__main__":
    main()

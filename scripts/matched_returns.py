#!/usr/bin/env python3
"""Raw returns of two experiments on the runs both have finished (same mode, target, method and
seed), for A/B arms whose normalisations differ or that are still running. Reads experiment
folders (runs/<mode>_<t>/<variant>/seed_<s>/) or their compact copies (curves/...), e.g.

    scripts/matched_returns.py docs/results/walker2d_angle_small runs/table/walker2d_angle_small_imit1m

Per (mode, method): mean ± std (population, as `irgail table`) over the matched runs of the deterministic evaluation return and
episode length, the paper's pooled score (R − R_random) / (R_expert − R_random) from each
folder's reference.json, and the training return (mean of the logged episode returns of the last 5 rows
before the point; compact copies keep every 4th row) at 50 %, 75 % and 100 % of each run.
"""
import argparse
import csv
import json
import statistics as st
from pathlib import Path


def runs(folder: Path):
    """{(mode, target, variant, seed): run folder} of the finished runs."""
    base = folder / "runs" if (folder / "runs").is_dir() else folder / "curves"
    out = {}
    for res in sorted(base.glob("*_*/*/seed_*/result.json")):
        mode_t, variant, seed = res.parent.parent.parent.name, res.parent.parent.name, res.parent.name
        mode, t = mode_t.rsplit("_", 1)
        out[(mode, int(t), variant, int(seed.split("_")[1]))] = res.parent
    return out


def training_return(run: Path, fraction: float):
    rows = list(csv.DictReader(open(run / "progress.csv")))
    if not rows:
        return None
    last = float(rows[-1]["global_step"])
    before = [r for r in rows if float(r["global_step"]) <= fraction * last]
    tail = before[-5:] or rows[:1]
    return st.mean(float(r["episode_return"]) for r in tail)


def pooled(folder: Path, key, ret: float) -> float:
    ref = json.load(open(folder / "reference.json"))
    mode = {"int": "interpolation", "ext": "extrapolation"}[key[0]]
    rand = ref[f"random_{mode}"][key[1]]
    return (ret - rand) / (ref["expert_return"] - rand)


def spread(xs, digits=0):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-"
    sd = st.pstdev(xs)
    return f"{st.mean(xs):.{digits}f} ± {sd:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    args = ap.parse_args()
    a, b = runs(args.a), runs(args.b)
    both = sorted(set(a) & set(b))
    print(f"{len(both)} matched runs ({len(a)} in A = {args.a}, {len(b)} in B = {args.b})")
    print("| mode | method | n | A return (length) | B return (length) | A / B pooled | A train 50/75/100 % | B train 50/75/100 % |")
    print("|---|---|---|---|---|---|---|---|")
    for mode in ["int", "ext"]:
        for variant in sorted({k[2] for k in both}, key=["gail", "tpil", "irgail", "irgail_no_dyn", "irgail_no_mi_grad"].index):
            keys = [k for k in both if k[0] == mode and k[2] == variant]
            if not keys:
                continue
            cells, scores = [], []
            for side, folder in ((a, args.a), (b, args.b)):
                res = [json.load(open(side[k] / "result.json")) for k in keys]
                cells.append(
                    f"{spread([r['return_mean'] for r in res])} ({spread([r['length_mean'] for r in res])})"
                )
                scores.append(spread([pooled(folder, k, r["return_mean"]) for k, r in zip(keys, res)], 2))
            curves = [
                " / ".join(spread([training_return(side[k], f) for k in keys]) for f in (0.5, 0.75, 1.0))
                for side in (a, b)
            ]
            print(
                f"| {mode} | {variant} | {len(keys)} | {cells[0]} | {cells[1]} | {scores[0]} / {scores[1]} | {curves[0]} | {curves[1]} |"
            )


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Scores extra imitation runs against an experiment's references, as `irgail experiment` does.

    scripts/rescore_runs.py EXPERIMENT_DIR LABEL RUN_DIR_PATTERN

RUN_DIR_PATTERN contains {mode} (int/ext), {t} (target index) and {s} (seed), e.g.
runs/latent_mean/half_cheetah_keypoint_small/{mode}_{t}_s{s}_mean. Prints the pooled and per-target scores (mean ± std over
seeds × targets, as the experiment's table: population std) beside the experiment's own
variants, and the per-run returns.
"""
import json
import statistics as st
import sys
from pathlib import Path

exp, label, pattern = Path(sys.argv[1]), sys.argv[2], sys.argv[3]
res = json.loads((exp / "results.json").read_text())
ref = res["reference"]
modes = {"int": "interpolation", "ext": "extrapolation"}


def score(ret, mode, t):
    rnd = ref[f"random_{modes[mode]}"][t]
    tgt = ref[f"target_expert_{modes[mode]}"][t]
    pooled = (ret - rnd) / (ref["expert_return"] - rnd)
    per = (ret - rnd) / (tgt - rnd)
    return pooled, per


def fmt(xs):
    return f"{st.mean(xs):.2f} ± {st.pstdev(xs):.2f}"


rows = {}
for r in res["runs"]:
    m = "int" if r["mode"] == "interpolation" else "ext"
    rows.setdefault((r["variant"], m), []).append((r["normalized"], r["normalized_target"], r["return_mean"]))
seeds = res["seeds"]
targets = max(r["target"] for r in res["runs"]) + 1
for mode in modes:
    extra = []
    for t in range(targets):
        for s in range(1, seeds + 1):
            p = Path(pattern.format(mode=mode, t=t, s=s)) / "result.json"
            ret = json.loads(p.read_text())["return_mean"]
            extra.append((*score(ret, mode, t), ret))
    rows[(label, mode)] = extra
print("| variant | mode | pooled | per target | returns |")
print("|---|---|---|---|---|")
for (v, mode), xs in sorted(rows.items(), key=lambda kv: (kv[0][1] != "int", kv[0][0])):
    print(f"| {v} | {mode} | {fmt([x[0] for x in xs])} | {fmt([x[1] for x in xs])} | "
          + " ".join(f"{x[2]:.0f}" for x in xs) + " |")

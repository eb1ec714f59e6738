#!/usr/bin/env python3
"""Normalised cells from any reference.json and run folders (live or compact), for folders without
results.json: per mode and normalisation (per target: the target's expert; pooled: the demonstrations),
mean ± std (population, as `irgail table`) over seeds × targets, and each target's mean over seeds.

    scripts/norm_cells.py docs/results/ab/idp_d0_h200/reference.json \
        gail=docs/results/ab/idp_d0_avx512:gail irgailB=docs/results/ab/idp_d0_prune02_avx512:irgail
"""
import json, statistics, sys
from pathlib import Path
ref = json.load(open(sys.argv[1]))
def norm(mode, t, r, per_target):
    rnd = ref[f"random_{mode}"][t]
    top = ref[f"target_expert_{mode}"][t] if per_target else ref["expert_return"]
    return (r - rnd) / (top - rnd)
rows = {}
for a in sys.argv[2:]:
    label, rest = a.split("=", 1); d, v = rest.rsplit(":", 1)
    for mode, key in (("interpolation", "int"), ("extrapolation", "ext")):
        vals = {}
        for sub in ("runs", "curves"):
            for f in Path(d).glob(f"{sub}/{key}_*/{v}/seed_*/result.json"):
                t = int(f.parts[-4].split("_")[1]); vals.setdefault(t, []).append(json.loads(f.read_text())["return_mean"])
        for pt in (True, False):
            xs = [norm(mode, t, r, pt) for t in vals for r in vals[t]]
            cell = f"{statistics.mean(xs):.3f} ± {statistics.pstdev(xs):.2f} (n={len(xs)})"
            per = " ".join(f"{statistics.mean(norm(mode,t,r,pt) for r in vals[t]):.2f}" for t in sorted(vals))
            rows.setdefault((key, pt), []).append((label, cell, per))
for (key, pt), rs in rows.items():
    print(f"{key} {'per-target' if pt else 'pooled'}:")
    for label, cell, per in rs: print(f"   {label:10s} {cell}   targets: {per}")

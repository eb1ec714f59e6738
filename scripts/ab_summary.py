#!/usr/bin/env python3
"""One Markdown row per experiment directory (an A/B arm): IR-GAIL's score (per-target and pooled
reference, mean ± std over seeds x targets) per mode, the other variants run, and the
invariance report of its `full` representations (mean over seeds).

    scripts/ab_summary.py DIR [DIR ...]          # e.g. runs/ab/idp_* or docs/results/ab/idp_*
"""
import json
import statistics
import sys
from pathlib import Path

from invariance_reports import full_reports


def mean_std(x):
    x = [v for v in x if v is not None]
    if not x:
        return None
    return statistics.fmean(x), statistics.pstdev(x)


def fmt(ms):
    return "–" if ms is None else f"{ms[0]:.2f}±{ms[1]:.2f}"


def main(dirs):
    cols = ["arm", "variant", "int (target)", "ext (target)", "int (pooled)", "ext (pooled)",
            "R²(c\\|z_s)", "R²(c\\|z_a)", "R²(c\\|μ_s)", "R²(c\\|μ_a)", "rec s / a", "runs", "wall s"]
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for d in map(Path, dirs):
        res = d / "results.json"
        if not res.exists():
            continue
        r = json.loads(res.read_text())
        inv = list(full_reports(d).values())
        def inv_mean(k):
            return statistics.fmean(i[k] for i in inv) if inv else float("nan")
        variants = []
        for run in r["runs"]:
            if run["variant"] not in variants:
                variants.append(run["variant"])
        for v in variants:
            cell = {}
            for mode in ["interpolation", "extrapolation"]:
                runs = [x for x in r["runs"] if x["variant"] == v and x["mode"] == mode]
                cell[mode] = (mean_std([x.get("normalized_target") for x in runs]),
                              mean_std([x["normalized"] for x in runs]), len(runs))
            row = [d.name, v, fmt(cell["interpolation"][0]), fmt(cell["extrapolation"][0]),
                   fmt(cell["interpolation"][1]), fmt(cell["extrapolation"][1])]
            if v == "irgail" and inv:
                row += [f"{inv_mean(k):.2f}" for k in ["r2_c_from_z_state", "r2_c_from_z_action",
                                                      "r2_c_from_mean_z_state",
                                                      "r2_c_from_mean_z_action"]]
                row.append(f"{inv_mean('rec_state'):.3f} / {inv_mean('rec_action'):.3f}")
            else:
                row += [""] * 5
            row += [str(cell["interpolation"][2] + cell["extrapolation"][2]),
                    f"{r['wall_seconds']:.0f}"]
            print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])

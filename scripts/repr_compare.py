#!/usr/bin/env python3
"""Representations against a baseline, seed by seed, from their held-out invariance reports: the
state dimensions kept by pruning, R²(c | μ_s) and R²(c | μ_a), the reconstruction (state +
action, and each alone) relative to the baseline's representation of the same seed, and the
latent dynamics error. docs/results.md's free-bits, HSIC and null-perturbation tables
(2026-12-24) come from it.

    scripts/repr_compare.py BASE DIR [DIR ...]

BASE and each DIR is an experiment folder (repr/full/seed_S/invariance.json), its compact copy
(invariance/full_seed_S.json) or one `irgail train-repr` output folder (invariance.json, its seed
read from repr.json). A DIR seed the baseline lacks is an error naming both.
"""
import json
import sys
from pathlib import Path

from invariance_reports import full_reports


def reports(folder):
    """{seed: invariance report} of one folder, whichever of the three layouts it has."""
    d = Path(folder)
    found = full_reports(d)
    if (d / "invariance.json").is_file():
        seed = json.loads((d / "repr.json").read_text())["run"]["seed"]
        found[int(seed)] = json.loads((d / "invariance.json").read_text())
    if not found:
        sys.exit(f"{folder}: no invariance report (repr/full/seed_S/invariance.json, "
                 "invariance/full_seed_S.json or invariance.json with repr.json)")
    return found


def kept(report):
    """State dimensions at or above the pruning ratio, or None where nothing was pruned."""
    p = report.get("pruned")
    if not p:
        return None
    return sum(r >= p["threshold"] for r in p["state_snr"]), len(p["state_snr"])


def change(new, old):
    return f"{100 * (new / old - 1):+.0f} %"


def row(name, seed, r, base):
    k, kb = kept(r), kept(base)
    kept_s = "–" if k is None else f"{kb[0] if kb else '–'} → {k[0]} of {k[1]}"
    both = change(r["rec_state"] + r["rec_action"], base["rec_state"] + base["rec_action"])
    return (f"| {name} | {seed} | {kept_s} | {base['r2_c_from_mean_z_state']:.3f} → "
            f"{r['r2_c_from_mean_z_state']:.3f} | {r['r2_c_from_mean_z_action']:.3f} | {both} | "
            f"{change(r['rec_state'], base['rec_state'])} | "
            f"{change(r['rec_action'], base['rec_action'])} | "
            f"{base['dynamics']:.3f} → {r['dynamics']:.3f} |")


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    base = reports(argv[0])
    rows = []
    for folder in argv[1:]:
        for seed, r in sorted(reports(folder).items()):
            if seed not in base:
                sys.exit(f"{folder}: seed {seed} has no representation in {argv[0]} "
                         f"(it has seeds {sorted(base)})")
            rows.append(row(folder, seed, r, base[seed]))
    print(f"against {argv[0]}")
    print("| folder | seed | kept state dims | R²(c \\| μ_s) | R²(c \\| μ_a) | rec. state + action "
          "| state | action | latent dynamics |")
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))

if __name__ == "__main__":
    main(sys.argv[1:])

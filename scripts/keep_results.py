#!/usr/bin/env python3
"""Copies an experiment's compact results into the repository (no policies, no datasets):
experiment.json, reference.json, results.json, table.md, each representation's
invariance.json (as invariance/<name>_seed_<s>.json; where it took several seeds also its
tries.json and each try's invariance.json and selection.json beside it), each expert's tries.json (as
tries/<experts|references>_<name>.json, where experts took several seeds) and each run's result.json
(and tries.json, where the run took several imitation seeds) and a
downsampled progress.csv (every K-th row and the last; as curves/<mode>_<t>/<variant>/seed_<s>.csv).

    scripts/keep_results.py runs/ab/idp_ours docs/results/ab/idp_ours [--every 4]

`irgail table DEST` reads the copy as it reads the experiment.
"""
import argparse
import shutil
from pathlib import Path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("src", type=Path)
    ap.add_argument("dest", type=Path)
    ap.add_argument("--every", type=int, default=4)
    a = ap.parse_args()
    a.dest.mkdir(parents=True, exist_ok=True)
    for f in ["experiment.json", "reference.json", "results.json", "table.md"]:
        if (a.src / f).exists():
            shutil.copy(a.src / f, a.dest / f)
    for tries in sorted(a.src.glob("experts/*/tries.json")) + sorted(a.src.glob("references/*/tries.json")):
        out = a.dest / "tries" / f"{tries.parent.parent.name}_{tries.parent.name}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(tries, out)
    for inv in sorted(a.src.glob("repr/*/seed_*/invariance.json")):
        name, seed = inv.parent.parent.name, inv.parent.name
        out = a.dest / "invariance" / f"{name}_{seed}.json"
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(inv, out)
        # a representation of several seeds: every try's record, and each try's two reports
        if (inv.parent / "tries.json").exists():
            shutil.copy(inv.parent / "tries.json", out.with_name(f"{name}_{seed}_tries.json"))
            for t in sorted(inv.parent.glob("try_*/invariance.json")):
                for rep in ["invariance.json", "selection.json"]:
                    if (t.parent / rep).exists():
                        dest = out.with_name(f"{name}_{seed}_{t.parent.name}_{rep}")
                        shutil.copy(t.parent / rep, dest)
    for res in sorted(a.src.glob("runs/*/*/seed_*/result.json")):
        rel = res.parent.relative_to(a.src / "runs")
        out = a.dest / "curves" / rel
        out.mkdir(parents=True, exist_ok=True)
        shutil.copy(res, out / "result.json")
        lines = (res.parent / "progress.csv").read_text().splitlines()
        keep = [lines[0]] + [l for i, l in enumerate(lines[1:]) if i % a.every == 0]
        if lines[-1] not in keep:
            keep.append(lines[-1])
        (out / "progress.csv").write_text("\n".join(keep) + "\n")
        # A run of several imitation seeds (imitate.tries): the record of every try.
        if (res.parent / "tries.json").exists():
            shutil.copy(res.parent / "tries.json", out / "tries.json")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""How far re-evaluation moved an experiment's scores: for each method, the median and the
largest absolute change of a run's score (per target and pooled) from the experiment's own
evaluation to `DIR/reeval<N>` (`scripts/reevaluate.py`), and for each target expert its
reference before and after.

    scripts/reeval_changes.py [--episodes 100] DIR [DIR ...]
"""
import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--episodes", type=int, default=100)
    args = ap.parse_args()
    moves = defaultdict(lambda: ([], []))
    refs = []
    for d in map(Path, args.dirs):
        old = {(r["mode"], r["target"], r["variant"], r["seed"]): r
               for r in json.loads((d / "results.json").read_text())["runs"]}
        new_dir = d / f"reeval{args.episodes}"
        new = json.loads((new_dir / "results.json").read_text())["runs"]
        for r in new:
            o = old[(r["mode"], r["target"], r["variant"], r["seed"])]
            t, p = moves[r["variant"]]
            t.append(abs(r["normalized_target"] - o["normalized_target"]))
            p.append(abs(r["normalized"] - o["normalized"]))
        before = json.loads((d / "reference.json").read_text())
        after = json.loads((new_dir / "reference.json").read_text())
        for mode in ("interpolation", "extrapolation"):
            key = f"target_expert_{mode}"
            for t, (a, b) in enumerate(zip(before[key], after[key])):
                refs.append((d.name, mode[:3], t, a, b))
    print("| method | runs | per target: median / largest change | pooled: median / largest |")
    print("|---|---|---|---|")
    every_t, every_p = [], []
    for v, (t, p) in sorted(moves.items()):
        every_t += t
        every_p += p
        print(f"| {v} | {len(t)} | {statistics.median(t):.3f} / {max(t):.3f} | "
              f"{statistics.median(p):.3f} / {max(p):.3f} |")
    print(f"| all | {len(every_t)} | {statistics.median(every_t):.3f} / {max(every_t):.3f} | "
          f"{statistics.median(every_p):.3f} / {max(every_p):.3f} |")
    print()
    print("| experiment | target | reference before | after | change |")
    print("|---|---|---|---|---|")
    seen = set()
    for name, mode, t, a, b in refs:
        if (a, b, mode, t) in seen:  # folders sharing their references (copied inputs)
            continue
        seen.add((a, b, mode, t))
        print(f"| {name} | {mode} {t} | {a:.0f} | {b:.0f} | {100 * (b - a) / a:+.0f} % |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Single IR-GAIL runs made outside an experiment (`scripts/imitate_one.sh` into
DIAG/<mode>_<t>_s<seed>) scored like the experiment's own runs: per target normalised
return against the experiment's references, and the early-fall share (returns under
`falls.py`'s EARLY), beside the experiment's GAIL, TPIL and IR-GAIL on the same targets and
seeds (EXPERIMENT: an experiment folder or its compact copy).

    scripts/diag_cells.py EXPERIMENT DIAG [--json OUT]
    e.g. scripts/diag_cells.py runs/heldout/idp_d12 runs/diag/encact_d12
"""
import json
import statistics as st
import sys
from pathlib import Path

from falls import EARLY
from matched_returns import runs as experiment_runs

MODES = {"int": "interpolation", "ext": "extrapolation"}


def main(args):
    if len(args) < 2:
        sys.exit(__doc__)
    exp, diag = Path(args[0]), Path(args[1])
    ref = json.loads((exp / "reference.json").read_text())
    theirs = experiment_runs(exp)
    runs = sorted(p for p in diag.iterdir() if (p / "result.json").exists())
    if not runs:
        sys.exit(f"{diag}: no finished runs")
    cells = {}
    records = []
    for p in runs:
        key, t, s = p.name.split("_")
        t, s = int(t), int(s.lstrip("s"))
        lo = ref[f"random_{MODES[key]}"][t]
        hi = ref[f"target_expert_{MODES[key]}"][t]
        arms = {"diag": p}
        for v in ["gail", "tpil", "irgail"]:
            arms[v] = theirs[(key, t, v, s)]
        for arm, d in arms.items():
            returns = json.loads((d / "result.json").read_text())["returns"]
            score = (st.mean(returns) - lo) / (hi - lo)
            falls = sum(r < EARLY for r in returns)
            c = cells.setdefault((key, arm), [[], 0, 0])
            c[0].append(score)
            c[1] += falls
            c[2] += len(returns)
            if arm == "diag":
                records.append(dict(run=p.name, return_mean=round(st.mean(returns), 1),
                                    normalized_target=round(score, 4), early_falls=falls))
    for (key, arm), (scores, falls, n) in sorted(cells.items()):
        print(f"{key}. {arm:7s} per target {st.mean(scores):.3f} ({len(scores)} runs), "
              f"early falls {100 * falls / n:.1f} % of {n}")
    if "--json" in args:
        out = args[args.index("--json") + 1]
        Path(out).write_text(json.dumps(dict(experiment=str(exp), runs=records), indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])

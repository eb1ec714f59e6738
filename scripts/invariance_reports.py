"""The held-out invariance reports of an experiment's `full` representations, by seed, from an
experiment folder (repr/full/seed_S/invariance.json) or its compact copy
(invariance/full_seed_S.json); a several-try representation's tries (full_seed_S_try_…,
full_seed_S_tries.json) are left out, its chosen one kept. Imported by ab_summary.py and
repr_compare.py."""
import json
from pathlib import Path


def full_reports(folder):
    """{seed: report} of the chosen representations in `folder` (empty if it has none)."""
    d = Path(folder)
    found = {}
    for f in d.glob("repr/full/seed_*/invariance.json"):
        seed = f.parent.name.removeprefix("seed_")
        if seed.isdigit():
            found[int(seed)] = f
    for f in d.glob("invariance/full_seed_*.json"):
        seed = f.stem.removeprefix("full_seed_")
        if seed.isdigit():
            found[int(seed)] = f
    return {s: json.loads(found[s].read_text()) for s in sorted(found)}

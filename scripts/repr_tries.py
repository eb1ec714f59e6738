#!/usr/bin/env python3
"""What `repr.tries` chose, seed by seed, against the single-seed default it is paired with:
for each pair of experiments (A the default, B the arm with several representation tries) and
each seed, every try's held-out state reconstruction (its reported `invariance.json`), its
selection numbers (reconstruction state + action and max(R²(c | μ_s), R²(c | μ_a)) on the
second held-out report, what the choice compares), the try kept, A's held-out state
reconstruction, IR-GAIL's runs under 1000 in A and in B, and how many of B's runs equal A's
return to every digit (expected for every run of a seed that kept try 0, whose seed is the
default's). Reads experiment folders or their compact copies (scripts/keep_results.py).

    scripts/repr_tries.py A_DIR:B_DIR [A_DIR:B_DIR ...]
    e.g. scripts/repr_tries.py runs/heldout/idp_d18:runs/ab/idp_d18_w10t2
"""
import json
import sys
from pathlib import Path

from invariance_reports import full_reports
from paired_arms import irgail_runs


def tries_of(d, seed):
    """(tries.json, [(try invariance report, try selection report)]) of seed `seed` in `d`."""
    d = Path(d)
    full = d / "repr" / "full" / f"seed_{seed}"
    if (full / "tries.json").is_file():
        rec = json.loads((full / "tries.json").read_text())
        reps = [
            (json.loads((full / f"try_{k}" / "invariance.json").read_text()),
             json.loads((full / f"try_{k}" / "selection.json").read_text()))
            for k in range(len(rec["tries"]))
        ]
        return rec, reps
    inv = d / "invariance"
    f = inv / f"full_seed_{seed}_tries.json"
    if not f.is_file():
        sys.exit(f"{d}: seed {seed} has no tries.json (repr/full/seed_{seed}/tries.json or "
                 f"invariance/full_seed_{seed}_tries.json): not a repr.tries arm")
    rec = json.loads(f.read_text())
    reps = [
        (json.loads((inv / f"full_seed_{seed}_try_{k}_invariance.json").read_text()),
         json.loads((inv / f"full_seed_{seed}_try_{k}_selection.json").read_text()))
        for k in range(len(rec["tries"]))
    ]
    return rec, reps


def main(pairs):
    if not pairs:
        sys.exit(__doc__)
    print("| pair | seed | tries: state rec. (reported) | selection: rec. s+a / score | kept | "
          "default's state rec. | runs under 1000 A → B | B runs equal to A's |")
    print("|---|---|---|---|---|---|---|---|")
    total = [0, 0, 0, 0]
    for pair in pairs:
        a_dir, b_dir = pair.split(":")
        a_rep = full_reports(a_dir)
        a_ret = {k: r["return_mean"] for k, r in irgail_runs(a_dir).items()}
        b_ret = {k: r["return_mean"] for k, r in irgail_runs(b_dir).items()}
        missing = set(b_ret) - set(a_ret)
        if missing:
            sys.exit(f"{b_dir}: runs {sorted(missing)} have no pair in {a_dir}")
        for seed in sorted(a_rep):
            rec, reps = tries_of(b_dir, seed)
            keys = [k for k in b_ret if k[2] == seed]
            low_a = sum(a_ret[k] < 1000 for k in keys)
            low_b = sum(b_ret[k] < 1000 for k in keys)
            equal = sum(a_ret[k] == b_ret[k] for k in keys)
            rep_rec = " / ".join(f"{i['rec_state']:.4f}" for i, _ in reps)
            sel = " · ".join(
                f"{s['rec_state'] + s['rec_action']:.4f} / "
                f"{max(s['r2_c_from_mean_z_state'], s['r2_c_from_mean_z_action']):.3f}"
                for _, s in reps)
            print(f"| {Path(b_dir).name} | {seed} | {rep_rec} | {sel} | {rec['chosen']} | "
                  f"{a_rep[seed]['rec_state']:.4f} | {low_a} → {low_b} | {equal} of {len(keys)} |")
            total[0] += low_a
            total[1] += low_b
            total[2] += equal
            total[3] += len(keys)
    print(f"\nruns under 1000: {total[0]} → {total[1]}; B runs equal to A's: {total[2]} of {total[3]}")


if __name__ == "__main__":
    main(sys.argv[1:])

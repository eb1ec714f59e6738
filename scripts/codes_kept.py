#!/usr/bin/env python3
"""What representations' state codes keep of the observation on the demonstrations' (balanced)
states, and whether a discriminator trained on the demonstrations against a target's
random-policy rows gives the target's own expert the demonstrations' reward (`irgail separate`).

    scripts/codes_kept.py EXPERIMENT REFS REPR... [--targets 32,33,34] [--encode both] [--json OUT] [--bin B]

EXPERIMENT: an experiment folder (its data/demos.safetensors and data/repr.safetensors);
REFS: `irgail collect --experts EXPERIMENT/references/...` output holding the targets' own
experts' rollouts (demos.safetensors); REPR: representation folders ("raw" for raw features);
--targets: the targets' random-policy robot ids in data/repr.safetensors. Prints, per
representation, the held-out R² of each observation component from a z_s sample and from the
mean on the demonstrations ("expert"), the targets' random-policy rows ("other") and the
targets' experts ("score"), the fraction of the targets' expert
rows rated expert (D > 1/2) and their mean reward over the demonstrations'.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path


def separate(binary, exp, refs, repr_dir, targets, family, encode):
    cmd = [binary, "separate", "--robot", family,
           "--expert", f"{exp}/data/demos.safetensors",
           "--other", f"{exp}/data/repr.safetensors", "--other-robots", targets,
           "--score", f"{refs}/demos.safetensors", "--disc", "updates=40"]
    if repr_dir != "raw":
        cmd += ["--repr", repr_dir, "--encode", encode]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def fmt(v):
    return " ".join("    -" if x is None else f"{x:5.2f}" for x in v)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment")
    ap.add_argument("refs")
    ap.add_argument("reprs", nargs="+")
    ap.add_argument("--targets", default="32,33,34")
    ap.add_argument("--bin", default="target/release/irgail")
    ap.add_argument("--encode", default="both", help="both, state or action (irgail separate --encode)")
    ap.add_argument("--json")
    a = ap.parse_args()
    family = json.loads((Path(a.experiment) / "experiment.json").read_text())["family"]
    records = []
    for r in a.reprs:
        d = separate(a.bin, a.experiment, a.refs, r, a.targets, family, a.encode)
        s = d["scored"]
        ratio = s["mean_reward"] / d["expert"]["mean_reward"]
        print(f"{r}: balanced accuracy {d['accuracy']:.3f}; targets' experts rated expert "
              f"{s['accuracy']:.3f}, reward {ratio:.2f} of the demonstrations'")
        for k in d["state_kept"]:
            print(f"  R² of s from z_s on {k['rows_of']:6} sample {fmt(k['r2_from_sample'])}")
            print(f"  {'':25}  mean {fmt(k['r2_from_mean'])}")
        records.append({"repr": r, "encode": a.encode, "accuracy": d["accuracy"], "target_expert_rated_expert": s["accuracy"],
                        "target_expert_reward_ratio": ratio, "state_kept": d["state_kept"]})
    if a.json:
        Path(a.json).write_text(json.dumps({"experiment": a.experiment, "refs": a.refs,
                                            "targets": a.targets, "records": records}, indent=1))


if __name__ == "__main__":
    sys.exit(main())

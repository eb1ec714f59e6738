#!/usr/bin/env python3
"""Evaluate every finished policy of an experiment again, with more episodes, and score it
against per-target references evaluated the same way.

An experiment scores each imitation run and each target's own expert on `plan.eval_episodes`
deterministic episodes (10 at `small`). Where an episode either lasts (IDPend: ≈ 9350) or
falls early (≈ 70–330), ten episodes leave a binomial error of up to ±0.16 on one run's
score, and the same on the per-target reference it is divided by. This script reruns
`irgail evaluate --deterministic --json` on every run in `DIR/results.json` and on every
target expert in `DIR/references/`, `--episodes N` episodes each from the reset seeds the
experiment used (a seed-k run from 1000000 + 1000·k, a target expert from 1001000, the
seed-1 run's), so the first ten episodes are the experiment's own: the script checks that
they give its recorded returns, and `N` episodes give what `--set plan.eval_episodes=N` would
have reported.

It writes `DIR/reeval<N>/results.json` in the layout of an experiment's `results.json` (runs
with `normalized` against the unchanged pooled demonstration return and `normalized_target`
against the re-evaluated target expert; random-policy returns from `DIR/reference.json`), so
`scripts/pool_draws.py DIR/reeval<N> ...` pools it like any experiment, and
`DIR/reeval<N>/reference.json` with the new per-target references. Each evaluation is kept in
`DIR/reeval<N>/evals/` as it finishes (written to a temporary file and renamed): a killed run
resumes where it stopped.

    scripts/reevaluate.py [--episodes 100] [--jobs 2] [--irgail BIN] DIR [DIR ...]
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys
from pathlib import Path

MODES = {"interpolation": "int", "extrapolation": "ext"}
# The experiment's reset seeds (crates/irgail/src/imitate.rs, experiment/mod.rs).
RUN_SEED = 1_000_000
REFERENCE_SEED = 1_000_000 + 1000


def evaluate(irgail, policy, episodes, seed, out):
    """One `irgail evaluate --json`, cached in `out`."""
    if out.exists():
        return json.loads(out.read_text())
    cmd = [irgail, "evaluate", "--policy", str(policy), "--episodes", str(episodes),
           "--seed", str(seed), "--deterministic", "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {p.stderr.strip()}")
    res = json.loads(p.stdout)
    if len(res["returns"]) != episodes:
        raise RuntimeError(f"{policy}: {len(res['returns'])} returns, expected {episodes}")
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(res))
    os.replace(tmp, out)
    return res


def run_key(r):
    """A run's key among the evaluations: `("run", mode, target, variant, seed)`."""
    return ("run", r["mode"], r["target"], r["variant"], r["seed"])


def close(a, b):
    return abs(a - b) <= 1e-6 * max(1.0, abs(b))


def check_first_episodes(d, results, reference, done):
    """The first ten episodes must be the experiment's own evaluation."""
    for r in results["runs"]:
        new = done[run_key(r)]["returns"]
        old = json.loads((d / r["dir"] / "result.json").read_text())["returns"]
        n = min(len(old), len(new))
        if not all(close(a, b) for a, b in zip(new[:n], old[:n])):
            sys.exit(f"{d / r['dir']}: the first {n} episodes give {new[:n]}, "
                     f"the experiment recorded {old[:n]} (another binary or host?)")
    n = json.loads((d / "experiment.json").read_text())["plan"]["eval_episodes"]
    for mode in MODES:
        for t, old in enumerate(reference.get(f"target_expert_{mode}", [])):
            new = done[("reference", mode, t)]["returns"]
            if len(new) >= n and not close(sum(new[:n]) / n, old):
                sys.exit(f"{d}: target expert {mode} {t}: its first {n} episodes average "
                         f"{sum(new[:n]) / n}, the experiment recorded {old}")


def reevaluate(d, args, pool):
    d = Path(d)
    results = json.loads((d / "results.json").read_text())
    reference = json.loads((d / "reference.json").read_text())
    out = d / f"reeval{args.episodes}"
    (out / "evals").mkdir(parents=True, exist_ok=True)
    jobs = {}
    for mode, short in MODES.items():
        for t in range(len(reference[f"random_{mode}"])):
            ref_dir = d / "references" / f"{short}_{t}"
            if not ref_dir.is_dir():
                sys.exit(f"{d}: no target expert {ref_dir} (run the experiment to its end first)")
            jobs[("reference", mode, t)] = (ref_dir, REFERENCE_SEED,
                                            out / "evals" / f"reference_{short}_{t}.json")
    for r in results["runs"]:
        name = f"{MODES[r['mode']]}_{r['target']}_{r['variant']}_seed_{r['seed']}.json"
        jobs[run_key(r)] = (d / r["dir"], RUN_SEED + 1000 * r["seed"], out / "evals" / name)
    futures = {k: pool.submit(evaluate, args.irgail, p, args.episodes, seed, o)
               for k, (p, seed, o) in jobs.items()}
    done = {k: f.result() for k, f in futures.items()}
    check_first_episodes(d, results, reference, done)
    targets = {mode: [done[("reference", mode, t)]["return_mean"]
                      for t in range(len(reference[f"random_{mode}"]))] for mode in MODES}
    new_ref = dict(reference)
    for mode in MODES:
        new_ref[f"target_expert_{mode}"] = targets[mode]
    new_ref["episodes"] = args.episodes
    new_ref["seeds"] = {"runs": f"{RUN_SEED} + 1000 * seed", "references": REFERENCE_SEED}
    runs = []
    for r in results["runs"]:
        e = done[run_key(r)]
        random = reference[f"random_{r['mode']}"][r["target"]]
        ret = e["return_mean"]
        runs.append({
            **{k: r[k] for k in ("mode", "target", "variant", "seed", "dir")},
            "return_mean": ret,
            "length_mean": e["length_mean"],
            "normalized": (ret - random) / (reference["expert_return"] - random),
            "normalized_target": (ret - random) / (targets[r["mode"]][r["target"]] - random),
            "return_mean_original": r["return_mean"],
        })
    version = subprocess.run([args.irgail, "--version"], capture_output=True,
                             text=True).stdout.strip()
    summary = {
        "source": str(d),
        "episodes": args.episodes,
        "evaluated_by": version,
        "runs": runs,
    }
    for name, obj in [("results.json", summary), ("reference.json", new_ref)]:
        tmp = out / (name + ".tmp")
        tmp.write_text(json.dumps(obj, indent=1))
        os.replace(tmp, out / name)
    print(f"{d}: {len(runs)} runs and {len(jobs) - len(runs)} references at "
          f"{args.episodes} episodes -> {out}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="experiment directories (runs/...)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--irgail", default="target/release/irgail")
    args = ap.parse_args()
    if args.episodes < 1:
        sys.exit(f"--episodes {args.episodes}: must be at least 1")
    with cf.ThreadPoolExecutor(args.jobs) as pool:
        for d in args.dirs:
            reevaluate(d, args, pool)


if __name__ == "__main__":
    main()

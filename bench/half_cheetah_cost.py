#!/usr/bin/env python3
"""What a HalfCheetah PPO step costs, and how far our update is from its FLOP floor (issue 14).

For each preset, runs `irgail train-expert --robot half_cheetah --preset P` for STEPS steps
(`--set` lines may change the preset) and reads progress.csv: the median rollout and update
seconds per update (the first update, which warms up, left out). It counts the update's
floating-point work from the network shapes (forward, backward of inputs and weights, for the
actor and the critic, over every minibatch of every epoch) and times the same matrix products
with NumPy's BLAS (OpenBLAS, written by nobody here) at the same shapes and thread count: the
floor is that BLAS time for exactly those products, with no activation, loss, Adam or
bookkeeping. Prints one JSON object per preset; `--out FILE` writes them as a JSON list.

    bench/half_cheetah_cost.py [--steps 20480] [--presets half_cheetah,default] [--out F]

Run with the project's Python (.venv, NumPy) from the repository root after a release build.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OBS, ACT = 17, 6  # HalfCheetah-v5


def run(bin_path, preset, steps, sets, threads):
    with tempfile.TemporaryDirectory() as d:
        cmd = [str(bin_path), "train-expert", "--robot", "half_cheetah", "--preset", preset,
               "--steps", str(steps), "--seed", "1", "--out", d, "--quiet"]
        for s in sets:
            cmd += ["--set", s]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        wall = time.perf_counter() - t0
        rows = list(csv.DictReader(open(Path(d) / "progress.csv")))
        meta = json.load(open(Path(d) / "policy.json"))
    cfg = meta["ppo"]["cfg"]
    rollout = statistics.median(float(r["rollout_seconds"]) for r in rows[1:])
    update = statistics.median(float(r["update_seconds"]) for r in rows[1:])
    return cfg, rollout, update, wall, len(rows)


def layers(hidden, out):
    dims = [OBS] + list(hidden) + [out]
    return list(zip(dims[:-1], dims[1:]))


def update_flops(cfg):
    """FLOPs of one PPO update: per minibatch row, forward 2·i·o, backward 4·i·o (input and
    weight gradients) per layer, actor (output ACT) and critic (output 1)."""
    hidden = cfg["net"]["hidden"]
    per_row = sum(6 * i * o for i, o in layers(hidden, ACT) + layers(hidden, 1))
    batch = cfg["num_envs"] * cfg["num_steps"]
    minibatches = cfg["num_minibatches"]
    mb = batch // minibatches
    return per_row * mb * minibatches * cfg["update_epochs"], mb, minibatches


def blas_floor(cfg, threads, repeats=5):
    """Seconds NumPy's BLAS takes for the same products as one update (median of `repeats`)."""
    os.environ["OPENBLAS_NUM_THREADS"] = str(threads)
    import numpy as np

    hidden = cfg["net"]["hidden"]
    _, mb, minibatches = update_flops(cfg)
    rng = np.random.default_rng(0)
    shapes = layers(hidden, ACT) + layers(hidden, 1)
    mats = [(rng.standard_normal((mb, i), dtype=np.float32),
             rng.standard_normal((i, o), dtype=np.float32),
             rng.standard_normal((mb, o), dtype=np.float32)) for i, o in shapes]
    n = minibatches * cfg["update_epochs"]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            for x, w, g in mats:
                x @ w          # forward
                g @ w.T        # input gradient
                x.T @ g        # weight gradient
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=20480)
    ap.add_argument("--presets", default="half_cheetah,default")
    ap.add_argument("--set", action="append", default=[], dest="sets",
                    help="PRESET:KEY=VALUE, a --set line for one preset's run")
    ap.add_argument("--threads", type=int, default=1,
                    help="BLAS threads of the floor (our update runs actor and critic on the env "
                         "pool's threads: 1 with one env thread)")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    bin_path = ROOT / "target/release/irgail"
    if not bin_path.exists():
        sys.exit(f"{bin_path} missing: cargo build --release -p irgail first")
    out = []
    for preset in a.presets.split(","):
        sets = [s.split(":", 1)[1] for s in a.sets if s.split(":", 1)[0] == preset]
        cfg, rollout, update, wall, updates = run(bin_path, preset, a.steps, sets, a.threads)
        flops, mb, minibatches = update_flops(cfg)
        floor = blas_floor(cfg, a.threads)
        batch = cfg["num_envs"] * cfg["num_steps"]
        r = {
            "preset": preset,
            "sets": sets,
            "hidden": cfg["net"]["hidden"],
            "rollout_steps": batch,
            "minibatch": mb,
            "epochs": cfg["update_epochs"],
            "updates": updates,
            "steps_per_second": round(a.steps / wall),
            "rollout_s": round(rollout, 4),
            "update_s": round(update, 4),
            "update_share": round(update / (update + rollout), 3),
            "update_gflop": round(flops / 1e9, 3),
            "update_gflops_per_s": round(flops / update / 1e9, 2),
            "blas_floor_s": round(floor, 4),
            "blas_gflops_per_s": round(flops / floor / 1e9, 2),
            "update_vs_floor": round(floor / update, 3),
            "steps_per_second_if_update_at_floor": round(batch / (rollout + floor)),
        }
        print(json.dumps(r), flush=True)
        out.append(r)
    if a.out:
        a.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()

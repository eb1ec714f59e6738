"""Per-step cost from Python: irgail's Gymnasium env against Gymnasium's own v5 env, and
irgail's vector env against gymnasium.vector.SyncVectorEnv, on the same machine in one run.

Usage: .venv/bin/python bench/python_step.py [--family hopper] [--steps 20000] [--repeats 5]
(scripts/setup_python.sh installs the package and the pinned Gymnasium into .venv).
Random actions (pre-drawn), episodes reset when they end, the same workload for both sides;
the median over repeats, the two sides interleaved within each repeat.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import irgail

# Gymnasium's id of each family (Hopper-v5, ...), as irgail names it.
GYM_IDS = {name: f["gym_id"] for name, f in irgail.families().items()}


def time_single(env, actions) -> float:
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - t0) / len(actions)


def time_vector(venv, actions) -> float:
    venv.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    return (time.perf_counter() - t0) / (len(actions) * venv.num_envs)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--family", default="hopper")
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--num-envs", type=int, default=8)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--json", help="write the medians here")
    args = p.parse_args()
    gym_id, our_id = GYM_IDS[args.family], irgail.ENV_IDS[args.family]
    n = args.num_envs
    rng = np.random.default_rng(0)
    single_env = gym.make(gym_id)
    low, high = single_env.action_space.low, single_env.action_space.high
    acts = rng.uniform(low, high, (args.steps, len(low))).astype(np.float32)
    vsteps = max(args.steps // n, 1)
    vacts = rng.uniform(low, high, (vsteps, n, len(low))).astype(np.float32)

    cases = {
        f"gymnasium.make('{gym_id}')": lambda: time_single(gym.make(gym_id), acts),
        f"gymnasium.make('{our_id}')": lambda: time_single(gym.make(our_id), acts),
        f"{gym_id} unwrapped": lambda: time_single(gym.make(gym_id).unwrapped, acts),
        f"{our_id} unwrapped": lambda: time_single(gym.make(our_id).unwrapped, acts),
        f"SyncVectorEnv({n} x {gym_id})": lambda: time_vector(
            gym.vector.SyncVectorEnv([lambda: gym.make(gym_id)] * n), vacts),
        f"SyncVectorEnv({n} x {our_id})": lambda: time_vector(
            gym.vector.SyncVectorEnv([lambda: gym.make(our_id)] * n), vacts),
        f"irgail.RobotVectorEnv({n}, threads={args.threads})": lambda: time_vector(
            irgail.RobotVectorEnv(args.family, num_envs=n, threads=args.threads), vacts),
        f"irgail.RobotVectorEnv({n}, threads=1)": lambda: time_vector(
            irgail.RobotVectorEnv(args.family, num_envs=n, threads=1), vacts),
    }
    samples: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(args.repeats):
        for name, fn in cases.items():
            samples[name].append(fn())
    med = {k: statistics.median(v) for k, v in samples.items()}
    names = list(cases)
    print(f"{args.family}: {args.steps} steps x {args.repeats} repeats, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, irgail {irgail.__version__}")
    print(f"{'case':<48} {'us/step (median)':>17} {'min':>8} {'max':>8}")
    for k in names:
        v = samples[k]
        print(f"{k:<48} {med[k] * 1e6:>17.1f} {min(v) * 1e6:>8.1f} {max(v) * 1e6:>8.1f}")
    single = med[names[0]] / med[names[1]]
    raw = med[names[2]] / med[names[3]]
    vec = med[names[4]] / med[names[6]]
    print(f"single env (gymnasium.make) speed-up: {single:.2f}x; unwrapped: {raw:.2f}x")
    print(f"vector env of {n} vs SyncVectorEnv of {n} Gymnasium envs: {vec:.2f}x")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"family": args.family, "steps": args.steps, "repeats": args.repeats,
                       "median_us_per_step": {k: v * 1e6 for k, v in med.items()},
                       "single_speedup": single, "unwrapped_speedup": raw, "vector_speedup": vec}, f, indent=1)


if __name__ == "__main__":
    main()

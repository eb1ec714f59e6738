"""Gymnasium v5 env-step cost on this machine, for a side-by-side comparison with `irgail bench env`.

Same protocol as irgail's: default robots, uniform random actions (seed 1), reset on episode end,
`--steps` steps per measurement, median of `--repeats`. Prints a Markdown table of µs per step.
"""
import argparse
import statistics
import time

import gymnasium as gym
import numpy as np

ENVS = [
    ("inverted_pendulum", "InvertedPendulum-v5"),
    ("inverted_double_pendulum", "InvertedDoublePendulum-v5"),
    ("swimmer", "Swimmer-v5"),
    ("hopper", "Hopper-v5"),
    ("walker2d", "Walker2d-v5"),
    ("half_cheetah", "HalfCheetah-v5"),
]


def measure(env_id, steps):
    env = gym.make(env_id)
    env.action_space.seed(1)
    env.reset(seed=1)
    actions = [env.action_space.sample() for _ in range(steps)]
    t = time.perf_counter()
    for a in actions:
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return (time.perf_counter() - t) / steps * 1e6


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    print(f"Gymnasium {gym.__version__}, numpy {np.__version__}: µs per env step (median of {args.repeats})\n")
    print("| robot | Gymnasium µs/step |")
    print("|---|---|")
    for name, env_id in ENVS:
        t = statistics.median(measure(env_id, args.steps) for _ in range(args.repeats))
        print(f"| {name} | {t:.1f} |", flush=True)


if __name__ == "__main__":
    main()

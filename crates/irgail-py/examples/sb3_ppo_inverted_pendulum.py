"""Stable-Baselines3's PPO on an irgail robot that Gymnasium does not have: an inverted pendulum
with a pole twice as long and a motor of 0.8x the gear.

    scripts/setup_python.sh --with-sb3
    .venv/bin/python crates/irgail-py/examples/sb3_ppo_inverted_pendulum.py [--steps 100000] [--seed 0]

Prints the deterministic return over 10 evaluation episodes (1000 = balanced for the whole
episode) and writes it as JSON to --out.
"""
from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO

import irgail

CONFIG = {"pole_length": 2.0, "gear": 0.8}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--out", default="sb3_ppo_inverted_pendulum.json")
    args = p.parse_args()
    torch.set_num_threads(1)
    env = gym.make("irgail/InvertedPendulum-v0", config=CONFIG)
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0
    eval_env = gym.make("irgail/InvertedPendulum-v0", config=CONFIG)
    returns = []
    for e in range(args.episodes):
        obs, _ = eval_env.reset(seed=10_000 + e)
        done, total = False, 0.0
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, terminated, truncated, _ = eval_env.step(action)
            total += float(r)
            done = terminated or truncated
        returns.append(total)
    result = {
        "env": "irgail/InvertedPendulum-v0",
        "config": CONFIG,
        "steps": args.steps,
        "seed": args.seed,
        "train_seconds": round(train_s, 1),
        "eval_episodes": args.episodes,
        "return_mean": float(np.mean(returns)),
        "return_min": float(np.min(returns)),
        "irgail": irgail.__version__,
    }
    print(json.dumps(result))
    with open(args.out, "w") as f:
        json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()

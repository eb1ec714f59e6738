#!/usr/bin/env python3
"""How the policies of an experiment move: torso height, torso pitch and forward speed of every
expert (on its own robot) and every imitation run (on its target), from the joint positions
(`env.unwrapped.state()`), whatever the observation mode. For the planar runners (hopper,
walker2d, half_cheetah), whose qpos starts rootx, rootz, rooty.

    .venv/bin/python scripts/gait_stats.py EXPERIMENT_DIR [--episodes N] [--out FILE.json]

Prints one row per policy (mean and std over the episodes' steps) and the variant means, and
writes them as JSON. Deterministic actions, reset seeds 3_000_000 + episode (apart from the
evaluations').
"""
import argparse
import json
import math
import pathlib
import sys

import numpy as np

import gymnasium as gym
import irgail

IDS = {
    "hopper": "irgail/Hopper-v0",
    "walker2d": "irgail/Walker2d-v0",
    "half_cheetah": "irgail/HalfCheetah-v0",
}


def rollout(family, obs_mode, values, policy_dir, episodes):
    if not (policy_dir / "policy.safetensors").exists():
        return None
    env = gym.make(IDS[family], config=list(values), obs=obs_mode)
    policy = irgail.load_policy(str(policy_dir))
    z, pitch, vel, ret, flipped, lens = [], [], [], [], 0, []
    for ep in range(episodes):
        obs, _ = env.reset(seed=3_000_000 + ep)
        total, n, done = 0.0, 0, False
        x0 = env.unwrapped.state()[0][0]
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, r, term, trunc, _ = env.step(action)
            qpos, _qvel = env.unwrapped.state()
            z.append(qpos[1])
            pitch.append(qpos[2])
            total += r
            n += 1
            done = term or trunc
        x1 = env.unwrapped.state()[0][0]
        vel.append((x1 - x0) / (n * env.unwrapped.dt))
        ret.append(total)
        lens.append(n)
        # Upside down at the episode's end: the torso turned by more than a quarter turn.
        flipped += abs(math.remainder(pitch[-1], 2 * math.pi)) > math.pi / 2
    return {
        "return": float(np.mean(ret)),
        "length": float(np.mean(lens)),
        "speed": float(np.mean(vel)),
        "height_mean": float(np.mean(z)),
        "height_std": float(np.std(z)),
        "pitch_mean": float(np.mean(pitch)),
        "pitch_std": float(np.std(pitch)),
        "flipped_episodes": int(flipped),
        "episodes": episodes,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("experiment", type=pathlib.Path)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--out", type=pathlib.Path)
    args = ap.parse_args()
    exp = json.loads((args.experiment / "experiment.json").read_text())
    family, obs_mode = exp["family"], exp["obs"]
    if family not in IDS:
        sys.exit(f"gait_stats: family {family!r} is not a planar runner ({', '.join(IDS)})")
    rows = []
    for i, e in enumerate(exp["experts"]):
        r = rollout(family, obs_mode, e["values"], args.experiment / "experts" / f"expert_{i}",
                    args.episodes)
        if r:
            rows.append({"who": f"expert_{i}", "variant": "expert", **r})
    for mode, key in (("int", "interpolation"), ("ext", "extrapolation")):
        for t, target in enumerate(exp[key]):
            ref = args.experiment / "references" / f"{mode}_{t}"
            r = rollout(family, obs_mode, target["values"], ref, args.episodes)
            if r:
                rows.append({"who": f"{mode}_{t}/reference", "variant": "reference", **r})
            runs = args.experiment / "runs" / f"{mode}_{t}"
            for vdir in sorted(runs.glob("*")) if runs.exists() else []:
                for sdir in sorted(vdir.glob("seed_*")):
                    r = rollout(family, obs_mode, target["values"], sdir, args.episodes)
                    if r:
                        rows.append({"who": f"{mode}_{t}/{vdir.name}/{sdir.name}",
                                     "variant": vdir.name, "mode": mode, **r})
    keys = ["return", "speed", "height_mean", "height_std", "pitch_mean", "pitch_std"]
    print(f"{'policy':34} " + " ".join(f"{k:>11}" for k in keys) + "  flipped")
    for r in rows:
        print(f"{r['who']:34} " + " ".join(f"{r[k]:11.3f}" for k in keys)
              + f"  {r['flipped_episodes']}/{r['episodes']}")
    summary = {}
    for r in rows:
        g = (r["variant"], r.get("mode", "-"))
        summary.setdefault(g, []).append(r)
    print()
    for (variant, mode), rs in sorted(summary.items()):
        print(f"{variant + ' ' + mode:34} " + " ".join(
            f"{np.mean([x[k] for x in rs]):11.3f}" for k in keys)
            + f"  {sum(x['flipped_episodes'] for x in rs)}/{sum(x['episodes'] for x in rs)}")
    if args.out:
        args.out.write_text(json.dumps({"experiment": str(args.experiment), "rows": rows},
                                       indent=1) + "\n")


if __name__ == "__main__":
    main()

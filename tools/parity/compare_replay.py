#!/usr/bin/env python3
"""Replay a state + action sequence in Gymnasium and diff it against another implementation.

Usage (from the repo root, with the venv made by tools/parity/record.sh):

    tools/parity/.venv/bin/python tools/parity/compare_replay.py \
        --robot hopper --state STATE.json --actions ACTIONS.json --other OTHER.jsonl [--tol 1e-6]

STATE.json   = {"qpos": [...], "qvel": [...]}
ACTIONS.json = [[a0...], [a1...], ...]
OTHER.jsonl  = one JSON object per step, in order:
               {"obs": [...], "reward": r, "terminated": b, "truncated": b}
               ('-' reads it from stdin).

Gymnasium side, exactly as gymnasium does it: gymnasium.make(env_id) at default
kwargs (TimeLimit 1000 included), env.reset(seed=--reset-seed), then
env.unwrapped.set_state(qpos, qvel) (which calls mj_forward), then env.step(a)
for every action. Actions are cast to float32 like Box(float32).sample() gives
them (a warning is printed if that cast is not exact). The TimeLimit step
counter starts at --elapsed-steps (default 0, i.e. as right after reset), so
truncation at step 1000 lines up with an episode started from this state.

Prints the per-step max |obs diff| and |reward diff| and flag agreement, then
the overall maxima. Exit code 1 if a diff exceeds --tol, a flag differs, or the
number of steps differs; 0 otherwise.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

import gymnasium as gym
import numpy as np

ENV_IDS = {
    "inverted_pendulum": "InvertedPendulum-v5",
    "inverted_double_pendulum": "InvertedDoublePendulum-v5",
    "hopper": "Hopper-v5",
    "walker2d": "Walker2d-v5",
    "swimmer": "Swimmer-v5",
    "half_cheetah": "HalfCheetah-v5",
}


def load_json(path: str):
    with open(path) as f:
        return json.load(f)


def load_jsonl(path: str) -> list[dict]:
    f = sys.stdin if path == "-" else open(path)
    try:
        return [json.loads(line) for line in f if line.strip()]
    finally:
        if f is not sys.stdin:
            f.close()


def find_time_limit(env):
    e = env
    while True:
        if isinstance(e, gym.wrappers.TimeLimit):
            return e
        if not hasattr(e, "env"):
            return None
        e = e.env


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robot", required=True, choices=sorted(ENV_IDS))
    ap.add_argument("--state", required=True, help='JSON file {"qpos":[...],"qvel":[...]}')
    ap.add_argument("--actions", required=True, help="JSON file: list of action lists")
    ap.add_argument("--other", required=True, help="JSON-lines file from the other implementation, or '-'")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--reset-seed", type=int, default=0,
                    help="seed for the env.reset() done before set_state (default 0)")
    ap.add_argument("--elapsed-steps", type=int, default=0,
                    help="TimeLimit counter to start from (default 0)")
    ap.add_argument("--quiet", action="store_true", help="print only failing steps and the summary")
    args = ap.parse_args()

    state = load_json(args.state)
    actions = load_json(args.actions)
    other = load_jsonl(args.other)

    env = gym.make(ENV_IDS[args.robot])
    uw = env.unwrapped
    env.reset(seed=args.reset_seed)
    uw.set_state(np.asarray(state["qpos"], dtype=np.float64),
                 np.asarray(state["qvel"], dtype=np.float64))
    if args.elapsed_steps:
        tl = find_time_limit(env)
        if tl is None:
            print("no TimeLimit wrapper found; --elapsed-steps ignored", file=sys.stderr)
        else:
            tl._elapsed_steps = args.elapsed_steps

    n = min(len(actions), len(other))
    failed = False
    if len(actions) != len(other):
        print(f"step count differs: {len(actions)} actions, {len(other)} lines from the other side")
        failed = True

    max_obs = 0.0
    max_rew = 0.0
    flag_mismatches = 0
    inexact_cast = False
    for i in range(n):
        a64 = np.asarray(actions[i], dtype=np.float64)
        a = a64.astype(np.float32)
        if not inexact_cast and not np.array_equal(a.astype(np.float64), a64):
            print(f"warning: action {i} is not exactly representable in float32; cast anyway",
                  file=sys.stderr)
            inexact_cast = True
        obs, reward, terminated, truncated, _ = env.step(a)
        o = other[i]
        oo = np.asarray(o["obs"], dtype=np.float64)
        if oo.shape != obs.shape:
            d_obs = math.inf
        else:
            d = np.abs(obs - oo)
            d_obs = math.inf if np.isnan(d).any() else float(d.max(initial=0.0))
        d_rew = abs(float(reward) - float(o["reward"]))
        if math.isnan(d_rew):
            d_rew = math.inf
        flags_ok = bool(terminated) == bool(o["terminated"]) and bool(truncated) == bool(o["truncated"])
        bad = d_obs > args.tol or d_rew > args.tol or not flags_ok
        max_obs = max(max_obs, d_obs)
        max_rew = max(max_rew, d_rew)
        flag_mismatches += not flags_ok
        failed |= bad
        if bad or not args.quiet:
            flag_txt = "ok" if flags_ok else (
                f"MISMATCH gym(term={bool(terminated)},trunc={bool(truncated)}) "
                f"other(term={bool(o['terminated'])},trunc={bool(o['truncated'])})")
            print(f"step {i:4d}: obs {d_obs:.3e}  reward {d_rew:.3e}  flags {flag_txt}"
                  + ("  <-- FAIL" if bad else ""))

    print(f"overall ({n} steps, tol {args.tol:g}): max |obs diff| {max_obs:.3e}, "
          f"max |reward diff| {max_rew:.3e}, flag mismatches {flag_mismatches}")
    print("FAIL" if failed else "PASS")
    env.close()
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

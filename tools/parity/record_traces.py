#!/usr/bin/env python3
"""Record reference traces from Gymnasium's own v5 MuJoCo environments.

One gzip-compressed JSON file per robot is written to the output directory
(default: crates/irgail-robots/tests/data/parity/<robot>.json.gz). The Rust
parity tests replay the recorded initial states and actions and compare the
observations, rewards and termination flags. See tools/parity/README.md for
the schema. Run through tools/parity/record.sh so the pinned versions are used.
"""

from __future__ import annotations

import argparse
import gzip
import json
import math
import os
import sys

import gymnasium as gym
import mujoco
import numpy as np

ENVS = [
    ("InvertedPendulum-v5", "inverted_pendulum"),
    ("InvertedDoublePendulum-v5", "inverted_double_pendulum"),
    ("Hopper-v5", "hopper"),
    ("Walker2d-v5", "walker2d"),
    ("Swimmer-v5", "swimmer"),
    ("HalfCheetah-v5", "half_cheetah"),
]

STEPS_PER_POLICY = 1000
RESET_SEED_BASE = 1000
ACTION_SEED = 12345
SIZE_WARN_BYTES = 1_000_000

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEFAULT_OUT = os.path.join(REPO_ROOT, "crates", "irgail-robots", "tests", "data", "parity")


def flist(a) -> list:
    """numpy array -> nested list of Python floats (repr round-trips exactly)."""
    return np.asarray(a, dtype=np.float64).tolist()


def ilist(a) -> list:
    """numpy array (int / bool) -> nested list of Python ints."""
    return np.asarray(a).astype(np.int64).tolist()


def dump_model(model: mujoco.MjModel) -> dict:
    opt = model.opt
    return {
        "nq": int(model.nq),
        "nv": int(model.nv),
        "nu": int(model.nu),
        "nbody": int(model.nbody),
        "ngeom": int(model.ngeom),
        "njnt": int(model.njnt),
        "nsite": int(model.nsite),
        "opt": {
            "timestep": float(opt.timestep),
            "gravity": flist(opt.gravity),
            "density": float(opt.density),
            "viscosity": float(opt.viscosity),
            "integrator": int(opt.integrator),
            "solver": int(opt.solver),
            "iterations": int(opt.iterations),
            "tolerance": float(opt.tolerance),
            "ls_iterations": int(opt.ls_iterations),
            "cone": int(opt.cone),
            "impratio": float(opt.impratio),
            "jacobian": int(opt.jacobian),
            "noslip_iterations": int(opt.noslip_iterations),
            "disableflags": int(opt.disableflags),
            "enableflags": int(opt.enableflags),
        },
        "body_mass": flist(model.body_mass),
        "body_inertia": flist(model.body_inertia),
        "body_pos": flist(model.body_pos),
        "body_quat": flist(model.body_quat),
        "body_ipos": flist(model.body_ipos),
        "body_iquat": flist(model.body_iquat),
        "body_parentid": ilist(model.body_parentid),
        "geom_type": ilist(model.geom_type),
        "geom_bodyid": ilist(model.geom_bodyid),
        "geom_size": flist(model.geom_size),
        "geom_pos": flist(model.geom_pos),
        "geom_quat": flist(model.geom_quat),
        "geom_friction": flist(model.geom_friction),
        "geom_contype": ilist(model.geom_contype),
        "geom_conaffinity": ilist(model.geom_conaffinity),
        "geom_condim": ilist(model.geom_condim),
        "geom_margin": flist(model.geom_margin),
        "geom_solimp": flist(model.geom_solimp),
        "geom_solref": flist(model.geom_solref),
        "jnt_type": ilist(model.jnt_type),
        "jnt_bodyid": ilist(model.jnt_bodyid),
        "jnt_pos": flist(model.jnt_pos),
        "jnt_axis": flist(model.jnt_axis),
        "jnt_range": flist(model.jnt_range),
        "jnt_limited": ilist(model.jnt_limited),
        "jnt_stiffness": flist(model.jnt_stiffness),
        "jnt_margin": flist(model.jnt_margin),
        "qpos0": flist(model.qpos0),
        "qpos_spring": flist(model.qpos_spring),
        "dof_armature": flist(model.dof_armature),
        "dof_damping": flist(model.dof_damping),
        "actuator_gear": flist(np.asarray(model.actuator_gear).reshape(model.nu, -1)[:, 0]),
        "actuator_ctrlrange": flist(model.actuator_ctrlrange),
        "actuator_ctrllimited": ilist(model.actuator_ctrllimited),
        "actuator_trnid": ilist(np.asarray(model.actuator_trnid).reshape(model.nu, -1)[:, 0]),
        "site_pos": flist(np.asarray(model.site_pos).reshape(model.nsite, 3)),
        "totals": {"mass": float(mujoco.mj_getTotalmass(model))},
    }


def record_policy(env: gym.Env, policy: str) -> dict:
    uw = env.unwrapped
    action_dim = env.action_space.shape[0]
    trace: dict = {"policy": policy}
    if policy == "random":
        trace["action_seed"] = ACTION_SEED
        env.action_space.seed(ACTION_SEED)
    episodes = []
    total = 0
    k = 0
    while total < STEPS_PER_POLICY:
        reset_seed = RESET_SEED_BASE + k
        obs0, _info = env.reset(seed=reset_seed)
        ep = {
            "reset_seed": reset_seed,
            "qpos0": flist(uw.data.qpos.copy()),
            "qvel0": flist(uw.data.qvel.copy()),
            "obs0": flist(obs0),
            "actions": [],
            "obs": [],
            "rewards": [],
            "terminated": [],
            "truncated": [],
        }
        while True:
            if policy == "random":
                a = env.action_space.sample()
            else:
                a = np.zeros(action_dim, dtype=np.float32)
            assert a.dtype == np.float32, a.dtype
            obs, reward, terminated, truncated, _info = env.step(a)
            total += 1
            ep["actions"].append([float(x) for x in a])
            ep["obs"].append(flist(obs))
            ep["rewards"].append(float(reward))
            ep["terminated"].append(bool(terminated))
            ep["truncated"].append(bool(truncated))
            if terminated or truncated or total >= STEPS_PER_POLICY:
                break
        ep["qpos_final"] = flist(uw.data.qpos.copy())
        ep["qvel_final"] = flist(uw.data.qvel.copy())
        episodes.append(ep)
        k += 1
    assert total == STEPS_PER_POLICY
    trace["episodes"] = episodes
    return trace


def check_finite(x, path="") -> None:
    if isinstance(x, float):
        if not math.isfinite(x):
            raise ValueError(f"non-finite float at {path}")
    elif isinstance(x, dict):
        for k, v in x.items():
            check_finite(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            check_finite(v, f"{path}[{i}]")


def record_env(env_id: str, robot: str, out_dir: str) -> dict:
    env = gym.make(env_id)
    uw = env.unwrapped
    doc = {
        "env_id": env_id,
        "robot": robot,
        "versions": {
            "gymnasium": gym.__version__,
            "mujoco": mujoco.__version__,
            "numpy": np.__version__,
        },
        "frame_skip": int(uw.frame_skip),
        "dt": float(uw.dt),
        "model": dump_model(uw.model),
        "traces": [record_policy(env, "random"), record_policy(env, "zero")],
    }
    env.close()
    check_finite(doc)
    text = json.dumps(doc, separators=(",", ":"), allow_nan=False)
    # mtime=0 and no file name in the header: byte-identical output per run.
    data = gzip.compress(text.encode("utf-8"), compresslevel=9, mtime=0)
    path = os.path.join(out_dir, f"{robot}.json.gz")
    with open(path, "wb") as f:
        f.write(data)

    print(f"{env_id} -> {os.path.relpath(path, REPO_ROOT)} "
          f"({len(data)} bytes gz, {len(text)} bytes json)")
    for tr in doc["traces"]:
        eps = tr["episodes"]
        lens = [len(e["rewards"]) for e in eps]
        rets = [sum(e["rewards"]) for e in eps]
        ends = ["T" if e["terminated"][-1] else ("t" if e["truncated"][-1] else "-") for e in eps]
        print(f"  {tr['policy']:6s}: {len(eps)} episodes, {sum(lens)} steps")
        print("          " + ", ".join(f"{n}{c}:{r:.3f}" for n, c, r in zip(lens, ends, rets)))
    if len(data) >= SIZE_WARN_BYTES:
        print(f"  WARNING: {path} is {len(data)} bytes (>= {SIZE_WARN_BYTES})")
    return {"path": path, "bytes": len(data)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out-dir", default=DEFAULT_OUT)
    ap.add_argument("--only", nargs="*", help="robot names to record (default: all)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)

    print(f"gymnasium {gym.__version__}, mujoco {mujoco.__version__}, numpy {np.__version__}")
    print("legend: <steps><T=terminated|t=truncated|-=cut at step cap>:<return>")
    for env_id, robot in ENVS:
        if args.only and robot not in args.only:
            continue
        record_env(env_id, robot, args.out_dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Policies trained by irgail (`irgail train-expert`, `irgail imitate`) with Stable-Baselines3's
`predict` signature."""
from __future__ import annotations

import json
import os
from typing import Any

import numpy as np
from gymnasium import spaces

from . import _native
from ._robot import RobotInfo


class Policy(RobotInfo):
    """A trained policy with its frozen observation normalisation.

    `predict(observation, state=None, episode_start=None, deterministic=False)` returns
    `(actions, None)` like SB3: one observation `[obs]` gives one action `[act]`, a batch
    `[B, obs]` gives `[B, act]`; actions are float32, clipped to the robot's action space;
    stochastic actions come from the policy's own generator (seeded by `load_policy(seed=...)`).
    """

    def __init__(self, path: str | os.PathLike, seed: int = 0):
        self._native = _native.NativePolicy(os.fspath(path), seed)
        self.run = json.loads(self._native.run_json)
        env = _native.NativeEnv(self._native.family, self._native.config, self._native.obs_mode)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(env.obs_dim,), dtype=np.float64)
        self.action_space = spaces.Box(env.act_low.astype(np.float32), env.act_high.astype(np.float32), dtype=np.float32)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        batch = obs.reshape(1, -1) if single else obs
        acts = self._native.act(np.ascontiguousarray(batch), bool(deterministic))
        acts = acts.reshape(batch.shape[0], self._native.act_dim)
        return (acts[0] if single else acts), None

    def __repr__(self) -> str:
        return f"Policy({self.family} {self.config}, {self.obs_mode}, from {self._native.path})"


def load_policy(path: str | os.PathLike, seed: int = 0) -> Policy:
    """Loads the final policy of a run directory (or its latest checkpoint if it has not finished).

    Raises FileNotFoundError if the directory does not exist, ValueError if it holds no valid
    policy."""
    return Policy(path, seed)

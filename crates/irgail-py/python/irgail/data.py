"""irgail's transition datasets (`irgail collect`: demonstrations, representation data) in NumPy."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _native


@dataclass
class Dataset:
    """Transitions of one family, row-aligned.

    `observations`, `actions`, `next_observations` (before any reset) and `configs` (the robot's
    factors) are float32 `[N, ·]`; `rewards` float32 `[N]`; `terminated`, `truncated` bool `[N]`;
    `episode` and `robot` uint32 `[N]` (robot indexes `header["robots"]`, which records each robot's
    configuration, policy and seed).
    """

    observations: np.ndarray
    actions: np.ndarray
    next_observations: np.ndarray
    configs: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    episode: np.ndarray
    robot: np.ndarray
    header: dict[str, Any] = field(default_factory=dict)

    @property
    def dones(self) -> np.ndarray:
        """Whether each step ended its episode (terminated or truncated)."""
        return self.terminated | self.truncated

    def __len__(self) -> int:
        return len(self.observations)

    def to_imitation(self):
        """`imitation.data.types.Transitions` (the `imitation` package must be installed):
        obs, acts, next_obs and dones as above; each info holds the robot's configuration."""
        from imitation.data.types import Transitions

        names = self.header.get("config_names", [])
        infos = np.array([dict(zip(names, map(float, c))) for c in self.configs], dtype=object)
        return Transitions(
            obs=self.observations,
            acts=self.actions,
            infos=infos,
            next_obs=self.next_observations,
            dones=self.dones,
        )


def load_dataset(path: str | os.PathLike) -> Dataset:
    """Reads and validates a dataset file (`demos.safetensors`, `repr.safetensors`, ...).

    Raises FileNotFoundError if it does not exist, ValueError if it is not a valid irgail dataset
    (truncated, wrong tensors or shapes, non-finite values)."""
    d = dict(_native.load_dataset(os.fspath(path)))
    header = json.loads(d.pop("header"))
    return Dataset(header=header, **d)

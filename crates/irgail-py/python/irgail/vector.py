"""Robot instances of one family, stepped in parallel on Rust threads, as a Gymnasium `VectorEnv`.

Each sub-env may be a different robot (`configs`, e.g. from `irgail.sample_configs`). Autoreset
is Gymnasium's default next-step mode: the step after an episode ends resets that sub-env (its
action is ignored; reward 0, both flags false). Sub-env `i` has its own `np_random`, seeded
with `seed + i` on `reset(seed=seed)`, so a `RobotVectorEnv` gives the same arrays as
`gymnasium.vector.SyncVectorEnv` over `irgail.RobotEnv`s of the same robots.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native
from .envs import _FAMILIES, ResetNoise


class RobotVectorEnv(VectorEnv):
    """`num_envs` robots of `family`.

    Args:
        family: family name (or Gymnasium id).
        num_envs: number of sub-envs (default: `len(configs)`, else 1).
        config: one configuration for every sub-env, or
        configs: one configuration per sub-env (dicts, strings or factor sequences).
        obs: `angle` or `keypoint`.
        threads: Rust threads stepping the sub-envs (the caller's included).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        family: str,
        num_envs: int | None = None,
        config: Any = None,
        configs: Sequence[Any] | None = None,
        obs: str = "angle",
        threads: int = 2,
        **kwargs: Any,
    ):
        if kwargs.pop("render_mode", None) is not None:
            raise ValueError("the vector env does not render; render a single irgail.RobotEnv")
        kwargs.pop("max_episode_steps", None)  # episodes end at 1000 steps in every sub-env
        if kwargs:
            raise ValueError(f"unknown arguments {sorted(kwargs)}; valid: num_envs, config, configs, obs, threads")
        if configs is not None and config is not None:
            raise ValueError("give either config (the same robot everywhere) or configs (one per sub-env)")
        if configs is None:
            configs = [config] * (1 if num_envs is None else num_envs)
        elif num_envs is not None and num_envs != len(configs):
            raise ValueError(f"num_envs={num_envs} but {len(configs)} configs were given")
        configs = list(configs)
        self._native = _native.NativeVecEnv(family, configs, obs, threads)
        # One single env per robot for the reset noise and the spaces (they are never stepped).
        self._singles = [_native.NativeEnv(family, c, obs) for c in configs]
        self._noise = [ResetNoise(s) for s in self._singles]
        self._term_names = list(self._native.term_names)
        self.num_envs = self._native.num_envs
        first = self._singles[0]
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(first.obs_dim,), dtype=np.float64)
        low = np.max([s.act_low for s in self._singles], axis=0).astype(np.float32)
        high = np.min([s.act_high for s in self._singles], axis=0).astype(np.float32)
        self.single_action_space = spaces.Box(low=low, high=high, dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._np_randoms: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._obs = np.zeros((self.num_envs, first.obs_dim))

    @property
    def configs(self) -> list[dict[str, float]]:
        return [s.config for s in self._singles]

    @property
    def native(self):
        """The Rust vector env (`irgail._native.NativeVecEnv`)."""
        return self._native

    def _rng(self, i: int) -> np.random.Generator:
        if self._np_randoms[i] is None:
            self._np_randoms[i], _ = seeding.np_random()
        return self._np_randoms[i]

    def _reset_envs(self, indices: list[int]) -> np.ndarray:
        states = [self._noise[i].draw(self._rng(i)) for i in indices]
        qpos = np.stack([q for q, _ in states])
        qvel = np.stack([v for _, v in states])
        return self._native.set_states(indices, qpos, qvel)

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=seed)
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset got {len(seeds)} seeds for {self.num_envs} sub-envs")
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask must have shape ({self.num_envs},), got {mask.shape}")
        indices = [i for i in range(self.num_envs) if mask[i]]
        for i in indices:
            if seeds[i] is not None:
                self._np_randoms[i], _ = seeding.np_random(seeds[i])
        if indices:
            self._obs = self._obs.copy()
            self._obs[indices] = self._reset_envs(indices)
        self._autoreset[mask] = False
        return self._obs.copy(), {}

    def step(self, actions):
        actions = np.asarray(actions, dtype=np.float64)
        if actions.shape != self.action_space.shape:
            raise ValueError(f"actions must have shape {self.action_space.shape}, got {actions.shape}")
        skip = self._autoreset.copy()
        obs, rewards, terminated, truncated, unstable, terms, present = self._native.step(actions, skip)
        indices = np.flatnonzero(skip).tolist()
        if indices:
            obs[indices] = self._reset_envs(indices)
        self._obs = obs
        self._autoreset = terminated | truncated
        # `obs` is a fresh array each step: handed out without a copy.
        infos: dict[str, Any] = {}
        stepped = ~skip
        for j, name in enumerate(self._term_names):
            if present[:, j].any():
                infos[name] = terms[:, j]
                infos[f"_{name}"] = present[:, j]
        if stepped.any():
            infos["unstable"] = unstable
            infos["_unstable"] = stepped
        return obs, rewards, terminated, truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        pass


def _family_class(name: str, cls: str) -> type:
    def __init__(self, num_envs: int | None = None, **kwargs: Any):
        RobotVectorEnv.__init__(self, name, num_envs=num_envs, **kwargs)

    return type(f"{cls}VectorEnv", (RobotVectorEnv,), {"__init__": __init__, "__doc__": f"`{name}` robots."})


for _name, _cls in _FAMILIES:
    globals()[f"{_cls}VectorEnv"] = _family_class(_name, _cls)

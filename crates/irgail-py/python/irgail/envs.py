"""The six robot families as Gymnasium environments (`irgail/<Family>-v0`).

Semantics follow Gymnasium's v5 MuJoCo environments: `reset(seed=...)` seeds `self.np_random`
and draws the family's reset noise from it exactly as v5's `reset_model` does (so at the default
configuration, observations, rewards and flags equal `gymnasium.make("<Family>-v5")`'s for the
same seed and actions), `step` returns (obs, reward, terminated, truncated, info) with the reward
terms and the instability flag in `info`, and `unwrapped.set_state(qpos, qvel)` sets a state.
Episodes end at 1000 steps (truncated), as `gymnasium.make` does for v5.
"""
from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from . import _native
from ._robot import RobotInfo

# (family name, Gymnasium class name) -> registered as irgail/<Class>-v0.
_FAMILIES = [
    ("inverted_pendulum", "InvertedPendulum"),
    ("inverted_double_pendulum", "InvertedDoublePendulum"),
    ("hopper", "Hopper"),
    ("walker2d", "Walker2d"),
    ("swimmer", "Swimmer"),
    ("half_cheetah", "HalfCheetah"),
]
ENV_IDS = {name: f"irgail/{cls}-v0" for name, cls in _FAMILIES}

MAX_EPISODE_STEPS = 1000


class ResetNoise:
    """A robot's start state and its family's reset noise, read once from the Rust env."""

    def __init__(self, native):
        self.scale, self.normal_qvel = native.reset_noise
        self.init_qpos = native.init_qpos
        self.init_qvel = np.zeros(native.nv)
        self.nq, self.nv = native.nq, native.nv

    def draw(self, np_random: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """The start state of a new episode: `init_qpos` + U(-s, s), then `init_qvel` (zero) +
        U(-s, s) or s * N(0, 1), drawn in Gymnasium v5's order from `np_random`."""
        s = self.scale
        qpos = self.init_qpos + np_random.uniform(low=-s, high=s, size=self.nq)
        if self.normal_qvel:
            qvel = self.init_qvel + np_random.standard_normal(self.nv) * s
        else:
            qvel = self.init_qvel + np_random.uniform(low=-s, high=s, size=self.nv)
        return qpos, qvel


class RobotEnv(RobotInfo, gymnasium.Env):
    """One robot instance of a family.

    Args:
        family: `hopper`, `walker2d`, ... (or a Gymnasium id such as `Hopper-v5`).
        config: `{name: factor}` (missing names stay 1.0), a `"name=value,..."` string, or the
            full sequence of factors; factors are relative to Gymnasium's robot and must lie in
            the family's configuration space (`irgail.families()`).
        obs: `angle` (Gymnasium v5's observation) or `keypoint` (link end points and velocities).
        render_mode: `rgb_array` or None.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, family: str, config: Any = None, obs: str = "angle", render_mode: str | None = None):
        self._native = _native.NativeEnv(family, config, obs)
        self._noise = ResetNoise(self._native)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} is not supported; valid: rgb_array or None")
        self.render_mode = render_mode
        self.metadata = {"render_modes": ["rgb_array"], "render_fps": int(np.round(1.0 / self._native.dt))}
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self._native.obs_dim,), dtype=np.float64)
        self.action_space = spaces.Box(
            low=self._native.act_low.astype(np.float32), high=self._native.act_high.astype(np.float32), dtype=np.float32
        )

    # Gymnasium MujocoEnv-style attributes (family, config, obs_mode: RobotInfo).
    @property
    def dt(self) -> float:
        return self._native.dt

    @property
    def init_qpos(self) -> np.ndarray:
        return self._noise.init_qpos.copy()

    @property
    def init_qvel(self) -> np.ndarray:
        return self._noise.init_qvel.copy()

    @property
    def native(self):
        """The Rust environment (`irgail._native.NativeEnv`)."""
        return self._native

    def mjcf(self) -> str:
        """The MJCF generated for this robot."""
        return self._native.mjcf()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        qpos, qvel = self._noise.draw(self.np_random)
        return self._native.set_state(qpos, qvel), {}

    def step(self, action):
        obs, reward, terminated, truncated, info = self._native.step(np.asarray(action, dtype=np.float64))
        return obs, reward, terminated, truncated, info

    def set_state(self, qpos, qvel) -> None:
        """Sets the joint positions and velocities (as Gymnasium's MujocoEnv.set_state); the
        1000-step count restarts from here."""
        self._native.set_state(np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64))

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current (qpos, qvel)."""
        return self._native.state()

    def snapshot(self) -> str:
        """The simulation's whole state as JSON text (MuJoCo's mjSTATE_INTEGRATION: everything
        mj_step reads, the solver's warm start included; the 1000-step count; the observation).
        Gymnasium's `np_random`, which draws the reset noise, is not in it."""
        return self._native.snapshot()

    def restore(self, snapshot: str) -> np.ndarray:
        """Puts the simulation back into a `snapshot()` of the same robot and returns its
        observation; the steps that follow are those that followed the snapshot, bit for bit."""
        return self._native.restore(snapshot)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._native.render()
        return None


def _family_class(name: str, cls: str) -> type:
    def __init__(self, config: Any = None, obs: str = "angle", render_mode: str | None = None):
        RobotEnv.__init__(self, name, config=config, obs=obs, render_mode=render_mode)

    doc = f"The `{name}` family (Gymnasium's {cls}-v5 at the default configuration)."
    return type(f"{cls}Env", (RobotEnv,), {"__init__": __init__, "__doc__": doc})


for _name, _cls in _FAMILIES:
    globals()[f"{_cls}Env"] = _family_class(_name, _cls)


def register_envs() -> None:
    """Registers irgail/<Family>-v0 for every family (done on `import irgail`)."""
    for name, cls in _FAMILIES:
        env_id = ENV_IDS[name]
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"irgail.envs:{cls}Env",
            vector_entry_point=f"irgail.vector:{cls}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
        )

"""irgail for Python: robot families as Gymnasium environments, datasets and policies in NumPy.

    import gymnasium as gym
    import irgail                      # registers irgail/<Family>-v0
    env = gym.make("irgail/Hopper-v0", config={"torso_length": 1.5}, obs="keypoint")

The physics, the models generated from a configuration, datasets and policies are irgail's Rust
crates (`irgail._native`); this package only adapts them to Gymnasium's and NumPy's APIs.
"""
from __future__ import annotations

import ctypes as _ctypes
import importlib.util as _importlib_util
import os as _os


def _preload_mujoco() -> None:
    # The extension needs libmujoco.so.3.17.0; the `mujoco` wheel (a dependency) ships it. The
    # extension's rpath finds it beside this package; loading it here also covers other layouts
    # (editable installs, a different site-packages for mujoco).
    spec = _importlib_util.find_spec("mujoco")
    if spec is None or spec.origin is None:
        return
    lib = _os.path.join(_os.path.dirname(spec.origin), "libmujoco.so.3.17.0")
    if _os.path.exists(lib):
        _ctypes.CDLL(lib, mode=_ctypes.RTLD_GLOBAL)


_preload_mujoco()

from . import _native  # noqa: E402
from .data import Dataset, load_dataset  # noqa: E402
from .envs import ENV_IDS, RobotEnv, register_envs  # noqa: E402
from .families import families, sample_configs  # noqa: E402
from .policy import Policy, load_policy  # noqa: E402
from .vector import RobotVectorEnv  # noqa: E402

__version__ = _native.__version__

register_envs()

__all__ = [
    "ENV_IDS",
    "Dataset",
    "Policy",
    "RobotEnv",
    "RobotVectorEnv",
    "families",
    "load_dataset",
    "load_policy",
    "register_envs",
    "sample_configs",
]

"""The robot families' configuration spaces and the protocol's robot sampling."""
from __future__ import annotations

from . import _native


def families() -> dict[str, dict]:
    """Every family by name: Gymnasium id, parameters (name -> low, high, doc), observation sizes
    (angle and keypoint modes), action size, keypoint names."""
    out = {}
    for f in _native.families():
        f = dict(f)
        f["params"] = {p["name"]: {k: p[k] for k in ("low", "high", "doc")} for p in f["params"]}
        out[f["name"]] = f
    return out


def sample_configs(family: str, n: int, seed: int = 0, region: str = "inside") -> list[dict]:
    """`n` robots of `family` as {name: factor} dicts, drawn with `seed` as irgail's protocol does:
    `inside` the ball B (training robots, interpolation targets), `outside` it or
    `outside_spread` (extrapolation targets), or the whole `space`."""
    return list(_native.sample_configs(family, n, seed, region))

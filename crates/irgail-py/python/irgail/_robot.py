"""What every object backed by one Rust robot reports: its family, configuration, observation mode."""
from __future__ import annotations


class RobotInfo:
    """Mixin for classes whose `_native` has `family`, `config` and `obs_mode`."""

    _native: object

    @property
    def family(self) -> str:
        """The family's name."""
        return self._native.family

    @property
    def config(self) -> dict[str, float]:
        """The robot: {parameter: factor}."""
        return self._native.config

    @property
    def obs_mode(self) -> str:
        """`angle` or `keypoint`."""
        return self._native.obs_mode

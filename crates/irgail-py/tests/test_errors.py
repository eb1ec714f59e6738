"""Bad input gives a ValueError with the command-line program's message, never a crash."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import irgail
from conftest import cli_error


def test_out_of_range_configuration_has_the_cli_message():
    msg = cli_error("mjcf", "--robot", "hopper", "--config", "torso_length=9")
    with pytest.raises(ValueError) as e:
        gym.make("irgail/Hopper-v0", config={"torso_length": 9})
    assert str(e.value) == msg and "torso_length" in msg and "9" in msg


def test_unknown_parameter_has_the_cli_message():
    msg = cli_error("mjcf", "--robot", "walker2d", "--config", "foot_length=1.2")
    with pytest.raises(ValueError) as e:
        irgail.RobotEnv("walker2d", config="foot_length=1.2")
    assert str(e.value) == msg and "thigh_length" in msg


def test_unknown_family_and_mode():
    with pytest.raises(ValueError, match="hopper, walker2d"):
        irgail.RobotEnv("ant")
    with pytest.raises(ValueError, match="angle"):
        irgail.RobotEnv("hopper", obs="pixels")
    with pytest.raises(ValueError, match="must be a number"):
        irgail.RobotEnv("hopper", config={"torso_length": "long"})
    with pytest.raises(ValueError, match=r"2 configuration parameters \(torso_length, thigh_length\), got 3"):
        irgail.RobotEnv("hopper", config=[1.0, 1.0, 1.0])


def test_wrong_action_shape_and_nan():
    env = gym.make("irgail/Hopper-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action has 2 entries, the action space has dimension 3"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match="1-D array of 3 values"):
        env.step(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="action entry 1 is NaN; actions must be finite"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(ValueError, match="qvel has 5 entries"):
        env.set_state(env.init_qpos, np.zeros(5))
    # The env is still usable after the errors.
    obs, *_ = env.step(np.zeros(3))
    assert np.isfinite(obs).all()

"""The vector env against Gymnasium's own SyncVectorEnv, and through gymnasium.make_vec."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import irgail


@pytest.mark.parametrize("threads", [1, 2])
def test_vector_env_equals_sync_vector_env_of_the_same_robots(threads):
    configs = irgail.sample_configs("hopper", 4, seed=3)
    ours = irgail.RobotVectorEnv("hopper", configs=configs, threads=threads)
    ref = gym.vector.SyncVectorEnv([lambda c=c: irgail.RobotEnv("hopper", config=c) for c in configs])
    assert ours.metadata["autoreset_mode"] == ref.metadata["autoreset_mode"]
    a, _ = ours.reset(seed=11)
    b, _ = ref.reset(seed=11)
    np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(300):
        act = rng.uniform(-1, 1, (4, 3)).astype(np.float32)
        x, y = ours.step(act), ref.step(act)
        for u, v in zip(x[:4], y[:4]):
            np.testing.assert_array_equal(u, v)
        for key in ("reward_forward", "_reward_forward", "unstable", "_unstable"):
            np.testing.assert_array_equal(x[4][key], y[4][key], err_msg=key)
        resets += int((~y[4]["_reward_forward"]).sum())
    assert resets >= 4, "random actions end Hopper episodes: autoreset was exercised"


def test_make_vec_and_partial_reset():
    venv = gym.make_vec("irgail/InvertedPendulum-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        config={"pole_length": 2.0})
    assert isinstance(venv.unwrapped, irgail.RobotVectorEnv) and venv.num_envs == 3
    assert venv.unwrapped.configs == [{"pole_length": 2.0, "gear": 1.0}] * 3
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (3, 4)
    for _ in range(5):
        obs2, *_ = venv.step(np.full((3, 1), 0.5, dtype=np.float32))
    again, _ = venv.reset(seed=[None, 1, None], options={"reset_mask": np.array([False, True, False])})
    np.testing.assert_array_equal(again[[0, 2]], obs2[[0, 2]])
    single, _ = irgail.RobotEnv("inverted_pendulum", config={"pole_length": 2.0}).reset(seed=1)
    np.testing.assert_array_equal(again[1], single)


def test_vector_bad_input():
    venv = irgail.RobotVectorEnv("swimmer", num_envs=2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 2\)"):
        venv.step(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0.0, np.nan], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="num_envs=3 but 2 configs"):
        irgail.RobotVectorEnv("swimmer", num_envs=3, configs=[{}, {}])

"""The Gymnasium environments: Gymnasium's own checker, parity with Gymnasium's v5 envs, spaces,
configurations, rendering."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import irgail

FAMILIES = list(irgail.families())
# Gymnasium's id of each family (Hopper-v5, ...), as irgail names it.
GYM_IDS = {name: f["gym_id"] for name, f in irgail.families().items()}


def corners(family: str) -> list[dict]:
    params = irgail.families()[family]["params"]
    return [
        {},
        {n: p["low"] for n, p in params.items()},
        {n: p["high"] for n, p in params.items()},
    ]


@pytest.mark.parametrize("obs", ["angle", "keypoint"])
@pytest.mark.parametrize("family", FAMILIES)
def test_gymnasium_check_env_passes(family, obs):
    for config in corners(family):
        env = irgail.RobotEnv(family, config=config, obs=obs, render_mode="rgb_array")
        check_env(env, skip_render_check=False)


@pytest.mark.parametrize("family", FAMILIES)
def test_default_robot_equals_gymnasium_v5(family):
    """Same seed and actions: the same observations, rewards, flags and reward terms."""
    ref = gym.make(GYM_IDS[family])
    ours = gym.make(irgail.ENV_IDS[family])
    rng = np.random.default_rng(7)
    low, high = ref.action_space.low, ref.action_space.high
    episodes, steps, seed = 0, 0, 0
    while steps < 600 or episodes < 2:
        seed += 1
        a, _ = ref.reset(seed=seed)
        b, _ = ours.reset(seed=seed)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-6)
        for _ in range(400):
            act = rng.uniform(low, high).astype(np.float32)
            ra, rb = ref.step(act), ours.step(act)
            steps += 1
            np.testing.assert_allclose(rb[0], ra[0], rtol=0, atol=1e-6)
            assert abs(rb[1] - ra[1]) <= 1e-6
            assert (rb[2], rb[3]) == (ra[2], ra[3]), f"flags at step {steps}"
            for k, v in rb[4].items():
                if k.startswith("reward_"):
                    assert abs(v - ra[4][k]) <= 1e-6, k
            if ra[2] or ra[3]:
                break
        episodes += 1
    assert ours.spec.max_episode_steps == ref.spec.max_episode_steps == 1000


def test_spaces_follow_gymnasium_and_configuration():
    env = gym.make("irgail/Hopper-v0", config={"torso_length": 1.5}, obs="keypoint")
    assert env.observation_space.dtype == np.float64
    assert env.observation_space.shape == (irgail.families()["hopper"]["obs_dim_keypoint"],)
    assert env.action_space == gym.make("Hopper-v5").action_space
    assert env.unwrapped.config == {"torso_length": 1.5, "thigh_length": 1.0}
    # A longer torso changes the model: the first keypoint observation differs from the default's.
    o1, _ = env.reset(seed=0)
    o0, _ = gym.make("irgail/Hopper-v0", obs="keypoint").reset(seed=0)
    assert np.abs(o1 - o0).max() > 0.1


def test_config_forms_agree():
    a = irgail.RobotEnv("walker2d", config={"shank_length": 0.7})
    b = irgail.RobotEnv("walker2d", config="shank_length=0.7")
    c = irgail.RobotEnv("Walker2d-v5", config=[1.0, 0.7])
    assert a.mjcf() == b.mjcf() == c.mjcf() != irgail.RobotEnv("walker2d").mjcf()


def test_set_state_then_step_matches_gymnasium():
    ref = gym.make("Hopper-v5").unwrapped
    ours = gym.make("irgail/Hopper-v0").unwrapped
    ref.reset(seed=0)
    ours.reset(seed=0)
    qpos = ref.init_qpos + np.array([0.0, 0.02, 0.1, -0.2, 0.3, -0.1])
    qvel = np.linspace(-0.5, 0.5, 6)
    ref.set_state(qpos, qvel)
    ours.set_state(qpos, qvel)
    q, v = ours.state()
    np.testing.assert_array_equal(q, qpos)
    np.testing.assert_array_equal(v, qvel)
    act = np.array([0.3, -0.4, 0.5], dtype=np.float32)
    for _ in range(20):
        ra, rb = ref.step(act), ours.step(act)
        np.testing.assert_allclose(rb[0], ra[0], rtol=0, atol=1e-6)


def test_reset_seed_is_deterministic_and_seeds_differ():
    env = gym.make("irgail/HalfCheetah-v0")
    a, _ = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    c, _ = env.reset(seed=4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0


def test_render_returns_an_rgb_image_that_shows_the_robot():
    env = gym.make("irgail/InvertedDoublePendulum-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    # More than the background: several distinct colours.
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3
    env.unwrapped.set_state(env.unwrapped.init_qpos + np.array([0.0, 0.8, -0.8]), np.zeros(3))
    assert np.abs(env.render().astype(int) - frame.astype(int)).sum() > 0


def test_episodes_are_truncated_at_1000_steps():
    env = gym.make("irgail/Swimmer-v0")
    env.reset(seed=0)
    zero = np.zeros(2, dtype=np.float32)
    for t in range(1, 1001):
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated
        if truncated:
            break
    assert t == 1000


@pytest.mark.parametrize("family", FAMILIES)
def test_a_snapshot_continues_the_episode_bit_for_bit(family):
    env = irgail.RobotEnv(family, obs="keypoint")
    env.reset(seed=3)
    rng = np.random.default_rng(5)
    actions = rng.uniform(env.action_space.low, env.action_space.high, size=(80, env.action_space.shape[0]))
    for a in actions[:30]:
        env.step(a)
    snap = env.snapshot()

    def run():
        out = []
        for a in actions[30:]:
            obs, reward, terminated, truncated, _ = env.step(a)
            out.append((obs.tobytes(), reward, terminated, truncated))
            if terminated or truncated:
                break
        return out

    first = run()
    other = irgail.RobotEnv(family, obs="keypoint")
    other.reset(seed=11)
    env, fresh = other, env
    env.restore(snap)
    assert run() == first
    # Into another robot it is a ValueError naming both.
    params = irgail.families()[family]["params"]
    name, p = next(iter(params.items()))
    elsewhere = irgail.RobotEnv(family, config={name: p["high"]}, obs="keypoint")
    with pytest.raises(ValueError, match="it was taken from"):
        elsewhere.restore(snap)
    with pytest.raises(ValueError, match="JSON"):
        fresh.restore("not json")

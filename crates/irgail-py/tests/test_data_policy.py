"""Datasets and policies written by the CLI, read from Python; the configuration spaces."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import irgail
from conftest import run_cli


def test_families_list_the_papers_configuration_spaces():
    fams = irgail.families()
    assert sorted(fams) == sorted(irgail.ENV_IDS)
    assert fams["hopper"]["params"]["torso_length"]["low"] == 0.5
    assert fams["hopper"]["params"]["thigh_length"]["high"] == 3.0
    assert set(fams["swimmer"]["params"]) == {"head_length", "body_length", "tail_length"}
    assert fams["half_cheetah"]["act_dim"] == 6 and fams["hopper"]["obs_dim_angle"] == 11


def test_sample_configs_inside_the_ball_and_outside():
    space = irgail.families()["inverted_double_pendulum"]["params"]
    norm = lambda c: np.array([(c[n] - p["low"]) / (p["high"] - p["low"]) for n, p in space.items()])
    inside = irgail.sample_configs("inverted_double_pendulum", 20, seed=1)
    outside = irgail.sample_configs("inverted_double_pendulum", 20, seed=1, region="outside")
    assert all(np.linalg.norm(norm(c) - 0.5) <= 0.2 for c in inside)
    assert all(np.linalg.norm(norm(c) - 0.5) >= 0.35 for c in outside)
    assert inside == irgail.sample_configs("inverted_double_pendulum", 20, seed=1)


def test_dataset_arrays_match_their_header(data_dir):
    demos = irgail.load_dataset(data_dir / "demos.safetensors")
    n = len(demos)
    assert demos.observations.shape == (n, 4) and demos.actions.shape == (n, 1)
    assert demos.configs.shape == (n, 2) and demos.rewards.shape == (n,)
    assert demos.header["family"] == "inverted_pendulum"
    assert demos.header["config_names"] == ["pole_length", "gear"]
    # Every row's configuration is its robot's, as the header records it.
    for r, src in enumerate(demos.header["robots"]):
        rows = demos.robot == r
        np.testing.assert_allclose(demos.configs[rows], np.tile(src["config"], (rows.sum(), 1)), rtol=1e-6)
    np.testing.assert_allclose(demos.configs[0], [1.5, 1.0])
    # Within an episode, the next observation is the following row's observation.
    same = (demos.episode[1:] == demos.episode[:-1]) & ~demos.dones[:-1]
    np.testing.assert_array_equal(demos.next_observations[:-1][same], demos.observations[1:][same])
    assert demos.dones.sum() == len(np.unique(demos.episode)) == 3


def test_corrupt_or_missing_dataset_is_a_clear_error(data_dir, tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.safetensors does not exist"):
        irgail.load_dataset(tmp_path / "nothing.safetensors")
    cut = tmp_path / "cut.safetensors"
    cut.write_bytes((data_dir / "demos.safetensors").read_bytes()[:500])
    with pytest.raises(ValueError, match="cut.safetensors: not a valid safetensors file"):
        irgail.load_dataset(cut)


def test_policy_balances_its_robot_in_the_gymnasium_env(expert_dir):
    policy = irgail.load_policy(expert_dir)
    assert policy.family == "inverted_pendulum" and policy.config == {"pole_length": 1.5, "gear": 1.0}
    env = gym.make("irgail/InvertedPendulum-v0", config=policy.config)
    returns = []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            action, state = policy.predict(obs, deterministic=True)
            assert state is None and action.shape == (1,) and action.dtype == np.float32
            obs, r, terminated, truncated, _ = env.step(action)
            total += r
            done = terminated or truncated
        returns.append(total)
    # The CLI's own evaluation of the same policy on the same robot.
    cli = run_cli("evaluate", "--policy", str(expert_dir), "--episodes", "3", "--deterministic").stdout
    cli_return = float(cli.split("return ")[1].split(" ")[0])
    assert cli_return >= 900, cli
    assert min(returns) >= 900, returns


def test_predict_batches_clips_and_reproduces(expert_dir):
    policy = irgail.load_policy(expert_dir, seed=5)
    obs = np.random.default_rng(0).normal(size=(6, 4))
    batch, _ = policy.predict(obs, deterministic=True)
    rows = np.stack([policy.predict(o, deterministic=True)[0] for o in obs])
    # float32 matrix products of a batch and of single rows may differ in the last bit.
    np.testing.assert_allclose(batch, rows, rtol=1e-5, atol=1e-6)
    huge, _ = policy.predict(np.full(4, 1e6), deterministic=True)
    assert policy.action_space.contains(huge)
    a1, _ = irgail.load_policy(expert_dir, seed=5).predict(obs)
    a2, _ = irgail.load_policy(expert_dir, seed=5).predict(obs)
    np.testing.assert_array_equal(a1, a2)
    assert np.abs(a1 - batch).max() > 0, "stochastic actions differ from the mean"
    with pytest.raises(ValueError, match=r"shape \(batch, 4\)"):
        policy.predict(np.zeros((2, 5)))
    with pytest.raises(ValueError, match="finite"):
        policy.predict(np.array([0.0, np.nan, 0.0, 0.0]))


def test_missing_or_empty_policy_dir_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        irgail.load_policy(tmp_path / "absent")
    with pytest.raises(ValueError, match="holds no policy"):
        irgail.load_policy(tmp_path)

"""Shared fixtures: the repository's `irgail` binary and a small trained policy with its data."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
os.environ.setdefault("MUJOCO_GL", "disable")


def irgail_binary() -> Path:
    exe = REPO / "target" / "release" / "irgail"
    if not exe.exists():
        pytest.fail(f"{exe} is missing: build it with `cargo build --release -p irgail` (./test.sh does)")
    return exe


def run_cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run([str(irgail_binary()), *args], capture_output=True, text=True, check=check)


def cli_error(*args: str) -> str:
    """The message the CLI prints for a bad invocation (without its `error: ` prefix)."""
    p = run_cli(*args, check=False)
    assert p.returncode != 0, p.stdout
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("error: "), p.stderr
    return line[len("error: "):]


@pytest.fixture(scope="session")
def expert_dir(tmp_path_factory) -> Path:
    """A PPO expert trained by the CLI on a non-default inverted pendulum (25k steps balance it)."""
    out = tmp_path_factory.mktemp("expert") / "ip"
    run_cli("train-expert", "--robot", "inverted_pendulum", "--config", "pole_length=1.5",
            "--steps", "25000", "--seed", "1", "--out", str(out))
    return out


@pytest.fixture(scope="session")
def data_dir(tmp_path_factory, expert_dir) -> Path:
    out = tmp_path_factory.mktemp("data")
    run_cli("collect", "--robot", "inverted_pendulum", "--experts", str(expert_dir), "--out", str(out),
            "--trajectories", "3", "--random-robots", "2", "--random-steps", "300",
            "--expert-repr-steps", "200", "--negative-steps", "100", "--seed", "4")
    return out

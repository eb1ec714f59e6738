#!/usr/bin/env bash
# The test suite, in release mode (learning and physics tests need optimised code), then the
# Python package's tests (pytest, in .venv). Installs what it needs (MuJoCo 3.17.0 from PyPI, the
# Python package and its pinned test requirements) first. Extra arguments go to `cargo test`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
./scripts/setup_mujoco.sh
cargo test --release --workspace "$@"
./scripts/setup_python.sh
MUJOCO_GL=disable .venv/bin/python -m pytest -q -p no:cacheprovider crates/irgail-py/tests

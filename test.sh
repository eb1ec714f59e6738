#!/usr/bin/env bash
# The test suite, in release mode (learning and physics tests need optimised code).
# Installs what it needs (MuJoCo 3.17.0 from PyPI) first. Extra arguments go to `cargo test`.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
./scripts/setup_mujoco.sh
exec cargo test --release --workspace "$@"

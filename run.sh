#!/usr/bin/env bash
# The main job on its built-in default. Installs what it needs (MuJoCo 3.17.0 from PyPI) first.
# Extra arguments go to the irgail binary, e.g. ./run.sh robots, ./run.sh --help.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
./scripts/setup_mujoco.sh
cargo build --release --quiet -p irgail
exec ./target/release/irgail "$@"

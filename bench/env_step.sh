#!/usr/bin/env bash
# Env-step benchmark, in one run: irgail's env step against raw mj_step (and its vectorised env on
# 2 threads against 1), then Gymnasium 1.4.0's own v5 envs on the same machine.
# Usage: bench/env_step.sh [STEPS] [REPEATS]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
steps=${1:-20000}
repeats=${2:-5}
cd "$root"
./scripts/setup_mujoco.sh
cargo build --release --quiet -p irgail
echo "commit $(git rev-parse --short HEAD), $(nproc) cores, $(date -u +%F)"
./target/release/irgail bench env --steps "$steps" --repeats "$repeats"
venv="$root/tools/parity/.venv"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet -r "$root/tools/parity/requirements.txt"
fi
echo
"$venv/bin/python" "$root/bench/gym_env_step.py" --steps "$steps" --repeats "$repeats"

#!/usr/bin/env bash
# Record Gymnasium v5 MuJoCo reference traces for the Rust parity tests.
# Usage: tools/parity/record.sh   (works from any current directory)
# Env: PYTHON=python3.11 to choose the interpreter used to create the venv.
set -euo pipefail

SCRIPT_DIR="$(cd -- "$(dirname -- "${BASH_SOURCE[0]}")" && pwd)"
REPO_ROOT="$(cd -- "${SCRIPT_DIR}/../.." && pwd)"
VENV="${SCRIPT_DIR}/.venv"
OUT_DIR="${REPO_ROOT}/crates/irgail-robots/tests/data/parity"
PYTHON="${PYTHON:-python3}"

if [[ ! -x "${VENV}/bin/python" ]]; then
    echo "creating venv at ${VENV}"
    "${PYTHON}" -m venv "${VENV}"
fi

"${VENV}/bin/python" -m pip install --disable-pip-version-check -q -r "${SCRIPT_DIR}/requirements.txt"

mkdir -p "${OUT_DIR}"
# No rendering is done; keep MuJoCo from probing for a GL context.
export MUJOCO_GL="${MUJOCO_GL:-disable}"
"${VENV}/bin/python" "${SCRIPT_DIR}/record_traces.py" --out-dir "${OUT_DIR}" "$@"

#!/usr/bin/env bash
# Builds the `irgail` Python package (crates/irgail-py, PyO3 + maturin) and installs it into the
# virtual environment .venv at the repository root (created if missing), with its pinned test
# requirements. Usage: scripts/setup_python.sh [--with-sb3]   (PYTHON=python3.11 picks the interpreter)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
./scripts/setup_mujoco.sh
PYTHON="${PYTHON:-python3}"
VENV=.venv
if [[ ! -x "$VENV/bin/python" ]]; then
    echo "creating $VENV"
    "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --disable-pip-version-check -q -r crates/irgail-py/requirements-dev.txt
if [[ "${1:-}" == "--with-sb3" ]]; then
    "$VENV/bin/python" -m pip install --disable-pip-version-check -q -r crates/irgail-py/requirements-sb3.txt
fi
rm -rf target/wheels
# The wheel links against the mujoco wheel's libmujoco.so.3.17.0 (a dependency): no bundling.
(cd crates/irgail-py && VIRTUAL_ENV="$PWD/../../$VENV" "../../$VENV/bin/maturin" build --release \
    --interpreter "../../$VENV/bin/python" --auditwheel skip --compatibility linux -o ../../target/wheels -q)
"$VENV/bin/python" -m pip install --disable-pip-version-check -q --force-reinstall --no-deps target/wheels/irgail-*.whl
echo "irgail $("$VENV/bin/python" -c 'import irgail; print(irgail.__version__)') installed in $VENV"

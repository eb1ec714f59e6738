#!/usr/bin/env bash
# Fetches MuJoCo 3.17.0's shared library and headers from the official `mujoco==3.17.0` wheel on PyPI
# into third_party/mujoco (git-ignored), checks the wheel's sha256 and creates the `libmujoco.so` link
# that the `mujoco-rs` build script looks for. Idempotent: does nothing when the library is in place.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
dest="$root/third_party/mujoco"
lib="$dest/lib/libmujoco.so.3.17.0"
wheel_sha=d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874
lib_sha=23496b023ee80fb61ab71167e94bc649f9941710fde96b18bb8204fb332523ad

if [ -f "$lib" ] && [ -L "$dest/lib/libmujoco.so" ] && [ -f "$dest/include/mujoco/mujoco.h" ]; then
  exit 0
fi
python=$(command -v python3 || command -v python) || { echo "setup_mujoco: python3 with pip is needed to fetch the MuJoCo wheel" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "setup_mujoco: downloading mujoco==3.17.0 wheel from PyPI" >&2
"$python" -m pip download --quiet --no-deps --only-binary=:all: \
  --platform manylinux_2_28_x86_64 --python-version 3.11 mujoco==3.17.0 -d "$tmp"
whl=$(ls "$tmp"/mujoco-3.17.0-*.whl)
got=$(sha256sum "$whl" | cut -d' ' -f1)
if [ "$got" != "$wheel_sha" ]; then
  echo "setup_mujoco: sha256 of $(basename "$whl") is $got, expected $wheel_sha" >&2
  exit 1
fi
"$python" - "$whl" "$tmp/x" <<'PY'
import sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    for n in z.namelist():
        if n == "mujoco/libmujoco.so.3.17.0" or n.startswith("mujoco/include/mujoco/"):
            z.extract(n, sys.argv[2])
PY
got=$(sha256sum "$tmp/x/mujoco/libmujoco.so.3.17.0" | cut -d' ' -f1)
if [ "$got" != "$lib_sha" ]; then
  echo "setup_mujoco: sha256 of libmujoco.so.3.17.0 is $got, expected $lib_sha" >&2
  exit 1
fi
rm -rf "$dest"
mkdir -p "$dest/lib"
mv "$tmp/x/mujoco/include" "$dest/include"
mv "$tmp/x/mujoco/libmujoco.so.3.17.0" "$lib"
ln -s libmujoco.so.3.17.0 "$dest/lib/libmujoco.so"
echo "setup_mujoco: MuJoCo 3.17.0 installed in third_party/mujoco" >&2

#!/usr/bin/env bash
# The Python package in CI (issue 22): a venv, the registries' maturin, numpy, pytest and
# bsk (Basilisk), the package built and installed by `pip install ./python`, then pytest.
#
# The wheel is built with CARGO_TARGET_DIR at the repository's target/ (unless set), with
# the workspace's release profile: the dependencies `cargo build --release` already built
# there are reused. The tests compare with target/release/tst-sim (built if missing).
# Call from .ci/run after the smoke run of `cargo run --release -p tst-sim`.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$repo/target}"
venv="${TST_PY_VENV:-$CARGO_TARGET_DIR/python-venv}"
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
  "$python" -m venv "$venv"
fi
# the build backend runs `maturin` from PATH
export PATH="$venv/bin:$PATH"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet maturin numpy pytest bsk
start=$(date +%s)
# the venv's maturin, not a second download in an isolated build environment
"$venv/bin/python" -m pip install --quiet --no-build-isolation --force-reinstall --no-deps ./python
echo "python: wheel built and installed in $(( $(date +%s) - start )) s"
"$venv/bin/python" -c "import tst, Basilisk; print('tst', tst.__file__); print('Basilisk', Basilisk.__file__)"
# from the repository root: python/ itself on sys.path would shadow the installed package
"$venv/bin/python" -m pytest python/tests -q -rs

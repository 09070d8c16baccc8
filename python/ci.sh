#!/usr/bin/env bash
# The Python package's check: builds the wheel into a fresh virtual environment (`pip install .`,
# as a user would), builds the CLI the results are compared with, and runs the pytest suite.
# Ray is installed when possible; its tests skip without it. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${QUADGRASP_VENV:-$(mktemp -d)/venv}"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --upgrade pip
"$venv/bin/python" -m pip install -q . pytest trimesh
"$venv/bin/python" -m pip install -q ray || echo "python/ci.sh: ray could not be installed; its tests skip" >&2
# the simulator check of `quadgrasp mjcf` scenes (python/tests/test_mjcf.py)
"$venv/bin/python" -m pip install -q mujoco || echo "python/ci.sh: mujoco could not be installed; its tests skip" >&2
cargo build --release --bin quadgrasp
export QUADGRASP_CLI="${CARGO_TARGET_DIR:-$PWD/target}/release/quadgrasp"
set +e
"$venv/bin/python" -m pytest python/tests -q -p no:cacheprovider
rc=$?
set -e
if [ "$rc" -eq 5 ]; then
    echo "python/ci.sh: pytest collected no tests" >&2
    exit 1
fi
exit "$rc"

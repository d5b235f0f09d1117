#!/usr/bin/env bash
# The Python package's tests: a virtual environment of its own (target/python-venv), the build
# tools and test dependencies from PyPI, `pip install ./python` (maturin builds the native module),
# then pytest, the doctests of the package included. Run from anywhere; ../test.sh calls it.
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${CDPR_VENV:-target/python-venv}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
# The build backend runs `maturin` from PATH.
export PATH="$PWD/$venv/bin:$PATH"
"$venv/bin/python" -m pip install -q --disable-pip-version-check \
    "maturin>=1.7,<2" "numpy>=1.21" "scipy>=1.9" "dask[distributed]>=2023.1" "pytest>=7"
"$venv/bin/python" -m pip install -q --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps ./python
# The command line the tests compare against (built by `cargo test --release` or here).
cargo build --release -q
export CDPR_BOUNDARY_BIN="$PWD/target/release/cdpr-boundary"
"$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests --doctest-modules "$venv"/lib/python*/site-packages/cdpr_boundary/__init__.py

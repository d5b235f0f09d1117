import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the command line (the binary run-tests.sh built) in a folder, returns the result."""
    binary = os.environ.get("CDPR_BOUNDARY_BIN", str(ROOT / "target" / "release" / "cdpr-boundary"))
    if not os.path.exists(binary):
        pytest.fail(f"the command line is not built at {binary} (cargo build --release)")

    def run(args, cwd, input=None):
        return subprocess.run([binary, *args], cwd=cwd, input=input, capture_output=True, text=True)

    return run

"""Fixtures of the Python module's tests (run by ctest: python.* with PYTHONPATH, CEDAR_CLI and
CEDAR_SOURCE_DIR set by python/CMakeLists.txt). The `cedar` program is the oracle: what the
module returns must equal what the CLI prints or writes for the same input."""

import json
import os
import pathlib
import subprocess

import pytest

import cedar

SOURCE_DIR = pathlib.Path(os.environ.get("CEDAR_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
EXAMPLES = SOURCE_DIR / "examples"


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("CEDAR_CLI")
    if not path or not os.path.exists(path):
        pytest.fail("CEDAR_CLI must name the built cedar program (ctest sets it)")

    def run(*args, expect_ok=True):
        r = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        if expect_ok and r.returncode != 0:
            raise AssertionError(f"cedar {' '.join(map(str, args))} failed ({r.returncode}):\n"
                                 f"{r.stdout}\n{r.stderr}")
        return r

    return run


@pytest.fixture(scope="session")
def dump(cli):
    def run(path):
        return json.loads(cli("dump", path, "--json").stdout)

    return run


@pytest.fixture(scope="session")
def examples():
    return EXAMPLES

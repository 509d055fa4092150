"""Fixtures of the climbsim Python tests.

ctest runs them through run_pytest.sh, which puts the built module on
PYTHONPATH and names the CLI in CLIMBSIM: several tests check that the
module gives what the CLI gives for the same input.
"""

import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    """Runs the climbsim CLI: cli("dataset", "exp1", ...) -> CompletedProcess."""
    binary = os.environ.get("CLIMBSIM")
    if not binary:
        pytest.fail("CLIMBSIM is not set: run the tests through ctest "
                    "(tests/python/run_pytest.sh)")

    def run(*args, check=True):
        done = subprocess.run([binary, *map(str, args)], capture_output=True,
                              text=True)
        if check and done.returncode != 0:
            raise AssertionError(f"climbsim {' '.join(map(str, args))} exited "
                                 f"{done.returncode}: {done.stderr}")
        return done

    return run


def files_of(folder):
    """{relative path: bytes} of every file under folder."""
    out = {}
    for root, _, names in os.walk(folder):
        for name in names:
            path = os.path.join(root, name)
            with open(path, "rb") as f:
                out[os.path.relpath(path, folder)] = f.read()
    return out

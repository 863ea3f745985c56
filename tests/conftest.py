"""Shared fixtures. Compiled loops are memoised per process, so scenes are built once per session."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# under pytest-xdist (one worker per core, pyproject.toml), one numba thread per worker and per
# process a test starts: two workers' parallel loops on two threads each would oversubscribe the
# cores. Set before any test module imports numba, which reads it once.
if os.environ.get("PYTEST_XDIST_WORKER"):
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def run_cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run ``python -m sphvof ARGS`` as a user would; return the completed process."""
    return subprocess.run([sys.executable, "-m", "sphvof", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT, env=os.environ | {"PYTHONUNBUFFERED": "1"})


@pytest.fixture(scope="session")
def cli():
    return run_cli

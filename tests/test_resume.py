"""Checkpoints: a run killed (SIGKILL) after a checkpoint and resumed with ``--resume`` ends with
the same result as an uninterrupted run, bit for bit: the loops are deterministic (no atomic
reductions; a stable sort) and the resumed run stops at the same events, so it takes the same
time steps. Real processes, a real kill."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import meshio
import numpy as np
import pytest

DAM_BREAK = ["-m", "sphvof", "run", "dam_break", "--set", "numerics.dx=0.008", "--set", "numerics.end_time=0.3",
             "--set", "numerics.checkpoint_interval=0.1", "--quiet"]
# the constant-head sluice: the inflow buffer's event hook adds, releases and absorbs particles
CONSTANT_HEAD = ["-m", "sphvof", "run", "sluice_gate", "--preset", "constant_head", "--set", "numerics.dx=0.5",
                 "--set", "numerics.end_time=4.0", "--set", "numerics.checkpoint_interval=1.0", "--quiet"]


def _env():
    env = dict(os.environ)
    env.setdefault("NUMBA_NUM_THREADS", "2")
    return env


@pytest.mark.parametrize("ARGS", [DAM_BREAK, CONSTANT_HEAD], ids=["dam_break", "constant_head"])
def test_killed_run_resumes_to_the_same_result(tmp_path, ARGS):
    end = float(next(a for a in ARGS if a.startswith("numerics.end_time=")).split("=")[1])
    a, b = tmp_path / "a", tmp_path / "b"
    subprocess.run([sys.executable, *ARGS, "--out", str(a)], check=True, env=_env())
    proc = subprocess.Popen([sys.executable, *ARGS, "--out", str(b)], env=_env())
    marker = tmp_path / ".b.partial" / "resume.pkl"
    deadline = time.time() + 300
    while not marker.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    assert not b.exists(), "the killed run must not leave a final folder"
    assert marker.exists(), "the killed run left no checkpoint"
    subprocess.run([sys.executable, *ARGS, "--out", str(b), "--resume"], check=True, env=_env())
    meta = json.loads((b / "meta.json").read_text())
    assert meta["resumed_at"], "the second run did not resume"
    assert 0.0 < meta["resumed_at"][0] < end
    assert not (tmp_path / ".b.partial").exists()
    for name in ("sections.csv", "probes.csv", "fronts.csv", "volumes.csv"):
        assert (a / name).read_text() == (b / name).read_text(), name
    last = sorted((a / "particles").glob("*.vtu"))[-1].name
    ma, mb = meshio.read(a / "particles" / last), meshio.read(b / "particles" / last)
    assert np.array_equal(ma.points, mb.points)
    for key in ma.point_data:
        assert np.array_equal(ma.point_data[key], mb.point_data[key]), key

"""``sphvof doctor`` tells the truth: OpenFOAM is judged by a real interFoam run of a small tank
(not by a version string), and any failed row makes the command exit non-zero. A fake
``interFoam`` first on PATH (a banner, exit 0) is found out."""
from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from foam_cases import selfcheck

pytestmark = pytest.mark.foam

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _doctor(env_extra: dict | None = None) -> subprocess.CompletedProcess:
    env = os.environ | {"NUMBA_NUM_THREADS": "1"} | (env_extra or {})
    return subprocess.run([sys.executable, "-m", "sphvof", "doctor"], capture_output=True, text=True,
                          timeout=120, cwd=ROOT, env=env)


def _fake_bin(tmp_path, script: str):
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    exe = bin_ / "interFoam"
    exe.write_text("#!/bin/sh\n" + script)
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    return {"PATH": f"{bin_}{os.pathsep}{os.environ['PATH']}"}


def test_interfoam_selfcheck_runs_the_tank(tmp_path):
    res = selfcheck.interfoam_test(workdir=tmp_path)
    assert res["ok"], res["detail"]
    end = selfcheck.TANK_STEPS * selfcheck.TANK_DT
    assert res["t_end"] == pytest.approx(end)
    assert (tmp_path / f"{end:g}" / "alpha.water").is_file(), "no fields written at the end time"
    lo, hi = res["alpha_range"]
    assert -1e-6 <= lo and hi <= 1 + 1e-6
    assert abs(res["volume_change"]) < 1e-6
    assert res["max_speed"] < selfcheck.SPEED_LIMIT


def test_doctor_passes_on_this_machine():
    res = _doctor()
    assert res.returncode == 0, res.stdout + res.stderr
    rows = [ln for ln in res.stdout.splitlines() if ln.strip()]
    assert rows and all(ln.startswith("ok ") for ln in rows), res.stdout
    assert any("OpenFOAM self-check" in ln and "water tank" in ln for ln in rows), res.stdout


@pytest.mark.parametrize("script", [
    # answers to its name: a banner and exit 0
    'echo "/*---------------------------------------------------------------------------*\\\\"\n'
    'echo "| =========                 |                                                 |"\n'
    'echo "|  \\\\\\\\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox           |"\n'
    'echo "Build  : v1912 OPENFOAM=1912"\n'
    "exit 0\n",
    # logs the right lines but computes nothing
    'echo "Time = 0.005"\necho "End"\nexit 0\n',
], ids=["banner", "log_only"])
def test_doctor_fails_with_a_fake_interfoam(tmp_path, script):
    res = _doctor(_fake_bin(tmp_path, script))
    assert res.returncode == 1, res.stdout + res.stderr
    failed = [ln for ln in res.stdout.splitlines() if ln.startswith("NO ")]
    assert len(failed) == 1 and "OpenFOAM self-check" in failed[0], res.stdout
    assert str(tmp_path / "bin" / "interFoam") in failed[0]
    assert "OpenFOAM self-check" in res.stderr and "Traceback" not in res.stderr

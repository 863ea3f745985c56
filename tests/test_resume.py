"""Checkpoints: a run killed (SIGKILL) after a checkpoint and resumed with ``--resume`` ends with
the same result as an uninterrupted run, bit for bit: the loops are deterministic (no atomic
reductions; a stable sort) and the resumed run stops at the same events, so it takes the same
time steps. Real processes, a real kill.

A damaged checkpoint (truncated, overwritten, a manifest edited, a file missing) is found before
anything is compiled: one message naming the file and the way out, exit status 2."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import meshio
import numpy as np
import pytest

DAM_BREAK = ["-m", "sphvof", "run", "dam_break", "--set", "numerics.dx=0.008", "--set", "numerics.end_time=0.3",
             "--set", "numerics.checkpoint_interval=0.1", "--quiet"]
# the constant-head sluice: the inflow buffer's event hook adds, releases and absorbs particles
CONSTANT_HEAD = ["-m", "sphvof", "run", "sluice_gate", "--preset", "constant_head", "--set", "numerics.dx=0.5",
                 "--set", "numerics.end_time=4.0", "--set", "numerics.checkpoint_interval=1.0", "--quiet"]


def _env():
    # two threads, so two force chunks: the configuration a user runs (the suite's workers run
    # one numba thread each, tests/conftest.py)
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = "2"
    return env


@pytest.mark.parametrize("ARGS", [DAM_BREAK, CONSTANT_HEAD], ids=["dam_break", "constant_head"])
def test_killed_run_resumes_to_the_same_result(tmp_path, ARGS):
    end = float(next(a for a in ARGS if a.startswith("numerics.end_time=")).split("=")[1])
    a, b = tmp_path / "a", tmp_path / "b"
    subprocess.run([sys.executable, *ARGS, "--out", str(a)], check=True, env=_env())
    proc = subprocess.Popen([sys.executable, *ARGS, "--out", str(b)], env=_env())
    marker = tmp_path / ".b.partial" / "checkpoint.json"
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
    # with the wall sensors (both scenes have them): their rows and next sample times go through
    # the checkpoint
    names = ["sections.csv", "probes.csv", "fronts.csv", "volumes.csv", "sensors.csv"]
    for name in names:
        assert (a / name).read_text() == (b / name).read_text(), name
    last = sorted((a / "particles").glob("*.vtu"))[-1].name
    ma, mb = meshio.read(a / "particles" / last), meshio.read(b / "particles" / last)
    assert np.array_equal(ma.points, mb.points)
    for key in ma.point_data:
        assert np.array_equal(ma.point_data[key], mb.point_data[key]), key


# ----------------------------------------------------------------------------------------------
# damaged checkpoints
# ----------------------------------------------------------------------------------------------
CHECKPOINTED = ["numerics.dx=0.008", "numerics.end_time=0.3", "numerics.checkpoint_interval=0.1"]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A checkpoint of DAM_BREAK's scene at t = 0.1 s, as the Checkpointer writes it (of the
    initial state: what is verified is the files, not the physics), without compiling."""
    from scenes import load_scene
    from sph import output as O
    from sph.solver import Simulation
    scene = load_scene("dam_break", overrides=CHECKPOINTED)
    sim = Simulation(scene)
    out = tmp_path_factory.mktemp("checkpoint") / "run"
    work = O.work_folder(out)
    work.mkdir(parents=True)
    fields = O.FieldWriter(work, O.output_times(scene))
    sampler = O.Sampler(scene, scene.numerics.dx / 2, sim.num.support)
    sim.t = 0.1
    O.Checkpointer(work, O.checkpoint_times(scene), fields, sampler,
                   {"mass_initial": sim.mass(), "resumed_at": []}, scene)(sim)
    assert O.read_checkpoint(out, scene)["t"] == 0.1
    return scene, out


def _damaged(checkpoint, tmp_path, damage) -> tuple[Path, Path]:
    scene, src = checkpoint
    from sph.output import read_checkpoint, work_folder
    out = tmp_path / "run"
    shutil.copytree(work_folder(src), work_folder(out))
    assert read_checkpoint(out, scene)["t"] == 0.1, "the copy itself must be intact"
    return out, damage(work_folder(out))


def _npz(work: Path) -> Path:
    return next(work.glob("checkpoint-*.npz"))


def _truncate(work):
    path = _npz(work)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    return path


def _garbage(work):
    path = _npz(work)
    path.write_bytes(np.random.default_rng(0).bytes(path.stat().st_size))
    return path


def _edit_manifest(work):
    path = work / "checkpoint.json"
    man = json.loads(path.read_text())
    man["t"] = 0.2
    path.write_text(json.dumps(man))
    return path


def _garbage_manifest(work):
    path = work / "checkpoint.json"
    path.write_bytes(b"\x00\xffnot json")
    return path


def _missing_records(work):
    path = next(work.glob("resume-*.json"))
    path.unlink()
    return path


@pytest.mark.parametrize("damage", [_truncate, _garbage, _edit_manifest, _garbage_manifest, _missing_records],
                         ids=["truncated", "garbage", "manifest_edited", "manifest_garbage", "records_missing"])
def test_damaged_checkpoint_is_refused_before_compiling(checkpoint, tmp_path, damage):
    out, bad = _damaged(checkpoint, tmp_path, damage)
    args = [sys.executable, "-m", "sphvof", "run", "dam_break", "--quiet", "--out", str(out), "--resume"]
    for kv in CHECKPOINTED:
        args += ["--set", kv]
    t0 = time.perf_counter()
    res = subprocess.run(args, capture_output=True, text=True, timeout=120, env=_env())
    wall = time.perf_counter() - t0
    assert res.returncode == 2, res.stderr[-2000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert bad.name in lines[0] and "rerun without --resume" in lines[0], lines[0]
    assert wall < 10, f"{wall:.1f} s: the checkpoint must be checked before compiling"
    assert not out.exists()
    assert (out.parent / f".{out.name}.partial").exists(), "a refused resume must not delete the checkpoint"


def test_damaged_checkpoint_raises_scene_error_in_run_sph(checkpoint, tmp_path, monkeypatch):
    """The library call refuses too, before it builds the solver."""
    from scenes import SceneError
    from sph import output as O
    scene = checkpoint[0]
    out, bad = _damaged(checkpoint, tmp_path, _truncate)
    built = []
    monkeypatch.setattr(O, "Simulation", lambda *a, **k: built.append(a))
    with pytest.raises(SceneError, match="rerun without --resume") as err:
        O.run_sph(scene, out, quiet=True, resume=True)
    assert bad.name in str(err.value)
    assert not built, "the solver was built before the checkpoint was checked"

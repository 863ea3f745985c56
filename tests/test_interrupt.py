"""SIGINT and SIGTERM during a run: the solver stops at the next step boundary (never inside a
compiled call), no output folder appears, a checkpointed run keeps its last checkpoint for
``--resume``, and the command line prints one line and exits 128 + the signal's number.

The compiled loop runs in chunks of steps; chunking must not change a single bit of the result.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import textwrap
from pathlib import Path

import numpy as np
import pytest

from scenes import load_scene
from sph.output import read_checkpoint, run_sph, work_folder
from sph.solver import RunInterrupted, Simulation

SMALL = ["numerics.dx=0.008", "numerics.end_time=0.05"]


def _scene(*extra: str):
    return load_scene("dam_break", overrides=[*SMALL, *extra])


@pytest.fixture(autouse=True)
def python_sigint():
    """SIGINT as a terminal's Ctrl-C finds it (not ignored, as in a background job), restored
    afterwards."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def _signal_at(t_signal: float, signum=signal.SIGINT):
    """An event hook that sends ``signum`` to this process once, at the first event at or
    after ``t_signal`` (the solver's handlers are installed then)."""
    sent = []

    def hook(sim):
        if sim.t >= t_signal - 1e-12 and not sent:
            sent.append(sim.t)
            os.kill(os.getpid(), signum)
    return hook, sent


def test_chunked_run_is_bit_identical():
    a, b = Simulation(_scene()), Simulation(_scene())
    a._chunk = 2**62                      # one compiled call per event interval
    b._chunk, b.MAX_CHUNK_STEPS, b.CHUNK_SECONDS = 7, 7, 1e9     # 7 steps per call
    calls = {"a": 0, "b": 0}
    for name, sim in (("a", a), ("b", b)):
        orig = sim._advance

        def counted(*args, _orig=orig, _name=name):
            calls[_name] += 1
            return _orig(*args)
        sim._advance = counted
        sim.run(events=[0.01, 0.02, 0.03, 0.04])
    assert b.stats.steps > 50
    assert calls["b"] >= b.stats.steps / 7 > 5 * calls["a"], calls
    # info[1] is the step count of the last call; the rest is the state the next step starts from
    assert a.t == b.t and np.array_equal(np.delete(a.info, 1), np.delete(b.info, 1))
    assert (a.stats.steps, a.stats.dt_min, a.stats.dt_max, a.stats.max_density_deviation) == \
           (b.stats.steps, b.stats.dt_min, b.stats.dt_max, b.stats.max_density_deviation)
    for name in Simulation.PER_PARTICLE:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_signal_during_compiled_steps_stops_at_a_step_boundary():
    """A signal that arrives while the compiled loop runs is acted on within a chunk (about
    0.1 s), as RunInterrupted; the previous handlers are back afterwards."""
    sim = Simulation(load_scene("dam_break", overrides=["numerics.dx=0.008", "numerics.end_time=2"]))
    sim.warm_up()
    running = threading.Event()
    sent = []

    def start(s):   # an observer at t = 0, inside run (its handlers are installed)
        if s.t == 0.0:
            running.set()

    def send():
        running.wait(30)
        time.sleep(0.3)
        if running.is_set():
            sent.append(time.perf_counter())
            os.kill(os.getpid(), signal.SIGTERM)

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    thread = threading.Thread(target=send)
    thread.start()
    try:
        with pytest.raises(RunInterrupted) as err:
            sim.run(observers=[start])
    finally:
        running.clear()
        thread.join()
    caught = time.perf_counter()
    assert sent, "the signal was not sent"
    assert caught - sent[0] < 0.5, f"{caught - sent[0]:.2f} s from the signal to the stop"
    assert err.value.signum == signal.SIGTERM and err.value.exit_code == 143
    assert 0.0 < err.value.t < 2.0 and err.value.t == sim.t == float(sim.info[0])
    assert np.isfinite(sim.x).all() and np.isfinite(sim.vx).all()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_interrupted_run_leaves_no_output_folder(tmp_path):
    scene = _scene()
    sim = Simulation(scene)
    hook, sent = _signal_at(0.02)
    sim.event_hooks.append((hook, 0.005))   # (hook, its clock [s])
    out = tmp_path / "run"
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(RunInterrupted) as err:
        run_sph(scene, out, quiet=True, sim=sim)
    assert sent and err.value.signum == signal.SIGINT
    assert err.value.checkpoint_folder is None and err.value.checkpoint_t is None
    assert list(tmp_path.iterdir()) == [], "an interrupted run must leave nothing behind"
    assert signal.getsignal(signal.SIGINT) is before


def test_an_ignored_signal_stays_ignored(tmp_path):
    """A process that ignores SIGINT (a background job of a script) runs on."""
    scene = _scene()
    sim = Simulation(scene)
    hook, sent = _signal_at(0.02)
    sim.event_hooks.append((hook, 0.005))   # (hook, its clock [s])
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    meta = run_sph(scene, tmp_path / "run", quiet=True, sim=sim)
    assert sent and meta["status"] == "ok" and (tmp_path / "run" / "meta.json").exists()
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


def test_interrupted_checkpointed_run_keeps_its_checkpoint(tmp_path):
    scene = _scene("numerics.checkpoint_interval=0.01")
    sim = Simulation(scene)
    hook, sent = _signal_at(0.025, signal.SIGTERM)
    sim.event_hooks.append((hook, 0.005))   # (hook, its clock [s])
    out = tmp_path / "run"
    with pytest.raises(RunInterrupted) as err:
        run_sph(scene, out, quiet=True, sim=sim)
    assert err.value.signum == signal.SIGTERM
    assert err.value.checkpoint_t == pytest.approx(0.02)
    assert err.value.checkpoint_folder == work_folder(out)
    assert not out.exists()
    assert read_checkpoint(out, scene)["t"] == pytest.approx(0.02)


def test_interrupted_before_the_first_checkpoint_leaves_nothing(tmp_path):
    scene = _scene("numerics.checkpoint_interval=0.03")
    sim = Simulation(scene)
    hook, _ = _signal_at(0.01)
    sim.event_hooks.append((hook, 0.005))   # (hook, its clock [s])
    with pytest.raises(RunInterrupted) as err:
        run_sph(scene, tmp_path / "run", quiet=True, sim=sim)
    assert err.value.checkpoint_folder is None
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kept", [True, False], ids=["checkpoint", "no_checkpoint"])
def test_cli_prints_one_line_and_exits_128_plus_signal(monkeypatch, capsys, kept):
    from sphvof import cli

    def interrupted(args):
        err = RunInterrupted(signal.SIGTERM, 0.1234)
        if kept:
            err.checkpoint_t, err.checkpoint_folder = 0.1, Path("runs/x/.sph.partial")
        raise err
    monkeypatch.setattr(cli, "cmd_run", interrupted)
    assert cli.main(["run", "dam_break"]) == 143
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("sphvof: interrupted (SIGTERM) at t = 0.1234 s; ")
    if kept:
        assert "(t = 0.1 s) is kept in runs/x/.sph.partial" in err[0] and "--resume" in err[0]
    else:
        assert "no output folder was written" in err[0]


# ----------------------------------------------------------------------------------------------
# real processes, real signals
# ----------------------------------------------------------------------------------------------
RUN = ["-m", "sphvof", "run", "dam_break", "--set", "numerics.dx=0.008", "--set", "numerics.end_time=0.5",
       "--set", "numerics.checkpoint_interval=0.1", "--quiet"]


def _env():
    # two threads, so two force chunks: the configuration a user runs (the suite's workers run
    # one numba thread each, tests/conftest.py)
    env = dict(os.environ)
    env["NUMBA_NUM_THREADS"] = "2"
    return env


def _interrupt(tmp_path, signum) -> tuple[subprocess.CompletedProcess, Path]:
    out = tmp_path / "run"
    # SIGINT as at a terminal, also where the tests run as a background job (SIGINT ignored)
    proc = subprocess.Popen([sys.executable, *RUN, "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    marker = work_folder(out) / "checkpoint.json"
    deadline = time.time() + 300
    while not marker.exists() and proc.poll() is None and time.time() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the run ended before it could be interrupted: " + proc.stderr.read()
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr), out


def _assert_interrupted(res, out, signum):
    name = signal.Signals(signum).name
    assert res.returncode == 128 + signum, res.stderr[-3000:]
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr[-3000:]
    assert lines[0].startswith(f"sphvof: interrupted ({name}) at t = ")
    assert str(work_folder(out)) in lines[0] and "--resume" in lines[0], lines[0]
    assert not out.exists(), "an interrupted run must not leave an output folder"
    assert (work_folder(out) / "checkpoint.json").exists(), "the checkpoint must be kept"


def test_sigint_keeps_the_checkpoint_and_resume_completes(tmp_path):
    res, out = _interrupt(tmp_path, signal.SIGINT)
    _assert_interrupted(res, out, signal.SIGINT)
    done = subprocess.run([sys.executable, *RUN, "--out", str(out), "--resume"], capture_output=True,
                          text=True, env=_env(), timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    meta = json.loads((out / "meta.json").read_text())
    assert meta["status"] == "ok" and meta["t_end"] == pytest.approx(0.5)
    assert meta["resumed_at"] and 0.0 < meta["resumed_at"][0] < 0.5
    assert not work_folder(out).exists()


def test_sigterm_keeps_the_checkpoint(tmp_path):
    res, out = _interrupt(tmp_path, signal.SIGTERM)
    _assert_interrupted(res, out, signal.SIGTERM)


def test_meshing_keeps_pythons_sigterm_handler():
    """gmsh's initialisation installs C signal handlers that end the process at once: an
    interrupted VOF run would then leave interFoam running and its temporary folders behind. The
    mesher puts Python's handlers back; checked in a child process (without the fix the signal
    kills it, exit status 143)."""
    code = textwrap.dedent("""
        import os, signal, time
        import gmsh
        from foam_cases.mesh import _python_signals
        got = []
        signal.signal(signal.SIGTERM, lambda s, f: got.append(s))
        with _python_signals():
            gmsh.initialize(interruptible=False)
        gmsh.finalize()
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.1)
        print("handled", got)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "handled [15]" in r.stdout, (r.returncode, r.stderr)

"""Outputs and guards through the command line, as a user runs them."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

QUICK = ["--set", "numerics.dx=0.01", "--set", "numerics.end_time=0.1", "--set", "outputs.interval=0.05"]


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("run") / "dam"
    r = run_cli("run", "dam_break", *QUICK, "--out", str(out), "--quiet")
    return r, out


def test_run_writes_pvd_vtu_series_and_meta(quick_run):
    r, out = quick_run
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""  # --quiet
    meta = json.loads((out / "meta.json").read_text())
    assert meta["status"] == "ok" and meta["t_end"] == pytest.approx(0.1)
    assert [e["name"] for e in meta["effects"]] == list(meta["scene"]["effects"])
    for key in ("numerics", "code_version", "steps", "wall_seconds", "particle_steps_per_second", "scene_hash"):
        assert key in meta
    files = [d.attrib["file"] for d in ET.parse(out / "particles.pvd").getroot().iter("DataSet")]
    assert files == meta["outputs"]["fields"] and len(files) == 3  # t = 0, 0.05, 0.1
    mesh = meshio.read(out / files[-1])
    for name in ("velocity", "pressure", "density", "kind", "id"):
        assert name in mesh.point_data
    assert set(np.unique(mesh.point_data["kind"])) == {0, 1}
    assert np.isfinite(mesh.points).all()
    for series in ("sections.csv", "probes.csv", "fronts.csv", "martin_moyce.csv", "martin_moyce.png"):
        assert (out / series).stat().st_size > 0
    # sampled every 5 ms: 20 samples per section after t = 0
    rows = (out / "sections.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 21


def test_unstable_run_stops_with_a_diagnosis_and_no_nan(cli, tmp_path):
    """dt far above the stable limit (refused without --force, see test_unstable_dt_is_refused):
    the run stops naming the criterion, time and particle; the folder holds the last good state
    and no NaN."""
    out = tmp_path / "bad"
    r = cli("run", "dam_break", *QUICK, "--set", "numerics.dt_mode=fixed", "--set", "numerics.dt=0.002",
            "--out", str(out), "--quiet", "--force")   # --force: past the acoustic limit on purpose
    assert r.returncode == 3, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "unstable" in r.stderr and " at t = " in r.stderr
    meta = json.loads((out / "meta.json").read_text())
    assert meta["status"] == "unstable" and meta["diagnosis"]["criterion"]
    good = meshio.read(out / "last_good.vtu")
    assert np.isfinite(good.points).all() and np.isfinite(good.point_data["velocity"]).all()
    for f in meta["outputs"]["fields"]:
        m = meshio.read(out / f)
        assert np.isfinite(m.point_data["density"]).all()


def test_interrupted_run_leaves_no_folder(tmp_path):
    from scenes import load_scene
    from sph.output import run_sph

    class Boom(Exception):
        pass

    class Exploding:
        def __call__(self, sim):
            if sim.t > 0.02:
                raise Boom()

    scene = load_scene("dam_break", overrides=["numerics.dx=0.01", "numerics.end_time=0.1"])
    out = tmp_path / "never"
    from sph import output
    orig = output.Sampler.__call__
    try:
        output.Sampler.__call__ = lambda self, sim: Exploding()(sim)
        with pytest.raises(Boom):
            run_sph(scene, out, quiet=True)
    finally:
        output.Sampler.__call__ = orig
    assert not out.exists() and not any(tmp_path.iterdir())


def test_run_caches_key_on_each_solvers_own_sources(tmp_path):
    """compare's and the studies' run caches key on scenes.provenance.solver_digest: a change to
    a solver's package or to scenes/ changes that solver's digest; a change elsewhere (the other
    solver, compare/, the docs) changes neither."""
    import shutil
    from pathlib import Path

    from scenes.provenance import solver_digest
    repo = Path(__file__).resolve().parent.parent
    for pkg in ("sph", "foam_cases", "scenes", "compare"):
        shutil.copytree(repo / pkg, tmp_path / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "docs").mkdir()

    def digests():
        return solver_digest("sph", tmp_path), solver_digest("foam", tmp_path)

    base = digests()
    assert base == (solver_digest("sph", repo), solver_digest("foam", repo))
    # (file changed, on top of the rows before it; does the SPH digest change, does the VOF one)
    for path, expect in (("compare/report.py", (False, False)), ("docs/x.md", (False, False)),
                         ("sph/solver.py", (True, False)), ("foam_cases/case.py", (False, True)),
                         ("scenes/model.py", (True, True))):
        f = tmp_path / path
        f.write_text((f.read_text() if f.exists() else "") + "\n# changed\n")
        now = digests()
        assert (now[0] != base[0], now[1] != base[1]) == expect, path
        base = now

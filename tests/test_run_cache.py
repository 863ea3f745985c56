"""One run cache (compare.runs) for `sphvof compare`, the studies and the gallery: a run one of
them made is found by the others, because all key it by the scene it simulates, the solver, the
resolution and the solver's sources, and nothing else."""
from __future__ import annotations

import dataclasses
import json
import os

from compare import runs as cache
from scenes import load_scene
from scenes.model import Report
from sphvof.study.runs import RunSpec, cached_result, execute, run_all

SHORT = ("numerics.end_time=0.05",)


def test_the_key_is_what_the_run_simulates():
    dam = load_scene("dam_break")
    k = cache.key(dam, "sph", dam.numerics.dx)
    # what is done with a run afterwards does not change it
    assert cache.key(dataclasses.replace(dam, report=Report()), "sph", dam.numerics.dx) == k
    # VOF does not read dx: only its cell counts
    coarse = load_scene("dam_break", overrides=["numerics.dx=0.008"])
    assert cache.key(coarse, "foam", 0.01) == cache.key(dam, "foam", 0.01) != cache.key(dam, "foam", 0.005)
    # the SPH run does read it, and any other change of the scene is another run
    assert cache.key(coarse, "sph", 0.008) != k
    # nor the SPH numerics among the effects (another wall model): VOF models none of them
    mdbc = load_scene("dam_break", overrides=["effects.dynamic_boundary=off", "effects.modified_dynamic_boundary={}"])
    assert cache.key(mdbc, "foam", 0.01) == cache.key(dam, "foam", 0.01)
    assert cache.key(mdbc, "sph", dam.numerics.dx) != k
    # an effect VOF does model is part of its run
    still = load_scene("dam_break", overrides=["effects.gravity=off"])
    assert cache.key(still, "foam", 0.01) != cache.key(dam, "foam", 0.01)
    assert cache.key(load_scene("dam_break", overrides=["numerics.end_time=0.5"]), "sph", dam.numerics.dx) != k
    assert cache.key(dam, "foam", dam.numerics.dx) != k
    assert cache.entry("root", dam, "sph", dam.numerics.dx).parts[-3:] == ("dam_break", "sph", k)
    # a preset that changes only SPH numerics (the wall model) is the same VOF run, in one folder
    loads = load_scene("dam_break", preset="wall_loads")
    assert cache.entry("root", loads, "foam", 0.01) == cache.entry("root", dam, "foam", 0.01)
    assert cache.entry("root", loads, "sph", dam.numerics.dx).parts[-3] == "dam_break_wall_loads"
    assert cache.key(load_scene("dam_break", preset="paper"), "foam", 0.01) != cache.key(dam, "foam", 0.01)


def test_a_compare_run_is_a_study_run_and_back(tmp_path):
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    root = tmp_path / "cache"
    # sphvof compare's scene: its dx and field interval set by options
    scene = cache.compare_scene("dam_break", overrides=list(SHORT), dx=0.02, interval=0.01)
    run, ran = cache.ensure_sph(scene, root, say=lambda m: None)
    assert ran and (run / "meta.json").is_file() and run.name == cache.RUN
    rec = cache.read_record(run.parent)
    assert rec["made_by"] == "sphvof compare" and rec["status"] == "ok" and rec["peak_rss_mb"] is None
    # the study's spec of the same scene at the same resolution finds it: nothing is computed
    spec = RunSpec("sph", "dam_break", 0.02, None, SHORT + ("outputs.interval=0.01",), label="dx 20 mm",
                   isolate=False)
    assert spec.folder(root) == run.parent
    out = run_all([spec], root, quiet=True)
    assert out.computed == 0
    r = out.results[0]
    assert r["folder"] == str(run.parent) and r["status"] == "ok" and r["steps"] > 0
    assert r["run_wall_s"] == rec["run_wall_s"] and r["peak_rss_mb"] is None
    # a run a study made is reused by compare
    other = RunSpec("sph", "dam_break", 0.024, None, SHORT + ("outputs.interval=0.01",), isolate=False)
    made = execute(other.to_dict(), str(root))
    assert made["made_by"] == "sphvof study" and cached_result(other, other.folder(root)) == made
    again = cache.compare_scene("dam_break", overrides=list(SHORT), dx=0.024, interval=0.01)
    said: list[str] = []
    run2, ran2 = cache.ensure_sph(again, root, say=said.append)
    assert not ran2 and said == [] and run2 == other.folder(root) / cache.RUN
    assert json.loads((run2 / "meta.json").read_text())["numerics"]["dx"] == 0.024

"""`sphvof study cost`: a tiny SPH ladder through Dask, run twice: the second run reuses every
cached run (0 computed) and gives the same table. About 45 s (three fresh processes compile)."""
import json
import os

import pytest

from sphvof.cli import main

TINY = ["study", "cost", "dam_break", "--levels", "3", "--sph-dx", "0.032", "--end-time", "0.1",
        "--no-options", "--solvers", "sph", "--quiet"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("cost")
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    args = TINY + ["--cache", str(root / "cache"), "--out", str(root / "study")]
    assert main(args) == 0
    first = json.loads((root / "study" / "study.json").read_text())
    table1 = (root / "study" / "levels.csv").read_text()
    assert main(args) == 0
    second = json.loads((root / "study" / "study.json").read_text())
    return first, second, table1, (root / "study" / "levels.csv").read_text(), root


def test_rerun_reuses_every_cached_run(tiny):
    first, second, t1, t2, _ = tiny
    assert first["computed_runs"] == 3 and first["total_runs"] == 3
    assert second["computed_runs"] == 0            # nothing recomputed
    assert [r["key"] for r in first["runs"]] == [r["key"] for r in second["runs"]]
    assert t1 == t2


def test_levels_record_cost_and_error(tiny):
    first, _, _, _, root = tiny
    rows = first["levels"]
    assert [r["resolution"] for r in rows] == [0.032, 0.016, 0.008]
    sizes = [r["size"] for r in rows]
    assert sizes == sorted(sizes) and sizes[2] > 2 * sizes[1]     # halving dx: ~4x particles
    steps = [r["steps"] for r in rows]
    assert steps[2] > 1.5 * steps[1]                              # ~2x steps (acoustic dt ~ h)
    for r in rows:
        assert r["status"] == "ok"
        assert 50 < r["peak_rss_mb"] < 4000                       # a Python + numba process
        assert 0 < r["e_exp"] < 0.5                               # vs Martin & Moyce (height, tau <= 1.6)
    assert rows[-1]["e_self"] == 0.0
    # the right-wall sensor: by 0.1 s the surge is still far from the wall (the front at about
    # 0.3 m of 0.584 m), so no level records an impact; its convergence rows are there
    assert all(r["sensor_peak"] != r["sensor_peak"] for r in rows)
    assert {c["quantity"] for c in first["convergence"]} >= {"right_wall_16mm peak [Pa]",
                                                             "right_wall_16mm impulse [Pa s]"}
    assert (root / "study" / "pareto.png").stat().st_size > 10_000
    assert "| sph | 2 | 8 |" in (root / "study" / "cost.md").read_text()


@pytest.mark.parametrize("bad", [["--levels", "2"], ["--solvers", "lbm"], ["--sph-dx", "-1"]])
def test_bad_input_is_one_message(bad, capsys, tmp_path):
    args = ["study", "cost", "dam_break", "--cache", str(tmp_path), "--out", str(tmp_path / "o")] + bad
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "allowed" in err and "Traceback" not in err


def test_wall_loads_compare_the_finest_levels_per_sensor():
    from scenes import load_scene
    from sphvof.study.cost import wall_load_rows
    scene = load_scene("dam_break")
    names = [s.name for s in scene.outputs.sensors]
    load = lambda peak, imp: {n: {"peak": peak * (k + 1), "impulse": imp * (k + 1), "event": 0.1}
                              for k, n in enumerate(names)}
    by_method = {"sph": [{"key": "s1", "resolution": 0.004}, {"key": "s2", "resolution": 0.002}],
                 "foam": [{"key": "f1", "resolution": 0.005}, {"key": "f2", "resolution": 0.0025}]}
    loads = {"s1": load(9e3, 900.0), "s2": load(6e3, 440.0), "f1": load(4e3, 380.0), "f2": load(5e3, 400.0)}
    rows = wall_load_rows(by_method, loads, scene)
    assert [r["sensor"] for r in rows] == names
    assert [(r["sph_mm"], r["foam_mm"]) for r in rows] == [(2.0, 2.5)] * len(names)
    assert all(abs(r["peak_ratio"] - 1.2) < 1e-12 and abs(r["impulse_ratio"] - 1.1) < 1e-12 for r in rows)
    assert wall_load_rows({"sph": by_method["sph"]}, loads, scene) == []     # one solver: no ratio

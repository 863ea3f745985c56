"""Dam break in VOF for 1 s at 5 mm and 2.5 mm cells against Martin & Moyce (slow: about 1 and
8 minutes on one core). The same numbers come from
    .venv/bin/python bench/bench_foam.py --cell 0.005 --cell 0.0025
"""
from __future__ import annotations

import pytest

from scenes import load_scene

import foam_cases as fc

pytestmark = [pytest.mark.foam, pytest.mark.slow]


@pytest.mark.parametrize("cell", [0.005, 0.0025])
def test_dam_break_against_martin_moyce(tmp_path, cell):
    scene = load_scene("dam_break")
    case = fc.write_case(scene, tmp_path / "dam", cell=cell)
    meta = fc.run_case(case, quiet=True)
    from compare.dam_break import foam_report
    mm = foam_report(case, scene)
    # VOF runs ahead of the experiment early on (the gate lifts in finite time): within 25 %
    assert set(mm["front_deviation"]) == {"T=1", "T=2", "T=3"}
    assert all(-0.05 < d < 0.25 for d in mm["front_deviation"].values()), mm["front_deviation"]
    # the residual column height within 5 % up to tau = 2, 20 % up to tau = 3
    for key, dev in mm["height_deviation"].items():
        tau = float(key.split("=")[1])
        assert abs(dev) < (0.05 if tau <= 2.0 else 0.2), (key, dev)
    # the solver conserves water: what is in the tank plus what left over the top
    assert abs(meta["water_volume"]["balance_drift"]) < 0.005
    # about 2.5 % splashes out over the 0.6 m tank walls (the right-wall run-up jet)
    assert abs(meta["water_volume"]["drift"]) < 0.05

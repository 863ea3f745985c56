"""Dam break in VOF for 1 s at 5 mm and 2.5 mm cells against Martin & Moyce (slow: about 3 and
50 minutes on one core; the tank is 1.6 m tall so that no water leaves). The same numbers come
from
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
    # Issue 3's criterion: the water volume in the tank conserved within 0.5 % over the whole
    # second. The 1.6 m walls are above the run-up jet's ballistic apex (docs/foam.md), so no
    # water may leave, and MULES keeps the alpha integral to the linear solvers' tolerance
    # (measured drift ~1e-4); 0.5 % fails on a leaking tank (0.8 m walls: -1.8 %) or a
    # non-conservative alpha scheme.
    wv = meta["water_volume"]
    assert abs(wv["drift"]) < 0.005, wv
    assert wv["max_abs_drift"] < 0.005, wv
    # what left through the open top: at most spray (the jet's apex estimate puts under 0.02 %
    # of the water above 1.6 m); 0.1 % of the initial volume
    assert wv["left_through_open_patches"] < 1e-3 * wv["initial"], wv
    assert abs(wv["balance_drift"]) < 0.005, wv


"""Observed order, GCI and Pareto flags (sphvof.study): pure functions against closed forms."""
import math

import pytest

from sphvof.study.convergence import observed_order, slope_order
from sphvof.study.cost import pareto_flags


@pytest.mark.parametrize("p", [1.0, 1.5, 2.0])
def test_observed_order_recovers_a_power_law(p):
    # f(h) = 3 + 0.7 h^p exactly: p, the Richardson value and the GCI follow in closed form
    f = [3 + 0.7 * h ** p for h in (0.01, 0.02, 0.04)]
    o = observed_order(*f, r=2.0)
    assert o["kind"] == "monotone"
    assert o["p"] == pytest.approx(p, abs=1e-9)
    assert o["f_ext"] == pytest.approx(3.0, abs=1e-9)
    gci = 1.25 * abs((f[0] - f[1]) / f[0]) / (2 ** p - 1)
    assert o["gci_fine"] == pytest.approx(gci, rel=1e-9)
    assert o["asymptotic"] == pytest.approx(f[0] / f[1], rel=1e-9)   # ~1 in the asymptotic range


def test_oscillatory_and_degenerate():
    o = observed_order(1.0, 1.1, 0.9)
    assert o["kind"] == "oscillatory" and o["p"] == pytest.approx(1.0)
    assert observed_order(1.0, 1.0, 1.2)["kind"] == "no change"
    assert math.isnan(observed_order(1.0, math.nan, 1.2)["p"])
    d = observed_order(1.0, 1.2, 1.25)            # the change grows with refinement: p < 0
    assert d["p"] < 0 and d["kind"] == "monotone diverging" and math.isnan(d["gci_fine"])


def test_slope_order():
    h = [0.04, 0.02, 0.01]
    assert slope_order(h, [5 * x ** 1.3 for x in h]) == pytest.approx(1.3)
    assert math.isnan(slope_order(h, [0, math.nan, 0]))


def test_pareto_flags():
    pts = [(1, 0.5), (2, 0.3), (3, 0.4), (4, 0.1), (math.nan, 0.01)]
    assert pareto_flags(pts) == [True, True, False, True, False]

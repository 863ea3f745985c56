"""The discrepancy metrics on pairs with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from compare import Series, discrepancy, fs_agreement, max_abs, relative_l2, rmse, time_lag


def test_constant_offset():
    b = np.linspace(1.0, 2.0, 51)
    a = b + 0.1
    assert rmse(a, b) == pytest.approx(0.1)
    assert max_abs(a, b) == pytest.approx(0.1)
    assert relative_l2(a, b) == pytest.approx(0.1 * np.sqrt(51) / np.linalg.norm(b))
    assert rmse(b, b) == 0 and relative_l2(b, b) == 0


def test_nan_points_are_left_out():
    a = np.array([1.0, np.nan, 3.0, 4.0])
    b = np.array([1.0, 2.0, np.nan, 5.0])
    assert rmse(a, b) == pytest.approx(np.sqrt(0.5)) and max_abs(a, b) == 1.0


@pytest.mark.parametrize("lag", [0.0, 0.05, -0.03, 0.0123])
def test_time_lag_of_a_shifted_pulse(lag):
    t = np.arange(0, 2.0 + 1e-9, 0.01)
    b = np.exp(-((t - 0.8) / 0.1) ** 2)
    a = np.exp(-((t - 0.8 - lag) / 0.1) ** 2)     # a lags b by `lag`
    got, corr = time_lag(t, a, b)
    assert got == pytest.approx(lag, abs=0.002) and corr > 0.99


def test_fs_agreement():
    x = np.linspace(0, 1, 101)
    assert fs_agreement(x, np.ones_like(x), np.ones_like(x)) == pytest.approx(100.0)
    assert fs_agreement(x, np.ones_like(x), 0.5 * np.ones_like(x)) == pytest.approx(50.0)
    # a rectangle of height 1 and a triangle 0..1: intersection 1/2, union 1
    assert fs_agreement(x, np.ones_like(x), x) == pytest.approx(50.0, abs=0.01)
    # symmetric, and disjoint profiles share nothing
    d1, d2 = np.where(x < 0.5, 1.0, 0.0), np.where(x >= 0.5, 1.0, 0.0)
    assert fs_agreement(x, d1, d2) == pytest.approx(fs_agreement(x, d2, d1)) and fs_agreement(x, d1, d2) < 2.1


def test_discrepancy_interpolates_series_onto_a_common_grid():
    ta = np.arange(0, 1.0 + 1e-9, 0.01)
    tb = np.arange(0, 1.0 + 1e-9, 0.025)
    a = Series("SPH", "s", "depth", ta, 2 * ta + 0.01, "m")
    b = Series("VOF", "s", "depth", tb, 2 * tb, "m")
    d = discrepancy(a, b)
    assert d["n"] == len(tb) and d["units"] == "m"
    assert d["rmse"] == pytest.approx(0.01) and d["max_abs"] == pytest.approx(0.01)
    assert abs(d["lag_s"]) < 0.01

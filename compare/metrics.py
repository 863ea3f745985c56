"""Discrepancy metrics: pure numpy functions of two series on a common grid.

``a`` is the series under test, ``b`` the reference (VOF when SPH is compared with VOF; the
experiment when either is compared with it). Over the N grid points where both are finite:

- RMSE            sqrt(mean (a - b)^2)
- relative L2     ||a - b||_2 / ||b||_2
- max abs         max |a - b|
- time lag        tau maximising the normalised cross-correlation of a - mean(a) and b - mean(b)
                  over |tau| <= max_lag (a quarter of the span by default), refined by a parabola
                  through the peak; tau > 0 when a lags b, a(t) ~ b(t - tau)
- free-surface agreement  S = 100 % * int min(d_a, d_b) dx / int max(d_a, d_b) dx, the area of
                  the intersection of the two water regions under the depth profiles d(x) over the
                  area of their union (intersection over union; 100 % = identical profiles)
"""
from __future__ import annotations

import numpy as np


def _pair(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    return a[ok], b[ok]


def rmse(a, b) -> float:
    a, b = _pair(a, b)
    return float(np.sqrt(np.mean((a - b) ** 2))) if a.size else float("nan")


def relative_l2(a, b) -> float:
    a, b = _pair(a, b)
    nb = float(np.linalg.norm(b))
    return float(np.linalg.norm(a - b) / nb) if a.size and nb > 0 else float("nan")


def max_abs(a, b) -> float:
    a, b = _pair(a, b)
    return float(np.max(np.abs(a - b))) if a.size else float("nan")


def time_lag(t, a, b, max_lag: float | None = None) -> tuple[float, float]:
    """(lag [s], peak normalised correlation) of ``a`` behind ``b`` on the uniform grid ``t``."""
    t, a, b = np.asarray(t, float), np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 4:
        return float("nan"), float("nan")
    # the longest run of consecutive finite points (the grid must stay uniform)
    idx = np.flatnonzero(ok)
    t, a, b = t[idx[0]:idx[-1] + 1], a[idx[0]:idx[-1] + 1], b[idx[0]:idx[-1] + 1]
    good = np.isfinite(a) & np.isfinite(b)
    a = np.where(good, a, np.interp(t, t[good], a[good]))
    b = np.where(good, b, np.interp(t, t[good], b[good]))
    dt = float(np.median(np.diff(t)))
    x, y = a - a.mean(), b - b.mean()
    den = float(np.sqrt(np.sum(x * x) * np.sum(y * y)))
    if den == 0:
        return 0.0, float("nan")
    n = len(x)
    c = np.correlate(x, y, mode="full") / den         # c[n - 1 + k] = sum_m x[m + k] y[m]
    lags = np.arange(-(n - 1), n)
    kmax = int(round((max_lag if max_lag is not None else 0.25 * (t[-1] - t[0])) / dt))
    sel = np.abs(lags) <= max(kmax, 1)
    cs, ls = c[sel], lags[sel]
    k = int(np.argmax(cs))
    shift = float(ls[k])
    if 0 < k < len(cs) - 1:
        c0, c1, c2 = cs[k - 1], cs[k], cs[k + 1]
        d = c0 - 2 * c1 + c2
        if d < 0:
            shift += 0.5 * (c0 - c2) / d
    return shift * dt, float(cs[k])


def fs_agreement(x, d_a, d_b) -> float:
    """Free-surface agreement S [%] of two depth profiles on the columns x (module docstring)."""
    x, d_a, d_b = (np.asarray(v, float) for v in (x, d_a, d_b))
    ok = np.isfinite(d_a) & np.isfinite(d_b)
    x, d_a, d_b = x[ok], np.maximum(d_a[ok], 0), np.maximum(d_b[ok], 0)
    union = np.trapezoid(np.maximum(d_a, d_b), x)
    return float(100.0 * np.trapezoid(np.minimum(d_a, d_b), x) / union) if union > 0 else float("nan")


def discrepancy(a, b, t=None, max_lag: float | None = None) -> dict:
    """All metrics of ``a`` against the reference ``b``.

    ``a`` and ``b`` are :class:`compare.results.Series` (each interpolated linearly onto the
    common grid ``t``; default: ``b``'s times inside both ranges) or arrays on the grid ``t``.
    Returns {rmse, rel_l2, max_abs, lag_s, corr, n, units}."""
    units = getattr(b, "units", "")
    if hasattr(a, "at") and hasattr(b, "at"):
        if t is None:
            lo = max(np.nanmin(a.t), np.nanmin(b.t))
            hi = min(np.nanmax(a.t), np.nanmax(b.t))
            t = b.t[(b.t >= lo - 1e-9) & (b.t <= hi + 1e-9)]
        t = np.asarray(t, float)
        av, bv = a.at(t), b.at(t)
    else:
        av, bv = np.asarray(a, float), np.asarray(b, float)
        t = np.arange(len(av), dtype=float) if t is None else np.asarray(t, float)
    lag, corr = time_lag(t, av, bv, max_lag) if len(t) >= 4 and np.allclose(np.diff(t), np.diff(t)[0], rtol=1e-3) \
        else (float("nan"), float("nan"))
    n = int(np.sum(np.isfinite(av) & np.isfinite(bv)))
    return {"rmse": rmse(av, bv), "rel_l2": relative_l2(av, bv), "max_abs": max_abs(av, bv),
            "lag_s": lag, "corr": corr, "n": n, "units": units}

"""The section quantities, defined once for every solver and for the comparison.

On a section x = const sampled at points k with fluid fraction phi_k, horizontal velocity u_k
and quadrature weight w_k (the row spacing, or a column's weights) [m]:

- wetted depth           d = sum_k w_k phi_k                        [m]
- unit discharge         q = sum_k w_k phi_k u_k                    [m^2/s]
- section-mean velocity  U = q / d  (0 where d = 0)                 [m/s]
- maximum velocity       max u_k over the points with phi_k >= 1/2  [m/s]

A non-finite u (a point no fluid reaches) counts as 0. Surge front: the largest x of the sample
points (spacing ds, rows in the front band y_min..y_max, x over x_lo..x_hi) with phi >= 1/2.

SPH (``sph.output``, ``sph.sampling``), VOF (``foam_cases.sections``) and ``compare.quantities``
all call these functions, so the two solvers' CSV files and the comparison's tables mean the
same thing.
"""
from __future__ import annotations

import numpy as np

WET_FRACTION = 0.5   # phi at or above which a point is "in the water" (max_u, fronts)


def section_quantities(phi: np.ndarray, u: np.ndarray, w) -> dict[str, float]:
    """depth, q, mean_u, max_u of one section; ``w`` a scalar spacing or per-point weights."""
    phi = np.asarray(phi, float)
    u0 = np.where(np.isfinite(u), u, 0.0)
    depth = float(np.sum(w * phi))
    q = float(np.sum(w * phi * u0))
    wet = phi >= WET_FRACTION
    return {"depth": depth, "q": q, "mean_u": q / depth if depth > 0 else 0.0,
            "max_u": float(np.max(u0[wet])) if wet.any() else 0.0}


def front_points(y_min: float, y_max: float, x_lo: float, x_hi: float, ds: float):
    """(X, Y), flat: the surge front's sample points, cell centres of a grid of spacing ~ds."""
    ny = max(1, int(np.ceil((y_max - y_min) / ds - 1e-9)))
    ys = y_min + (np.arange(ny) + 0.5) * (y_max - y_min) / ny
    nx = max(2, int(np.ceil((x_hi - x_lo) / ds)))
    xs = x_lo + (np.arange(nx) + 0.5) * (x_hi - x_lo) / nx
    X, Y = np.meshgrid(xs, ys)
    return X.ravel(), Y.ravel()


def front_x(X: np.ndarray, phi: np.ndarray) -> float:
    """The largest x of the sample points in the water (phi >= 1/2); NaN where none is."""
    wet = phi >= WET_FRACTION
    return float(X[wet].max()) if wet.any() else float("nan")

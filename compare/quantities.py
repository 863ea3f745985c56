"""The comparison's quantities, defined once on a frame (:mod:`compare.sampling`) and so applied
identically to SPH particles and VOF cells. All values SI.

With phi the fluid fraction and u the horizontal velocity of a frame, on the section x = const,
lo <= y <= hi (the column quadrature w_k of the frame):

- wetted depth           d = int phi dy                          [m]
- unit discharge         q = int phi u dy                        [m^2/s]
- section-mean velocity  U = q / d  (0 where d = 0)              [m/s]
- maximum velocity       max u over the points with phi >= 1/2   [m/s]

Free-surface profile: the depth d(x) of the columns x_i over the whole domain height, and the
elevation eta(x) = z_b(x) + d(x), z_b the bed (the lowest wall crossing of the vertical line,
:func:`bed_elevation`). Surge front: the largest x of the sample points with phi >= 1/2 on rows
at spacing ds in the front band. Probes: phi, u, v and gauge pressure p at the point.
"""
from __future__ import annotations


import numpy as np

from scenes import geometry as geo
from scenes.quantities import front_points, front_x
from scenes.quantities import section_quantities as section_q

from .sampling import FrontBand, ProbePoint, SectionLine

UNITS = {"depth": "m", "q": "m^2/s", "mean_u": "m/s", "max_u": "m/s", "front": "m", "p": "Pa",
         "u": "m/s", "v": "m/s", "phi": "-", "eta": "m"}
NAMES = {"depth": "wetted depth", "q": "unit discharge", "mean_u": "section-mean velocity",
         "max_u": "maximum velocity", "front": "surge-front position", "p": "pressure",
         "u": "velocity u", "v": "velocity v", "phi": "fluid fraction", "eta": "free-surface depth"}


def section_quantities(frame, sec: SectionLine, ds: float) -> dict[str, float]:
    """The section quantities (``scenes.quantities``) of a frame's column at ``sec``."""
    c = frame.column(sec.x, sec.y_min, sec.y_max, ds)
    return section_q(c["phi"], c["u"], c["w"])


def front_position(frame, band: FrontBand, x_lo: float, x_hi: float, ds: float) -> float:
    """The surge front (``scenes.quantities``) of a frame."""
    X, Y = front_points(band.y_min, band.y_max, x_lo, x_hi, ds)
    return front_x(X, frame.points(X, Y)["phi"])


def probe_values(frame, probe: ProbePoint) -> dict[str, float]:
    s = frame.points(np.array([probe.x]), np.array([probe.y]))
    return {k: float(v[0]) for k, v in s.items()}


def depth_profile(frame, xs: np.ndarray, lo: float, hi: float, ds: float) -> np.ndarray:
    """d(x_i) = int_lo^hi phi(x_i, y) dy at each x_i [m]."""
    return np.array([float(np.sum((c := frame.column(float(x), lo, hi, ds))["w"] * c["phi"])) for x in xs])


def _polyline(wall, spacing: float) -> np.ndarray:
    """The wall path's vertices, arcs sampled at most ``spacing`` apart."""
    from scenes import geometry as geo
    return geo.path_polyline(wall, spacing)


def bed_elevation(scene, xs: np.ndarray) -> np.ndarray:
    """z_b(x): the lowest y where a wall path crosses (or runs along) the vertical line x; the
    domain's lower y where none does."""
    (x0, y_low), (x1, _) = scene.geometry.domain.lower, scene.geometry.domain.upper
    xs = np.atleast_1d(np.asarray(xs, float))
    zb = np.full(xs.shape, np.inf)
    eps = 1e-9 * (x1 - x0)
    for wall in geo.all_walls(scene.geometry):
        pts = _polyline(wall, (x1 - x0) / 2000.0)
        for a, b in zip(pts[:-1], pts[1:]):
            lo, hi = min(a[0], b[0]), max(a[0], b[0])
            hit = (xs >= lo - eps) & (xs <= hi + eps)
            if not hit.any():
                continue
            if hi - lo <= eps:                       # vertical: the whole segment lies on x
                y = np.full(hit.sum(), min(a[1], b[1]))
            else:
                y = a[1] + (xs[hit] - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
            zb[hit] = np.minimum(zb[hit], y)
    return np.where(np.isfinite(zb), np.maximum(zb, y_low), y_low)

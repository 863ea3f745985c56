"""Kernel interpolation of a particle state at points: fluid fraction, velocity, pressure.

At a point x the kernel sums S_f = sum_fluid V_j W(x - x_j) and S_w = sum_wall V_j W(x - x_j),
V_j = m_j / rho_j, give the fluid fraction

    phi(x) = clip( S_f / (1 - S_w), 0, 1 )      (0 where S_w > 0.9: inside a wall)

which is 1 in the bulk and next to dynamic-boundary walls, 1/2 on a flat free surface and 0 in the
air; velocity and pressure are Shepard-normalised over fluid particles only,
u(x) = sum_fluid V_j u_j W / S_f (Shepard 1968). On a section x = const from y0 to y1, sampled at
spacing ds:

    wetted depth d = int phi dy,   section-mean velocity U = int phi u dy / d,
    unit discharge q = int phi u dy,   maximum velocity = max u where phi >= 1/2.
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from scenes.quantities import section_quantities  # noqa: F401  (re-exported: the one definition)

from .compose import R
from .effects.base import FLUID, INV_H, SUPPORT2, W_NORM


def make_interpolator(kernel_w):
    @njit(parallel=True)
    def interpolate(px, py, x, y, vx, vy, rho, p, m, kind, cell_start, grid_f, ncx, ncy, prm, out):
        """out[k] = (phi, u, v, p, S_f) at point k."""
        inv_h = prm[INV_H]
        w_norm = prm[W_NORM]
        support2 = prm[SUPPORT2]
        for k in prange(px.size):
            cxi = min(max(int((px[k] - grid_f[0]) * grid_f[2]), 0), ncx - 1)
            cyi = min(max(int((py[k] - grid_f[1]) * grid_f[2]), 0), ncy - 1)
            sf = 0.0
            sw = 0.0
            su = 0.0
            sv = 0.0
            sp = 0.0
            for cy in range(max(cyi - R, 0), min(cyi + R + 1, ncy)):
                row = cy * ncx
                for j in range(cell_start[row + max(cxi - R, 0)], cell_start[row + min(cxi + R, ncx - 1) + 1]):
                    dxk = px[k] - x[j]
                    dyk = py[k] - y[j]
                    r2 = dxk * dxk + dyk * dyk
                    if r2 >= support2 or m[j] == 0.0:
                        continue
                    vw = m[j] / rho[j] * w_norm * kernel_w(np.sqrt(r2) * inv_h)
                    if kind[j] == FLUID:
                        sf += vw
                        su += vw * vx[j]
                        sv += vw * vy[j]
                        sp += vw * p[j]
                    else:
                        sw += vw
            phi = 0.0
            if sw < 0.9:
                phi = min(max(sf / (1.0 - sw), 0.0), 1.0)
            out[k, 0] = phi
            if sf > 1e-9:
                out[k, 1] = su / sf
                out[k, 2] = sv / sf
                out[k, 3] = sp / sf
            else:
                out[k, 1] = np.nan
                out[k, 2] = np.nan
                out[k, 3] = np.nan
            out[k, 4] = sf
    return interpolate


_INTERP = {}


def interpolator(kernel_spec):
    if kernel_spec.name not in _INTERP:
        _INTERP[kernel_spec.name] = make_interpolator(kernel_spec.w)
    return _INTERP[kernel_spec.name]


def front_position(x: np.ndarray, y: np.ndarray, kind: np.ndarray, y_min: float, y_max: float) -> float:
    """The surge front: the largest x of fluid particles in the band y_min <= y <= y_max."""
    sel = (kind == FLUID) & (y >= y_min) & (y <= y_max)
    return float(x[sel].max()) if sel.any() else float("nan")

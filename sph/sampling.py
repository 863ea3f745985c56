"""Kernel interpolation of a particle state at points: fluid fraction, velocity, pressure.

At a point x the kernel sums S_f = sum_fluid V_j W(x - x_j) and S_w = sum_wall V_j W(x - x_j),
V_j = m_j / rho_j, give the fluid fraction (an inflow buffer's particles, kind 3, are water here:
they count in S_f, with their set velocity)

    phi(x) = clip( S_f / (1 - S_w), 0, 1 )      (0 where S_w > 0.9: inside a wall)

which is 1 in the bulk and next to dynamic-boundary walls, 1/2 on a flat free surface and 0 in the
air. On sections and fronts phi is also 0 at points inside the walls' solids
(:func:`make_solid_mask`: beyond a wall's face, inside a thin plate), as VOF cells in a solid are:
there S_f / (1 - S_w) still counts the wall's fringe as water (a section over a bed read 13.19 m
of water at rest for 13 m, one through the baffle hole 3.44 m for 3 m, at dx = 0.25 m).
Velocity and pressure are Shepard-normalised over fluid particles only,
u(x) = sum_fluid V_j u_j W / S_f (Shepard 1968). On a section x = const from y0 to y1, sampled at
spacing ds:

    wetted depth d = int phi dy,   section-mean velocity U = int phi u dy / d,
    unit discharge q = int phi u dy,   maximum velocity = max u where phi >= 1/2.
"""
from __future__ import annotations

import hashlib

import numpy as np
from numba import njit, prange
from scipy.spatial import cKDTree

from scenes import geometry as geo
from scenes.model import Scene, Side
from scenes.quantities import section_quantities  # noqa: F401  (re-exported: the one definition)

from .compose import R
from .effects.base import BUFFER, FLUID, INV_H, SUPPORT2, W_NORM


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
                    if kind[j] == FLUID or kind[j] == BUFFER:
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


def make_solid_mask(scene: Scene, support: float):
    """A function (px, py) -> bool array, True inside the solid of a wall as SPH lays its
    particles (:func:`sph.particles.sph_walls`): within the particle layers' thickness of a thin
    plate (``side = both``), or on a one-sided wall's solid side to the layers' depth plus the
    kernel support (beyond that no fluid is within reach). Only where the foot of the point on
    the path lies inside the path: the water beside a plate's end (a baffle hole, the gate's
    lip) stays. Set-up only (numpy, scipy): the walls' fine samplings and trees are built here."""
    from .particles import sph_walls
    eff = scene.effects
    dx = scene.numerics.dx
    if eff.dynamic_boundary is not None:
        thickness = eff.dynamic_boundary.layers * dx
    elif eff.repulsive_wall is not None:
        rw = eff.repulsive_wall
        thickness = max(rw.layers - 1, 0) * (rw.spacing or dx)
    else:
        return lambda px, py: np.zeros(np.size(px), bool)
    fine = dx / 8
    walls = []
    for wall in sph_walls(scene):
        line, nrm = geo.sample_path(wall, fine, 0.0)
        if len(line):
            walls.append((wall.side, line, nrm, cKDTree(line)))

    done: dict[bytes, np.ndarray] = {}   # compare samples the same points at every time

    def mask(px, py) -> np.ndarray:
        pts = np.column_stack([np.ravel(px), np.ravel(py)])
        key = hashlib.blake2b(pts.tobytes(), digest_size=16).digest()
        if key in done:
            return done[key]
        solid = np.zeros(len(pts), bool)
        for side, line, nrm, tree in walls:
            _d, k = tree.query(pts)
            rel = pts - line[k]
            s = np.einsum("ij,ij->i", rel, nrm[k])                  # to the path's right
            t = rel[:, 0] * -nrm[k, 1] + rel[:, 1] * nrm[k, 0]      # along the path
            inside = np.abs(t) <= 0.75 * fine                       # mid-spaced samples: fine/2
            if side is Side.both:
                solid |= inside & (np.abs(s) <= max(thickness, fine) / 2)
            elif side is Side.right:
                solid |= inside & (s > 0) & (s <= thickness + support)
            else:
                solid |= inside & (s < 0) & (s >= -(thickness + support))
        solid.flags.writeable = False
        done[key] = solid
        return solid
    return mask


def front_position(x: np.ndarray, y: np.ndarray, kind: np.ndarray, y_min: float, y_max: float) -> float:
    """The surge front: the largest x of fluid particles in the band y_min <= y <= y_max."""
    sel = (kind == FLUID) & (y >= y_min) & (y <= y_max)
    return float(x[sel].max()) if sel.any() else float("nan")

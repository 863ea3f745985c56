"""Guards: the checks after every step that stop a run going unstable, with a diagnosis.

Criteria, in increasing priority: the density deviation |rho/rho0 - 1| above
``numerics.max_density_deviation``, a fluid particle outside the guard box (:func:`guard_box`), a
fluid particle inside a wall's solid (:func:`solid_raster`), a NaN or Inf, and a time step
collapsed below 1e-4 of its initial estimate. The guard pass also reduces the largest speed,
acceleration and density deviation, which set the next time step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from scenes import geometry as geo

from .effects import wall_layout
from .effects.base import EXPANSION_GUARD, FLUID, MAX_DEV, RHO0
from .state import Bounds

NCHUNK = 64
# guard codes, in increasing priority
OK, DENSITY, LEFT_DOMAIN, IN_WALL, NONFINITE, DT_COLLAPSE = 0, 1, 2, 3, 4, 5
GUARD_NAMES = {DENSITY: "density deviation", LEFT_DOMAIN: "particle left the domain",
               IN_WALL: "particle crossed a wall", NONFINITE: "NaN or Inf in the state",
               DT_COLLAPSE: "time step collapsed"}


@njit(cache=True, parallel=True)
def guard(s, w, prm, bounds, res):
    """The guards, and the reductions the next time step needs:
    res[c] = (max |v|^2, max |a|^2, max |rho/rho0-1|, code, particle, value) per chunk c."""
    x = s.x
    y = s.y
    vx = s.vx
    vy = s.vy
    rho = s.rho
    kind = s.kind
    ax = w.ax
    ay = w.ay
    dom = bounds.box
    solid = bounds.solid
    solid_f = bounds.solid_f
    n = x.size
    rho0 = prm[RHO0]
    max_dev = prm[MAX_DEV]
    expansion = prm[EXPANSION_GUARD]
    nsx, nsy = solid.shape
    chunk = (n + NCHUNK - 1) // NCHUNK
    for c in prange(NCHUNK):
        v2max = 0.0
        a2max = 0.0
        devmax = 0.0
        code = 0
        who = -1
        val = 0.0
        for i in range(c * chunk, min(n, (c + 1) * chunk)):
            if kind[i] != FLUID:
                continue
            v2 = vx[i] * vx[i] + vy[i] * vy[i]
            a2 = ax[i] * ax[i] + ay[i] * ay[i]
            # summation density is deficient at free surfaces and massless walls by construction:
            # there only compression is a guard criterion (expansion_guard = 0)
            dev = rho[i] / rho0 - 1.0
            if dev < 0.0:
                dev = -dev * expansion
            xi = x[i]
            yi = y[i]
            if not (np.isfinite(v2) and np.isfinite(a2) and np.isfinite(dev)
                    and np.isfinite(xi) and np.isfinite(yi)):
                if code < NONFINITE:
                    code, who, val = NONFINITE, i, 0.0
                continue
            v2max = max(v2max, v2)
            a2max = max(a2max, a2)
            devmax = max(devmax, dev)
            if code < IN_WALL:
                ix = int((xi - solid_f[0]) * solid_f[2])
                iy = int((yi - solid_f[1]) * solid_f[2])
                if 0 <= ix < nsx and 0 <= iy < nsy and solid[ix, iy]:
                    code, who, val = IN_WALL, i, 0.0
            if code < LEFT_DOMAIN and (xi < dom[0] or xi > dom[2] or yi < dom[1] or yi > dom[3]):
                code, who, val = LEFT_DOMAIN, i, 0.0
            if code < DENSITY and dev > max_dev:
                code, who, val = DENSITY, i, dev
        res[c, 0] = v2max
        res[c, 1] = a2max
        res[c, 2] = devmax
        res[c, 3] = code
        res[c, 4] = who
        res[c, 5] = val


def solid_raster(scene, support: float) -> tuple[np.ndarray, np.ndarray]:
    """A raster of the walls' solid side, cell dx/4: a fluid particle in a marked cell has crossed
    a wall's surface (by up to 0.4 dx, the raster's resolution). Returns (raster, (x origin,
    y origin, 1 / cell)). The solid's depth is the wall model's ``solid_depth``; a thin plate of
    a model without one (massless repulsive lines) is not rastered."""
    dx = scene.numerics.dx
    cs = dx / 4
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    pad = support + 8 * dx
    ox, oy = x0 - pad, y0 - pad
    nx = int(math.ceil((x1 - x0 + 2 * pad) / cs))
    ny = int(math.ceil((y1 - y0 + 2 * pad) / cs))
    while nx * ny > 32_000_000:
        cs *= 2
        nx, ny = (nx + 1) // 2, (ny + 1) // 2
    solid = np.zeros((nx, ny), dtype=np.uint8)
    layout = wall_layout(scene)
    depth = layout.solid_depth if layout is not None else 0.0
    # a marked cell reaches up to sqrt(2) cs from its sample point: sampling starts 1.5 cs inside
    # the solid so that no cell reaches across the wall's surface into the fluid
    margin = 1.5 * cs
    from .particles import sph_walls
    for wall in sph_walls(scene):
        if wall.side is geo.Side.both:
            # a thin plate: its surfaces lie at +-depth / 2 about the path
            half = depth / 2 - margin
            if half <= 0:
                continue
            offsets = np.arange(-half, half + 1e-12, cs / 2)
        else:
            offsets = np.arange(margin, max(depth, support) + 1e-12, cs / 2)
            if wall.side is geo.Side.left:
                offsets = -offsets
        for off in offsets:
            pts, _ = geo.sample_path(wall, cs / 2, float(off))
            ix = np.floor((pts[:, 0] - ox) / cs).astype(np.int64)
            iy = np.floor((pts[:, 1] - oy) / cs).astype(np.int64)
            ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
            solid[ix[ok], iy[ok]] = 1
    return solid, np.array([ox, oy, 1.0 / cs])


def wall_box(scene) -> list[float]:
    """(x0, y0, x1, y1): the domain grown by the wall layers' thickness (at least a kernel
    support), which holds every wall particle."""
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    n = scene.numerics
    layout = wall_layout(scene)
    thickness = layout.thickness if layout is not None else 0.0
    pad = max(thickness, n.dx, 2 * n.h_over_dx * n.dx)
    return [x0 - pad, y0 - pad, x1 + pad, y1 + pad]


def guard_box(scene) -> np.ndarray:
    """(x0, y0, x1, y1) a fluid particle must stay in: the :func:`wall_box` (crossing a wall is
    the solid raster's test, not this one), with a side holding an atmosphere opening moved out
    by the domain's size (a splash through the open top of a tank falls back; it has not left)."""
    from scenes.model import OpeningKind
    (x0, y0), (x1, y1) = scene.geometry.domain.lower, scene.geometry.domain.upper
    box = wall_box(scene)
    wx, wy = x1 - x0, y1 - y0
    moved = {"left": (0, x0 - wx), "bottom": (1, y0 - wy), "right": (2, x1 + wx), "top": (3, y1 + wy)}
    for op in scene.geometry.openings:
        if op.kind is OpeningKind.atmosphere:
            k, value = moved[geo.box_side(scene.geometry.domain, op.start, op.end)]   # validated
            box[k] = value
    return np.array(box)


def bounds_for(scene, support: float) -> Bounds:
    solid, solid_f = solid_raster(scene, support)
    return Bounds(guard_box(scene), solid, solid_f)

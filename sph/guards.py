"""Guards: the checks after every step that stop a run going unstable, with a diagnosis.

Criteria, in increasing priority: the density deviation |rho/rho0 - 1| above
``numerics.max_density_deviation``, a fluid particle outside the guard box (:func:`guard_box`), a
fluid particle inside a wall's solid (:func:`solid_raster`), a NaN or Inf, and a time step
collapsed below 1e-4 of its initial estimate. The force loop checks each fluid particle where it
settles the particle's rates (:func:`check_fluid`, :func:`merge_check`), and reduces per chunk the
largest speed, acceleration and density deviation, which set the next time step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from scenes import geometry as geo

from .effects import wall_layout
from .effects.base import EXPANSION_GUARD, MAX_DEV, RHO0
from .state import Bounds

# guard codes, in increasing priority
OK, DENSITY, LEFT_DOMAIN, IN_WALL, NONFINITE, DT_COLLAPSE = 0, 1, 2, 3, 4, 5
GUARD_NAMES = {DENSITY: "density deviation", LEFT_DOMAIN: "particle left the domain",
               IN_WALL: "particle crossed a wall", NONFINITE: "NaN or Inf in the state",
               DT_COLLAPSE: "time step collapsed"}


FLOAT_MAX = float(np.finfo(np.float64).max)


@njit(inline="always")
def finite(v):
    """v is neither NaN nor infinite. Written as comparisons, which are false for a NaN under
    every fast-math flag but 'nnan': inlined into the force loop's fast-math body,
    ``np.isfinite`` of a computed value (|v|^2 of a NaN velocity) read True."""
    return -FLOAT_MAX <= v <= FLOAT_MAX


@njit(inline="always")
def check_fluid(i, s, ax_i, ay_i, prm, bounds):
    """Fluid particle i against the guards, its rates ``ax_i, ay_i`` just settled:
    (|v|^2, |a|^2, density deviation, code, value), ``code`` the highest-priority criterion it
    trips (OK for none). A NaN or Inf gives zero maxima, so it cannot set the next time step.
    The force loop calls it where it settles each particle's rates (sph.compose), while the
    particle's state is still in cache: a pass of its own streamed the state and the rates once
    more, 3-6 % of a step (more past the L3, ``bench/bench_sph.py --stages --weak``)."""
    x_i = s.x[i]
    y_i = s.y[i]
    vx_i = s.vx[i]
    vy_i = s.vy[i]
    v2 = vx_i * vx_i + vy_i * vy_i
    a2 = ax_i * ax_i + ay_i * ay_i
    # summation density is deficient at free surfaces and massless walls by construction:
    # there only compression is a guard criterion (expansion_guard = 0)
    dev = s.rho[i] / prm[RHO0] - 1.0
    if dev < 0.0:
        dev = -dev * prm[EXPANSION_GUARD]
    if not (finite(v2) and finite(a2) and finite(dev) and finite(x_i) and finite(y_i)):
        return 0.0, 0.0, 0.0, NONFINITE, 0.0
    solid = bounds.solid
    solid_f = bounds.solid_f
    ix = int((x_i - solid_f[0]) * solid_f[2])
    iy = int((y_i - solid_f[1]) * solid_f[2])
    if 0 <= ix < solid.shape[0] and 0 <= iy < solid.shape[1] and solid[ix, iy]:
        return v2, a2, dev, IN_WALL, 0.0
    box = bounds.box
    if x_i < box[0] or x_i > box[2] or y_i < box[1] or y_i > box[3]:
        return v2, a2, dev, LEFT_DOMAIN, 0.0
    if dev > prm[MAX_DEV]:
        return v2, a2, dev, DENSITY, dev
    return v2, a2, dev, OK, 0.0


@njit(inline="always")
def merge_check(found, i, v2, a2, dev, code, value):
    """One particle's check into a chunk's row ``found`` = (max |v|^2, max |a|^2, max density
    deviation, code, particle, value): the highest code, and of the particles that trip it the
    first slot, so the diagnosis names the same particle however the slots are split in chunks."""
    found[0] = max(found[0], v2)
    found[1] = max(found[1], a2)
    found[2] = max(found[2], dev)
    if code > found[3] or (code == found[3] and code != OK and i < found[4]):
        found[3] = code
        found[4] = i
        found[5] = value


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

"""Outlet: fluid that crosses an ``outlet`` opening leaves the simulation.

An outlet opening is a segment a-b on the domain box with outward normal n and unit tangent t.
A fluid particle i is removed when

    (x_i - a) . n > 0   and   0 <= (x_i - a) . t <= |b - a|

i.e. once it has crossed the opening's line within its extent. Removal is exact bookkeeping, not
a force: the particle becomes ``GONE`` in the compiled loop (it takes no further part in any sum)
and is dropped from the arrays at the next event, where its volume m_i / rho0 is added to the
run's outflow. As the outflow boundary of Federico et al. (2012), Eur. J. Mech. B/Fluids 34:35,
doi:10.1016/j.euromechflu.2012.02.002 (particles leaving the domain are deleted); upstream of the
outlet the scene's ``calm_reach`` keeps the flow that reaches it slow, so the missing support
beyond the line does not disturb the flow.
"""
from __future__ import annotations

import math

from numba import njit

from scenes.model import OpeningKind

from .base import Effect

MAX_OUTLETS = 4
SLOTS = 7  # ax, ay, nx, ny, tx, ty, length


@njit(cache=True, inline="always")
def outlet_crossed(i, x, y, prm, off):
    for k in range(int(prm[off])):
        b = off + 1 + SLOTS * k
        dxa = x[i] - prm[b]
        dya = y[i] - prm[b + 1]
        if dxa * prm[b + 2] + dya * prm[b + 3] > 0.0:
            s = dxa * prm[b + 4] + dya * prm[b + 5]
            if 0.0 <= s <= prm[b + 6]:
                return True
    return False


def outlet_segments(scene) -> list[tuple[float, ...]]:
    """(ax, ay, nx, ny, tx, ty, length) of each outlet opening, n the domain box's outward normal."""
    from scenes.geometry import BOX_NORMALS, box_side
    out = []
    for op in scene.geometry.openings:
        if op.kind is not OpeningKind.outlet:
            continue
        (ax, ay), (bx, by) = op.start, op.end
        n = BOX_NORMALS[box_side(scene.geometry.domain, op.start, op.end)]   # validated: on a side
        length = math.hypot(bx - ax, by - ay)
        out.append((ax, ay, *n, (bx - ax) / length, (by - ay) / length, length))
    return out


def outlet(params) -> Effect:
    def values(scene, num):
        segs = outlet_segments(scene)
        flat = [float(len(segs))]
        for seg in segs:
            flat.extend(seg)
        return tuple(flat + [0.0] * (1 + SLOTS * MAX_OUTLETS - len(flat)))

    return Effect(
        name="outlet",
        summary="remove fluid particles that cross an outlet opening; count their volume",
        reference="Federico et al. (2012) doi:10.1016/j.euromechflu.2012.02.002",
        param_names=("n_outlets",) + tuple(f"outlet{k}_{s}" for k in range(MAX_OUTLETS)
                                           for s in ("ax", "ay", "nx", "ny", "tx", "ty", "length")),
        fluid_sink=outlet_crossed, param_values=values,
    )

"""Constant-head inflow: the level beside an inlet opening is held at a given elevation.

The inlet opening (a vertical side of the domain box, from the bed up) is closed for SPH by wall
particles (:func:`inlet_closures`), and the zone of width ``zone_width`` beside it is a reservoir
of unlimited supply: at every event (sampling time) every site of the zone's lattice below
``level`` (columns dx apart from the opening, rows dx apart from the bed; the free surface of such
a lattice lies dx/2 above its top row) is refilled: the zone's deficit of particles against its
sites is made up at the emptiest sites (none closer than 0.9 dx to a particle), moving at the
zone's mean horizontal velocity. The added volume is counted (``Simulation.inflow_volume``), so mass
bookkeeping stays exact. Between events the level falls by at most the drawdown of one sampling
interval (about q dt_sample / zone_width: 0.4 m for q = 16 m^2/s, 0.05 s and 2 m), so the head is
constant to that accuracy. An alternative to a replenishment tank (issue 4), of the kind of the
inflow buffers of Federico et al. (2012), doi:10.1016/j.euromechflu.2012.02.002, simplified to
top-ups at events.
"""
from __future__ import annotations

import numpy as np

from scenes.model import LineTo, Side, Wall

from .base import FLUID, Effect


def _inlet(scene, params):
    return [op for op in scene.geometry.openings if op.name == params.opening][0]


def inlet_closures(scene) -> tuple[Wall, ...]:
    """SPH walls along the constant-head inlet, solid outside the domain."""
    ch = scene.effects.constant_head_inflow
    if ch is None:
        return ()
    op = _inlet(scene, ch)
    (x0, _), _ = scene.geometry.domain.lower, scene.geometry.domain.upper
    lo, hi = sorted((op.start[1], op.end[1]))
    x = op.start[0]
    # travel upwards: on the left side the solid (x < x0) lies on the left of travel
    side = Side.left if abs(x - x0) < 1e-9 else Side.right
    return (Wall(name=f"{op.name}_closure", start=(x, lo), segments=(LineTo(to=(x, hi)),), side=side),)


def constant_head_inflow(params) -> Effect:
    state = {}

    def zone(sim):
        """Fixed at the first event: the zone's centre, half width and lattice sites below the
        level (columns dx apart from the opening, rows bed + (k + 1/2) dx)."""
        if not state:
            dx = sim.num.dx
            op = _inlet(sim.scene, params)
            x_in, bed = op.start[0], min(op.start[1], op.end[1])
            n = max(1, int(round(params.zone_width / dx)))
            sign = 1.0 if abs(x_in - sim.scene.geometry.domain.lower[0]) < 1e-9 else -1.0
            cols = x_in + sign * (np.arange(n) + 0.5) * dx
            rows = bed + (np.arange(int(np.floor((params.level - bed) / dx + 1e-9))) + 0.5) * dx
            X, Y = np.meshgrid(cols, rows)
            state.update(centre=cols.mean(), half=(cols.max() - cols.min()) / 2 + dx / 2,
                         sites=np.column_stack([X.ravel(), Y.ravel()]))
        return state["centre"], state["half"], state["sites"]

    def refill(sim) -> None:
        dx = sim.num.dx
        centre, half, sites = zone(sim)
        beside = (sim.kind == FLUID) & (np.abs(sim.x - centre) <= half)
        # the zone holds as many particles below the level as its lattice has sites: the deficit
        # is refilled at the emptiest sites (largest distance to any particle, at least 0.9 dx),
        # wherever the flow opened them (holes, a film on the closure wall); counting first keeps
        # a disordered zone, whose spacing fluctuates about dx, from being over-packed
        from scipy.spatial import cKDTree
        deficit = len(sites) - int(np.count_nonzero(beside & (sim.y < params.level)))
        if deficit <= 0:
            return
        d, _ = cKDTree(np.column_stack([sim.x, sim.y])).query(sites)
        order = np.argsort(-d)
        pick = order[d[order] >= 0.9 * dx][:deficit]
        if len(pick) == 0:
            return
        pts = sites[pick]
        # new water moves on with the zone's mean horizontal speed: supply, not water at rest
        # that the flow must first accelerate (that would need a mound above the level)
        u = float(sim.vx[beside].mean()) if beside.any() else 0.0
        vel = np.column_stack([np.full(len(pts), u), np.zeros(len(pts))])
        sim.add_fluid(pts, vel)

    return Effect(
        name="constant_head_inflow",
        summary="refill every empty lattice site of the zone beside an inlet below `level` at every event; count the volume",
        reference="project's construction; cf. Federico et al. (2012) doi:10.1016/j.euromechflu.2012.02.002",
        on_event=refill,
    )

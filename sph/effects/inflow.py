"""Constant-head inflow: the level beside an inlet opening is held at a given elevation.

The inlet opening (a vertical side of the domain box, from the bed up) is closed for SPH by wall
particles (:func:`inlet_closures`), and the zone of width ``zone_width`` beside it is a reservoir
of unlimited supply: at every event (sampling time) each lattice column x_c of the zone whose
highest fluid particle (within dx/2 of x_c) lies at or below ``level - 3 dx / 2`` is topped up with
particles moving at the column's mean horizontal velocity, dx apart, up to ``level - dx/2``, none closer than 0.9 dx to a particle there (the free surface of a lattice of spacing dx
lies dx/2 above its top row). The added volume is counted (``Simulation.inflow_volume``), so mass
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

    def refill(sim) -> None:
        scene = sim.scene
        dx = sim.num.dx
        if "cols" not in state:
            op = _inlet(scene, params)
            (x0, _) = scene.geometry.domain.lower
            x_in = op.start[0]
            n = max(1, int(round(params.zone_width / dx)))
            sign = 1.0 if abs(x_in - x0) < 1e-9 else -1.0
            state["cols"] = x_in + sign * (np.arange(n) + 0.5) * dx
            state["bed"] = min(op.start[1], op.end[1])
        cols, bed, level = state["cols"], state["bed"], params.level
        fl = sim.kind == FLUID
        xs, ys = sim.x[fl], sim.y[fl]
        zone = (xs >= cols.min() - dx / 2) & (xs <= cols.max() + dx / 2)
        xs, ys = xs[zone], ys[zone]
        us = sim.vx[fl][zone]
        new, vel = [], []
        for xc in cols:
            sel = np.abs(xs - xc) < dx / 2
            top = float(ys[sel].max()) if sel.any() else bed - dx / 2
            if top > level - 1.5 * dx + 1e-9:
                continue
            # new water moves on with the column's mean horizontal speed: supply, not a
            # pile of water at rest that the flow must first accelerate (that would need a mound
            # above the level to drive it and the head would sag by its height)
            u_col = float(us[sel].mean()) if sel.any() else 0.0
            y = top + dx
            while y <= level - dx / 2 + 1e-9:
                new.append((xc, y))
                vel.append((u_col, 0.0))
                y += dx
        if new:
            pts = np.array(new)
            vel = np.array(vel)
            # never closer than 0.9 dx to a particle already there (a neighbour column's drifted
            # particle): an overlap would be a density spike of the order of the overlap
            from scipy.spatial import cKDTree
            d, _ = cKDTree(np.column_stack([sim.x, sim.y])).query(pts)
            keep = d >= 0.9 * dx
            sim.add_fluid(pts[keep], vel[keep])

    return Effect(
        name="constant_head_inflow",
        summary="top up the zone beside an inlet to `level` at every event (moving with the column); count the volume",
        reference="project's construction; cf. Federico et al. (2012) doi:10.1016/j.euromechflu.2012.02.002",
        on_event=refill,
    )

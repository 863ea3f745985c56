"""Initial particles of a scene: a lattice of fluid in each water polygon, wall particles along the
wall paths (layers for dynamic boundaries, one line for the repulsive force), hydrostatic density."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from scenes import geometry as geo
from scenes.model import Scene, Side

from .effects.base import BUFFER, FLUID, WALL


@dataclass
class Particles:
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    m: np.ndarray
    kind: np.ndarray   # int32: 0 fluid, 1 wall, 3 inflow buffer
    pid: np.ndarray    # int64 identity, survives reordering
    wall_spacing: float

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == FLUID))

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.kind == WALL))

    @property
    def n_buffer(self) -> int:
        return int(np.count_nonzero(self.kind == BUFFER))


def sph_walls(scene: Scene):
    """The scene's walls (openings, constant-head inlets included, stay open), as SPH lays its
    particles on them. A radial gate's skin plate is wetted on its upstream face only: its
    layers lie behind that face, on the trunnion side (``side = right`` of the path, which runs
    clockwise about the trunnion), so the plate's wetted face is the arc and its lip stands at
    the scene's opening. Layers centred on the arc (right for a plate wetted on both sides, as
    the baffle is) put the wetted face 1.5 dx upstream of the arc and the lowest particle level
    with the lip, so the lip acted half a spacing low: at dx = 0.25 m an opening of 2.88 m
    instead of 3 m, and a jet contraction Cc of 0.60 instead of 0.65 (docs/sluice.md).
    """
    gates = {g.name for g in scene.geometry.radial_gates}
    return tuple(dataclasses.replace(w, side=Side.right) if w.name in gates else w
                 for w in geo.all_walls(scene.geometry))


def wall_points(scene: Scene) -> tuple[np.ndarray, float, bool]:
    """Wall particle positions, their spacing, and whether they carry mass (dynamic boundary)."""
    dx = scene.numerics.dx
    eff = scene.effects
    pts = []
    if eff.dynamic_boundary is not None:
        spacing, massive = dx, True
        for wall in sph_walls(scene):
            for off in geo.wall_layer_offsets(wall.side, eff.dynamic_boundary.layers, dx):
                p, _ = geo.sample_path(wall, dx, off)
                pts.append(p)
    elif eff.repulsive_wall is not None:
        rw = eff.repulsive_wall
        spacing, massive = (rw.spacing or dx), rw.layers > 1
        for wall in sph_walls(scene):
            # a massless line on the wall itself (the force); with layers > 1, layers - 1 more
            # lines with mass behind it, at (k + 1/2) spacing like a lattice continued into the
            # solid, so that the fluid's kernel sums have their support (massive ones tagged below)
            pts.append(geo.sample_path(wall, spacing, 0.0)[0])
            for off in geo.wall_layer_offsets(wall.side, rw.layers - 1, spacing):
                pts.append(geo.sample_path(wall, spacing, off)[0])
    else:
        return np.zeros((0, 2)), dx, False
    allp = np.vstack(pts) if pts else np.zeros((0, 2))
    # where walls meet, keep one of two particles closer than 0.4 spacing (layers are 0.5 apart)
    keep = geo.dedupe(allp, 0.4 * spacing)
    return allp[keep], spacing, massive


def wall_masses(scene: Scene, walls: np.ndarray, spacing: float, massive: bool) -> np.ndarray:
    """Dynamic boundaries: every particle rho0 s^2. Repulsive walls: 0 on the force line (on a
    wall path), rho0 s^2 on the support layers behind it (layers > 1)."""
    rho0 = scene.fluid.rho0
    if not massive:
        return np.zeros(len(walls))
    m = np.full(len(walls), rho0 * spacing * spacing)
    if scene.effects.repulsive_wall is not None:
        for wall in sph_walls(scene):
            # on the path: within spacing/4 of a fine sampling of it (support layers are >= s/2 off)
            line, _ = geo.sample_path(wall, spacing / 16, 0.0)
            d, _ = cKDTree(line).query(walls)
            m[d < 0.25 * spacing] = 0.0
    return m


def fluid_points(scene: Scene, walls: np.ndarray, wall_spacing: float, massive: bool):
    dx = scene.numerics.dx
    pts, vel, surf = [], [], []
    for region in scene.geometry.water:
        p = geo.lattice_in_polygon(geo.water_polygon(scene.geometry, region), dx)
        pts.append(p)
        vel.append(np.tile(region.velocity, (len(p), 1)))
        surf.append(np.full(len(p), max(q[1] for q in region.polygon)))
    p = np.vstack(pts)
    v = np.vstack(vel)
    s = np.concatenate(surf)
    if len(walls):
        # fluid must not overlap the wall particles: a dynamic-boundary layer sits dx from the
        # first fluid row, a repulsive wall line dx/2 from it
        clearance = 0.75 * dx if scene.effects.dynamic_boundary is not None else 0.4 * dx
        # bounded: only whether a wall particle is within the clearance matters (d = inf beyond),
        # and an unbounded query from the bulk to wall lines costs seconds at fine dx
        d, _ = cKDTree(walls).query(p, distance_upper_bound=clearance)
        ok = d >= clearance
        p, v, s = p[ok], v[ok], s[ok]
    return p, v, s


def hydrostatic_density(rho0, c0, gamma, g_abs, depth):
    """rho = rho0 (1 + rho0 g depth / B)^(1/gamma), the Tait inverse of p = rho0 g depth."""
    B = rho0 * c0 * c0 / gamma
    return rho0 * (1.0 + rho0 * g_abs * np.maximum(depth, 0.0) / B) ** (1.0 / gamma)


def make_particles(scene: Scene, c0: float, support: float) -> Particles:
    rho0 = scene.fluid.rho0
    dx = scene.numerics.dx
    g_abs = math.hypot(*scene.fluid.g)
    gamma = scene.effects.tait_eos.gamma
    walls, wall_spacing, massive = wall_points(scene)
    fp, fv, fsurf = fluid_points(scene, walls, wall_spacing, massive)
    nf, nw = len(fp), len(walls)
    x = np.concatenate([fp[:, 0], walls[:, 0]]) if nw else fp[:, 0].copy()
    y = np.concatenate([fp[:, 1], walls[:, 1]]) if nw else fp[:, 1].copy()
    vx = np.concatenate([fv[:, 0], np.zeros(nw)])
    vy = np.concatenate([fv[:, 1], np.zeros(nw)])
    rho = np.full(nf + nw, rho0)
    if scene.effects.continuity_density is not None:
        rho[:nf] = hydrostatic_density(rho0, c0, gamma, g_abs, fsurf - fp[:, 1])
    if massive and nw and scene.effects.dynamic_boundary is not None:
        # wall particles under water start hydrostatic too (surface of the nearest fluid)
        d, k = cKDTree(fp).query(walls, distance_upper_bound=support)
        near = np.isfinite(d)
        depth = np.zeros(nw)
        depth[near] = fsurf[k[near]] - walls[near, 1]
        rho[nf:] = hydrostatic_density(rho0, c0, gamma, g_abs, depth)
    m = np.concatenate([np.full(nf, rho0 * dx * dx), wall_masses(scene, walls, wall_spacing, massive)])
    kind = np.concatenate([np.full(nf, FLUID, np.int32), np.full(nw, WALL, np.int32)])
    # the water beside a constant-head inlet starts as its inflow buffer (sph.effects.inflow)
    from .effects.inflow import initial_buffer
    kind[:nf][initial_buffer(scene, fp[:, 0], fp[:, 1])] = BUFFER
    return Particles(x=x, y=y, vx=vx, vy=vy, rho=rho, m=m, kind=kind,
                     pid=np.arange(nf + nw, dtype=np.int64), wall_spacing=wall_spacing)

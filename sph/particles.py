"""Initial particles of a scene: a lattice of fluid in each water polygon, wall particles along the
wall paths as the scene's wall model lays them (``Effect.walls``), and the initial density and
mass the density model asks for (hydrostatic for an evolved density; for a summed one the mass
that makes the lattice's sum rho0)."""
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
    fluid_mass: float  # mass of a water particle [kg per metre of width] (of the first water region)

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


def wall_model(effects):
    models = [e.walls for e in effects if e.walls is not None]
    return models[0] if models else None


def wall_points(scene: Scene, effects=None) -> tuple[np.ndarray, float, bool]:
    """Wall particle positions, their spacing, and whether they carry mass."""
    from .effects import build_effects
    model = wall_model(build_effects(scene) if effects is None else effects)
    if model is None:
        return np.zeros((0, 2)), scene.numerics.dx, False
    layout = model.layout(scene)
    return model.points(scene), layout.spacing, layout.massive


def _axis(lo: float, hi: float, dx: float, walled_lo: bool, walled_hi: bool) -> tuple[float, float, int]:
    """(first centre's cell edge, spacing, count) of the lattice along one axis of a water box."""
    extent = hi - lo
    if walled_lo and walled_hi:
        # between two walls: a whole number of spacings fits (the walls' own lines are laid so,
        # scenes.geometry.sample_path), within dx / (2 n) of dx
        n = max(1, round(extent / dx))
        return lo, (dx if abs(extent / dx - n) < 1e-9 else extent / n), n
    n = max(1, math.floor(extent / dx + 1e-9))
    # from the wall side: the partial row is left out at the free side
    return (hi - n * dx if walled_hi else lo), dx, n


def water_lattice(poly, dx: float, walled) -> tuple[np.ndarray, float, float]:
    """The cell centres strictly inside ``poly`` of a lattice over its bounding box, half a
    spacing off each side of the box that a wall holds: ``walled(side)`` for side in left, right,
    bottom, top. Along an axis with walls at both ends a whole number of spacings fits (spacing
    extent / round(extent / dx)); otherwise the spacing is dx from the walled end (or the low one)
    and the partial row is left out at the free end. Returns (points, sx, sy).

    A lattice of spacing dx from the low side leaves up to 1.5 dx at the far side where dx does
    not divide the box: water between two walls then starts with a gap at one of them, into
    which it falls (a hydrostatic tank 0.4 m wide at dx = 5.9 mm reached 0.27 m/s, against
    0.011 m/s at 5 mm)."""
    import shapely
    pts = np.asarray(poly, dtype=float)
    (xmin, ymin), (xmax, ymax) = pts.min(axis=0), pts.max(axis=0)
    x0, sx, nx = _axis(xmin, xmax, dx, walled("left"), walled("right"))
    y0, sy, ny = _axis(ymin, ymax, dx, walled("bottom"), walled("top"))
    X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * sx, y0 + (np.arange(ny) + 0.5) * sy, indexing="xy")
    cand = np.column_stack([X.ravel(), Y.ravel()])
    shape = shapely.Polygon(pts)
    shapely.prepare(shape)
    return cand[shapely.contains_xy(shape, cand[:, 0], cand[:, 1])], sx, sy


def _walled(walls: np.ndarray, poly, dx: float):
    """walled(side): whether wall particles lie within dx outside that side of the polygon's box
    all along it (sampled at 10-90 % of its length)."""
    pts = np.asarray(poly, dtype=float)
    (xmin, ymin), (xmax, ymax) = pts.min(axis=0), pts.max(axis=0)
    tree = cKDTree(walls) if len(walls) else None
    f = np.linspace(0.1, 0.9, 9)
    lines = {"left": (np.full(9, xmin - 0.5 * dx), ymin + f * (ymax - ymin)),
             "right": (np.full(9, xmax + 0.5 * dx), ymin + f * (ymax - ymin)),
             "bottom": (xmin + f * (xmax - xmin), np.full(9, ymin - 0.5 * dx)),
             "top": (xmin + f * (xmax - xmin), np.full(9, ymax + 0.5 * dx))}

    def walled(side: str) -> bool:
        if tree is None:
            return False
        d, _ = tree.query(np.column_stack(lines[side]), distance_upper_bound=dx)
        return bool(np.isfinite(d).all())
    return walled


def fluid_points(scene: Scene, walls: np.ndarray, clearance: float):
    """The fluid lattice in each water polygon (:func:`water_lattice`, fitted to the walls that
    hold it), without the points closer than ``clearance`` to a wall particle: positions,
    velocities, the region's surface level and each point's lattice cell area (sx sy)."""
    dx = scene.numerics.dx
    pts, vel, surf, area = [], [], [], []
    for region in scene.geometry.water:
        poly = geo.water_polygon(scene.geometry, region)
        p, sx, sy = water_lattice(poly, dx, _walled(walls, poly, dx))
        pts.append(p)
        vel.append(np.tile(region.velocity, (len(p), 1)))
        surf.append(np.full(len(p), max(q[1] for q in region.polygon)))
        area.append(np.full(len(p), sx * sy))
    p = np.vstack(pts)
    v = np.vstack(vel)
    s = np.concatenate(surf)
    a = np.concatenate(area)
    if len(walls):
        # bounded: only whether a wall particle is within the clearance matters (d = inf beyond),
        # and an unbounded query from the bulk to wall lines costs seconds at fine dx
        d, _ = cKDTree(walls).query(p, distance_upper_bound=clearance)
        ok = d >= clearance
        p, v, s, a = p[ok], v[ok], s[ok], a[ok]
    return p, v, s, a


def hydrostatic_density(rho0, c0, gamma, g_abs, depth):
    """rho = rho0 (1 + rho0 g depth / B)^(1/gamma), the Tait inverse of p = rho0 g depth."""
    B = rho0 * c0 * c0 / gamma
    return rho0 * (1.0 + rho0 * g_abs * np.maximum(depth, 0.0) / B) ** (1.0 / gamma)


def make_particles(scene: Scene, effects=None) -> Particles:
    from .effects import build_effects, common_values
    from .kernels import KERNELS
    from .numerics import speed_of_sound
    effects = build_effects(scene) if effects is None else effects
    rho0 = scene.fluid.rho0
    n = scene.numerics
    dx = n.dx
    kernel = KERNELS[n.kernel.value]
    h = n.h_over_dx * dx
    support = kernel.support * h
    c0, _ = speed_of_sound(scene)
    g_abs = math.hypot(*scene.fluid.g)
    gamma = common_values(scene, effects)["gamma"]
    model = wall_model(effects)
    layout = model.layout(scene) if model is not None else None
    walls = model.points(scene) if model is not None else np.zeros((0, 2))
    fp, fv, fsurf, farea = fluid_points(scene, walls, layout.clearance if layout else 0.0)
    nf, nw = len(fp), len(walls)
    x = np.concatenate([fp[:, 0], walls[:, 0]]) if nw else fp[:, 0].copy()
    y = np.concatenate([fp[:, 1], walls[:, 1]]) if nw else fp[:, 1].copy()
    vx = np.concatenate([fv[:, 0], np.zeros(nw)])
    vy = np.concatenate([fv[:, 1], np.zeros(nw)])
    rho = np.full(nf + nw, rho0)
    if any(e.hydrostatic_start for e in effects):
        rho[:nf] = hydrostatic_density(rho0, c0, gamma, g_abs, fsurf - fp[:, 1])
    if nw and layout.hydrostatic:
        # wall particles under water start hydrostatic too (surface of the nearest fluid)
        d, k = cKDTree(fp).query(walls, distance_upper_bound=support)
        near = np.isfinite(d)
        depth = np.zeros(nw)
        depth[near] = fsurf[k[near]] - walls[near, 1]
        rho[nf:] = hydrostatic_density(rho0, c0, gamma, g_abs, depth)
    mass_of = [e.particle_mass for e in effects if e.particle_mass is not None]
    # the water's mass (the inflow buffer's too: it becomes fluid and enters the fluid's sums), on
    # a lattice of spacing dx, scaled by each particle's cell area sx sy over dx^2 (the fitted
    # lattice's cells are within a few per cent of dx^2)
    m_fluid = mass_of[0](scene, kernel, h) if mass_of else rho0 * dx * dx
    m_water = m_fluid * (farea / (dx * dx))   # exactly m_fluid on a lattice of spacing dx
    if nf:
        m_fluid = float(m_water[0])
    m = np.concatenate([m_water, model.masses(scene, walls) if nw else np.zeros(0)])
    kind = np.concatenate([np.full(nf, FLUID, np.int32), np.full(nw, WALL, np.int32)])
    for e in effects:
        if e.buffer_mask is not None:
            kind[:nf][e.buffer_mask(scene, fp[:, 0], fp[:, 1])] = BUFFER
    return Particles(x=x, y=y, vx=vx, vy=vy, rho=rho, m=m, kind=kind,
                     pid=np.arange(nf + nw, dtype=np.int64),
                     wall_spacing=layout.spacing if layout else dx, fluid_mass=m_fluid)

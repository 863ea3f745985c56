"""Derived numerics of a scene: one pure function, logged and stored with every run."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from scenes.model import DtMode, Scene

from .kernels import KERNELS

# the state and its sorted copy (2 x 92 B), the evaluation's six arrays, the sort permutation,
# and the force loop's accumulators on two threads (2 x 24 B): bench_sph --memory counts them
BYTES_PER_PARTICLE = 288

# The largest run started without --force. A scene beyond one of these is most often a slip (dx
# in mm, end_time in ms, g of 1e300), and building it would take minutes or all memory before the
# first step; `sphvof check` prints the estimate against them.
LIMITS = {"particles": 2_000_000, "steps": 10_000_000, "memory_mb": 4_000.0}


@dataclass(frozen=True)
class SphNumerics:
    dx: float
    h: float
    support: float
    kernel: str
    reference_speed: float
    c0: float
    B: float
    particle_mass: float
    n_fluid: int
    n_wall: int
    n_buffer: int        # inflow buffer particles (sph.effects.inflow); fluid once they enter
    wall_spacing: float
    dt_limits: dict
    dt_binding: str
    dt: float
    estimated_steps: int
    estimated_memory_mb: float
    warnings: tuple[str, ...]

    def as_dict(self) -> dict:
        return asdict(self)


def water_height(scene: Scene) -> float:
    ys = [p[1] for r in scene.geometry.water for p in r.polygon]
    return max(ys) - min(ys)


def speed_of_sound(scene: Scene) -> tuple[float, float]:
    """(c0, reference speed) [m/s]: numerics.c0, or c0_factor x the reference speed, which
    defaults to sqrt(2 g H) with H the height of the water."""
    n = scene.numerics
    g_abs = math.hypot(*scene.fluid.g)
    ref = n.reference_speed if n.reference_speed > 0 else math.sqrt(2.0 * g_abs * water_height(scene))
    c0 = n.c0 if n.c0 > 0 else n.c0_factor * ref
    return c0, ref


def dt_limits(scene: Scene, h: float, c0: float, speed: float, accel: float, effects=None) -> dict:
    """Each time-step limit [s]: acoustic CFL h/(c0 + |v|max), force CFL sqrt(h/|a|max), and
    those the effects declare (``Effect.dt_limits``: e.g. viscous 0.125 h^2/nu)."""
    from .effects import build_effects
    cfl = scene.numerics.cfl
    lim = {"acoustic": cfl * h / (c0 + speed),
           "force": cfl * math.sqrt(h / accel) if accel > 0 else math.inf}
    for e in build_effects(scene) if effects is None else effects:
        lim.update(e.dt_limits(scene, h))
    return lim


def _time_step(scene: Scene, effects=None) -> tuple[float, dict, str]:
    """(dt, the limits at rest, the binding limit's name or 'fixed') before any particle exists."""
    n = scene.numerics
    h = n.h_over_dx * n.dx
    c0, ref = speed_of_sound(scene)
    g_abs = math.hypot(*scene.fluid.g)
    limits = dt_limits(scene, h, c0, 0.0, g_abs, effects)
    binding = min(limits, key=limits.get)
    if n.dt_mode is DtMode.fixed:
        return n.dt, limits, "fixed"
    # during the run the acoustic limit also sees the flow speed (about the reference speed)
    moving = dt_limits(scene, h, c0, ref, g_abs, effects)
    return min(moving.values()), limits, min(moving, key=moving.get)


def estimate(scene: Scene) -> dict:
    """The run's size from the scene alone, before anything is built: particles (fluid from the
    water's area, walls from their length and layers), steps (end_time / dt), and memory
    (particles, the cell list over the domain and its walls, the wall raster) [MB]."""
    from scenes import geometry as geo

    from .effects import wall_layout
    from .guards import wall_box
    from .neighbours import CELLS_PER_SUPPORT
    n, g = scene.numerics, scene.geometry
    dx = n.dx
    fluid = sum(geo.polygon_area(geo.water_polygon(g, r)) for r in g.water) / dx**2
    layout = wall_layout(scene)
    lines, spacing = (layout.lines, layout.spacing) if layout is not None else (0, dx)
    wall = sum(geo.path_length(w) for w in geo.all_walls(g)) * lines / spacing
    support = KERNELS[n.kernel.value].support * n.h_over_dx * dx
    x0, y0, x1, y1 = wall_box(scene)
    cs = support / CELLS_PER_SUPPORT
    cells = ((x1 - x0) / cs + 3) * ((y1 - y0) / cs + 3)
    raster = min(((x1 - x0) / (dx / 4)) * ((y1 - y0) / (dx / 4)), 32e6)   # guards.solid_raster
    dt, _, binding = _time_step(scene)
    steps = n.end_time / dt if dt > 0 else math.inf
    memory = ((fluid + wall) * BYTES_PER_PARTICLE + 8 * cells + raster) / 1e6
    return {"particles": fluid + wall, "fluid": fluid, "wall": wall, "steps": steps, "dt": dt,
            "dt_binding": binding, "memory_mb": memory, "grid_cells": cells}


def check_budget(scene: Scene, est: dict | None = None) -> dict:
    """Raise SceneError, naming the key to change, when the estimated run exceeds LIMITS, holds
    no fluid, or takes a fixed dt above the acoustic stability limit (CFL 1); return the
    estimate. ``--force`` skips this."""
    from scenes import SceneError
    est = est or estimate(scene)
    n = scene.numerics
    over = "the limit without --force"
    if not est["particles"] <= LIMITS["particles"]:
        fits = n.dx * math.sqrt(est["particles"] / LIMITS["particles"])
        raise SceneError(f"numerics.dx: {n.dx:g} m gives an estimated {est['particles']:.3g} particles "
                         f"({est['fluid']:.3g} fluid, {est['wall']:.3g} wall); allowed: at most "
                         f"{LIMITS['particles']:,} ({over}; dx >= {fits:.3g} m fits)")
    if not est["fluid"] >= 1.0:
        raise SceneError(f"numerics.dx: {n.dx:g} m is too coarse for the water ({est['fluid'] * n.dx**2:.3g} "
                         f"m^2 holds {est['fluid']:.2g} particles of dx^2); allowed: dx small enough "
                         "to place fluid particles in geometry.water")
    if n.dt_mode is DtMode.fixed:
        h = n.h_over_dx * n.dx
        c0, ref = speed_of_sound(scene)
        stable = h / (c0 + ref)
        if n.dt > stable:
            raise SceneError(f"numerics.dt: {n.dt:g} s is above the acoustic stability limit h / (c0 + U) = "
                             f"{stable:.3g} s (h = {h:.3g} m, c0 = {c0:.3g} m/s, U = {ref:.3g} m/s); "
                             f"allowed: dt <= {stable:.3g} s, or --force to run it anyway")
    if not est["steps"] <= LIMITS["steps"]:
        dt, binding = est["dt"], est["dt_binding"]
        key = {"fixed": "numerics.dt", "force": "fluid.g", "viscous": "fluid.nu"}.get(binding, "numerics.end_time")
        value = {"numerics.dt": n.dt, "fluid.g": scene.fluid.g, "fluid.nu": scene.fluid.nu}.get(key, n.end_time)
        raise SceneError(f"{key}: {value} gives an estimated {est['steps']:.3g} steps to end_time "
                         f"{n.end_time:g} s (dt ~ {dt:.3g} s, the {binding} limit); allowed: at most "
                         f"{LIMITS['steps']:,} steps ({over})")
    if not est["memory_mb"] <= LIMITS["memory_mb"]:
        raise SceneError(f"numerics.dx: {n.dx:g} m needs an estimated {est['memory_mb']:.4g} MB "
                         f"({est['particles']:.3g} particles, a cell list of {est['grid_cells']:.3g} cells "
                         f"over the domain); allowed: at most {LIMITS['memory_mb']:.0f} MB ({over})")
    return est


def derive(scene: Scene, particles=None, force: bool = False, effects=None) -> SphNumerics:
    """h, c0, particle mass, counts, each dt limit (and which binds), steps and memory.

    Without ``particles`` it builds them, after :func:`check_budget` (unless ``force``) has
    refused a scene too large to build, holding no fluid or with an unstable fixed dt."""
    from scenes import SceneError

    from .effects import build_effects, common_values
    from .particles import make_particles
    effects = build_effects(scene) if effects is None else effects
    n = scene.numerics
    h = n.h_over_dx * n.dx
    kern = KERNELS[n.kernel.value]
    support = kern.support * h
    c0, ref = speed_of_sound(scene)
    gamma = common_values(scene, effects)["gamma"]
    dt, limits, binding = _time_step(scene, effects)
    if particles is None:
        if not force:
            check_budget(scene)
        particles = make_particles(scene, effects)
        if particles.n_fluid + particles.n_buffer == 0 and not force:
            raise SceneError(f"numerics.dx: {n.dx:g} m places no fluid particle in geometry.water "
                             "(the lattice of spacing dx misses every region); allowed: a finer dx")
    warnings = []
    binding = "fixed" if n.dt_mode is DtMode.fixed else min(limits, key=limits.get)
    if n.dt_mode is DtMode.fixed:
        lim = min(limits.values())
        if dt > lim:
            name = min(limits, key=limits.get)
            warnings.append(f"fixed dt = {dt:g} s exceeds the {name} limit {lim:.3g} s "
                            f"(CFL {n.cfl:g}); the run may go unstable")
    if c0 < 10.0 * ref * 0.999:
        warnings.append(f"c0 = {c0:.3g} m/s is below 10 x the reference speed {ref:.3g} m/s: "
                        f"density errors may exceed 1 % (compressibility error ~ (U/c0)^2 = "
                        f"{(ref / c0) ** 2:.2%})")
    n_total = particles.n
    return SphNumerics(
        dx=n.dx, h=h, support=support, kernel=kern.name, reference_speed=ref, c0=c0,
        B=scene.fluid.rho0 * c0 * c0 / gamma, particle_mass=particles.fluid_mass,
        n_fluid=particles.n_fluid, n_wall=particles.n_wall, n_buffer=particles.n_buffer,
        wall_spacing=particles.wall_spacing,
        dt_limits=limits, dt_binding=binding, dt=dt,
        estimated_steps=int(math.ceil(min(n.end_time / dt, 2.0**62))) if dt > 0 else 2**62,
        estimated_memory_mb=n_total * BYTES_PER_PARTICLE / 1e6, warnings=tuple(warnings))

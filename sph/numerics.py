"""Derived numerics of a scene: one pure function, logged and stored with every run."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from scenes.model import DtMode, Scene

from .kernels import KERNELS

BYTES_PER_PARTICLE = 8 * 24  # state, sorted copies, accelerations, cell ids (float64/int64)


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


def dt_limits(scene: Scene, h: float, c0: float, speed: float, accel: float) -> dict:
    """Each time-step limit [s] (before the CFL factor is applied to the first two):
    acoustic h/(c0 + |v|max), force sqrt(h/|a|max), viscous 0.125 h^2/nu (laminar viscosity)."""
    cfl = scene.numerics.cfl
    lim = {"acoustic": cfl * h / (c0 + speed),
           "force": cfl * math.sqrt(h / accel) if accel > 0 else math.inf}
    if scene.effects.laminar_viscosity is not None and scene.fluid.nu > 0:
        lim["viscous"] = 0.125 * h * h / scene.fluid.nu
    return lim


def derive(scene: Scene, particles=None) -> SphNumerics:
    """h, c0, particle mass, counts, each dt limit (and which binds), steps and memory."""
    from .particles import make_particles
    n = scene.numerics
    h = n.h_over_dx * n.dx
    kern = KERNELS[n.kernel.value]
    support = kern.support * h
    c0, ref = speed_of_sound(scene)
    gamma = scene.effects.tait_eos.gamma
    g_abs = math.hypot(*scene.fluid.g)
    if particles is None:
        particles = make_particles(scene, c0, support)
    limits = dt_limits(scene, h, c0, 0.0, g_abs)
    binding = min(limits, key=limits.get)
    warnings = []
    if n.dt_mode is DtMode.fixed:
        dt = n.dt
        if dt > limits[binding]:
            warnings.append(f"fixed dt = {dt:g} s exceeds the {binding} limit {limits[binding]:.3g} s "
                            f"(CFL {n.cfl:g}); the run may go unstable")
        binding = "fixed"
    else:
        # during the run the acoustic limit also sees the flow speed (about the reference speed)
        dt = min(dt_limits(scene, h, c0, ref, g_abs).values())
    if c0 < 10.0 * ref * 0.999:
        warnings.append(f"c0 = {c0:.3g} m/s is below 10 x the reference speed {ref:.3g} m/s: "
                        f"density errors may exceed 1 % (compressibility error ~ (U/c0)^2 = "
                        f"{(ref / c0) ** 2:.2%})")
    n_total = particles.n
    return SphNumerics(
        dx=n.dx, h=h, support=support, kernel=kern.name, reference_speed=ref, c0=c0,
        B=scene.fluid.rho0 * c0 * c0 / gamma, particle_mass=scene.fluid.rho0 * n.dx * n.dx,
        n_fluid=particles.n_fluid, n_wall=particles.n_wall, n_buffer=particles.n_buffer,
        wall_spacing=particles.wall_spacing,
        dt_limits=limits, dt_binding=binding, dt=dt,
        estimated_steps=int(math.ceil(n.end_time / dt)),
        estimated_memory_mb=n_total * BYTES_PER_PARTICLE / 1e6, warnings=tuple(warnings))


def grid_for(scene: Scene, particles, support: float):
    """Cell-list grid: cell size = kernel support / CELLS_PER_SUPPORT, covering the guard box
    and every wall particle."""
    from .compose import CELLS_PER_SUPPORT
    from .solver import guard_box
    x0, y0, x1, y1 = guard_box(scene)
    xs = np.concatenate([particles.x, [x0, x1]])
    ys = np.concatenate([particles.y, [y0, y1]])
    margin = support
    cs = support / CELLS_PER_SUPPORT
    gx0, gy0 = xs.min() - margin, ys.min() - margin
    ncx = int(math.ceil((xs.max() + margin - gx0) / cs))
    ncy = int(math.ceil((ys.max() + margin - gy0) / cs))
    return gx0, gy0, cs, ncx, ncy

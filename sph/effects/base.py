"""What an effect is, and the fixed slots of the run-time parameter vector.

An effect is a small Python object that the composer (:mod:`sph.compose`) reads once, at set-up:

- ``fluid_pair``: a module-level ``@njit(cache=True, inline="always")`` pair function (inlined into the
  composed loop at IR level; callable on its own in tests) evaluated for every fluid particle i and
  neighbour j within the kernel support, returning its contribution (a_x, a_y, drho/dt) to i;
- ``wall_pair``: the same for a wall particle i (only effects that evolve wall particles);
- ``fluid_particle``: a particle function (no neighbours) returning (a_x, a_y, drho/dt) for a
  fluid particle;
- ``param_values(scene, num)``: its run-time parameters, copied into the parameter vector at
  ``offset``. Changing a value never recompiles; changing the set of effects does.

Pair functions all share one signature, so they chain::

    f(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off)
        -> (ax_i, ay_i, drho_i)

with x_ij = x_i - x_j [m], r2_ij = |x_ij|^2 [m^2], w_ij = W(r_ij, h) [1/m^2] and
f_ij = W'(r_ij)/r_ij [1/m^4], so grad_i W_ij = f_ij * (x_ij, y_ij). Particle functions::

    g(i, x, y, vx, vy, rho, p, m, kind, prm, off) -> (ax_i, ay_i, drho_i)

Two more hooks serve open boundaries:

- ``fluid_sink``: an ``@njit`` predicate ``s(i, x, y, prm, off) -> bool`` evaluated after each
  position update; a fluid particle for which it holds becomes ``GONE`` (it leaves every loop and
  is dropped from the arrays at the next event, its mass counted as outflow);
- ``on_event``: a plain Python callable ``e(sim)`` run between steps, e.g. to add particles; it
  is not part of the compiled loop. It runs on the effect's own clock, every
  ``event_interval(scene, num)`` seconds of simulated time (multiples of it from t = 0), an
  interval derived from the effect's physics, so that its result does not depend on when the
  run writes output or samples (``Simulation.run`` stops there as well).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

FLUID = 0
WALL = 1
GONE = 2    # a fluid particle removed by an outlet: sorted into a sink cell no loop visits
BUFFER = 3  # an inflow buffer particle: moves at its set velocity, density set (sph.effects.inflow)
WATER = (FLUID, BUFFER)  # the kinds that are water: to the samplers, the masses and the volume

# fixed slots of the parameter vector (SI units); effects' own parameters follow from N_COMMON
H, INV_H, W_NORM, F_NORM, SUPPORT2, C0, RHO0, B, GAMMA, GX, GY, ETA2, NU, DT_FIXED, CFL, MAX_DEV, DT_VISC, VERLET_STEPS, EXPANSION_GUARD, WALL_RHO_MIN = range(20)
N_COMMON = 20
COMMON_NAMES = ("h", "inv_h", "w_norm", "f_norm", "support2", "c0", "rho0", "B", "gamma", "gx", "gy",
                "eta2", "nu", "dt_fixed", "cfl", "max_density_deviation", "dt_viscous",
                "verlet_steps", "expansion_guard", "wall_rho_min")


@dataclass(frozen=True)
class Effect:
    """One physical term of the model; see the module docstring."""
    name: str                       # the scene's [effects.NAME]
    summary: str                    # one line: the equation
    reference: str                  # author, year, DOI
    param_names: tuple[str, ...] = ()
    fluid_pair: Optional[Callable] = None
    wall_pair: Optional[Callable] = None
    fluid_particle: Optional[Callable] = None
    fluid_sink: Optional[Callable] = None
    on_event: Optional[Callable] = None
    event_interval: Optional[Callable[[Any, Any], float]] = None   # [s]; required with on_event
    param_values: Callable[[Any, Any], tuple[float, ...]] = lambda scene, num: ()

    def compiled_functions(self) -> tuple[Callable, ...]:
        return tuple(f for f in (self.fluid_pair, self.wall_pair, self.fluid_particle, self.fluid_sink)
                     if f is not None)

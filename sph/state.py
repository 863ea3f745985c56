"""The particle state as typed structures that numba compiles as such (named tuples of arrays).

- :class:`State`: the per-particle arrays that the neighbour sort reorders every step. The
  solver holds two of them, the current one and a scratch one of the same size; the evaluation
  gathers the current one into the scratch one in cell order and the two swap.
- :class:`Work`: per-particle results of an evaluation (pressure, accelerations, density rate)
  and the cell list (``cell_start``, ``order``), and the force loop's per-chunk accumulators
  (``acc``, one chunk per thread: :func:`force_accumulators`); not reordered.
- :class:`Fields`: what an effect's pair or particle function reads (positions, velocities,
  density, pressure, mass, kind), a view of the cell-sorted state and the pressure.
- :class:`Grid`: the cell list's geometry; :class:`Bounds`: what the guards test against.

All arrays SI: x, y [m], vx, vy [m/s], rho [kg/m^3], m [kg per metre of width], p [Pa],
ax, ay [m/s^2], drho [kg/(m^3 s)]. ``vx0, vy0, rho0`` hold the previous step's values for the
integrator (Verlet: step n-1; symplectic: the step's start).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np


class State(NamedTuple):
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    m: np.ndarray
    kind: np.ndarray     # int32: FLUID, WALL, GONE, BUFFER (sph.effects.base)
    pid: np.ndarray      # int64: the particle's identity, kept through every reorder
    cell: np.ndarray     # int64: cell id (sph.neighbours.compute_cells)
    vx0: np.ndarray
    vy0: np.ndarray
    rho0: np.ndarray


STATE_FIELDS = State._fields


class Work(NamedTuple):
    p: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    drho: np.ndarray
    cell_start: np.ndarray   # int64, ncx * ncy + 2: the slots of each cell, then the sink cell
    order: np.ndarray        # int64: the counting sort's permutation
    acc: np.ndarray          # (chunks, 3, n): each force-loop chunk's pair sums (ax, ay, drho)


class Fields(NamedTuple):
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    kind: np.ndarray


class Grid(NamedTuple):
    origin_x: float      # [m]
    origin_y: float      # [m]
    inv_cell: float      # 1 / cell size [1/m]
    ncx: int
    ncy: int


class Bounds(NamedTuple):
    box: np.ndarray      # (x0, y0, x1, y1) a fluid particle must stay in [m]
    solid: np.ndarray    # uint8 raster of the walls' solid side
    solid_f: np.ndarray  # (x origin, y origin, 1 / raster cell) of the raster


def empty_like_state(s: State) -> State:
    return State(*(np.empty_like(a) for a in s))


def force_accumulators(n: int, chunks: int | None = None) -> np.ndarray:
    """The force loop's accumulators for n particles: one (ax, ay, drho) row set per chunk, a
    chunk per thread of numba's pool (sph.compose's ``force_loop``)."""
    if chunks is None:
        import numba
        chunks = numba.get_num_threads()
    return np.zeros((max(int(chunks), 1), 3, n))


def fields(s: State, p: np.ndarray) -> Fields:
    return Fields(s.x, s.y, s.vx, s.vy, s.rho, p, s.m, s.kind)

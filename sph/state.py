"""The particle state as typed structures that numba compiles as such (named tuples of arrays).

- :class:`State`: the per-particle arrays that the neighbour sort reorders every step. The
  solver holds two of them, the current one and a scratch one of the same size; the evaluation
  gathers the current one into the scratch one in cell order and the two swap.
- :class:`Work`: per-particle results of an evaluation (pressure, accelerations, density rate)
  and the cell list (``cell_start``, ``order``), and the force loop's per-chunk overflow rows
  (``acc``, one chunk per thread: :func:`force_accumulators`); not reordered.
- :class:`Fields`: what an effect's pair or particle function reads (positions, velocities,
  density, pressure, mass, kind, and two per-particle values the equation-of-state stage derives
  for the pair terms: p / rho^2 and the volume m / rho), a view of the cell-sorted state and the
  evaluation's arrays.
- :class:`Grid`: the cell list's geometry; :class:`Bounds`: what the guards test against.

All arrays SI: x, y [m], vx, vy [m/s], rho [kg/m^3], m [kg per metre of width], p [Pa],
ax, ay [m/s^2], drho [kg/(m^3 s)], p_rho2 = p / rho^2 [m^5/(kg s^2)], vol = m / rho
[m^2: the particle's area, per metre of width]. ``vx0, vy0, rho0`` hold the previous step's values for the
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
    cell: np.ndarray     # int32: cell id (sph.neighbours.compute_cells)
    vx0: np.ndarray
    vy0: np.ndarray
    rho0: np.ndarray


STATE_FIELDS = State._fields


class Work(NamedTuple):
    p: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    drho: np.ndarray
    cell_start: np.ndarray   # int32, row_len * n_rows + 2: the slots of each cell, then the sink cell
    order: np.ndarray        # int32: the counting sort's permutation
    acc: np.ndarray          # (chunks, n, 3): each force-loop chunk's pair sums (ax, ay, drho) for
                             # the slots past its end that it reaches (only those rows are touched)
    p_rho2: np.ndarray       # p / rho^2, with p (the EOS stage): the pressure gradient's terms
    vol: np.ndarray          # m / rho: the volume V_j of the diffusion terms
    shift: np.ndarray        # (n, 2) the particle shifting's displacements [m]; (0, 2) without one
    ghost: np.ndarray        # (ids, 2) by pid: a wall particle's vector to its ghost node [m]
                             # (a wall model with ghost nodes, sph.effects.walls); (0, 2) without


class Fields(NamedTuple):
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    m: np.ndarray
    kind: np.ndarray
    # per particle, so that no pair term divides by a particle's own density: a pair of
    # particles shares them, and a force pass visits each particle's ~20 pairs
    p_rho2: np.ndarray
    vol: np.ndarray


class Sensors(NamedTuple):
    """The wall pressure sensors the compiled time loop samples (:mod:`compare.sensors`): each
    sensor's face points (``scenes.geometry.SENSOR_POINTS`` per sensor, sensor by sensor), its
    sampling interval and next sample time, and the rows taken since Python last drained them."""
    px: np.ndarray         # (K,) face points [m]
    py: np.ndarray
    nx: np.ndarray         # (K,) the face's normal into the water: only water on that side counts
    ny: np.ndarray
    interval: np.ndarray   # (S,) 1 / rate [s]
    next_t: np.ndarray     # (S,) the next sample time [s]
    rows: np.ndarray       # (R, S + 1): t, then each sensor's mean pressure [Pa] (NaN: not due)
    count: np.ndarray      # (1,) int64: rows filled


def sensors_for(faces: list[tuple[np.ndarray, np.ndarray]], rates: list[float], rows: int = 4096) -> Sensors:
    """Sensors of the given faces ((points (K_s, 2), normal (2,)) each, equal K_s, as
    ``scenes.geometry.sensor_face`` gives them) and rates [Hz]; none: empty."""
    pts = np.concatenate([f for f, _ in faces]) if faces else np.zeros((0, 2))
    nrm = np.concatenate([np.tile(n, (len(f), 1)) for f, n in faces]) if faces else np.zeros((0, 2))
    return Sensors(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
                   np.ascontiguousarray(nrm[:, 0]), np.ascontiguousarray(nrm[:, 1]),
                   np.array([1.0 / r for r in rates]), np.zeros(len(rates)),
                   np.zeros((rows if faces else 1, len(rates) + 1)), np.zeros(1, np.int64))


class Grid(NamedTuple):
    origin_x: float      # [m]
    origin_y: float      # [m]
    inv_cell: float      # 1 / cell size [1/m]
    row_len: int         # cells in a row of the cell order
    n_rows: int          # rows
    rows_along_y: bool   # a row runs along y (the cells (ix, iy) in order ix * row_len + iy), else x


class Bounds(NamedTuple):
    box: np.ndarray      # (x0, y0, x1, y1) a fluid particle must stay in [m]
    solid: np.ndarray    # uint8 raster of the walls' solid side
    solid_f: np.ndarray  # (x origin, y origin, 1 / raster cell) of the raster


def empty_like_state(s: State) -> State:
    return State(*(np.empty_like(a) for a in s))


def force_accumulators(n: int, chunks: int | None = None) -> np.ndarray:
    """The force loop's overflow rows for n particles: one (ax, ay, drho) row set per chunk, a
    chunk per thread of numba's pool (sph.compose's ``force_loop``). Allocated for every slot,
    since how far past its end a chunk reaches depends on the state; a chunk touches only the
    R rows of the cell order past its last slot, so the rest is never paged in."""
    if chunks is None:
        import numba
        chunks = numba.get_num_threads()
    return np.zeros((max(int(chunks), 1), n, 3))


def fields(s: State, w: Work) -> Fields:
    """What the pair and particle functions read: the state ``s`` with the pressure and the
    derived per-particle values of the evaluation ``w`` (valid after its EOS stage)."""
    return Fields(s.x, s.y, s.vx, s.vy, s.rho, w.p, s.m, s.kind, w.p_rho2, w.vol)


def fields_from(x, y, vx, vy, rho, p, m, kind) -> Fields:
    """Fields from the particles' own arrays, with the derived values computed here (a
    particle of zero density gets zero p / rho^2 and volume): for pair and particle functions
    called outside a force pass."""
    rho = np.asarray(rho, float)
    inv_rho = np.divide(1.0, rho, out=np.zeros_like(rho), where=rho != 0.0)
    return Fields(x, y, vx, vy, rho, p, m, kind, p * inv_rho * inv_rho, m * inv_rho)


def work_arrays(n: int, n_cells: int, chunks: int | None = None, p=None, ax=None, ay=None,
                drho=None, shifting: bool = False, ghost=None) -> Work:
    """A Work for n particles and a cell list of n_cells cells (plus the sink cell and the end),
    zeroed or from given p, ax, ay, drho; the shifting's displacements only with ``shifting``;
    the ghost-node table as given (set-up data, by particle id), else empty."""
    def arr(a):
        return np.zeros(n) if a is None else np.ascontiguousarray(a, float)
    return Work(arr(p), arr(ax), arr(ay), arr(drho), np.zeros(n_cells + 2, np.int32),
                np.zeros(n, np.int32), force_accumulators(n, chunks), np.zeros(n), np.zeros(n),
                np.zeros((n if shifting else 0, 2)),
                np.zeros((0, 2)) if ghost is None else np.ascontiguousarray(ghost, float))

"""Neighbours: the cell list, the counting sort that reorders the state by cell, and the stencil.

Cells are 1/CELLS_PER_SUPPORT of the kernel support: the stencil is (2 R + 1)^2 cells, R = 2,
which scans 25 h^2 of area per particle instead of 36 h^2 with support-sized cells (the support
circle is 12.6 h^2); each stencil row is one contiguous range of the cell-sorted arrays
(:func:`stencil`), which the force loops and the samplers share.

The cell order is row by row, and a row runs along the grid's shorter side (:func:`grid_for`):
along x in a tall tank, along y in a long flume. A force pass meets each particle again two rows
after its own, so a row's particles are the data it must keep in cache between the visits. Along
a 12 m flume a row is 4 000 cells of 3 mm with 4 500 particles in the water (0.45 MB; three rows
overflow a core's 1 MB L2); across it a row is 137 cells, and a step took 4 % less (both orders
timed in one process). In the loops, (cx, cy) name a cell's place in its row and its row,
whichever axis the rows run along.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .effects.base import FLUID, GONE
from .state import Grid, State

CELLS_PER_SUPPORT = 2
R = CELLS_PER_SUPPORT


@njit(cache=True, inline="always")
def cell_of(px, py, grid):
    """(cx, cy), the place in its row and the row of the cell holding the point, clipped to the
    grid."""
    ix = int((px - grid.origin_x) * grid.inv_cell)
    iy = int((py - grid.origin_y) * grid.inv_cell)
    if grid.rows_along_y:
        return min(max(iy, 0), grid.row_len - 1), min(max(ix, 0), grid.n_rows - 1)
    return min(max(ix, 0), grid.row_len - 1), min(max(iy, 0), grid.n_rows - 1)


@njit(cache=True, inline="always")
def stencil(cx, cy, grid):
    """(cy_lo, cy_hi, cx_lo, cx_hi): rows cy_lo <= cy < cy_hi, and in each row the cells
    cx_lo..cx_hi, whose particles are the slots cell_start[row + cx_lo]:cell_start[row + cx_hi + 1]
    (row = cy * row_len) of the cell-sorted arrays."""
    return (max(cy - R, 0), min(cy + R + 1, grid.n_rows), max(cx - R, 0), min(cx + R, grid.row_len - 1))


@njit(cache=True, parallel=True)
def compute_cells(s, grid):
    """Cell id of each particle (row * row_len + place in the row); removed (GONE) particles go
    to the sink cell row_len * n_rows past the grid, which no neighbour loop visits (the counting
    sort puts them last)."""
    row_len = grid.row_len
    sink = row_len * grid.n_rows
    x = s.x
    y = s.y
    kind = s.kind
    cell = s.cell
    for i in prange(x.size):
        if kind[i] == GONE:
            cell[i] = sink
            continue
        cx, cy = cell_of(x[i] if np.isfinite(x[i]) else grid.origin_x,
                         y[i] if np.isfinite(y[i]) else grid.origin_y, grid)
        cell[i] = cy * row_len + cx


@njit(cache=True, parallel=True)
def _zero(a):
    """a[:] = 0 on every thread: the cell list is several times longer than the state."""
    for k in prange(a.size):
        a[k] = 0


@njit(cache=True)
def counting_sort(cell, cell_start, order, sorted_cell):
    """Stable counting sort of particles by cell: order[k] is the particle that goes to slot k,
    sorted_cell[k] its cell, cell_start[c]:cell_start[c+1] the slots of cell c. Inclusive counts,
    then a backward scatter that counts each cell's end down to its start: two passes over the
    cells, not three (the cells far outnumber the particles in a tall tank: 2.6 M cells for 295 k
    particles in the dam break at dx = 0.4 mm). The scatter knows each slot's cell, so the cell
    ids need not travel with the gather."""
    n = cell.size
    _zero(cell_start)
    for i in range(n):
        cell_start[cell[i]] += 1
    total = 0
    for c in range(cell_start.size - 1):
        total += cell_start[c]
        cell_start[c] = total
    cell_start[cell_start.size - 1] = n
    for i in range(n - 1, -1, -1):
        c = cell[i]
        k = cell_start[c] - 1
        cell_start[c] = k
        order[k] = i
        sorted_cell[k] = c


@njit(cache=True, parallel=True)
def gather(order, a, b):
    """b[k] = a[order[k]] for every array of the state but the cell ids (the counting sort writes
    those in cell order), in one parallel pass (one launch of
    the thread pool, not one per array). numba's parfors do not store reliably into arrays
    reached through a tuple inside ``prange``, nor into arrays bound by tuple-unpacking, so
    each array is bound to its own name first, one assignment each (as in every parallel
    loop of the package)."""
    a_x = a.x
    a_y = a.y
    a_vx = a.vx
    a_vy = a.vy
    a_rho = a.rho
    a_m = a.m
    a_kind = a.kind
    a_pid = a.pid
    a_vx0 = a.vx0
    a_vy0 = a.vy0
    a_rho0 = a.rho0
    b_x = b.x
    b_y = b.y
    b_vx = b.vx
    b_vy = b.vy
    b_rho = b.rho
    b_m = b.m
    b_kind = b.kind
    b_pid = b.pid
    b_vx0 = b.vx0
    b_vy0 = b.vy0
    b_rho0 = b.rho0
    for k in prange(order.size):
        o = order[k]
        b_x[k] = a_x[o]
        b_y[k] = a_y[o]
        b_vx[k] = a_vx[o]
        b_vy[k] = a_vy[o]
        b_rho[k] = a_rho[o]
        b_m[k] = a_m[o]
        b_kind[k] = a_kind[o]
        b_pid[k] = a_pid[o]
        b_vx0[k] = a_vx0[o]
        b_vy0[k] = a_vy0[o]
        b_rho0[k] = a_rho0[o]


@njit(cache=True, parallel=True)
def gather_kind(order, a_kind, b_kind):
    """b_kind[k] = a_kind[order[k]]: the kinds in cell order, ahead of the rest of the state
    (the force loop's chunks split the slots by their fluid count before it fills them,
    ``gather_force_loop`` in sph.compose)."""
    for k in prange(order.size):
        b_kind[k] = a_kind[order[k]]


@njit(cache=True)
def sort_by_cell(s, back, cell_start, order, grid):
    """Cell ids, counting sort, and the state gathered into ``back`` in cell order."""
    compute_cells(s, grid)
    counting_sort(s.cell, cell_start, order, back.cell)
    gather(order, s, back)


def grid_for(box, x: np.ndarray, y: np.ndarray, support: float) -> Grid:
    """The cell list's grid: cells of support / CELLS_PER_SUPPORT covering the box
    (x0, y0, x1, y1) and every particle, with a support's margin, its rows along the shorter
    side. The solver's box is the domain with its walls (:func:`sph.guards.wall_box`), not the
    guard box, which reaches a domain's height above an open top: that would double a tank's
    cells, and the counting sort's passes over them, for the rare splash. A particle outside the
    grid counts in the nearest edge cell (:func:`compute_cells`), where the stencils still find
    its neighbours (every candidate's distance is tested; its neighbours beyond the edge share its
    edge cells): a splash costs candidates while it is out, not correctness."""
    x0, y0, x1, y1 = box
    xs = np.concatenate([x, [x0, x1]])
    ys = np.concatenate([y, [y0, y1]])
    cs = support / CELLS_PER_SUPPORT
    gx0, gy0 = float(xs.min() - support), float(ys.min() - support)
    nx = int(math.ceil((xs.max() + support - gx0) / cs))
    ny = int(math.ceil((ys.max() + support - gy0) / cs))
    if ny < nx:
        return Grid(gx0, gy0, 1.0 / cs, ny, nx, True)
    return Grid(gx0, gy0, 1.0 / cs, nx, ny, False)


def empty_state(n: int) -> State:
    f = np.empty
    return State(f(n), f(n), f(n), f(n), f(n), f(n), f(n, np.int32), f(n, np.int64), f(n, np.int32),
                 f(n), f(n), f(n))


@njit(cache=True)
def chunk_starts(kind, n_chunks):
    """The first slot of each of ``n_chunks`` consecutive chunks of the cell-sorted particles, and
    the end (n_chunks + 1 entries), such that each chunk holds an equal share of the fluid
    particles (the force loop's work; wall and removed particles ride along)."""
    n = kind.size
    starts = np.empty(n_chunks + 1, np.int64)
    n_fluid = 0
    for i in range(n):
        if kind[i] == FLUID:
            n_fluid += 1
    starts[0] = 0
    c = 1
    seen = 0
    for i in range(n):
        while c < n_chunks and seen >= c * n_fluid // n_chunks:
            starts[c] = i
            c += 1
        if kind[i] == FLUID:
            seen += 1
    while c <= n_chunks:
        starts[c] = n
        c += 1
    starts[n_chunks] = n
    return starts


@njit(cache=True)
def chunk_spans(kind, cell, cell_start, grid, n_chunks):
    """(lo, hi, reach) of each force-loop chunk: its slots lo <= i < hi (:func:`chunk_starts`) and
    the end of the slots that its half stencils reach past hi (the R rows above its last slot's
    row), the largest over the chunk and every one before it, so that ``reach`` of chunk c - 1 is
    where chunk c's slots stop receiving terms from earlier chunks (an empty chunk reaches
    nothing of its own)."""
    starts = chunk_starts(kind, n_chunks)
    n = kind.size
    row_len = grid.row_len
    spans = np.empty((n_chunks, 3), np.int64)
    reached = 0
    for c in range(n_chunks):
        lo = starts[c]
        hi = starts[c + 1]
        if hi > lo:
            reached = max(reached, cell_start[min(cell[hi - 1] // row_len + R + 1, grid.n_rows) * row_len])
        reached = min(max(reached, hi), n)
        spans[c, 0] = lo
        spans[c, 1] = hi
        spans[c, 2] = reached
    return spans

"""The pair loop's memory layouts: one hand-written half-stencil force loop over the weak-scaling
flume's water column (bench/flume.toml: 0.2 m deep, half the flume long, dx = 2 mm, h = 1.5 dx),
its particles in cell order, with the particle fields

- ``separate``: in one array per field, as the solver keeps them (sph.state);
- ``packed``: in one record of eight float64 per particle (64 B, one cache line);
- ``indexed``: in separate arrays left in an older cell order and reached through the current
  sort's index (slot k holds particle order[k]), which is what reordering the state by cell only
  every few steps would ask of every step in between.

    .venv/bin/python bench/pair_layouts.py [--lengths 0.71,12] [--threads 2] [--rounds 15] [--solver-state]

It prints the ns per particle of one force pass in each layout at each length (17 700 and
300 000 particles by default), the growth per particle from the shortest to the longest, and what
the index costs over the sorted arrays: that against the gather it would save
(``bench_sph.py --stages``: the whole state in cell order, 3-7 ns per particle) decides whether
sorting only an index pays. The loops share one pair function (continuity with a density
diffusion term, pressure with Monaghan's viscosity, Wendland C2); the three give the same rates
to round-off (checked before timing). Two threads, each chunk of the particles writing its own
copy of the rates, summed outside the timing.

``--solver-state`` runs the separate and packed loops on the solver's own state of the weak flume
instead (``bench_sph.py --weak``'s runs, warmed: walls, the cell list and grid of
``sph.neighbours``, the water at rest after 20 steps). There the pair loop's work is the
solver's, not the column's (random velocities, which make the viscosity's branch unpredictable).
"""
from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np
from numba import njit, prange

DX = 0.002                  # m, the weak flume's spacing
H = 1.5 * DX                # m
SUPPORT = 2.0 * H
CELL = SUPPORT / 2.0        # cells of half the support, a 5 x 5 stencil (sph.neighbours)
R = 2
C0 = 20.0                   # m/s
RHO0 = 1000.0               # kg/m^3
DEPTH = 0.2                 # m, the column
HEIGHT = 0.4                # m, the flume: the grid's rows run across it
N_FIELDS = 8                # x, y, vx, vy, rho, m, p / rho^2, m / rho


def column(length: float, seed: int = 0) -> dict:
    """The flume's water column at ``length`` [m] (its column is half of it), jittered by 0.1 dx,
    with small random velocities and densities, in cell order: the fields (N_FIELDS, n), the cell
    of each slot, the cell list and the grid's shape (rows along x, each row across the height)."""
    rng = np.random.default_rng(seed)
    nx, ny = int(length / 2 / DX), int(DEPTH / DX)
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * DX, (np.arange(ny) + 0.5) * DX, indexing="ij")
    n = gx.size
    x = gx.ravel() + rng.uniform(-0.1, 0.1, n) * DX
    y = gy.ravel() + rng.uniform(-0.1, 0.1, n) * DX
    row_len = int(math.ceil(HEIGHT / CELL)) + 2 * R
    n_rows = int(math.ceil(length / CELL)) + 2 * R
    cell = ((x / CELL).astype(np.int64) + R) * row_len + (y / CELL).astype(np.int64) + R
    order = np.argsort(cell, kind="stable")
    rho = RHO0 * (1.0 + rng.normal(0.0, 1e-3, n))
    m = np.full(n, RHO0 * DX * DX)
    p = C0 ** 2 * (rho - RHO0)
    fields = np.stack([x, y, rng.normal(0.0, 0.1, n), rng.normal(0.0, 0.1, n), rho, m, p / rho ** 2, m / rho])
    fields = np.ascontiguousarray(fields[:, order])
    cell = cell[order]
    cell_start = np.searchsorted(cell, np.arange(row_len * n_rows + 1)).astype(np.int64)
    return {"fields": fields, "cell": cell, "cell_start": cell_start, "row_len": row_len, "n_rows": n_rows}


def moved(col: dict, distance: float, seed: int = 1) -> tuple[dict, np.ndarray]:
    """The column with every particle moved by up to ``distance`` [m] in x and y (a few steps'
    travel), its fields left in their slots (the older order), and the index of the new cell
    order: slot k of the new order holds particle order[k]. Returns the column in the new order
    (sorted fields, new cells and cell list) and the index."""
    rng = np.random.default_rng(seed)
    f = col["fields"].copy()
    n = f.shape[1]
    f[0] += rng.uniform(-distance, distance, n)
    f[1] += rng.uniform(-distance, distance, n)
    row_len, n_rows = col["row_len"], col["n_rows"]
    cell = ((f[0] / CELL).astype(np.int64) + R) * row_len + (f[1] / CELL).astype(np.int64) + R
    order = np.argsort(cell, kind="stable")
    cell = cell[order]
    new = {"fields": np.ascontiguousarray(f[:, order]), "cell": cell,
           "cell_start": np.searchsorted(cell, np.arange(row_len * n_rows + 1)).astype(np.int64),
           "row_len": row_len, "n_rows": n_rows, "stale_fields": f}
    return new, order


@njit(inline="always", fastmath=True)
def pair(x_ij, y_ij, r2, vx_ij, vy_ij, rho_i, rho_j, p_rho2_i, p_rho2_j):
    """(vr F, D, P F) of a pair within the support: F = W'(r) / r of Wendland C2 [1/m^4],
    vr = v_ij . r_ij; D, the diffusion factor 2 delta h c0 (rho_j - rho_i) F / (r^2 + 0.01 h^2)
    (delta = 0.1); P, p_i / rho_i^2 + p_j / rho_j^2 + Pi_ij with Monaghan's viscosity (alpha =
    0.01) on approach. Continuity: drho_i = sum_j m_j vr F + D V_j r^2; momentum:
    a_i = -sum_j m_j P F r_ij (Monaghan 1992, doi:10.1146/annurev.aa.30.090192.002551)."""
    q = math.sqrt(r2) / H
    t = 1.0 - 0.5 * q
    f_ij = 7.0 / (4.0 * math.pi * H * H) * (-5.0 * q * t * t * t) / (H * H)
    vr = vx_ij * x_ij + vy_ij * y_ij
    eta2 = 0.01 * H * H
    d = 0.2 * H * C0 * (rho_j - rho_i) * f_ij / (r2 + eta2)
    visc = 0.0
    if vr < 0.0:
        visc = -0.01 * C0 * (H * vr / (r2 + eta2)) * 2.0 / (rho_i + rho_j)
    return vr * f_ij, d, (p_rho2_i + p_rho2_j + visc) * f_ij


@njit(inline="always", fastmath=True)
def both(j, x_i, y_i, vx_i, vy_i, rho_i, m_i, pr_i, vol_i, x, y, vx, vy, rho, m, p_rho2, vol, drho, ax, ay):
    """Pair (i, j) in the separate arrays: j's terms added to its rates, i's returned
    (drho, ax, ay); nothing outside the support."""
    x_ij = x_i - x[j]
    y_ij = y_i - y[j]
    r2 = x_ij * x_ij + y_ij * y_ij
    if r2 >= SUPPORT * SUPPORT:
        return 0.0, 0.0, 0.0
    vrf, d, pf = pair(x_ij, y_ij, r2, vx_i - vx[j], vy_i - vy[j], rho_i, rho[j], pr_i, p_rho2[j])
    m_j = m[j]
    drho[j] += m_i * vrf - d * vol_i * r2
    ax[j] += m_i * pf * x_ij
    ay[j] += m_i * pf * y_ij
    return m_j * vrf + d * vol[j] * r2, -m_j * pf * x_ij, -m_j * pf * y_ij


@njit(fastmath=True, parallel=True)
def separate(x, y, vx, vy, rho, m, p_rho2, vol, cell, cell_start, row_len, n_rows, out):
    """The force pass with one array per field; ``out[c]`` = chunk c's (drho, ax, ay)."""
    n = x.size
    n_chunks = out.shape[0]
    for c in prange(n_chunks):
        drho, ax, ay = out[c, 0], out[c, 1], out[c, 2]
        drho[:] = 0.0
        ax[:] = 0.0
        ay[:] = 0.0
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            cy = cell[i] // row_len
            cx = cell[i] - cy * row_len
            x_i, y_i, vx_i, vy_i, rho_i, m_i, pr_i, vol_i = x[i], y[i], vx[i], vy[i], rho[i], m[i], p_rho2[i], vol[i]
            sd = 0.0
            sx = 0.0
            sy = 0.0
            for row in range(cy, min(cy + R + 1, n_rows)):
                lo = cell_start[row * row_len + max(cx - R, 0)] if row > cy else i + 1
                for j in range(lo, cell_start[row * row_len + min(cx + R, row_len - 1) + 1]):
                    d_sd, d_sx, d_sy = both(j, x_i, y_i, vx_i, vy_i, rho_i, m_i, pr_i, vol_i,
                                            x, y, vx, vy, rho, m, p_rho2, vol, drho, ax, ay)
                    sd += d_sd
                    sx += d_sx
                    sy += d_sy
            drho[i] += sd
            ax[i] += sx
            ay[i] += sy


@njit(fastmath=True, parallel=True)
def packed(rec, cell, cell_start, row_len, n_rows, out):
    """The force pass with each particle's fields in one record ``rec[i]``; ``out[c, i]`` =
    chunk c's (drho, ax, ay, unused) of particle i."""
    n = rec.shape[0]
    n_chunks = out.shape[0]
    for c in prange(n_chunks):
        o = out[c]
        o[:] = 0.0
        for i in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            cy = cell[i] // row_len
            cx = cell[i] - cy * row_len
            x_i, y_i, vx_i, vy_i = rec[i, 0], rec[i, 1], rec[i, 2], rec[i, 3]
            rho_i, m_i, pr_i, vol_i = rec[i, 4], rec[i, 5], rec[i, 6], rec[i, 7]
            sd = 0.0
            sx = 0.0
            sy = 0.0
            for row in range(cy, min(cy + R + 1, n_rows)):
                lo = cell_start[row * row_len + max(cx - R, 0)] if row > cy else i + 1
                for j in range(lo, cell_start[row * row_len + min(cx + R, row_len - 1) + 1]):
                    x_ij = x_i - rec[j, 0]
                    y_ij = y_i - rec[j, 1]
                    r2 = x_ij * x_ij + y_ij * y_ij
                    if r2 >= SUPPORT * SUPPORT:
                        continue
                    vrf, d, pf = pair(x_ij, y_ij, r2, vx_i - rec[j, 2], vy_i - rec[j, 3], rho_i, rec[j, 4],
                                      pr_i, rec[j, 6])
                    m_j = rec[j, 5]
                    sd += m_j * vrf + d * rec[j, 7] * r2
                    sx -= m_j * pf * x_ij
                    sy -= m_j * pf * y_ij
                    o[j, 0] += m_i * vrf - d * vol_i * r2
                    o[j, 1] += m_i * pf * x_ij
                    o[j, 2] += m_i * pf * y_ij
            o[i, 0] += sd
            o[i, 1] += sx
            o[i, 2] += sy


@njit(fastmath=True, parallel=True)
def indexed(order, x, y, vx, vy, rho, m, p_rho2, vol, cell, cell_start, row_len, n_rows, out):
    """The force pass over the slots of the current cell order, the fields in an older order:
    slot k is particle order[k] (cell[k] and cell_start in slots); ``out[c]`` = chunk c's
    (drho, ax, ay) by particle."""
    n = x.size
    n_chunks = out.shape[0]
    for c in prange(n_chunks):
        drho, ax, ay = out[c, 0], out[c, 1], out[c, 2]
        drho[:] = 0.0
        ax[:] = 0.0
        ay[:] = 0.0
        for k in range(c * n // n_chunks, (c + 1) * n // n_chunks):
            i = order[k]
            cy = cell[k] // row_len
            cx = cell[k] - cy * row_len
            x_i, y_i, vx_i, vy_i, rho_i, m_i, pr_i, vol_i = x[i], y[i], vx[i], vy[i], rho[i], m[i], p_rho2[i], vol[i]
            sd = 0.0
            sx = 0.0
            sy = 0.0
            for row in range(cy, min(cy + R + 1, n_rows)):
                lo = cell_start[row * row_len + max(cx - R, 0)] if row > cy else k + 1
                for slot in range(lo, cell_start[row * row_len + min(cx + R, row_len - 1) + 1]):
                    j = order[slot]
                    d_sd, d_sx, d_sy = both(j, x_i, y_i, vx_i, vy_i, rho_i, m_i, pr_i, vol_i,
                                            x, y, vx, vy, rho, m, p_rho2, vol, drho, ax, ay)
                    sd += d_sd
                    sx += d_sx
                    sy += d_sy
            drho[i] += sd
            ax[i] += sx
            ay[i] += sy


def passes(length: float, n_chunks: int = 2) -> tuple[int, dict, dict]:
    """(particles, {layout: a force pass as a call}, {layout: its rates (3, n) in the new slot
    order, after one call}) for the column at ``length``, moved by 0.15 h since its last sort."""
    col, order = moved(column(length), 0.15 * H)
    f = col["fields"]
    n = f.shape[1]
    grid = (col["cell"], col["cell_start"], col["row_len"], col["n_rows"])
    calls, rates = sorted_layouts(list(f), grid, n_chunks)
    stale = [np.ascontiguousarray(a) for a in col["stale_fields"]]
    out_i = np.zeros((n_chunks, 3, n))
    calls["indexed"] = lambda: indexed(order, *stale, *grid, out_i)
    calls["indexed"]()
    rates["indexed"] = out_i.sum(0)[:, order]
    return n, calls, rates


def sorted_layouts(fields: list, grid: tuple, n_chunks: int) -> tuple[dict, dict]:
    """({layout: a force pass as a call}, {layout: its rates (3, n) after one call}) of the
    separate and packed layouts of ``fields`` (N_FIELDS arrays in cell order) on ``grid``
    (cell, cell_start, row_len, n_rows)."""
    separate_fields = [np.ascontiguousarray(a, dtype=np.float64) for a in fields]
    n = separate_fields[0].size
    rec = np.ascontiguousarray(np.stack(separate_fields, axis=1))
    out_s = np.zeros((n_chunks, 3, n))
    out_p = np.zeros((n_chunks, n, 4))
    calls = {"separate": lambda: separate(*separate_fields, *grid, out_s),
             "packed": lambda: packed(rec, *grid, out_p)}
    for call in calls.values():
        call()
    return calls, {"separate": out_s.sum(0), "packed": out_p.sum(0)[:, :3].T}


def disagreement(rates: dict) -> float:
    """The largest difference of any layout's rates from the separate layout's, as a fraction of
    the largest rate of its kind."""
    ref = rates["separate"]
    scale = np.abs(ref).max(axis=1, keepdims=True)
    return max(float(np.abs((r - ref) / scale).max()) for r in rates.values())


def solver_passes(length: float, n_chunks: int = 2) -> tuple[int, dict, dict]:
    """As :func:`passes`, the separate and packed layouts only, on the solver's state of the weak
    flume at ``length`` (every particle treated as water)."""
    import sys
    from pathlib import Path
    here = Path(__file__).resolve().parent
    for folder in (here, here.parent):
        if str(folder) not in sys.path:
            sys.path.insert(0, str(folder))
    import bench_timing
    from bench_sph import DEFAULTS, ROOT, flume_overrides
    from scenes import load_scene
    from sph.solver import Simulation
    sim = bench_timing.warmed(Simulation(load_scene(ROOT / DEFAULTS["weak"]["scene"], preset=DEFAULTS["preset"],
                                                    overrides=flume_overrides(length))))
    s, w, g = sim.state, sim.work, sim.grid
    grid = (s.cell.copy(), w.cell_start.copy(), g.row_len, g.n_rows)
    calls, rates = sorted_layouts([s.x, s.y, s.vx, s.vy, s.rho, s.m, w.p_rho2, w.vol], grid, n_chunks)
    return s.x.size, calls, rates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lengths", default="0.71,12", help="flume lengths [m] (the column is half)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=15, help="interleaved rounds; the best counts")
    ap.add_argument("--solver-state", action="store_true",
                    help="the separate and packed loops on the solver's state of the weak flume")
    args = ap.parse_args()
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    cases = []
    for length in (float(v) for v in args.lengths.split(",")):
        n, calls, rates = (solver_passes if args.solver_state else passes)(length, numba.get_num_threads())
        worst = disagreement(rates)
        if worst > 1e-12:
            raise SystemExit(f"the layouts disagree at L = {length} m: {worst:.1e} of the largest rate")
        cases.append((length, n, calls))
    best = {(length, name): math.inf for length, _, calls in cases for name in calls}
    for _ in range(args.rounds):
        for length, n, calls in cases:
            for name, call in calls.items():
                t0 = time.perf_counter()
                call()
                best[(length, name)] = min(best[(length, name)], (time.perf_counter() - t0) / n * 1e9)
    print(f"threads: {numba.get_num_threads()}; one force pass, ns per particle (best of {args.rounds} rounds)")
    layouts = list(cases[0][2])
    print(f"{'length [m]':>10} {'particles':>9} " + " ".join(f"{k:>9}" for k in layouts)
          + (f" {'indexed - separate':>19}" if "indexed" in layouts else f" {'packed / separate':>18}"))
    for length, n, calls in cases:
        t = {k: best[(length, k)] for k in layouts}
        extra = (f" {t['indexed'] - t['separate']:+19.1f}" if "indexed" in t
                 else f" {t['packed'] / t['separate']:18.3f}")
        print(f"{length:10g} {n:9d} " + " ".join(f"{t[k]:9.1f}" for k in layouts) + extra)
    (l0, n0, _), (l1, n1, _) = cases[0], cases[-1]
    if n1 > n0:
        growth = "  ".join(f"{k} x{best[(l1, k)] / best[(l0, k)]:.3f}" for k in layouts)
        print(f"per particle, {n1} over {n0}: {growth}")


if __name__ == "__main__":
    main()

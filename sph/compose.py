"""Compose a scene's effects into compiled particle loops, once.

Structure is fixed here, values travel at run time: the enabled effects' pair functions are chained
into one body (closures of ``@njit`` functions; each effect's parameter offset is a compile-time
constant of its closure), and one ``prange`` loop is built around it. The effect, kernel and chain
functions are ``@njit(inline="always")``: numba inlines them at IR level, so the loop is one body,
as fast as the same terms written out by hand (3.92 against 3.87 ms per force pass at 26 k
particles; as plain calls, each with its tuple return and error-status check, 4.95 ms). An effect
the scene does not name is never referenced, so it is neither compiled nor evaluated. Parameter
values live in the float64 vector ``prm`` (slots in :mod:`sph.effects.base`), so a parameter
sweep never recompiles.
Built loops are memoised by their structure key.

The time loop itself (:func:`Compiled.advance`) is compiled too: between two output or sampling
events no Python runs. One step is the short list of stages in ``advance``:
time step, update (Verlet; or symplectic predictor, evaluation, corrector), evaluation (neighbour
sort, [summation density], equation of state, forces), guards.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from numba import get_num_threads, njit, prange

from .effects.base import (BUFFER, CFL, DT_FIXED, DT_VISC, F_NORM, FLUID, GONE, H, INV_H, MAX_DEV, N_COMMON,
                           RHO0, SUPPORT2, VERLET_STEPS, W_NORM, C0, EXPANSION_GUARD, WALL, WALL_RHO_MIN,
                           Effect)
from .kernels import KERNELS

# no 'nnan'/'ninf': the guards must still see NaN and Inf
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
NCHUNK = 64

# guard codes, in increasing priority
OK, DENSITY, LEFT_DOMAIN, IN_WALL, NONFINITE, DT_COLLAPSE = 0, 1, 2, 3, 4, 5
GUARD_NAMES = {DENSITY: "density deviation", LEFT_DOMAIN: "particle left the domain",
               IN_WALL: "particle crossed a wall", NONFINITE: "NaN or Inf in the state",
               DT_COLLAPSE: "time step collapsed"}


@njit(cache=True, inline="always")
def _zero_pair(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    return 0.0, 0.0, 0.0


@njit(cache=True, inline="always")
def _zero_particle(i, x, y, vx, vy, rho, p, m, kind, prm, off):
    return 0.0, 0.0, 0.0


def _link_pair(prev: Callable, fn: Callable, off: int) -> Callable:
    @njit(inline="always")
    def linked(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, _off):
        a0, b0, c0 = prev(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, 0)
        a1, b1, c1 = fn(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off)
        return a0 + a1, b0 + b1, c0 + c1
    return linked


def _link_particle(prev: Callable, fn: Callable, off: int) -> Callable:
    @njit(inline="always")
    def linked(i, x, y, vx, vy, rho, p, m, kind, prm, _off):
        a0, b0, c0 = prev(i, x, y, vx, vy, rho, p, m, kind, prm, 0)
        a1, b1, c1 = fn(i, x, y, vx, vy, rho, p, m, kind, prm, off)
        return a0 + a1, b0 + b1, c0 + c1
    return linked


def chain_pairs(fns_offsets) -> Callable:
    body = _zero_pair
    for fn, off in fns_offsets:
        body = _link_pair(body, fn, off)
    return body


def chain_particles(fns_offsets) -> Callable:
    body = _zero_particle
    for fn, off in fns_offsets:
        body = _link_particle(body, fn, off)
    return body


# ----------------------------------------------------------------------------------------------
# loop builders
# ----------------------------------------------------------------------------------------------
# cells are 1/CELLS_PER_SUPPORT of the kernel support: the stencil is (2 R + 1)^2 cells, R = 2,
# which scans 25 h^2 of area per particle instead of 36 h^2 with support-sized cells (the support
# circle is 12.6 h^2); each stencil row is one contiguous range of the cell-sorted arrays
CELLS_PER_SUPPORT = 2
R = CELLS_PER_SUPPORT


def make_neighbour_sum(kernel_w, kernel_fq, body):
    """Sum ``body`` over the neighbours j of particle i within the kernel support: the 2R+1 rows
    of 2R+1 cells around i's cell, each row one contiguous range of the cell-sorted arrays."""

    @njit(inline="always", fastmath=FASTMATH)
    def neighbour_sum(i, x, y, vx, vy, rho, p, m, kind, cell, cell_start, ncx, ncy, prm):
        inv_h = prm[INV_H]
        w_norm = prm[W_NORM]
        f_norm = prm[F_NORM]
        support2 = prm[SUPPORT2]
        xi = x[i]
        yi = y[i]
        ci = cell[i]
        cyi = ci // ncx
        cxi = ci - cyi * ncx
        cx_lo = max(cxi - R, 0)
        cx_hi = min(cxi + R, ncx - 1)
        sax = 0.0
        say = 0.0
        sdr = 0.0
        for cy in range(max(cyi - R, 0), min(cyi + R + 1, ncy)):
            row = cy * ncx
            for j in range(cell_start[row + cx_lo], cell_start[row + cx_hi + 1]):
                x_ij = xi - x[j]
                y_ij = yi - y[j]
                r2 = x_ij * x_ij + y_ij * y_ij
                if r2 >= support2 or j == i:
                    continue
                q = np.sqrt(r2) * inv_h
                a, b, c = body(i, j, x_ij, y_ij, r2, w_norm * kernel_w(q), f_norm * kernel_fq(q),
                               x, y, vx, vy, rho, p, m, kind, prm, 0)
                sax += a
                say += b
                sdr += c
        return sax, say, sdr

    return neighbour_sum


def make_force_loop(kernel_w, kernel_fq, fluid_body, wall_body, particle_body, with_walls: bool):
    """prange over particles i: the fluid pair body summed over a fluid particle's neighbours plus
    its particle terms; the wall pair body (density rate only) for a wall particle."""
    fluid_sum = make_neighbour_sum(kernel_w, kernel_fq, fluid_body)
    wall_sum = make_neighbour_sum(kernel_w, kernel_fq, wall_body)

    @njit(parallel=True, fastmath=FASTMATH)
    def force_loop(x, y, vx, vy, rho, p, m, kind, cell, cell_start, ncx, ncy, ax, ay, drho, prm):
        for i in prange(x.size):
            if kind[i] == FLUID:
                sax, say, sdr = fluid_sum(i, x, y, vx, vy, rho, p, m, kind, cell, cell_start, ncx, ncy, prm)
                a, b, c = particle_body(i, x, y, vx, vy, rho, p, m, kind, prm, 0)
                ax[i] = sax + a
                ay[i] = say + b
                drho[i] = sdr + c
            else:
                ax[i] = 0.0
                ay[i] = 0.0
                if with_walls and kind[i] == WALL:
                    drho[i] = wall_sum(i, x, y, vx, vy, rho, p, m, kind, cell, cell_start, ncx, ncy, prm)[2]
                else:
                    drho[i] = 0.0

    return force_loop


@njit(cache=True, inline="always")
def _summation_pair(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    return 0.0, 0.0, m[j] * w_ij


def make_summation_loop(kernel_w, kernel_fq):
    """rho_i = m_i W(0) + sum_j m_j W_ij for fluid particles (paper Eq. 5)."""
    density_sum = make_neighbour_sum(kernel_w, kernel_fq, _summation_pair)

    @njit(parallel=True, fastmath=FASTMATH)
    def summation_loop(x, y, m, kind, rho, cell, cell_start, ncx, ncy, prm):
        w0 = prm[W_NORM] * kernel_w(0.0)
        for i in prange(x.size):
            if kind[i] == FLUID:
                rho[i] = m[i] * w0 + density_sum(i, x, y, x, y, rho, rho, m, kind, cell, cell_start,
                                                 ncx, ncy, prm)[2]

    return summation_loop


def make_eos_loop(eos):
    @njit(parallel=True)
    def eos_loop(rho, p, prm):
        for i in prange(rho.size):
            p[i] = eos(rho[i], prm)
    return eos_loop


def make_sink_loop(sink):
    """Fluid particles for which the chained sink predicate holds become GONE, at rest."""
    @njit(parallel=True)
    def sink_loop(x, y, vx, vy, kind, prm):
        for i in prange(x.size):
            if kind[i] == FLUID and sink(i, x, y, prm, 0):
                kind[i] = GONE
                vx[i] = 0.0
                vy[i] = 0.0
    return sink_loop


def chain_sinks(fns_offsets) -> Callable:
    body = _no_sink
    for fn, off in fns_offsets:
        body = _link_sink(body, fn, off)
    return body


@njit(cache=True, inline="always")
def _no_sink(i, x, y, prm, off):
    return False


def _link_sink(prev: Callable, fn: Callable, off: int) -> Callable:
    @njit(inline="always")
    def linked(i, x, y, prm, _off):
        return prev(i, x, y, prm, 0) or fn(i, x, y, prm, off)
    return linked


@njit(parallel=True)
def compute_cells(x, y, kind, cell, gx0, gy0, inv_cs, ncx, ncy):
    """Cell id of each particle; removed (GONE) particles go to the sink cell ncx * ncy past the
    grid, which no neighbour loop visits (the counting sort puts them last)."""
    sink = ncx * ncy
    for i in prange(x.size):
        if kind[i] == GONE:
            cell[i] = sink
            continue
        cx = int((x[i] - gx0) * inv_cs) if np.isfinite(x[i]) else 0
        cy = int((y[i] - gy0) * inv_cs) if np.isfinite(y[i]) else 0
        cx = min(max(cx, 0), ncx - 1)
        cy = min(max(cy, 0), ncy - 1)
        cell[i] = cy * ncx + cx


@njit
def counting_sort(cell, cell_start, order):
    """Stable counting sort of particles by cell: order[k] is the particle that goes to slot k,
    cell_start[c]:cell_start[c+1] the slots of cell c. Inclusive counts, then a backward scatter
    that counts each cell's end down to its start: two passes over the cells, not three (the
    cells far outnumber the particles in a tall tank: 383 k cells for 26 k particles), 0.31 against
    0.57 ms for the modern dam break at 26 k particles."""
    n = cell.size
    cell_start[:] = 0
    for i in range(n):
        cell_start[cell[i]] += 1
    total = 0
    for c in range(cell_start.size - 1):
        total += cell_start[c]
        cell_start[c] = total
    cell_start[cell_start.size - 1] = n
    for i in range(n - 1, -1, -1):
        c = cell[i]
        cell_start[c] -= 1
        order[cell_start[c]] = i


@njit(parallel=True)
def gather(order, x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_,
           bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0):
    for k in prange(order.size):
        s = order[k]
        bvx0[k] = vx0[s]
        bvy0[k] = vy0[s]
        brho0[k] = rho0_[s]
        bx[k] = x[s]
        by[k] = y[s]
        bvx[k] = vx[s]
        bvy[k] = vy[s]
        brho[k] = rho[s]
        bm[k] = m[s]
        bkind[k] = kind[s]
        bpid[k] = pid[s]
        bcell[k] = cell[s]


@njit(parallel=True)
def verlet_update(dt, euler, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind, prm):
    """Verlet (Verlet 1967; as DualSPHysics, Dominguez et al. 2022, doi:10.1007/s40571-021-00404-2):

        x^{n+1} = x^n + dt v^n + dt^2/2 a^n,
        v^{n+1} = v^{n-1} + 2 dt a^n,   rho^{n+1} = rho^{n-1} + 2 dt drho^n,

    and every ``verlet_steps``-th step (``euler``) v^{n+1} = v^n + dt a^n, rho likewise, which
    couples the odd and even steps again. One force evaluation per step; centred in time, so the
    acoustic mode (rho, v) stays stable for c0 dt / h below about 1 (CFL 0.2 is used).
    ``vx0, vy0, rho0_`` hold the values of step n-1 on entry and of step n on exit. Wall particle
    densities are floored at prm[WALL_RHO_MIN] (rho0 for dynamic boundaries, as DualSPHysics:
    a wall below rho0 has negative pressure and would hold fluid to itself)."""
    two = 2.0 * dt
    half_dt2 = 0.5 * dt * dt
    wall_floor = prm[WALL_RHO_MIN]
    for i in prange(x.size):
        r_new = rho[i] + dt * drho[i] if euler else rho0_[i] + two * drho[i]
        rho0_[i] = rho[i]
        rho[i] = r_new
        if kind[i] != FLUID:
            rho[i] = max(r_new, wall_floor)
            if kind[i] == BUFFER:
                # an inflow buffer particle: no forces act on it, it moves at its set velocity
                x[i] += dt * vx[i]
        else:
            if euler:
                u_new = vx[i] + dt * ax[i]
                v_new = vy[i] + dt * ay[i]
            else:
                u_new = vx0[i] + two * ax[i]
                v_new = vy0[i] + two * ay[i]
            x[i] += dt * vx[i] + half_dt2 * ax[i]
            y[i] += dt * vy[i] + half_dt2 * ay[i]
            vx0[i] = vx[i]
            vy0[i] = vy[i]
            vx[i] = u_new
            vy[i] = v_new


@njit(parallel=True)
def symplectic_predict(dt, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind):
    """Predictor of the symplectic position-Verlet scheme (Leimkuhler & Reich 2004; as
    DualSPHysics, Dominguez et al. 2022): x^{n+1/2} = x^n + dt/2 v^n, v^{n+1/2} = v^n + dt/2 a^n,
    rho^{n+1/2} = rho^n + dt/2 drho^n; v^n, rho^n are kept in vx0, vy0, rho0_."""
    half = 0.5 * dt
    for i in prange(x.size):
        rho0_[i] = rho[i]
        rho[i] += half * drho[i]
        if kind[i] == BUFFER:
            x[i] += half * vx[i]
        if kind[i] == FLUID:
            vx0[i] = vx[i]
            vy0[i] = vy[i]
            x[i] += half * vx[i]
            y[i] += half * vy[i]
            vx[i] += half * ax[i]
            vy[i] += half * ay[i]


@njit(parallel=True)
def symplectic_correct(dt, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind, prm):
    """Corrector: v^{n+1} = v^n + dt a^{n+1/2}, x^{n+1} = x^{n+1/2} + dt/2 v^{n+1},
    rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -(drho/rho)^{n+1/2} dt. Stable for
    dissipative terms (strong artificial viscosity), where the Verlet leapfrog is not."""
    half = 0.5 * dt
    wall_floor = prm[WALL_RHO_MIN]
    for i in prange(x.size):
        eps = -drho[i] / rho[i] * dt
        rho[i] = rho0_[i] * (2.0 - eps) / (2.0 + eps)
        if kind[i] != FLUID:
            rho[i] = max(rho[i], wall_floor)
            if kind[i] == BUFFER:
                x[i] += half * vx[i]
        else:
            vx[i] = vx0[i] + dt * ax[i]
            vy[i] = vy0[i] + dt * ay[i]
            x[i] += half * vx[i]
            y[i] += half * vy[i]


@njit(parallel=True)
def guard(x, y, vx, vy, rho, ax, ay, kind, prm, dom, solid, solid_f, res):
    """The guards, and the reductions the next time step needs:
    res[c] = (max |v|^2, max |a|^2, max |rho/rho0-1|, code, particle, value) per chunk c."""
    n = x.size
    rho0 = prm[RHO0]
    max_dev = prm[MAX_DEV]
    expansion = prm[EXPANSION_GUARD]
    nsx, nsy = solid.shape
    chunk = (n + NCHUNK - 1) // NCHUNK
    for c in prange(NCHUNK):
        v2max = 0.0
        a2max = 0.0
        devmax = 0.0
        code = 0
        who = -1
        val = 0.0
        for i in range(c * chunk, min(n, (c + 1) * chunk)):
            if kind[i] != FLUID:
                continue
            v2 = vx[i] * vx[i] + vy[i] * vy[i]
            a2 = ax[i] * ax[i] + ay[i] * ay[i]
            # summation density is deficient at free surfaces and massless walls by construction:
            # there only compression is a guard criterion (expansion_guard = 0)
            dev = rho[i] / rho0 - 1.0
            if dev < 0.0:
                dev = -dev * expansion
            xi = x[i]
            yi = y[i]
            if not (np.isfinite(v2) and np.isfinite(a2) and np.isfinite(dev)
                    and np.isfinite(xi) and np.isfinite(yi)):
                if code < NONFINITE:
                    code, who, val = NONFINITE, i, 0.0
                continue
            v2max = max(v2max, v2)
            a2max = max(a2max, a2)
            devmax = max(devmax, dev)
            if code < IN_WALL:
                ix = int((xi - solid_f[0]) * solid_f[2])
                iy = int((yi - solid_f[1]) * solid_f[2])
                if 0 <= ix < nsx and 0 <= iy < nsy and solid[ix, iy]:
                    code, who, val = IN_WALL, i, 0.0
            if code < LEFT_DOMAIN and (xi < dom[0] or xi > dom[2] or yi < dom[1] or yi > dom[3]):
                code, who, val = LEFT_DOMAIN, i, 0.0
            if code < DENSITY and dev > max_dev:
                code, who, val = DENSITY, i, dev
        res[c, 0] = v2max
        res[c, 1] = a2max
        res[c, 2] = devmax
        res[c, 3] = code
        res[c, 4] = who
        res[c, 5] = val


@njit
def time_step(prm, v2max, a2max):
    """dt = CFL min(h / (c0 + |v|max), sqrt(h / |a|max)), capped by 0.125 h^2/nu; or the fixed dt."""
    if prm[DT_FIXED] > 0.0:
        return prm[DT_FIXED]
    h = prm[H]
    dt = prm[CFL] * h / (prm[C0] + np.sqrt(v2max))
    if a2max > 0.0:
        dt = min(dt, prm[CFL] * np.sqrt(h / np.sqrt(a2max)))
    return min(dt, prm[DT_VISC])


def make_advance(force_loop, summation_loop, eos_loop, sink_loop, with_summation: bool, symplectic: bool,
                 with_sink: bool):
    @njit
    def evaluate(x, y, vx, vy, rho, p, m, kind, pid, ax, ay, drho, cell, vx0, vy0, rho0_,
                 bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0,
                 cell_start, order, grid_f, ncx, ncy, prm):
        """Neighbours (cell ids, counting sort, reorder every array by cell), [summation
        density], equation of state, forces and density rates. Returns the swapped arrays."""
        compute_cells(x, y, kind, cell, grid_f[0], grid_f[1], grid_f[2], ncx, ncy)
        counting_sort(cell, cell_start, order)
        gather(order, x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_,
               bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0)
        if with_summation:
            summation_loop(bx, by, bm, bkind, brho, bcell, cell_start, ncx, ncy, prm)
        eos_loop(brho, p, prm)
        force_loop(bx, by, bvx, bvy, brho, p, bm, bkind, bcell, cell_start, ncx, ncy, ax, ay, drho, prm)
        return (bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0,
                x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_)

    @njit
    def advance(x, y, vx, vy, rho, p, m, kind, pid, ax, ay, drho, cell, vx0, vy0, rho0_,
                bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0,
                cell_start, order, grid_f, ncx, ncy, prm, dom, solid, solid_f,
                t, t_stop, dt_min, max_steps, info, res):
        """Advance from t to t_stop (or until a guard trips). info on return: [t, steps, code,
        particle, value, dt, v2max, a2max, devmax, total steps]; info[6:8] and info[9] are read too."""
        steps = 0
        code = 0
        who = -1
        val = 0.0
        dt = 0.0
        v2max = info[6]
        a2max = info[7]
        devmax = info[8]
        total = int(info[9])
        verlet_steps = int(prm[VERLET_STEPS])
        while t < t_stop and steps < max_steps:
            # 1. time step from the state's speeds and accelerations
            dt = time_step(prm, v2max, a2max)
            if dt < dt_min:
                code = DT_COLLAPSE
                val = dt
                break
            # land on t_stop in equal steps no longer than dt: the interval left in whole steps.
            # Cutting only the last step short would give Verlet's v^{n+1} = v^{n-1} + 2 dt a^n
            # a tiny dt, undoing a step's velocity change at every event (so the output and
            # sampling intervals would change the flow); this way dt changes smoothly, by
            # at most a step in the steps left
            n_left = np.ceil((t_stop - t) / dt - 1e-6)
            last = n_left <= 1.0
            if not last:
                dt = (t_stop - t) / n_left
            else:
                dt = t_stop - t
            if symplectic:
                # 2. predictor, 3. forces at the half step, 4. corrector, 5. forces at the new state
                symplectic_predict(dt, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind)
                (x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_,
                 bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0) = evaluate(
                    x, y, vx, vy, rho, p, m, kind, pid, ax, ay, drho, cell, vx0, vy0, rho0_,
                    bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0,
                    cell_start, order, grid_f, ncx, ncy, prm)
                symplectic_correct(dt, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind, prm)
            else:
                # 2. positions, velocities, densities to the next step (Verlet)
                verlet_update(dt, total % verlet_steps == 0, x, y, vx, vy, rho, vx0, vy0, rho0_, ax, ay, drho, kind, prm)
            if with_sink:
                # 2b. fluid that crossed an outlet leaves every loop from here on
                sink_loop(x, y, vx, vy, kind, prm)
            # 3. neighbours, [summation density], equation of state, forces at the new state
            (x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_,
             bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0) = evaluate(
                x, y, vx, vy, rho, p, m, kind, pid, ax, ay, drho, cell, vx0, vy0, rho0_,
                bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0,
                cell_start, order, grid_f, ncx, ncy, prm)
            # 4. guards
            guard(x, y, vx, vy, rho, ax, ay, kind, prm, dom, solid, solid_f, res)
            t = t_stop if last else t + dt
            steps += 1
            total += 1
            v2max = 0.0
            a2max = 0.0
            devmax = 0.0
            for c in range(res.shape[0]):
                v2max = max(v2max, res[c, 0])
                a2max = max(a2max, res[c, 1])
                devmax = max(devmax, res[c, 2])
                if res[c, 3] > code:
                    code = int(res[c, 3])
                    who = int(res[c, 4])
                    val = res[c, 5]
            if code != 0:
                break
        info[0] = t
        info[1] = steps
        info[2] = code
        info[3] = who
        info[4] = val
        info[5] = dt
        info[6] = v2max
        info[7] = a2max
        info[8] = devmax
        info[9] = total
        return (x, y, vx, vy, rho, m, kind, pid, cell, vx0, vy0, rho0_,
                bx, by, bvx, bvy, brho, bm, bkind, bpid, bcell, bvx0, bvy0, brho0)

    return evaluate, advance


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Compiled:
    """The loops built for one structure (kernel + effect set)."""
    key: tuple
    effects: tuple[Effect, ...]
    offsets: dict
    n_params: int
    force_loop: Callable
    summation_loop: Callable
    eos_loop: Callable
    sink_loop: Callable
    evaluate: Callable
    advance: Callable
    with_summation: bool


_CACHE: dict[tuple, Compiled] = {}


def compose(kernel_name: str, effects: tuple[Effect, ...], eos: Callable, with_summation: bool,
            integrator: str = "verlet") -> Compiled:
    """Build (or fetch) the compiled loops for this kernel, set of effects and integrator."""
    # the structure is the functions chosen, not just the effect names: a variant of an effect
    # (monaghan vs monaghan_fluid) is another loop
    key = (kernel_name, tuple((e.name, *(f.__name__ for f in e.compiled_functions())) for e in effects),
           eos.__name__, with_summation, integrator)
    if key in _CACHE:
        return _CACHE[key]
    kern = KERNELS[kernel_name]
    offsets, off = {}, N_COMMON
    fluid_pairs, wall_pairs, particles, sinks = [], [], [], []
    for e in effects:
        offsets[e.name] = off
        if e.fluid_pair is not None:
            fluid_pairs.append((e.fluid_pair, off))
        if e.wall_pair is not None:
            wall_pairs.append((e.wall_pair, off))
        if e.fluid_particle is not None:
            particles.append((e.fluid_particle, off))
        if e.fluid_sink is not None:
            sinks.append((e.fluid_sink, off))
        off += len(e.param_names)
    force = make_force_loop(kern.w, kern.fq, chain_pairs(fluid_pairs), chain_pairs(wall_pairs),
                            chain_particles(particles), with_walls=bool(wall_pairs))
    summ = make_summation_loop(kern.w, kern.fq)
    eos_loop = make_eos_loop(eos)
    sink_loop = make_sink_loop(chain_sinks(sinks))
    evaluate, adv = make_advance(force, summ, eos_loop, sink_loop, with_summation,
                                 symplectic=integrator == "symplectic", with_sink=bool(sinks))
    comp = Compiled(key=key, effects=effects, offsets=offsets, n_params=off, force_loop=force,
                    summation_loop=summ, eos_loop=eos_loop, sink_loop=sink_loop, evaluate=evaluate, advance=adv,
                    with_summation=with_summation)
    _CACHE[key] = comp
    return comp


def threads() -> int:
    return get_num_threads()

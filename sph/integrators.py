"""Time integration: the time step, Verlet, and the symplectic predictor-corrector.

Each update works on a :class:`sph.state.State` and the accelerations and density rates of a
:class:`sph.state.Work`. Buffer particles (an inflow's) move at their set velocity; wall
particles only have their density updated (floored at ``prm[WALL_RHO_MIN]``, which a wall model
sets: rho0 for dynamic boundaries, as DualSPHysics, since a wall below rho0 has negative
pressure and holds fluid to itself).
"""
from __future__ import annotations

import numpy as np
from numba import njit, prange

from .effects.base import BUFFER, C0, CFL, DT_FIXED, DT_VISC, FLUID, H, WALL_RHO_MIN


@njit(cache=True)
def time_step(prm, v2max, a2max):
    """dt = CFL min(h / (c0 + |v|max), sqrt(h / |a|max)), capped by the viscous limit; or the
    fixed dt."""
    if prm[DT_FIXED] > 0.0:
        return prm[DT_FIXED]
    h = prm[H]
    dt = prm[CFL] * h / (prm[C0] + np.sqrt(v2max))
    if a2max > 0.0:
        dt = min(dt, prm[CFL] * np.sqrt(h / np.sqrt(a2max)))
    return min(dt, prm[DT_VISC])


@njit(cache=True, parallel=True)
def verlet_update(dt, euler, s, w, prm):
    """Verlet (Verlet 1967; as DualSPHysics, Dominguez et al. 2022, doi:10.1007/s40571-021-00404-2):

        x^{n+1} = x^n + dt v^n + dt^2/2 a^n,
        v^{n+1} = v^{n-1} + 2 dt a^n,   rho^{n+1} = rho^{n-1} + 2 dt drho^n,

    and every ``verlet_steps``-th step (``euler``) v^{n+1} = v^n + dt a^n, rho likewise, which
    couples the odd and even steps again. One force evaluation per step; centred in time, so the
    acoustic mode (rho, v) stays stable for c0 dt / h below about 1 (CFL 0.2 is used).
    ``vx0, vy0, rho0`` hold the values of step n-1 on entry and of step n on exit."""
    two = 2.0 * dt
    half_dt2 = 0.5 * dt * dt
    wall_floor = prm[WALL_RHO_MIN]
    x = s.x
    y = s.y
    vx = s.vx
    vy = s.vy
    rho = s.rho
    vx0 = s.vx0
    vy0 = s.vy0
    rho0_ = s.rho0
    kind = s.kind
    ax = w.ax
    ay = w.ay
    drho = w.drho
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


@njit(cache=True, parallel=True)
def symplectic_predict(dt, s, w):
    """Predictor of the symplectic position-Verlet scheme (Leimkuhler & Reich 2004; as
    DualSPHysics, Dominguez et al. 2022): x^{n+1/2} = x^n + dt/2 v^n, v^{n+1/2} = v^n + dt/2 a^n,
    rho^{n+1/2} = rho^n + dt/2 drho^n; v^n, rho^n are kept in vx0, vy0, rho0."""
    half = 0.5 * dt
    x = s.x
    y = s.y
    vx = s.vx
    vy = s.vy
    rho = s.rho
    vx0 = s.vx0
    vy0 = s.vy0
    rho0_ = s.rho0
    kind = s.kind
    ax = w.ax
    ay = w.ay
    drho = w.drho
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


@njit(cache=True, parallel=True)
def symplectic_correct(dt, s, w, prm):
    """Corrector: v^{n+1} = v^n + dt a^{n+1/2}, x^{n+1} = x^{n+1/2} + dt/2 v^{n+1},
    rho^{n+1} = rho^n (2 - eps)/(2 + eps), eps = -(drho/rho)^{n+1/2} dt. Stable for
    dissipative terms (strong artificial viscosity), where the Verlet leapfrog is not."""
    half = 0.5 * dt
    wall_floor = prm[WALL_RHO_MIN]
    x = s.x
    y = s.y
    vx = s.vx
    vy = s.vy
    rho = s.rho
    vx0 = s.vx0
    vy0 = s.vy0
    rho0_ = s.rho0
    kind = s.kind
    ax = w.ax
    ay = w.ay
    drho = w.drho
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

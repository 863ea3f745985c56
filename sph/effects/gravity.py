"""Gravity: a body force on every fluid particle,  a_i = g   [m/s^2]  (fluid.g of the scene)."""
from __future__ import annotations

from numba import njit

from .base import GX, GY, Effect


@njit(cache=True, inline="always")
def gravity_force(i, x, y, vx, vy, rho, p, m, kind, prm, off):
    return prm[GX], prm[GY], 0.0


def gravity(params) -> Effect:
    return Effect(name="gravity", summary="a_i = g", reference="-", fluid_particle=gravity_force)

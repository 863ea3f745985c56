"""Smoothing kernels in 2D, as dimensionless shape functions of q = r / h with support q < 2.

Each kernel gives ``w(q)`` and ``fq(q) = w'(q) / q`` (smooth at q = 0, so the pair loop never
divides by r) and a 2D normalisation ``norm2d`` such that W(r, h) = norm2d / h^2 * w(r/h) and
grad_i W_ij = norm2d / h^4 * fq(q) * (x_i - x_j)   [1/m^3].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from numba import njit


@njit(cache=True, inline="always")
def cubic_spline_w(q):
    """Cubic B-spline (Monaghan & Lattanzio 1985, A&A 149:135, the paper's kernel)."""
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q * q * q
    if q < 2.0:
        t = 2.0 - q
        return 0.25 * t * t * t
    return 0.0


@njit(cache=True, inline="always")
def cubic_spline_fq(q):
    if q < 1.0:
        return -3.0 + 2.25 * q
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * t * t / q
    return 0.0


@njit(cache=True, inline="always")
def wendland_c2_w(q):
    """Wendland C2 (Wendland 1995, Adv. Comput. Math. 4:389, doi:10.1007/BF02123482)."""
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return t * t * t * t * (2.0 * q + 1.0)
    return 0.0


@njit(cache=True, inline="always")
def wendland_c2_fq(q):
    if q < 2.0:
        t = 1.0 - 0.5 * q
        return -5.0 * t * t * t
    return 0.0


@dataclass(frozen=True)
class KernelSpec:
    name: str
    w: Callable
    fq: Callable
    norm2d: float
    support: float = 2.0  # in units of h


KERNELS = {
    "cubic_spline": KernelSpec("cubic_spline", cubic_spline_w, cubic_spline_fq, 10.0 / (7.0 * math.pi)),
    "wendland_c2": KernelSpec("wendland_c2", wendland_c2_w, wendland_c2_fq, 7.0 / (4.0 * math.pi)),
}

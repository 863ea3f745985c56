"""Density: the continuity equation, or kernel summation (the paper's Eq. 5).

Continuity (Monaghan 1992, doi:10.1146/annurev.aa.30.090192.002551):

    drho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij                   [kg/(m^3 s)]

The fluid starts at the hydrostatic density of the water above it, so a column starts at rest.

Summation (paper Eq. 5; Monaghan 1992):

    rho_i = sum_j m_j W_ij   (j over all particles with mass, including i itself)   [kg/m^3]

a stage of its own before the equation of state (:mod:`sph.compose`). The particle mass is set so
that the sum on the initial lattice gives rho0 exactly, m = rho0 / sum_j W(x_i - x_j) (with m =
rho0 dx^2 the bulk would start with a spurious pressure: 0.34 % density, 2 kPa, for the paper's
dam break). The sum is deficient at a free surface, so only compression is a guard criterion.
Wall particles of the dynamic boundary keep a continuity density in both cases
(:mod:`sph.effects.walls`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import Effect, declare


@dataclass(frozen=True, kw_only=True)
class SummationDensityParams:
    """Density by kernel summation (paper Eq. 5)."""


@dataclass(frozen=True, kw_only=True)
class ContinuityDensityParams:
    """Density from the continuity equation."""


@njit(cache=True, inline="always")
def continuity(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    return 0.0, 0.0, s.m[j] * f_ij * ((s.vx[i] - s.vx[j]) * x_ij + (s.vy[i] - s.vy[j]) * y_ij)


@njit(cache=True, inline="always")
def continuity_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """continuity for i and for j: v_ji . x_ji = v_ij . x_ij, so each takes the other's mass."""
    c = f_ij * ((s.vx[i] - s.vx[j]) * x_ij + (s.vy[i] - s.vy[j]) * y_ij)
    return 0.0, 0.0, s.m[j] * c, 0.0, 0.0, s.m[i] * c


@njit(cache=True, inline="always")
def summation(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    return 0.0, 0.0, s.m[j] * w_ij


def lattice_kernel_sum(kernel, h: float, dx: float) -> float:
    """sum_j W(|x_i - x_j|, h) over a square lattice of spacing dx [1/m^2]."""
    k = int(math.ceil(kernel.support * h / dx)) + 1
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    q = np.hypot(i, j).ravel() * dx / h
    return kernel.norm2d / h**2 * sum(kernel.w(float(v)) for v in q)


def continuity_density(params) -> Effect:
    return Effect(
        name="continuity_density",
        summary="drho_i/dt = sum_j m_j v_ij . grad_i W_ij",
        equation=(r"\frac{\mathrm{d}\rho_i}{\mathrm{d}t} = \sum_j m_j \,(\mathbf{v}_i - \mathbf{v}_j)"
                  r" \cdot \nabla_i W_{ij}"),
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        role="density", fluid_pair=continuity, fluid_pair_both=continuity_both, hydrostatic_start=True,
    )


def summation_density(params) -> Effect:
    return Effect(
        name="summation_density",
        summary="rho_i = sum_j m_j W_ij (paper Eq. 5)",
        equation=r"\rho_i = \sum_j m_j W_{ij}",
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551; Zhang et al. (2023) Eq. 5",
        role="density", summation=summation,
        particle_mass=lambda scene, kernel, h: scene.fluid.rho0 / lattice_kernel_sum(kernel, h, scene.numerics.dx),
        common=lambda scene: {"expansion_guard": 0.0},
    )


EFFECTS = (declare("summation_density", SummationDensityParams, summation_density, order=1),
           declare("continuity_density", ContinuityDensityParams, continuity_density, order=2))

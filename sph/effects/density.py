"""Density: the continuity equation, or kernel summation (the paper's Eq. 5).

Continuity (Monaghan 1992, doi:10.1146/annurev.aa.30.090192.002551):

    drho_i/dt = sum_j m_j (v_i - v_j) . grad_i W_ij                   [kg/(m^3 s)]

Summation (paper Eq. 5; Monaghan 1992):

    rho_i = sum_j m_j W_ij   (j over all particles with mass, including i itself)   [kg/m^3]

Summation is a separate stage before the equation of state (see :mod:`sph.compose`); it needs no
pair function in the force loop. Wall particles of the dynamic boundary keep a continuity density
in both cases (see :mod:`sph.effects.dynamic_boundary`).
"""
from __future__ import annotations

from numba import njit

from .base import Effect


@njit(cache=True, inline="always")
def continuity(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    return 0.0, 0.0, m[j] * f_ij * ((vx[i] - vx[j]) * x_ij + (vy[i] - vy[j]) * y_ij)


def continuity_density(params) -> Effect:
    return Effect(
        name="continuity_density",
        summary="drho_i/dt = sum_j m_j v_ij . grad_i W_ij",
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        fluid_pair=continuity,
    )


def summation_density(params) -> Effect:
    # the summation stage itself lives in sph.compose (a loop of its own, before the EOS)
    return Effect(
        name="summation_density",
        summary="rho_i = sum_j m_j W_ij (paper Eq. 5)",
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551; Zhang et al. (2023) Eq. 5",
    )

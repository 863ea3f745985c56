"""Tait equation of state and the symmetric pressure gradient.

Equation of state (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110:399,
doi:10.1006/jcph.1994.1034):

    p_i = B [ (rho_i / rho0)^gamma - 1 ],   B = rho0 c0^2 / gamma     [Pa]

with gamma = 7. ``clamp_negative`` sets p = max(p, 0), the usual fix for kernel-summation density,
which is deficient at a free surface (a structural variant: a different function, not a flag).

Pressure gradient (Monaghan 1992, ARA&A 30:543, doi:10.1146/annurev.aa.30.090192.002551), which
conserves linear momentum pairwise:

    a_i = - sum_j m_j ( p_i / rho_i^2 + p_j / rho_j^2 ) grad_i W_ij       [m/s^2]
"""
from __future__ import annotations

from numba import njit

from .base import B, GAMMA, RHO0, Effect


@njit(cache=True, inline="always")
def tait_pressure(rho_i, prm):
    return prm[B] * ((rho_i / prm[RHO0]) ** prm[GAMMA] - 1.0)


@njit(cache=True, inline="always")
def tait_pressure_clamped(rho_i, prm):
    p = prm[B] * ((rho_i / prm[RHO0]) ** prm[GAMMA] - 1.0)
    return p if p > 0.0 else 0.0


@njit(cache=True, inline="always")
def pressure_gradient(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    rho_i = rho[i]
    rho_j = rho[j]
    s = -m[j] * (p[i] / (rho_i * rho_i) + p[j] / (rho_j * rho_j)) * f_ij
    return s * x_ij, s * y_ij, 0.0


def tait_eos(params) -> Effect:
    return Effect(
        name="tait_eos",
        summary="p = B((rho/rho0)^gamma - 1); a_i = -sum m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij",
        reference="Monaghan (1994) doi:10.1006/jcph.1994.1034; Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        fluid_pair=pressure_gradient,
    )


def eos_function(params):
    """The particle EOS chosen by the scene (structure, not a runtime flag)."""
    return tait_pressure_clamped if params.clamp_negative else tait_pressure

"""Viscosity: Monaghan's artificial viscosity (the paper's Eq. 3-4) and Morris's laminar term.

Monaghan artificial viscosity (Monaghan 1992, doi:10.1146/annurev.aa.30.090192.002551), exactly as
the paper writes it (Eq. 3-4):

    Pi_ij = (-alpha c_ij phi_ij + beta phi_ij^2) / rho_ij   if v_ij . x_ij < 0, else 0,
    phi_ij = h v_ij . x_ij / (r_ij^2 + phi^2),  phi = phi_factor h (the paper: 0.1 h),
    a_i = - sum_j m_j Pi_ij grad_i W_ij                                    [m/s^2]

with c_ij = c0 (the Tait sound speed varies by < 1 % at |rho/rho0 - 1| < 1 %) and rho_ij the pair
mean. Applied between all pairs with mass, or (``with_walls = false``: ``monaghan_fluid``) between
fluid particles only: against fixed wall particles the term is a numerical no-slip friction about
h thick, which a flow at Re ~ 1e5 (the dam break) does not have.

Laminar viscosity (Morris, Fox & Zhu 1997, J. Comput. Phys. 136:214, doi:10.1006/jcph.1997.5776):

    a_i = sum_j m_j (mu_i + mu_j) / (rho_i rho_j) (x_ij . grad_i W_ij) / (r_ij^2 + eta^2) v_ij,
    mu = rho nu, eta^2 = 0.01 h^2                                          [m/s^2]
"""
from __future__ import annotations

from numba import njit

from .base import C0, ETA2, FLUID, H, NU, Effect


@njit(cache=True, inline="always")
def monaghan(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    vdotx = (vx[i] - vx[j]) * x_ij + (vy[i] - vy[j]) * y_ij
    if vdotx >= 0.0:
        return 0.0, 0.0, 0.0
    h = prm[H]
    phi = prm[off + 2] * h
    phi_ij = h * vdotx / (r2_ij + phi * phi)
    pi_ij = (-prm[off] * prm[C0] * phi_ij + prm[off + 1] * phi_ij * phi_ij) / (0.5 * (rho[i] + rho[j]))
    s = -m[j] * pi_ij * f_ij
    return s * x_ij, s * y_ij, 0.0


@njit(cache=True, inline="always")
def monaghan_fluid(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    if kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    return monaghan(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off)


@njit(cache=True, inline="always")
def morris(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    rho_i = rho[i]
    rho_j = rho[j]
    nu = prm[NU]
    s = m[j] * nu * (rho_i + rho_j) / (rho_i * rho_j) * (r2_ij * f_ij) / (r2_ij + prm[ETA2])
    return s * (vx[i] - vx[j]), s * (vy[i] - vy[j]), 0.0


def monaghan_viscosity(params) -> Effect:
    return Effect(
        name="monaghan_viscosity",
        summary="Pi_ij = (-alpha c phi_ij + beta phi_ij^2)/rho_ij for approaching pairs (paper Eq. 3-4)",
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        param_names=("alpha", "beta", "phi_factor"),
        fluid_pair=monaghan if params.with_walls else monaghan_fluid,
        param_values=lambda scene, num: (params.alpha, params.beta, params.phi_factor),
    )


def laminar_viscosity(params) -> Effect:
    return Effect(
        name="laminar_viscosity",
        summary="a_i = sum m_j (mu_i+mu_j)/(rho_i rho_j) x_ij.grad W/(r^2+eta^2) v_ij",
        reference="Morris, Fox & Zhu (1997) doi:10.1006/jcph.1997.5776",
        fluid_pair=morris,
    )

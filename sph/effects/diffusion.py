"""delta-SPH density diffusion, added to the continuity equation.

Molteni & Colagrossi (2009), Comput. Phys. Commun. 180:861, doi:10.1016/j.cpc.2008.12.004:

    D_i = delta h c0 sum_j psi_ij (x_ji . grad_i W_ij) / (r_ij^2 + eta^2) V_j,
    psi_ij = 2 (rho_j - rho_i),  V_j = m_j / rho_j,  eta^2 = 0.01 h^2      [kg/(m^3 s)]

Fourtakas et al. (2019), Comput. Fluids 190:346, doi:10.1016/j.compfluid.2019.06.009, remove the
hydrostatic part of the density difference so the term does not drive a hydrostatic column:

    psi_ij = 2 (rho_j - rho_i - rho^H_ji),
    rho^H_ji = rho0 [ (1 + rho0 g.(x_j - x_i) / B)^(1/gamma) - 1 ]  ~=  rho0 g.(x_j - x_i) / c0^2

We use the first-order form on the right (B = rho0 c0^2 / gamma): with |g.x_ji| < 2h the argument
is below 1e-3 at c0 >= 10 sqrt(gH), so the neglected term is below 1e-3 of rho^H itself, and it saves a
pow() per pair. Both variants act between fluid particles only (walls excluded), as DualSPHysics.
"""
from __future__ import annotations

from numba import njit

from .base import C0, ETA2, FLUID, GX, GY, H, RHO0, Effect


@njit(cache=True)
def _diffusion_rate(psi, r2_ij, f_ij, m_j, rho_j, prm, off):
    """delta h c0 psi (x_ji . grad_i W_ij) / (r^2 + eta^2) V_j, with x_ji . grad_i W = -r2 f (> 0)."""
    return prm[off] * prm[H] * prm[C0] * psi * (-r2_ij * f_ij) / (r2_ij + prm[ETA2]) * m_j / rho_j


@njit(cache=True)
def molteni_colagrossi(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    if kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    psi = 2.0 * (rho[j] - rho[i])
    return 0.0, 0.0, _diffusion_rate(psi, r2_ij, f_ij, m[j], rho[j], prm, off)


@njit(cache=True)
def fourtakas(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    if kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    c0 = prm[C0]
    rho_h_ji = prm[RHO0] * (-(prm[GX] * x_ij + prm[GY] * y_ij)) / (c0 * c0)
    psi = 2.0 * (rho[j] - rho[i] - rho_h_ji)
    return 0.0, 0.0, _diffusion_rate(psi, r2_ij, f_ij, m[j], rho[j], prm, off)


def molteni_colagrossi_diffusion(params) -> Effect:
    return Effect(
        name="molteni_colagrossi_diffusion",
        summary="drho_i += delta h c0 sum_j 2(rho_j - rho_i) x_ji.grad W_ij/(r^2+eta^2) V_j",
        reference="Molteni & Colagrossi (2009) doi:10.1016/j.cpc.2008.12.004",
        param_names=("delta",), fluid_pair=molteni_colagrossi,
        param_values=lambda scene, num: (params.delta,),
    )


def fourtakas_diffusion(params) -> Effect:
    return Effect(
        name="fourtakas_diffusion",
        summary="delta-SPH with the hydrostatic part of rho_j - rho_i removed",
        reference="Fourtakas et al. (2019) doi:10.1016/j.compfluid.2019.06.009",
        param_names=("delta",), fluid_pair=fourtakas,
        param_values=lambda scene, num: (params.delta,),
    )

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

from dataclasses import dataclass

from numba import njit

from scenes.model import spec

from .base import C0, ETA2, FLUID, H, NU, Effect, Slot, declare, slots

ALPHA, BETA, PHI_FACTOR = slots("alpha", "beta", "phi_factor")
SLOTS = (Slot("alpha", "-", "linear (bulk) coefficient"), Slot("beta", "-", "quadratic coefficient"),
         Slot("phi_factor", "-", "phi = phi_factor h"))


@dataclass(frozen=True, kw_only=True)
class MonaghanViscosityParams:
    """Monaghan artificial viscosity, paper Eq. 3-4."""
    alpha: float = spec("-", 0.0, 10.0, default=1.2, doc="linear coefficient alpha")
    beta: float = spec("-", 0.0, 10.0, default=1.0, doc="quadratic coefficient beta")
    phi_factor: float = spec("-", 0.0, 1.0, lo_open=True, default=0.1,
                             doc="phi = phi_factor * h (the paper: 0.1)")
    with_walls: bool = spec("-", default=True,
                            doc="false: between fluid particles only (no numerical wall friction)")


@dataclass(frozen=True, kw_only=True)
class LaminarViscosityParams:
    """Morris et al. (1997) laminar viscosity with the fluid's nu."""


@njit(cache=True, inline="always")
def monaghan(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    vdotx = (s.vx[i] - s.vx[j]) * x_ij + (s.vy[i] - s.vy[j]) * y_ij
    if vdotx >= 0.0:
        return 0.0, 0.0, 0.0
    h = prm[H]
    phi = prm[off + PHI_FACTOR] * h
    phi_ij = h * vdotx / (r2_ij + phi * phi)
    pi_ij = ((-prm[off + ALPHA] * prm[C0] * phi_ij + prm[off + BETA] * phi_ij * phi_ij)
             / (0.5 * (s.rho[i] + s.rho[j])))
    c = -s.m[j] * pi_ij * f_ij
    return c * x_ij, c * y_ij, 0.0


@njit(cache=True, inline="always")
def monaghan_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """monaghan for i and for j of a fluid pair: v_ij . x_ij and Pi_ij are symmetric. Without a
    branch: phi_ij of min(v_ij . x_ij, 0) is zero for a receding pair, and so is Pi_ij (whether a
    pair approaches is as good as random, so a jump on it is mispredicted half the time)."""
    vdotx = min((s.vx[i] - s.vx[j]) * x_ij + (s.vy[i] - s.vy[j]) * y_ij, 0.0)
    h = prm[H]
    phi = prm[off + PHI_FACTOR] * h
    phi_ij = h * vdotx / (r2_ij + phi * phi)
    c = ((-prm[off + ALPHA] * prm[C0] * phi_ij + prm[off + BETA] * phi_ij * phi_ij)
         / (0.5 * (s.rho[i] + s.rho[j]))) * f_ij
    ci = -s.m[j] * c
    cj = s.m[i] * c
    return ci * x_ij, ci * y_ij, 0.0, cj * x_ij, cj * y_ij, 0.0


@njit(cache=True, inline="always")
def monaghan_fluid(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    if s.kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    return monaghan(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off)


@njit(cache=True, inline="always")
def morris(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    rho_i = s.rho[i]
    rho_j = s.rho[j]
    nu = prm[NU]
    c = s.m[j] * nu * (rho_i + rho_j) / (rho_i * rho_j) * (r2_ij * f_ij) / (r2_ij + prm[ETA2])
    return c * (s.vx[i] - s.vx[j]), c * (s.vy[i] - s.vy[j]), 0.0


@njit(cache=True, inline="always")
def morris_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """morris for i and for j: the factor is symmetric, v_ji = -v_ij."""
    rho_i = s.rho[i]
    rho_j = s.rho[j]
    c = prm[NU] * (rho_i + rho_j) / (rho_i * rho_j) * (r2_ij * f_ij) / (r2_ij + prm[ETA2])
    du = s.vx[i] - s.vx[j]
    dv = s.vy[i] - s.vy[j]
    ci = s.m[j] * c
    cj = -s.m[i] * c
    return ci * du, ci * dv, 0.0, cj * du, cj * dv, 0.0


def monaghan_viscosity(params: MonaghanViscosityParams) -> Effect:
    return Effect(
        name="monaghan_viscosity",
        summary="Pi_ij = (-alpha c phi_ij + beta phi_ij^2)/rho_ij for approaching pairs (paper Eq. 3-4)",
        equation=(
            r"\Pi_{ij} = \begin{cases} \dfrac{-\alpha\, c_0\, \phi_{ij} + \beta\, \phi_{ij}^2}"
            r"{\bar\rho_{ij}} & \mathbf{v}_{ij} \cdot \mathbf{x}_{ij} < 0 \\ 0 & \text{otherwise}"
            r" \end{cases}, \qquad \phi_{ij} = \frac{h\, \mathbf{v}_{ij} \cdot \mathbf{x}_{ij}}"
            r"{r_{ij}^2 + \varphi^2}, \qquad \varphi = \text{phi\_factor}\; h"
            "\n\n" r"\mathbf{a}_i = -\sum_j m_j \, \Pi_{ij} \, \nabla_i W_{ij}"),
        reference="Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        slots=SLOTS,
        fluid_pair=monaghan if params.with_walls else monaghan_fluid, fluid_pair_both=monaghan_both,
        slot_values=lambda scene, num: (params.alpha, params.beta, params.phi_factor),
    )


def laminar_viscosity(params) -> Effect:
    return Effect(
        name="laminar_viscosity",
        summary="a_i = sum m_j (mu_i+mu_j)/(rho_i rho_j) x_ij.grad W/(r^2+eta^2) v_ij",
        equation=(
            r"\mathbf{a}_i = \sum_j m_j \, \frac{\mu_i + \mu_j}{\rho_i \rho_j} \,"
            r" \frac{\mathbf{x}_{ij} \cdot \nabla_i W_{ij}}{r_{ij}^2 + \eta^2} \, \mathbf{v}_{ij},"
            r" \qquad \mu = \rho \nu, \qquad \eta^2 = 0.01\, h^2"),
        reference="Morris, Fox & Zhu (1997) doi:10.1006/jcph.1997.5776",
        fluid_pair=morris, fluid_pair_both=morris_both,
        # explicit diffusion of momentum is stable for dt <= 0.125 h^2 / nu (Morris et al. 1997)
        dt_limits=lambda scene, h: {"viscous": 0.125 * h * h / scene.fluid.nu} if scene.fluid.nu > 0 else {},
    )


EFFECTS = (declare("monaghan_viscosity", MonaghanViscosityParams, monaghan_viscosity, order=5),
           declare("laminar_viscosity", LaminarViscosityParams, laminar_viscosity, order=6))

"""delta-SPH density diffusion, added to the continuity equation.

Molteni & Colagrossi (2009), Comput. Phys. Commun. 180:861, doi:10.1016/j.cpc.2008.12.004:

    D_i = delta h c0 sum_j psi_ij (x_ji . grad_i W_ij) / (r_ij^2 + eta^2) V_j,
    psi_ij = 2 (rho_j - rho_i),  V_j = m_j / rho_j,  eta^2 = 0.01 h^2      [kg/(m^3 s)]

Fourtakas et al. (2019), Comput. Fluids 190:346, doi:10.1016/j.compfluid.2019.06.009, remove the
hydrostatic part of the density difference so the term does not drive a hydrostatic column:

    psi_ij = 2 (rho_j - rho_i - rho^H_ji),
    rho^H_ji = rho0 [ (1 + rho0 g.(x_j - x_i) / B)^(1/gamma) - 1 ]  ~=  rho0 g.(x_j - x_i) / c0^2,

Project's correction: the step rho^H_ji is taken at the pair's density, not at rho0. Tait's
hydrostatic density gradient is d rho/dz = -(rho0 g / c0^2) (rho/rho0)^(2-gamma) (from
dp = -rho g dz and c^2 = c0^2 (rho/rho0)^(gamma-1)), so

    rho^H_ji = rho0 g.(x_j - x_i) / c0^2 * [1 + (2 - gamma)(rho_bar/rho0 - 1)],
    rho_bar = (rho_i + rho_j)/2 (symmetric, so psi_ij stays antisymmetric and mass-neutral).

Fourtakas et al.'s form is exact at the free surface (rho = rho0) and 5 (rho/rho0 - 1) too steep
at depth: 5 % at the bottom of a tank at c0 = 10 sqrt(gH). That residual kept the term diffusing
in water at rest: a hydrostatic tank (dx = 10 mm, 10 s) gained mechanical + elastic energy
linearly, +2.0e-5 M g H per second (+2.0e-4 at 10 s). With the pair-density slope it loses
energy, -7.6e-5 at 10 s, levelling off, as water settling at rest must; without any diffusion
-1.8e-5 (the walls' density floor is not involved: +2.0e-4 without it). Reproduce:
`sphvof study stability --quick`, case "hydrostatic tank 10 s". Both variants act between
fluid particles only (walls excluded), as DualSPHysics.
"""
from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from scenes.model import spec

from .base import ETA2, FLUID, GAMMA, GX, GY, Effect, Slot, declare, slots

DELTA, K_DIFF, RHO0_C02, INV_RHO0 = slots("delta", "k_diff", "rho0_c02", "inv_rho0")
# the products and quotients of run-time values that every pair uses, computed once at set-up:
# a division per pair costs about as much as the rest of the term
SLOTS = (Slot("delta", "-", "the diffusion coefficient delta"),
         Slot("k_diff", "m^2/s", "delta h c0, the sum's coefficient"),
         Slot("rho0_c02", "kg s^2/m^5", "rho0 / c0^2: the hydrostatic density step per unit of g.x"),
         Slot("inv_rho0", "m^3/kg", "1 / rho0"))


@dataclass(frozen=True, kw_only=True)
class DensityDiffusionParams:
    """delta-SPH density diffusion coefficient."""
    delta: float = spec("-", 0.0, 1.0, default=0.1, doc="delta (0.1 is the usual choice)")


@njit(cache=True, inline="always")
def _diffusion_rate(psi, r2_ij, f_ij, vol_j, prm, off):
    """delta h c0 psi (x_ji . grad_i W_ij) / (r^2 + eta^2) V_j, with x_ji . grad_i W = -r2 f (> 0)."""
    return prm[off + K_DIFF] * psi * (-r2_ij * f_ij) / (r2_ij + prm[ETA2]) * vol_j


@njit(cache=True, inline="always")
def molteni_colagrossi(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    if s.kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    psi = 2.0 * (s.rho[j] - s.rho[i])
    return 0.0, 0.0, _diffusion_rate(psi, r2_ij, f_ij, s.vol[j], prm, off)


@njit(cache=True, inline="always")
def fourtakas(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    if s.kind[j] != FLUID:
        return 0.0, 0.0, 0.0
    # the hydrostatic density step at the pair's density: d rho / dz = rho g / c(rho)^2 with
    # Tait's c^2 = c0^2 (rho/rho0)^(gamma-1), so rho0 g dz / c0^2 times (rho/rho0)^(2-gamma),
    # linearised about rho0 (pair mean, so psi stays antisymmetric)
    r_bar = 0.5 * (s.rho[i] + s.rho[j]) * prm[off + INV_RHO0]
    slope = 1.0 + (2.0 - prm[GAMMA]) * (r_bar - 1.0)
    rho_h_ji = prm[off + RHO0_C02] * (-(prm[GX] * x_ij + prm[GY] * y_ij)) * slope
    psi = 2.0 * (s.rho[j] - s.rho[i] - rho_h_ji)
    return 0.0, 0.0, _diffusion_rate(psi, r2_ij, f_ij, s.vol[j], prm, off)


@njit(cache=True, inline="always")
def molteni_colagrossi_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """molteni_colagrossi for i and for j of a fluid pair: psi_ji = -psi_ij."""
    k = _diffusion_rate(2.0 * (s.rho[j] - s.rho[i]), r2_ij, f_ij, 1.0, prm, off)
    return 0.0, 0.0, k * s.vol[j], 0.0, 0.0, -k * s.vol[i]


@njit(cache=True, inline="always")
def fourtakas_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """fourtakas for i and for j of a fluid pair: the hydrostatic step is odd in x_ij and the
    pair-mean slope even, so psi_ji = -psi_ij."""
    r_bar = 0.5 * (s.rho[i] + s.rho[j]) * prm[off + INV_RHO0]
    slope = 1.0 + (2.0 - prm[GAMMA]) * (r_bar - 1.0)
    rho_h_ji = prm[off + RHO0_C02] * (-(prm[GX] * x_ij + prm[GY] * y_ij)) * slope
    k = _diffusion_rate(2.0 * (s.rho[j] - s.rho[i] - rho_h_ji), r2_ij, f_ij, 1.0, prm, off)
    return 0.0, 0.0, k * s.vol[j], 0.0, 0.0, -k * s.vol[i]


def _slot_values(params):
    def values(scene, num):
        rho0, c0 = scene.fluid.rho0, num.c0
        return (params.delta, params.delta * num.h * c0, rho0 / (c0 * c0), 1.0 / rho0)
    return values


_COMMON = dict(role="density_diffusion", requires=("continuity_density",), slots=SLOTS)


def molteni_colagrossi_diffusion(params) -> Effect:
    return Effect(
        name="molteni_colagrossi_diffusion",
        summary="drho_i += delta h c0 sum_j 2(rho_j - rho_i) x_ji.grad W_ij/(r^2+eta^2) V_j",
        equation=(
            r"\left.\frac{\mathrm{d}\rho_i}{\mathrm{d}t}\right|_{\delta} = \delta\, h\, c_0 \sum_j"
            r" \psi_{ij} \, \frac{\mathbf{x}_{ji} \cdot \nabla_i W_{ij}}{r_{ij}^2 + \eta^2} \, V_j"
            "\n\n" r"\psi_{ij} = 2\,(\rho_j - \rho_i), \qquad V_j = \frac{m_j}{\rho_j}, \qquad"
            r" \eta^2 = 0.01\, h^2"),
        reference="Molteni & Colagrossi (2009) doi:10.1016/j.cpc.2008.12.004",
        fluid_pair=molteni_colagrossi, fluid_pair_both=molteni_colagrossi_both, slot_values=_slot_values(params), **_COMMON,
    )


def fourtakas_diffusion(params) -> Effect:
    return Effect(
        name="fourtakas_diffusion",
        summary="delta-SPH with the hydrostatic part of rho_j - rho_i removed",
        equation=(
            r"\left.\frac{\mathrm{d}\rho_i}{\mathrm{d}t}\right|_{\delta} = \delta\, h\, c_0 \sum_j"
            r" \psi_{ij} \, \frac{\mathbf{x}_{ji} \cdot \nabla_i W_{ij}}{r_{ij}^2 + \eta^2} \, V_j,"
            r" \qquad \psi_{ij} = 2\,(\rho_j - \rho_i - \rho^H_{ji})"
            "\n\n" r"\rho^H_{ji} = \frac{\rho_0 \, \mathbf{g} \cdot (\mathbf{x}_j - \mathbf{x}_i)}{c_0^2}"
            r" \left[1 + (2 - \gamma)\left(\frac{\bar\rho_{ij}}{\rho_0} - 1\right)\right], \qquad"
            r" \bar\rho_{ij} = \frac{\rho_i + \rho_j}{2}"),
        reference="Fourtakas et al. (2019) doi:10.1016/j.compfluid.2019.06.009",
        fluid_pair=fourtakas, fluid_pair_both=fourtakas_both, slot_values=_slot_values(params), **_COMMON,
    )


EFFECTS = (declare("molteni_colagrossi_diffusion", DensityDiffusionParams, molteni_colagrossi_diffusion, order=3),
           declare("fourtakas_diffusion", DensityDiffusionParams, fourtakas_diffusion, order=4))

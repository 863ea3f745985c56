"""Particle shifting: fluid particles moved down the gradient of their concentration after each step.

Lind, Xu, Stansby & Rogers (2012), J. Comput. Phys. 231:1499, doi:10.1016/j.jcp.2011.10.027
(Fickian shifting), with the velocity-scaled coefficient of Skillen, Lind, Stansby & Rogers
(2013), Comput. Methods Appl. Mech. Eng. 265:163, doi:10.1016/j.cma.2013.05.017, as
DualSPHysics applies it (Dominguez et al. 2022, doi:10.1007/s40571-021-00404-2):

    delta r_i = -A h |v_i| dt grad C_i,   grad C_i = sum_j V_j grad_i W_ij           [m]

with A the dimensionless ``coefficient`` (2) and V_j = m_j / rho_j over every particle with mass:
the wall particles complete a wall's kernel support, so a particle beside a wall is not pushed
into it. The particle's velocity and density are kept (no Taylor correction of the moved
values: the shift is a small fraction of a spacing per step, A |v| dt < h).

At the free surface the concentration falls off and the shift would push particles out of the
water, so a particle shifts only where the divergence of position

    div r_i = -sum_j V_j x_ij . grad_i W_ij        (2 in a full support in 2D)

is at least ``surface_threshold`` (1.5 in 2D: Lee et al. 2008, doi:10.1016/j.jcp.2008.05.001;
DualSPHysics' free-surface bound).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from scenes.model import spec

from .base import H, Effect, Slot, declare, slots

COEFFICIENT, SURFACE = slots("coefficient", "surface_threshold")
SLOTS = (Slot("coefficient", "-", "A in delta r = -A h |v| dt grad C"),
         Slot("surface_threshold", "-", "no shift where div r is below this (free surface)"))


@dataclass(frozen=True, kw_only=True)
class ParticleShiftingParams:
    """Fickian particle shifting (Lind et al. 2012; Skillen et al. 2013's coefficient)."""
    coefficient: float = spec("-", 0.0, 10.0, lo_open=True, default=2.0,
                              doc="A in delta r = -A h |v| dt grad C (Skillen et al.: 1-6)")
    surface_threshold: float = spec("-", 0.0, 2.0, default=1.5,
                                    doc="div r below which a particle is at the free surface and keeps its place")


@njit(cache=True, inline="always")
def concentration_sums(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """j's share of (grad C_i, div r_i): V_j grad_i W_ij and -V_j x_ij . grad_i W_ij."""
    v = s.vol[j]
    return v * f_ij * x_ij, v * f_ij * y_ij, -v * f_ij * r2_ij


@njit(cache=True, inline="always")
def lind_shift(i, s, prm, off, gcx, gcy, div_r, dt):
    """delta r_i from the sums, zero at the free surface (module doc)."""
    if div_r < prm[off + SURFACE]:
        return 0.0, 0.0
    k = -prm[off + COEFFICIENT] * prm[H] * math.sqrt(s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i]) * dt
    return k * gcx, k * gcy


def particle_shifting(params: ParticleShiftingParams) -> Effect:
    return Effect(
        name="particle_shifting",
        summary="delta r_i = -A h |v_i| dt sum_j V_j grad W_ij where div r_i >= 1.5 (not at the free surface)",
        equation=(r"\delta\mathbf{r}_i = -A\, h\, |\mathbf{v}_i|\, \Delta t \sum_j V_j \nabla_i W_{ij}"
                  r" \quad \text{where} \quad -\sum_j V_j\, \mathbf{x}_{ij} \cdot \nabla_i W_{ij}"
                  r" \ge \text{surface\_threshold}"),
        reference="Lind et al. (2012) doi:10.1016/j.jcp.2011.10.027; Skillen et al. (2013) doi:10.1016/j.cma.2013.05.017",
        role="particle_shifting", slots=SLOTS,
        shift_pair=concentration_sums, shift_particle=lind_shift,
        slot_values=lambda scene, num: (params.coefficient, params.surface_threshold),
    )


EFFECTS = (declare("particle_shifting", ParticleShiftingParams, particle_shifting, order=13),)

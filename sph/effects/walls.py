"""Wall treatments, each its own effect.

Repulsive wall force (the paper's Eq. 6, after Liu, Liu & Lam 2003, Appl. Math. Model. 27:59,
doi:10.1016/S0307-904X(02)00085-9), from wall particles j on fluid particle i:

    a_i = D [ (r0/r_ij)^n1 - (r0/r_ij)^n2 ] x_ij / r_ij^2   for r_ij < r0, else 0   [m/s^2]

D [m^2/s^2] is of the order of the square of the largest speed (Liu & Liu: 5 g H); r0 [m] is the
initial fluid-wall distance. Liu's exponents are n1 = 12, n2 = 4; the paper recalibrates them to
n1 = 4, n2 = 2. Wall particles of this kind carry no mass, so they enter no other sum.

Dynamic boundary particles (Crespo, Gomez-Gesteira & Dalrymple 2007, CMC 5:173; the DBC of
DualSPHysics, Dominguez et al. 2022, doi:10.1007/s40571-021-00404-2): several layers of fixed
particles with mass that take part in every fluid sum; their own density follows the continuity
equation with their fluid and wall neighbours, and their pressure the equation of state, so an
approaching fluid particle compresses them and is pushed back. Their density is floored at rho0
(as DualSPHysics does "to prevent absorption of fluid particles by boundaries"): below rho0 the
wall's Tait pressure is negative and holds a film of fluid on the wall.
"""
from __future__ import annotations

from numba import njit

from .base import WALL, Effect
from .density import continuity


@njit(cache=True, inline="always")
def liu_repulsion(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, x, y, vx, vy, rho, p, m, kind, prm, off):
    if kind[j] != WALL:
        return 0.0, 0.0, 0.0
    r0 = prm[off + 1]
    if r2_ij >= r0 * r0:
        return 0.0, 0.0, 0.0
    q = r0 / r2_ij ** 0.5
    s = prm[off] * (q ** prm[off + 2] - q ** prm[off + 3]) / r2_ij
    return s * x_ij, s * y_ij, 0.0


def repulsive_wall(params) -> Effect:
    return Effect(
        name="repulsive_wall",
        summary="a_i = D[(r0/r)^n1 - (r0/r)^n2] x_ij/r^2 for r < r0 (paper Eq. 6)",
        reference="Liu, Liu & Lam (2003) doi:10.1016/S0307-904X(02)00085-9; Zhang et al. (2023) Eq. 6",
        param_names=("D", "r0", "n1", "n2"), fluid_pair=liu_repulsion,
        param_values=lambda scene, num: (params.D, params.r0_factor * scene.numerics.dx,
                                         params.n1, params.n2),
    )


def dynamic_boundary(params) -> Effect:
    return Effect(
        name="dynamic_boundary",
        summary="fixed wall particles with continuity density and Tait pressure (DBC)",
        reference="Crespo et al. (2007) CMC 5:173; Dominguez et al. (2022) doi:10.1007/s40571-021-00404-2",
        wall_pair=continuity,
    )

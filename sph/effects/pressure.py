"""Tait equation of state and the symmetric pressure gradient.

Equation of state (Batchelor 1967; Monaghan 1994, J. Comput. Phys. 110:399,
doi:10.1006/jcph.1994.1034):

    p_i = B [ (rho_i / rho0)^gamma - 1 ],   B = rho0 c0^2 / gamma     [Pa]

with gamma = 7. ``clamp_negative`` sets p = max(p, 0), the usual fix for kernel-summation density,
which is deficient at a free surface (a structural variant: a different function, not a flag).
An integer gamma is another: its power is taken by repeated squaring instead of ``pow``.

Pressure gradient (Monaghan 1992, ARA&A 30:543, doi:10.1146/annurev.aa.30.090192.002551), which
conserves linear momentum pairwise:

    a_i = - sum_j m_j ( p_i / rho_i^2 + p_j / rho_j^2 ) grad_i W_ij       [m/s^2]
"""
from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from scenes.model import spec

from .base import B, GAMMA, RHO0, Effect, declare


@dataclass(frozen=True, kw_only=True)
class TaitEOSParams:
    """Tait equation of state p = B ((rho/rho0)^gamma - 1), B = rho0 c0^2 / gamma."""
    gamma: float = spec("-", 1.0, 10.0, default=7.0, doc="the exponent gamma")
    clamp_negative: bool = spec("-", default=False, doc="p = max(p, 0) (for summation density)")


@njit(cache=True, inline="always")
def tait_pressure(rho_i, prm):
    return prm[B] * ((rho_i / prm[RHO0]) ** prm[GAMMA] - 1.0)


@njit(cache=True, inline="always")
def tait_pressure_clamped(rho_i, prm):
    p = prm[B] * ((rho_i / prm[RHO0]) ** prm[GAMMA] - 1.0)
    return p if p > 0.0 else 0.0


@njit(cache=True, inline="always")
def _integer_power(x, n):
    """x^n for an integer n >= 1 by repeated squaring: a few multiplications, against a pow
    call that costs about as much as the rest of the equation of state pass."""
    out = 1.0
    while n > 0:
        if n & 1:
            out *= x
        x *= x
        n >>= 1
    return out


@njit(cache=True, inline="always")
def tait_pressure_integer_gamma(rho_i, prm):
    """tait_pressure for an integer gamma (the usual 7): the same value, by multiplications."""
    return prm[B] * (_integer_power(rho_i / prm[RHO0], int(prm[GAMMA])) - 1.0)


@njit(cache=True, inline="always")
def tait_pressure_integer_gamma_clamped(rho_i, prm):
    p = prm[B] * (_integer_power(rho_i / prm[RHO0], int(prm[GAMMA])) - 1.0)
    return p if p > 0.0 else 0.0


@njit(cache=True, inline="always")
def pressure_gradient(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    c = -s.m[j] * (s.p_rho2[i] + s.p_rho2[j]) * f_ij
    return c * x_ij, c * y_ij, 0.0


@njit(cache=True, inline="always")
def pressure_gradient_both(i, j, x_ij, y_ij, r2_ij, w_ij, f_ij, s, prm, off):
    """pressure_gradient for i and for j: the bracket is symmetric, grad_j W_ji = -grad_i W_ij."""
    c = (s.p_rho2[i] + s.p_rho2[j]) * f_ij
    ci = -s.m[j] * c
    cj = s.m[i] * c
    return ci * x_ij, ci * y_ij, 0.0, cj * x_ij, cj * y_ij, 0.0


def tait_eos(params: TaitEOSParams) -> Effect:
    return Effect(
        name="tait_eos",
        summary="p = B((rho/rho0)^gamma - 1); a_i = -sum m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij",
        equation=(
            r"p_i = B\left[\left(\frac{\rho_i}{\rho_0}\right)^{\gamma} - 1\right],\qquad"
            r" B = \frac{\rho_0 c_0^2}{\gamma}"
            "\n\n" r"\mathbf{a}_i = -\sum_j m_j \left(\frac{p_i}{\rho_i^2} + \frac{p_j}{\rho_j^2}\right)"
            r" \nabla_i W_{ij}"),
        reference="Monaghan (1994) doi:10.1006/jcph.1994.1034; Monaghan (1992) doi:10.1146/annurev.aa.30.090192.002551",
        role="equation_of_state",
        fluid_pair=pressure_gradient, fluid_pair_both=pressure_gradient_both,
        # an integer gamma (a structural fact, fixed at set-up) takes its power by multiplication
        eos=((tait_pressure_integer_gamma_clamped if params.clamp_negative else tait_pressure_integer_gamma)
             if float(params.gamma).is_integer() else
             (tait_pressure_clamped if params.clamp_negative else tait_pressure)),
        common=lambda scene: {"gamma": params.gamma},
    )


EFFECTS = (declare("tait_eos", TaitEOSParams, tait_eos, order=0),)

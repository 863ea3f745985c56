"""Calm reach: a damping zone where speeds above a limit relax towards it.

For a fluid particle i with x_start <= x_i <= x_end and speed |v_i| > v_max,

    a_i = - s(x_i) / tau * (1 - v_max / |v_i|) v_i                        [m/s^2]

with s(x) = min(1, (x - x_start) / ramp) (1 beyond the ramp) and tau the relaxation time: the
excess speed |v| - v_max decays as exp(-s t / tau), the direction is kept, and speeds below
v_max are left alone. It stands for the paper's slow-flow reach ("maximum velocity 1 m/s",
Zhang et al. 2023, section 3.2) ahead of the outlet; the linear ramp keeps the zone's entrance
from reflecting the flow. A variant of the damping zone of DualSPHysics (Altomare et al. 2017,
Coastal Eng. 127:37, doi:10.1016/j.coastaleng.2017.06.004), which damps all speeds to zero.
Explicitly integrated it is stable for dt < 2 tau (tau = 0.2 s against dt ~ 4e-4 s).
"""
from __future__ import annotations

import math

from numba import njit

from .base import Effect


@njit(cache=True, inline="always")
def calm_reach_damping(i, x, y, vx, vy, rho, p, m, kind, prm, off):
    xi = x[i]
    if xi < prm[off] or xi > prm[off + 1]:
        return 0.0, 0.0, 0.0
    speed = math.sqrt(vx[i] * vx[i] + vy[i] * vy[i])
    v_max = prm[off + 2]
    if speed <= v_max:
        return 0.0, 0.0, 0.0
    s = min(1.0, (xi - prm[off]) * prm[off + 4])
    k = s * prm[off + 3] * (1.0 - v_max / speed)
    return -k * vx[i], -k * vy[i], 0.0


def calm_reach(params) -> Effect:
    return Effect(
        name="calm_reach",
        summary="a_i = -s(x)/tau (1 - v_max/|v|) v_i in x_start..x_end where |v| > v_max",
        reference="Zhang et al. (2023) sec. 3.2; after Altomare et al. (2017) doi:10.1016/j.coastaleng.2017.06.004",
        param_names=("x_start", "x_end", "max_speed", "inv_tau", "inv_ramp"),
        fluid_particle=calm_reach_damping,
        param_values=lambda scene, num: (params.x_start, params.x_end, params.max_speed,
                                         1.0 / params.relaxation_time,
                                         1.0 / params.ramp if params.ramp > 0 else 1e300),
    )

"""The open-boundary effects against exact answers: an outlet removes exactly the particles that
crossed it and keeps mass bookkeeping exact; the calm reach relaxes speed above its limit as
v(t) = v_max + (v0 - v_max) exp(-t / tau)."""
from __future__ import annotations

import math

import numpy as np

from sph.state import fields_from
import pytest

from scenes import scene_from_dict
from sph.effects.base import FLUID
from sph.effects.damping import calm_reach_damping
from sph.solver import Simulation


def moving_block(effects: dict, u: float, openings=(), n=10, dx=0.01, end=0.05, half=0.2) -> dict:
    """An n x n block at rest density moving at (u, 0) with no gravity and no walls: no pressure
    gradient and no velocity divergence, so every particle moves at exactly u. Nothing holds
    this water, so the loader takes it with ``force = True`` only."""
    return {
        "name": "block",
        "geometry": {"domain": {"lower": [-half, -half], "upper": [half, half]}, "walls": [],
                     "water": [{"name": "b", "polygon": [[0, 0], [n * dx, 0], [n * dx, n * dx], [0, n * dx]],
                                "velocity": [u, 0.0]}],
                     "openings": list(openings)},
        "effects": {"tait_eos": {}, "continuity_density": {}} | effects,
        "numerics": {"dx": dx, "end_time": end, "c0": 20.0},
        "fluid": {"g": [0.0, 0.0]},
    }


OUTLET = {"name": "out", "kind": "outlet", "start": [0.2, -0.2], "end": [0.2, 0.2]}


def test_outlet_removes_exactly_the_crossed_particles_and_counts_their_volume():
    u, t_end = 2.0, 0.06
    sim = Simulation(scene_from_dict(moving_block({"outlet": {}}, u, [OUTLET], end=t_end), force=True))
    x0 = sim.x.copy()
    m0 = sim.mass()
    sim.run(events=np.arange(0.01, t_end + 1e-9, 0.01))
    crossed = np.sum(x0 + u * t_end > 0.2)
    assert 0 < crossed < x0.size, "the test must remove some particles and keep some"
    assert np.sum(sim.kind == FLUID) == x0.size - crossed
    # bookkeeping is exact: mass in the domain + outflow = initial mass (round-off only)
    assert abs(sim.mass() + sim.outflow_volume * 1000.0 - m0) < 1e-9 * m0
    assert np.all(sim.x <= 0.2)
    # the particles that stayed moved exactly at u (the removal disturbed nothing)
    assert np.allclose(np.sort(sim.x), np.sort(x0[x0 + u * t_end <= 0.2] + u * t_end), atol=1e-9)


def test_without_an_outlet_effect_leaving_particles_stop_the_run():
    from sph.solver import SimulationUnstable
    sim = Simulation(scene_from_dict(moving_block({}, 2.0, [], end=0.2), force=True))
    with pytest.raises(SimulationUnstable, match="left the domain"):
        sim.run(events=[0.2])


def test_calm_reach_acceleration_formula():
    # prm: x_start, x_end, v_max, 1/tau, 1/ramp at offset 0
    prm = np.array([0.0, 10.0, 1.0, 1.0 / 0.2, 1.0 / 4.0])
    x = np.array([6.0, 2.0, -1.0, 6.0])
    y = np.zeros(4)
    vx = np.array([3.0, 3.0, 3.0, 0.6])
    vy = np.array([4.0, 4.0, 4.0, 0.0])
    z = np.zeros(4)
    s = fields_from(x, y, vx, vy, z, z, z, np.zeros(4, np.int32))
    ax, ay, _ = calm_reach_damping(0, s, prm, 0)
    k = 1.0 / 0.2 * (1 - 1.0 / 5.0)          # beyond the ramp: s = 1, |v| = 5
    assert ax == pytest.approx(-k * 3.0) and ay == pytest.approx(-k * 4.0)
    ax, ay, _ = calm_reach_damping(1, s, prm, 0)
    assert ax == pytest.approx(-0.5 * k * 3.0)   # half-way up the 4 m ramp
    assert calm_reach_damping(2, s, prm, 0) == (0.0, 0.0, 0.0)  # outside
    assert calm_reach_damping(3, s, prm, 0) == (0.0, 0.0, 0.0)  # slow enough


def test_calm_reach_relaxes_speed_exponentially():
    v0, v_max, tau, t_end = 3.0, 1.0, 0.05, 0.1
    calm = {"calm_reach": {"x_start": -0.5, "x_end": 0.5, "max_speed": v_max, "relaxation_time": tau,
                           "ramp": 0.0}}
    sim = Simulation(scene_from_dict(moving_block(calm, v0, end=t_end, n=6, half=0.5), force=True))
    sim.run(events=[t_end])
    expected = v_max + (v0 - v_max) * math.exp(-t_end / tau)
    # time integration error ~ (dt / tau)^2 with dt ~ 2e-4 s: far below the 0.1 % asserted
    assert np.allclose(sim.vx, expected, rtol=1e-3)
    assert np.allclose(sim.vy, 0.0, atol=1e-9)


def headed_box(level=0.6, dx=0.02, end=1.5) -> dict:
    """A 1 m box full to 0.6 m that drains through an orifice (outlet, 0-0.1 m) in its right side,
    with a constant-head inlet (level 0.6 m) on its left side."""
    return {
        "name": "headed_box",
        "geometry": {"domain": {"lower": [0.0, 0.0], "upper": [1.0, 1.0]},
                     "walls": [{"name": "top_left", "start": [0.0, 1.0], "segments": [{"to": [0.0, 0.6]}]},
                               {"name": "bed", "start": [0.0, 0.0], "segments": [{"to": [1.0, 0.0]}]},
                               {"name": "right", "start": [1.0, 0.1], "segments": [{"to": [1.0, 1.0]}]}],
                     "water": [{"name": "w", "polygon": [[0, 0], [1, 0], [1, level], [0, level]]}],
                     "openings": [{"name": "in", "kind": "inlet", "start": [0.0, 0.0], "end": [0.0, 0.6]},
                                  {"name": "orifice", "kind": "outlet", "start": [1.0, 0.0], "end": [1.0, 0.1]},
                                  {"name": "air", "kind": "atmosphere", "start": [0.0, 1.0], "end": [1.0, 1.0]}]},
        "effects": {"tait_eos": {}, "continuity_density": {}, "fourtakas_diffusion": {},
                    "monaghan_viscosity": {"alpha": 0.05, "beta": 0.0, "with_walls": False},
                    "gravity": {}, "dynamic_boundary": {}, "outlet": {},
                    "constant_head_inflow": {"opening": "in", "level": level, "zone_width": 0.1}},
        "numerics": {"dx": dx, "end_time": end, "h_over_dx": 1.5, "reference_speed": 3.5},
        "outputs": {"sample_interval": 0.02},
    }


def test_constant_head_inflow_holds_the_level_against_a_drain_and_counts_the_volume():
    sim = Simulation(scene_from_dict(headed_box()))
    m0 = sim.mass()
    levels = []

    def zone_level(s):
        # beside the buffer (x < 0.1 m): the fluid's surface, dx/2 above its top particle
        fl = (s.kind == FLUID) & (s.x >= 0.1) & (s.x < 0.2)
        levels.append((s.t, float(s.y[fl].max()) + 0.01))

    sim.run(events=np.arange(0.02, 1.5 + 1e-9, 0.02), observers=[zone_level])
    t, lv = np.array(levels).T
    late = t >= 0.5
    # the head beside the inlet stays within 2.5 dx of 0.6 m while the orifice drains the box
    # (between two top-ups it falls by the drawdown of one sampling interval)
    assert np.all(np.abs(lv[late] - 0.6) < 2.5 * 0.02), lv[late].min()
    assert sim.outflow_volume > 0.05 and sim.inflow_volume > 0.05
    # bookkeeping is exact: in the box = initial + inflow - outflow
    assert abs(sim.mass() - m0 - 1000.0 * (sim.inflow_volume - sim.outflow_volume)) < 1e-9 * m0


def test_constant_head_inflow_needs_an_inlet():
    from scenes import SceneError
    d = headed_box()
    d["effects"]["constant_head_inflow"]["opening"] = "air"
    with pytest.raises(SceneError, match="constant_head_inflow.opening"):
        scene_from_dict(d)


def test_constant_head_buffer_is_open_and_at_least_one_kernel_support_wide():
    """The inlet stays open (no wall particles on it); the water within zone_width of it starts
    as the buffer; a zone narrower than the kernel support (2 h = 0.06 m here) is refused."""
    from scenes import SceneError
    from sph.effects.base import BUFFER, WALL
    sim = Simulation(scene_from_dict(headed_box()))
    walls = sim.kind == WALL
    on_inlet = walls & (sim.x <= 0.0 + 1e-9) & (sim.y > 0.0) & (sim.y < 0.6)
    assert not on_inlet.any()
    buf = sim.kind == BUFFER
    assert buf.any() and sim.x[buf].max() < 0.1 and sim.x[buf].min() > 0.0
    # the buffer is water to the sampler: full inside the zone, as beside it (it read phi = 0,
    # as if the zone were a wall, before)
    sim.evaluate()   # sorts the particles by cell, as the sampler needs
    phi = sim.interpolate(np.array([0.05, 0.2]), np.array([0.3, 0.3]))[:, 0]
    assert np.all(phi > 0.99), phi
    d = headed_box()
    d["effects"]["constant_head_inflow"]["zone_width"] = 0.05
    with pytest.raises(SceneError, match="constant_head_inflow.zone_width: 0.05 m"):
        scene_from_dict(d)

"""The water's force on the radial gate: the integration over the skin plate against the closed
form, with an exact hydrostatic field and with an SPH run's first field."""
from __future__ import annotations

import math

import numpy as np
import pytest

from compare import sluice
from scenes import load_scene


class _Hydrostatic:
    """A field frame of water at rest up to ``level``, outside the gate's circle (upstream of its
    skin plate) or, ``both_faces``, on both sides of it; air above."""

    def __init__(self, level: float, rho_g: float, gate, both_faces: bool = False):
        self.level, self.rho_g, self.gate, self.both = level, rho_g, gate, both_faces

    def points(self, px, py):
        px, py = np.asarray(px, float), np.asarray(py, float)
        tx, ty = self.gate.trunnion
        upstream = np.hypot(px - tx, py - ty) >= self.gate.radius
        wet = (py <= self.level) & (upstream | self.both)
        return {"phi": wet.astype(float), "u": np.zeros_like(px), "v": np.zeros_like(px),
                "p": np.where(wet, self.rho_g * (self.level - py), 0.0)}


@pytest.fixture(scope="module")
def gate_scene():
    scene = load_scene("sluice_gate")
    return scene, scene.geometry.radial_gates[0]


def test_an_exact_hydrostatic_field_gives_the_closed_form(gate_scene):
    """Water at rest against the upstream face only: the sampled integral equals
    rho0 g (H - y_lip)^2 / 2 to the plate's discretisation (0.2 % at 5 cm spacing), and points
    downstream (Fx > 0); water on both faces at one level pushes the plate by the difference of
    the two faces only (here nothing: the same level on both sides of a plate that stands in it)."""
    scene, gate = gate_scene
    ref = sluice.hydrostatic_gate_force(scene, gate)
    assert ref is not None and ref["Fx"] > 0
    rho_g = scene.fluid.rho0 * math.hypot(*scene.fluid.g)
    f = sluice.gate_force(_Hydrostatic(ref["level_m"], rho_g, gate), gate, 0.05, 1e-3)
    assert f["Fx"] == pytest.approx(ref["Fx"], rel=2e-3)
    closed = rho_g * (ref["level_m"] - gate.lip[1]) ** 2 / 2   # the level is below the plate's top
    assert ref["Fx"] == pytest.approx(closed, rel=1e-12)
    both = sluice.gate_force(_Hydrostatic(ref["level_m"], rho_g, gate, both_faces=True), gate, 0.05, 1e-3)
    assert abs(both["Fx"]) < 1e-3 * ref["Fx"]


def test_the_sph_field_at_rest_gives_the_closed_form(tmp_path, gate_scene):
    """SPH's first field (t = 0: the hydrostatic start) at dx = 1 m, sampled half a spacing off
    the plate: within 5 % of the closed form. The tolerance is the kernel truncation at the
    free surface and at the lip at 10 particles over the wetted plate, and the first particle
    row's offset from the plate; the sign and the magnitude are what it checks."""
    from compare.results import open_run
    from sph.output import run_sph
    scene = load_scene("sluice_gate", overrides=["numerics.dx=1.0", "numerics.end_time=0.1",
                                                 "outputs.times=[0.0, 0.1]"])
    out = tmp_path / "run"
    run_sph(scene, out, quiet=True)
    loads = sluice.gate_loads(open_run(out))
    d = loads[scene.geometry.radial_gates[0].name]
    assert d["t"][0] == 0.0
    assert d["Fx"][0] == pytest.approx(d["hydrostatic_Fx_t0"], rel=0.05)

"""The full 20 s sluice run in SPH (``slow``: ~15 min on 2 cores), checked against hydrostatics,
textbook gate hydraulics and Belanger; the issue's Cd window, and its literal V1 window as a strict
xfail with its measured cause. Reproduce: ``sphvof run sluice_gate``, then read hydraulics.json."""
from __future__ import annotations

import json

import pytest

from conftest import run_cli

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def hydraulics(tmp_path_factory):
    out = tmp_path_factory.mktemp("sluice") / "sph"
    r = run_cli("run", "sluice_gate", "--out", str(out), "--quiet", timeout=5400)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "hydraulics.json").read_text())


def test_reservoir_bottom_pressure_at_rest(hydraulics):
    # the issue: within 2 % of rho g 13 m = 127.5 kPa (the paper: 127.4 kPa)
    assert abs(hydraulics["bottom_pressure_t0"]["deviation"]) < 0.02


def test_jet_contraction_and_velocity_coefficient(hydraulics):
    j = hydraulics["jet"]
    # Cc of a radial gate with a 64 deg lip: 0.65-0.69 (Henderson, Bollrich; the data file);
    # at 12 particles across the opening the lip's effective position is uncertain by about half
    # a spacing (4 % of the opening), so 0.62-0.72. Measured 0.653 (0.604 while the plate's
    # layers were centred on the arc and the lip acted dx/2 low)
    assert 0.62 <= j["Cc"] <= 0.72
    # energy loss from the reservoir to the vena contracta: Cv = V1 / sqrt(2 g (H - y1)) of
    # 0.94-1.0 (textbook 0.95-0.99; the measured head H is the reservoir's, drawn down meanwhile)
    assert 0.94 <= j["V1_ms"] / j["V1_ideal_ms"] <= 1.0


def test_sequent_depth_against_belanger(hydraulics):
    # the issue: the measured sequent depth within 10 % of Belanger's equation
    assert hydraulics["sequent_depth"]["within_10_percent"], hydraulics["sequent_depth"]


def test_issue_window_for_cd(hydraulics):
    """Cd = q / (a sqrt(2 g H)) at the measured head inside the textbook 0.56-0.68 (the data
    file's rows for this gate), q from the jet section (within 0.03 % of the reservoir's particle
    count). Measured 0.566 at dx = 0.25 m: 1 % inside (docs/sluice.md)."""
    assert hydraulics["jet"]["Cd_in_range"], hydraulics["jet"]["Cd"]


@pytest.mark.xfail(strict=True, reason=(
    "the issue's V1 window 14.1-14.9 m/s is textbook hydraulics at the full 13 m head: by t = 3-8 s "
    "the 40 m reservoir has drawn down to H = 11.1 m (25.1 m^2/s out under the gate, ~9 m^2/s in "
    "through the baffle), where even a loss-free jet has sqrt(2 g (H - y1)) = 13.4 m/s. Measured "
    "V1 = 12.9 m/s, Cv = 0.96 (artificial viscosity alpha h c0 / 8 = 0.4 m^2/s at dx = 0.25 m)"))
def test_issue_window_for_v1(hydraulics):
    assert hydraulics["jet"]["V1_in_range"], hydraulics["jet"]["V1_ms"]


@pytest.fixture(scope="module")
def constant_head(tmp_path_factory):
    from compare import sluice
    from scenes import load_scene
    out = tmp_path_factory.mktemp("sluice_ch") / "sph"
    r = run_cli("run", "sluice_gate", "--preset", "constant_head", "--out", str(out), "--quiet", timeout=3600)
    assert r.returncode == 0, r.stderr
    return load_scene("sluice_gate", preset="constant_head"), sluice.read_sections(out), \
        json.loads((out / "meta.json").read_text())


def test_constant_head_reservoir_rings_at_its_quarter_wave_period(constant_head):
    """With the total head held at x = 20 m and the gate opened at once, the 41 m reservoir is a
    quarter-wave resonator: a fixed level at the inlet, a nearly closed end at the gate. Its
    period is T = 4 L / sqrt(g d) = 4 x 41 / sqrt(9.81 x 13) = 14.5 s. VOF's total-pressure inlet
    rings the same way (docs/sluice.md). The depth at x = 40 m falls to its first minimum and
    rises to the next maximum half a period later. Tolerance: 20 %, as the samples are 0.05 s
    apart but the extremes are flat and the depth falls by up to 2 m, which slows the wave."""
    import numpy as np
    sc, sec, meta = constant_head
    assert meta["status"] == "ok"
    t, d = sec["x40"]["t"], sec["x40"]["depth"]
    first = (t > 1.0) & (t < 9.0)
    t_min = t[first][np.argmin(d[first])]
    later = (t > t_min) & (t < t_min + 12.0)
    t_max = t[later][np.argmax(d[later])]
    period = 2.0 * (t_max - t_min)
    # L: inlet to gate lip; d: the held level above the bed, both from the scene
    ch = sc.effects.constant_head_inflow
    inlet = next(op for op in sc.geometry.openings if op.name == ch.opening)
    length = sc.geometry.radial_gates[0].sill_x - inlet.start[0]
    depth = ch.level - min(inlet.start[1], inlet.end[1])
    expect = 4.0 * length / np.sqrt(abs(sc.fluid.g[1]) * depth)
    assert abs(period / expect - 1.0) < 0.2, (t_min, t_max, period, expect)
    # the head is held: the depth swings about the initial 13 m, it does not drain away
    assert abs(float(np.mean(d[t > 2.0])) - 13.0) < 1.0, float(np.mean(d[t > 2.0]))

"""Validation of the SPH core against physics that can disagree: a hydrostatic tank (rho g H) and
the dam break against Martin & Moyce (1952). Default suite at coarse dx; finer runs are `slow`."""
from __future__ import annotations

import csv
import math

import numpy as np

from sph.state import fields_from
import pytest

from compare.dam_break import deviations
from compare.dam_break import sph_series
from scenes import load_scene
from sph.output import run_sph

G = 9.81


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def hydrostatic(tmp_path_factory):
    scene = load_scene("hydrostatic_tank", overrides=["numerics.dx=0.005", "numerics.end_time=2.0"])
    out = tmp_path_factory.mktemp("hydro") / "run"
    meta = run_sph(scene, out, quiet=True)
    return scene, out, meta


def test_hydrostatic_bottom_pressure(hydrostatic):
    """The kernel-interpolated pressure 5 mm above the bed, averaged over the last second, is within
    3 % of rho g (H - 5 mm): the column carries its weight through the pressure, not the walls."""
    scene, out, meta = hydrostatic
    rows = [r for r in _rows(out / "probes.csv") if r["probe"] == "bottom" and float(r["t"]) >= 1.0]
    p = np.mean([float(r["p"]) for r in rows])
    expect = scene.fluid.rho0 * G * (0.2 - 0.005)
    assert abs(p / expect - 1) < 0.03, (p, expect)


def test_hydrostatic_settles_and_keeps_mass(hydrostatic):
    """After settling the largest speed is below 1 % of sqrt(g H); mass is exact (no particle is
    created or lost); no guard tripped (no particle crossed a wall, density within 10 %)."""
    scene, out, meta = hydrostatic
    assert meta["status"] == "ok" and meta["t_end"] == pytest.approx(2.0)
    assert meta["mass_final"] == meta["mass_initial"]
    import meshio
    last = meshio.read(out / meta["outputs"]["fields"][-1])
    fluid = last.point_data["kind"] == 0
    speed = np.linalg.norm(last.point_data["velocity"][fluid], axis=1)
    assert speed.max() < 0.01 * math.sqrt(G * 0.2), speed.max()


def _dam_break(tmp_path_factory, preset, overrides):
    scene = load_scene("dam_break", preset=preset, overrides=["numerics.end_time=0.4", *overrides])
    out = tmp_path_factory.mktemp(f"dam_{preset}") / "run"
    meta = run_sph(scene, out, quiet=True)
    s = sph_series(out)
    return meta, deviations(s["t"], s["front"], s["height"], scene.reference.length, G)


@pytest.fixture(scope="module")
def dam_modern(tmp_path_factory):
    return _dam_break(tmp_path_factory, "modern", ["numerics.dx=0.004"])


@pytest.fixture(scope="module")
def dam_paper(tmp_path_factory):
    return _dam_break(tmp_path_factory, "paper", [])


def test_modern_dam_break_against_martin_moyce(dam_modern):
    """The validation criteria for the default preset, at coarse dx = 4 mm: the surge front
    within 15 % of Martin & Moyce for T in [1, 3] (simulations run 5-15 % ahead of the records,
    whose time origin is not an instantaneous release: docs/compare.md; interFoam here is +16 % at
    T = 1) and the residual column height within 5 % for tau <= 3. Measured: front 14.7 % at worst
    (+12.3/+9.0/+7.2 % at T = 1/2/3; 3.7 % with the records' 0.175 T delay), height 4.2 % at worst.
    Closer than 10 % on the raw front only from T ~ 2 on."""
    meta, dev = dam_modern
    assert meta["status"] == "ok"
    assert dev["front_max_abs_deviation_T_1_3"] < 0.15, dev["front_deviation"]
    assert dev["height_max_abs_deviation_tau_le_3"] < 0.05, dev["height_deviation"]


@pytest.fixture(scope="module")
def dam_modern_fine(tmp_path_factory):
    return _dam_break(tmp_path_factory, "modern", [])   # the preset's own dx = 2 mm


@pytest.mark.slow
def test_modern_dam_break_at_its_default_dx(dam_modern_fine):
    """The default preset at its own dx = 2 mm (0.4 s, about 90 s on 2 cores): the column height
    within the criterion's 5 % (measured 4.8 % at worst), and the front within 20 %, a regression
    bound on the measured 18.6 % (the 15 % criterion is the strict xfail below)."""
    meta, dev = dam_modern_fine
    assert meta["status"] == "ok"
    assert dev["height_max_abs_deviation_tau_le_3"] < 0.05, dev["height_deviation"]
    assert dev["front_max_abs_deviation_T_1_3"] < 0.20, dev["front_deviation"]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the 15 % criterion on the raw front, not met at the default dx = 2 mm: 18.6 % at "
                   "T = 1.19 (14.7 % at 4 mm). The lead grows with refinement and interFoam at 2.5 mm shows it "
                   "too (+16.8 % at T = 1): the records' time origin is not an instantaneous release; with "
                   "the 0.175 T delay of public validations the front is within 7.1 % (docs/compare.md)")
def test_modern_front_within_15_percent_at_its_default_dx(dam_modern_fine):
    meta, dev = dam_modern_fine
    assert dev["front_max_abs_deviation_T_1_3"] < 0.15, dev["front_deviation"]


def test_paper_dam_break_front(dam_paper):
    """The paper's Table 1 set-up: its front lags the experiment by 6-12 % for T in [1, 3]
    (alpha = 1.2 at c0 = 24 m/s is an artificial viscosity of about 0.017 m^2/s, Re ~ 13)."""
    meta, dev = dam_paper
    assert meta["status"] == "ok"
    assert dev["front_max_abs_deviation_T_1_3"] < 0.15, dev["front_deviation"]


@pytest.mark.xfail(strict=True, reason="the validation criteria, not met by the paper preset: its residual "
                   "column drains too slowly (+51 % at tau = 2.7 over 1 s). Two causes, measured (docs/sph.md): "
                   "alpha = 1.2 (an artificial viscosity of ~0.017 m^2/s, Re ~ 13) holds the whole column up, "
                   "and a wedge of fluid a few particles thick clings to the massless wall under summation "
                   "density with the clamped EOS. Neither a smooth wall (particles 1.3 mm apart: +48 %) nor "
                   "alpha = 0.01 (+44 %), nor both (+44 %), nor an unclamped EOS (+33 %, front -26 %), nor c0 = 12 "
                   "or 17 m/s (+52 / +54 %) meets it; Shepard-normalised summation lets a particle through the bed. "
                   "Strict, so meeting the criteria turns this red")
@pytest.mark.parametrize("which", ["dam_paper"])
def test_dam_break_against_martin_moyce(which, request):
    """Surge front within 15 % of Martin & Moyce for T in [1, 3] (simulations run ahead of the
    records, whose time origin is not an instantaneous release: 5-15 % is typical for WCSPH and
    VOF), and the residual column height within 5 % for tau <= 3."""
    meta, dev = request.getfixturevalue(which)
    assert meta["status"] == "ok"
    assert dev["front_max_abs_deviation_T_1_3"] < 0.15, dev["front_deviation"]
    assert dev["height_max_abs_deviation_tau_le_3"] < 0.05, dev["height_deviation"]


def _wall_grip(spacing, r0, D, load, n1=4.0, n2=2.0):
    """Largest tangential over normal force on a fluid particle resting on a straight line of
    massless repulsive wall particles (Eq. 6, the compiled pair function), pressed on it with the
    normal acceleration ``load`` [m/s^2]: at each offset along the line, the distance where the
    normal force equals the load, and the tangential force there."""
    from sph.effects.walls import liu_repulsion
    prm = np.zeros(32)
    off = 20
    prm[off:off + 4] = D, r0, n1, n2
    kind = np.array([0, 1], np.int32)
    z = np.zeros(2)
    wy = np.arange(-8, 9) * spacing

    def force(d, s):
        fx = fy = 0.0
        for y in wy:
            ax, ay, _ = liu_repulsion(0, 1, d, s - y, d * d + (s - y) ** 2, 0.0, 0.0,
                                      fields_from(z, z, z, z, z, z, z, kind), prm, off)
            fx, fy = fx + ax, fy + ay
        return fx, fy

    grip = 0.0
    for s in np.linspace(0.0, spacing, 27):
        lo, hi = 0.05 * r0, r0  # the normal force falls monotonically with the distance here
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if force(mid, s)[0] > load else (lo, mid)
        grip = max(grip, abs(force(lo, s)[1]) / load)
    return grip


def test_paper_wall_is_corrugated():
    """A property of Table 1's wall, in isolation. With its wall spacing (2.6 mm) wider than the
    cut-off r0 = dx/2 = 1.9 mm, the central forces of Eq. 6 from single wall particles do not
    overlap into a smooth wall: a particle pressed on it (500 m/s^2: about the 1-2 kPa hydrostatic
    pressure on one particle of the column) sits in a groove between two wall particles and needs a
    tangential force up to ~0.9 times the load to move along it: a static-friction wall. Four times
    denser particles (D / 4, the same force per length of wall) make it nearly smooth (< 0.1).
    Thresholds: half-way between the two. (This is not what keeps the paper preset's column high:
    with a smooth wall the column is as high; docs/sph.md.)"""
    assert _wall_grip(0.0026, 0.0019, 14.3, 500.0) > 0.5
    assert _wall_grip(0.00065, 0.0019, 14.3 / 4, 500.0) < 0.15

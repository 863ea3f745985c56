"""Initial particles: lattice fluid, wall layers, masses, hydrostatic density."""
from __future__ import annotations

import numpy as np
import pytest

from scenes import load_scene
from sph.particles import make_particles


def _particles(preset, *overrides):
    scene = load_scene("dam_break", preset=preset, overrides=list(overrides))
    return scene, make_particles(scene)


def test_dynamic_boundary_layers_and_fluid_clearance():
    scene, p = _particles("modern")
    dx = scene.numerics.dx
    fl, wl = p.kind == 0, p.kind == 1
    assert p.n_fluid == 73 * 146                       # 0.146 x 0.292 at 2 mm
    # three layers under the bed at -dx/2, -3dx/2, -5dx/2, all with mass
    under = wl & (p.x > 0.01) & (p.x < 0.5)
    assert np.allclose(np.unique(np.round(p.y[under], 9)), [-2.5 * dx, -1.5 * dx, -0.5 * dx])
    assert (p.m[wl] == pytest.approx(scene.fluid.rho0 * dx * dx))
    # hydrostatic start for continuity density: deeper is denser
    bottom = fl & (p.y < dx)
    top = fl & (p.y > 0.29)
    assert p.rho[bottom].mean() > p.rho[top].mean() > scene.fluid.rho0 * 0.999999


def test_repulsive_wall_line_is_massless_and_support_layers_are_not():
    scene, p = _particles("paper")
    s = scene.effects.repulsive_wall.spacing
    wl = p.kind == 1
    assert (p.m[wl] == 0).all()
    assert np.abs(p.y[wl & (p.x > 0.01) & (p.x < 0.5)]).max() < 1e-12   # one line on the bed
    scene, p = _particles("paper", "effects.repulsive_wall.layers=3")
    wl = p.kind == 1
    bed = wl & (p.x > 0.01) & (p.x < 0.5)
    ys = np.unique(np.round(p.y[bed], 9))
    assert np.allclose(ys, [-1.5 * s, -0.5 * s, 0.0])
    assert (p.m[bed & (np.abs(p.y) < 1e-9)] == 0).all()
    assert (p.m[bed & (p.y < -1e-9)] == pytest.approx(scene.fluid.rho0 * s * s))


@pytest.mark.parametrize("dx", [0.005, 0.0059, 0.0066])
def test_water_between_walls_fills_them_at_any_dx(dx):
    """Between the tank's two side walls the lattice fits: its first and last columns half a
    spacing off both walls, whether or not dx divides the width, at a spacing within dx / (2 n)
    of dx; the rows keep dx from the bed (the top is free), and each particle's mass is rho0
    times its cell. A lattice of spacing dx from the left wall left 1.3 dx at the right wall at
    5.9 mm, and the water at rest fell into it (0.27 m/s against 0.011 m/s at 5 mm)."""
    scene = load_scene("hydrostatic_tank", overrides=[f"numerics.dx={dx}"])
    p = make_particles(scene)
    fl = p.kind == 0
    x, y = p.x[fl], p.y[fl]
    cols, rows = np.unique(np.round(x, 9)), np.unique(np.round(y, 9))
    sx = np.diff(cols).mean()
    assert np.allclose(np.diff(cols), sx) and np.allclose(np.diff(rows), dx)
    assert abs(sx - dx) <= dx / (2 * len(cols)) + 1e-12
    assert cols[0] == pytest.approx(sx / 2) and 0.4 - cols[-1] == pytest.approx(sx / 2)
    assert rows[0] == pytest.approx(dx / 2) and 0 < 0.2 - rows[-1] - dx / 2 < dx
    assert p.m[fl] == pytest.approx(scene.fluid.rho0 * sx * dx, rel=1e-6)
    assert len(x) == len(cols) * len(rows)
    # the fluid keeps about dx from the wall particles, as at a dividing dx
    from scipy.spatial import cKDTree
    d, _ = cKDTree(np.column_stack([p.x[~fl], p.y[~fl]])).query(np.column_stack([x, y]))
    assert d.min() >= 0.95 * dx


def test_a_column_against_one_wall_keeps_dx_from_it():
    """A dam-break column (walls left and below, free right and top) keeps the lattice of
    spacing dx from its walls at a dx that does not divide it, the partial row left out at the
    free sides; against the right wall instead, the lattice starts from that wall."""
    dx = 0.0043
    scene = load_scene("dam_break", overrides=[f"numerics.dx={dx}"])
    p = make_particles(scene)
    fl = p.kind == 0
    cols, rows = np.unique(np.round(p.x[fl], 9)), np.unique(np.round(p.y[fl], 9))
    assert np.allclose(np.diff(cols), dx) and np.allclose(np.diff(rows), dx)
    assert cols[0] == pytest.approx(dx / 2) and rows[0] == pytest.approx(dx / 2)
    assert len(cols) == int(0.146 / dx) and len(rows) == int(0.292 / dx)
    right = load_scene("dam_break", overrides=[f"numerics.dx={dx}",
                                               "geometry.water.0.polygon=[[0.438,0.0],[0.584,0.0],[0.584,0.292],[0.438,0.292]]"])
    p = make_particles(right)
    fl = p.kind == 0
    cols = np.unique(np.round(p.x[fl], 9))
    assert np.allclose(np.diff(cols), dx) and 0.584 - cols[-1] == pytest.approx(dx / 2)


def test_dedupe_keeps_a_point_unless_an_earlier_kept_point_is_closer():
    """scenes.geometry.dedupe against its definition written as the plain double loop: in index
    order, a point goes if a kept earlier point is closer than the distance. Random clouds of
    1-400 points, and a square lattice whose spacing is the distance (points exactly that far
    apart all stay)."""
    import numpy as np

    from scenes import geometry as geo

    def reference(p, md):
        kept = []
        for i in range(len(p)):
            if all(((p[i] - p[j]) ** 2).sum() >= md * md for j in kept):
                kept.append(i)
        return np.array(kept, dtype=np.int64)
    rng = np.random.default_rng(5)
    for _ in range(25):
        p = rng.uniform(0.0, 1.0, (int(rng.integers(1, 400)), 2))
        md = float(rng.uniform(0.01, 0.2))
        assert np.array_equal(geo.dedupe(p, md), reference(p, md))
    lattice = np.stack(np.meshgrid(np.arange(12) * 0.25, np.arange(12) * 0.25), -1).reshape(-1, 2)
    assert len(geo.dedupe(lattice, 0.25)) == len(lattice)
    assert len(geo.dedupe(np.zeros((0, 2)), 0.1)) == 0

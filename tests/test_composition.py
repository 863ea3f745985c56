"""Only the effects a scene names are compiled and evaluated; the run metadata lists them."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap

PROBE = textwrap.dedent("""
    import json, sys
    from scenes import load_scene
    from sph.solver import Simulation
    scene = load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02", "numerics.end_time=0.01"] + sys.argv[1:])
    sim = Simulation(scene)
    sim.run()
    effect_functions = ("pressure_gradient", "continuity", "monaghan", "morris", "fourtakas",
                        "molteni_colagrossi", "liu_repulsion", "gravity_force")

    # numba's own record of what it compiled: the typed variables of the loops the run used. An
    # effect body inlined at IR level brings its variables along, named <caller>_<callee>_v<n>...
    names = set()
    for loop in (sim.compiled.force_loop, sim.compiled.sink_loop, sim.compiled.summation_loop):
        for cres in (loop.overloads.values() if loop is not None else ()):
            names.update(cres.type_annotation.typemap)
    def inlined(name):
        return any(f"_{name}_v" in v for v in names)
    print(json.dumps({"steps": sim.stats.steps, "effects": sim.effect_names(),
                      "compiled": sorted(k for k in effect_functions if inlined(k))}))
""")


def probe(*overrides):
    # a fresh loop cache: numba's typed IR exists only for loops it compiles in this process
    with tempfile.TemporaryDirectory() as cache:
        r = subprocess.run([sys.executable, "-c", PROBE, *overrides], capture_output=True, text=True,
                           timeout=300, env=os.environ | {"SPHVOF_CACHE_DIR": cache})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_disabled_effects_are_never_compiled_nor_evaluated():
    """The effect bodies are inlined into the composed loops at numba IR level, so the typed IR of
    the loops a run used (numba's record, not the composer's) holds the source lines of exactly the
    effects that were compiled; an absent one was never evaluated."""
    base = probe()
    assert base["steps"] > 0
    assert set(base["compiled"]) == {"pressure_gradient", "continuity", "monaghan", "fourtakas", "gravity_force"}
    no_visc = probe("effects.monaghan_viscosity=off")
    assert "monaghan" not in no_visc["compiled"] and "monaghan_viscosity" not in no_visc["effects"]
    swapped = probe("effects.fourtakas_diffusion=off", "effects.molteni_colagrossi_diffusion=on",
                    "effects.monaghan_viscosity=off", "effects.laminar_viscosity=on")
    assert {"molteni_colagrossi", "morris"} <= set(swapped["compiled"])
    assert not {"fourtakas", "monaghan", "liu_repulsion"} & set(swapped["compiled"])


def test_effect_variants_are_different_loops():
    """Two scenes whose effects share names but not functions (Monaghan with and without walls)
    must not share a compiled loop (the memo key is the structure, not the names)."""
    from scenes import load_scene
    from sph.solver import Simulation
    a = Simulation(load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02"]))
    b = Simulation(load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02",
                                                             "effects.monaghan_viscosity.with_walls=false"]))
    assert a.compiled is not b.compiled
    assert a.compiled.key != b.compiled.key
    assert a.effect_names() == b.effect_names()


START = textwrap.dedent("""
    import json
    from scenes import load_scene
    from sph.solver import Simulation
    sim = Simulation(load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02"]))
    sim.warm_up()
    c = sim.compiled
    print(json.dumps({"module": c.module.__name__,
                      "hits": sum(sum(f.stats.cache_hits.values()) for f in (c.advance, c.evaluate)),
                      "misses": sum(sum(f.stats.cache_misses.values()) for f in (c.advance, c.evaluate))}))
""")


def test_a_second_process_loads_the_composed_loops_from_disk(tmp_path):
    """The composed loops are a generated module compiled with numba's disk cache: the first
    process compiles them (cache misses), a second one with the same structure loads them (hits,
    no compilation). The module's name does not depend on the process (string hashing is
    randomised per process: the generated source must not be)."""
    def start(seed):
        r = subprocess.run([sys.executable, "-c", START], capture_output=True, text=True, timeout=600,
                           env=os.environ | {"SPHVOF_CACHE_DIR": str(tmp_path), "PYTHONHASHSEED": seed})
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout.strip().splitlines()[-1])
    cold, warm = start("1"), start("2")
    assert cold["module"] == warm["module"]
    assert cold["misses"] == 2 and cold["hits"] == 0
    assert warm["hits"] == 2 and warm["misses"] == 0


def test_generated_module_names_each_effect_function_and_its_slots():
    """The composed source is plain Python that imports each enabled effect's function and calls
    it with its slot offset; a disabled effect is not in it, and a change of any source of the
    sph package gives another module (numba checks only the cached function's own file)."""
    from scenes import load_scene
    from sph import compose
    from sph.effects import build_effects
    scene = load_scene("hydrostatic_tank", overrides=["numerics.dx=0.02", "effects.monaghan_viscosity=off"])
    effects = build_effects(scene)
    source, offsets, n = compose.generate("wendland_c2", effects, "verlet")
    assert "from sph.effects.pressure import pressure_gradient" in source
    assert "monaghan" not in source
    assert offsets[effects[0].name] == 20 and n == 20 + sum(len(e.slots) for e in effects)
    for e in effects:
        assert f"{e.name} @ prm[{offsets[e.name]}:" in source
    compile(source, "generated", "exec")
    digest = compose.source_digest()
    compose._SOURCE_DIGEST = None
    try:
        assert compose.source_digest() == digest
    finally:
        compose._SOURCE_DIGEST = digest


def _sources(exclude: tuple[str, ...]) -> dict[str, str]:
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    out = {}
    for pkg in ("sph", "scenes", "compare", "foam_cases", "sphvof", "bench"):
        for f in (root / pkg).rglob("*.py"):
            rel = f.relative_to(root).as_posix()
            if not rel.startswith(exclude):
                out[rel] = f.read_text()
    return out


def test_no_effect_is_named_outside_its_own_modules():
    """The solver, the particle set-up, the numerics, the validator, the VOF case writer, compare,
    the CLI and the studies ask the effects' declarations; an effect's name appears only in its
    own module (sph/effects/, and foam_cases/effects/ for its VOF realisation). Names that are
    also plain words (gravity, outlet) are looked for as `effects.NAME` only."""
    import re

    from sph.effects import declarations
    sources = _sources(exclude=("sph/effects/", "foam_cases/effects/"))
    for d in declarations():
        pattern = rf"effects\.{d.name}\b" if "_" not in d.name else rf"\b{d.name}\b"
        where = [rel for rel, text in sources.items() if re.search(pattern, text)]
        assert where == [], f"effect {d.name!r} named in {where}"


def test_no_built_in_scene_is_named_in_code():
    """A scene's post-processing comes with its kind (compare/<kind>.py), its defaults with its
    file: no code names a built-in scene but the kind modules and the data set loader."""
    from compare.postprocess import kinds
    from scenes import builtin_names
    sources = _sources(exclude=tuple(f"compare/{k}.py" for k in kinds()) + ("compare/experiments.py",))
    for name in builtin_names():
        where = [rel for rel, text in sources.items() if name in text]
        assert where == [], f"built-in scene {name!r} named in {where}"


# ----------------------------------------------------------------------------------------------
# the force loop: each pair once, both sides, against the full-stencil sums
# ----------------------------------------------------------------------------------------------
def _full_stencil_sums(sim):
    """Each particle's sums over its whole stencil with the composed module's own pair
    functions (the gather form: every pair visited from both ends), plus the particle terms."""
    import numpy as np
    from numba import njit

    from sph.effects.base import F_NORM, FLUID, INV_H, SUPPORT2, W_NORM, WALL
    from sph.neighbours import stencil
    mod = sim.compiled.module
    fluid_pair, wall_pair, fluid_particle = mod.fluid_pair, mod.wall_pair, mod.fluid_particle
    kernel_w, kernel_fq = mod.kernel_w, mod.kernel_fq

    @njit
    def sums(s, cell, cell_start, grid, prm, out):
        for i in range(s.x.size):
            if s.kind[i] != FLUID and s.kind[i] != WALL:
                continue
            ci = cell[i]
            cyi = ci // grid.row_len
            cy_lo, cy_hi, cx_lo, cx_hi = stencil(ci - cyi * grid.row_len, cyi, grid)
            for cy in range(cy_lo, cy_hi):
                row = cy * grid.row_len
                for j in range(cell_start[row + cx_lo], cell_start[row + cx_hi + 1]):
                    x_ij = s.x[i] - s.x[j]
                    y_ij = s.y[i] - s.y[j]
                    r2 = x_ij * x_ij + y_ij * y_ij
                    if r2 >= prm[SUPPORT2] or j == i:
                        continue
                    q = np.sqrt(r2) * prm[INV_H]
                    w_ij = prm[W_NORM] * kernel_w(q)
                    f_ij = prm[F_NORM] * kernel_fq(q)
                    if s.kind[i] == FLUID:
                        a, b, d = fluid_pair(i, j, x_ij, y_ij, r2, w_ij, f_ij, s, prm)
                        out[i, 0] += a
                        out[i, 1] += b
                        out[i, 2] += d
                    else:
                        out[i, 2] += wall_pair(i, j, x_ij, y_ij, r2, w_ij, f_ij, s, prm)[2]
            if s.kind[i] == FLUID:
                a, b, d = fluid_particle(i, s, prm)
                out[i, 0] += a
                out[i, 1] += b
                out[i, 2] += d

    from sph.state import fields
    out = np.zeros((sim.x.size, 3))
    sums(fields(sim.state, sim.work), sim.state.cell, sim.work.cell_start, sim.grid, sim.prm, out)
    return out


def test_force_loop_matches_the_full_stencil_sums_for_any_chunk_count():
    """The force loop evaluates each pair once and gives both particles their terms (each from
    its own side), split into per-thread chunks with their own accumulators. Against the plain
    full-stencil sums of the same pair functions, in a dam break mid-collapse (fluid-fluid,
    fluid-wall and wall-wall pairs, viscosity active) and in the sluice gate's constant-head variant (buffer
    particles of the inflow, an outlet): equal to round-off (1e-10 of the largest term; the summation
    order differs), with one chunk, two, and a count that does not divide the particles; with the
    separate gather and EOS passes and with them inside the force pass."""
    import itertools

    import numpy as np

    from scenes import load_scene
    from sph.solver import Simulation
    from sph.state import force_accumulators
    from sph.effects.base import BUFFER, FLUID, WALL
    cases = (("dam_break", None, ["numerics.dx=0.008"], 300),
             ("sluice_gate", "constant_head", ["numerics.dx=0.5", "numerics.end_time=0.5"], 50))
    for (name, preset, over, steps), fuse in itertools.product(cases, (False, True)):
        sim = Simulation(load_scene(name, preset=preset, overrides=over), fuse_gather=fuse)
        assert sim.compiled.fused_gather == fuse
        sim.warm_up()
        sim._advance(1e9, max_steps=steps)
        kinds = set(np.unique(sim.kind).tolist())
        assert {FLUID, WALL} <= kinds and (name == "dam_break" or BUFFER in kinds), kinds
        for chunks in (1, 2, 7):
            sim.work = sim.work._replace(acc=force_accumulators(sim.x.size, chunks))
            sim.evaluate()
            got = np.stack([sim.ax, sim.ay, sim.drho], axis=1)
            want = _full_stencil_sums(sim)
            scale = np.abs(want).max(axis=0)
            err = np.abs(got - want).max(axis=0) / scale
            assert (err < 1e-10).all(), (name, chunks, err, kinds)
        assert np.abs(sim.ax).max() > 0 and np.abs(sim.drho).max() > 0


def test_the_fused_gather_fills_every_slot_for_any_chunk_count():
    """A step fuses the neighbour sort's gather and the equation of state into the force pass
    (sph.compose's ``gather_force_loop``: each chunk fills its slots just ahead of its traversal,
    the slots an earlier chunk reaches first). From a shuffled state, with the spare state
    poisoned (NaN, -1) so that a slot left unfilled shows: every array of the sorted state is
    the old one permuted by the sort's order, exactly (the cell ids ascending), and p, p / rho^2 and m / rho are the
    separate EOS stage's values (1e-12: the fused pass computes them under fast-math), with one
    chunk, two and seven; in a dam break and in the sluice gate's constant-head variant (buffer
    and removed particles)."""
    import numpy as np

    from scenes import load_scene
    from sph.effects.base import GONE
    from sph.solver import Simulation
    from sph.state import STATE_FIELDS, force_accumulators
    rng = np.random.default_rng(5)
    for name, preset, over, steps in (
            ("dam_break", None, ["numerics.dx=0.008"], 300),
            ("sluice_gate", "constant_head", ["numerics.dx=0.5", "numerics.end_time=0.5"], 50)):
        sim = Simulation(load_scene(name, preset=preset, overrides=over), fuse_gather=True)
        assert sim.compiled.fused_gather and hasattr(sim.compiled.module, "gather_force_loop")
        sim.warm_up()
        sim._advance(1e9, max_steps=steps)
        if name == "sluice_gate":
            sim.state.kind[rng.choice(np.flatnonzero(sim.state.kind == 0), 5, replace=False)] = GONE
        for chunks in (1, 2, 7):
            sim.work = sim.work._replace(acc=force_accumulators(sim.x.size, chunks))
            shuffle = rng.permutation(sim.x.size)
            for field in STATE_FIELDS:
                a = getattr(sim.state, field)
                a[:] = a[shuffle]
            old = {field: getattr(sim.state, field).copy() for field in STATE_FIELDS}
            for field in STATE_FIELDS:
                spare = getattr(sim.back, field)
                spare.fill(np.nan if spare.dtype.kind == "f" else -1)
            sim.work.p.fill(np.nan)
            sim.evaluate()
            order = sim.work.order
            # the cell ids are the sort's own (the removed particles' the sink cell), in order
            assert (np.diff(sim.state.cell) >= 0).all()
            for field in STATE_FIELDS:
                if field != "cell":
                    assert np.array_equal(getattr(sim.state, field), old[field][order]), (name, chunks, field)
            p, p_rho2, vol = (np.full(sim.x.size, np.nan) for _ in range(3))
            sim.compiled.eos_loop(sim.rho, sim.m, p, p_rho2, vol, sim.prm)
            for got, want in ((sim.work.p, p), (sim.work.p_rho2, p_rho2), (sim.work.vol, vol)):
                assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max()), (name, chunks)



def test_the_gather_is_fused_where_a_step_outgrows_the_largest_cache():
    """The structure is chosen at set-up by the step's bytes against the largest cache
    (sph.compose.fuse_gather_for): a step's per-particle arrays, two states and the
    evaluation's, are 228 B per particle with the modern preset (no shifting), so the dam break
    at dx = 8 mm (under 1 MB) is built with separate passes, and a 32 MB cache
    takes the fused pass from about 147 k particles."""
    from scenes import load_scene
    from sph import compose as C
    from sph.solver import Simulation
    assert C.last_level_cache_bytes() >= 1 << 20
    assert not C.fuse_gather_for(32 << 20, cache_bytes=32 << 20)
    assert C.fuse_gather_for((32 << 20) + 1, cache_bytes=32 << 20)
    sim = Simulation(load_scene("dam_break", preset="modern", overrides=["numerics.dx=0.008"]))
    assert sim.step_bytes() == 228 * sim.x.size
    assert not sim.compiled.fused_gather
    assert C.fuse_gather_for(228 * 147_200, cache_bytes=32 << 20) and not C.fuse_gather_for(
        228 * 147_100, cache_bytes=32 << 20)


def _guard_reference(sim):
    """The guards written out in numpy on the state and rates the evaluation left: (max |v|^2,
    max |a|^2, max density deviation) over the finite fluid particles, and the highest criterion
    any fluid particle trips with the first slot that trips it."""
    import numpy as np

    from sph import guards as G
    from sph.effects import base as P
    fluid = sim.kind == P.FLUID
    v2 = sim.vx ** 2 + sim.vy ** 2
    a2 = sim.ax ** 2 + sim.ay ** 2
    dev = sim.rho / sim.prm[P.RHO0] - 1.0
    dev = np.where(dev < 0.0, -dev * sim.prm[P.EXPANSION_GUARD], dev)
    finite = np.isfinite(v2) & np.isfinite(a2) & np.isfinite(dev) & np.isfinite(sim.x) & np.isfinite(sim.y)
    solid, (ox, oy, inv_cell) = sim.bounds.solid, sim.bounds.solid_f
    with np.errstate(invalid="ignore"):
        ix = np.trunc(np.nan_to_num((sim.x - ox) * inv_cell, nan=-1.0)).astype(np.int64)
        iy = np.trunc(np.nan_to_num((sim.y - oy) * inv_cell, nan=-1.0)).astype(np.int64)
    inside = (ix >= 0) & (ix < solid.shape[0]) & (iy >= 0) & (iy < solid.shape[1])
    in_wall = np.zeros_like(inside)
    in_wall[inside] = solid[ix[inside], iy[inside]] != 0
    x0, y0, x1, y1 = sim.bounds.box
    outside = (sim.x < x0) | (sim.x > x1) | (sim.y < y0) | (sim.y > y1)
    code = np.select([~finite, in_wall, outside, dev > sim.prm[P.MAX_DEV]],
                     [G.NONFINITE, G.IN_WALL, G.LEFT_DOMAIN, G.DENSITY], G.OK)
    code = np.where(fluid, code, G.OK)
    ok = fluid & finite
    worst = int(code.max())
    who = int(np.argmax(code == worst)) if worst != G.OK else -1
    return v2[ok].max(), a2[ok].max(), dev[ok].max(), worst, who


def test_guards_match_a_numpy_check():
    """The guard pass (sph.guards.guard, in chunks on every thread) against the same criteria in
    numpy, on a dam break mid-collapse: the same maxima (1e-12), the same criterion and the same
    particle, the first slot that trips the highest one; with particles put past each criterion
    in turn (density, outside the domain, in a wall, NaN), each added criterion outranks the ones
    before it."""
    import numpy as np

    from scenes import load_scene
    from sph import guards as G
    from sph.effects.base import FLUID, MAX_DEV, RHO0
    from sph.solver import Simulation
    sim = Simulation(load_scene("dam_break", overrides=["numerics.dx=0.008"]))
    sim.warm_up()
    sim._advance(1e9, max_steps=200)
    rng = np.random.default_rng(3)
    chosen = rng.choice(sim.pid[sim.kind == FLUID], size=8, replace=False)
    x_wall = float(sim.bounds.box[0]) + 1e-3       # inside the left wall's solid, in the guard box
    seen = []

    def put(k, what):
        slot = {int(q): i for i, q in enumerate(sim.pid)}
        for q in chosen[2 * k:2 * k + 2]:
            i = slot[int(q)]
            if what == "density":
                sim.rho[i] = sim.prm[RHO0] * (1.0 + 2.0 * sim.prm[MAX_DEV])
            elif what == "outside":
                sim.y[i] = sim.bounds.box[3] + 0.5
            elif what == "wall":
                sim.x[i] = x_wall
            else:
                sim.vx[i] = np.nan
    for k, what in enumerate((None, "density", "outside", "wall", "nan")):
        if what is not None:
            put(k - 1, what)
        sim.evaluate()
        G.guard(sim.state, sim.work, sim.prm, sim.bounds, sim.res)
        v2, a2, dev, code, who = _guard_reference(sim)
        res = sim.res
        got_code = int(res[:, 3].max())
        got_who = int(res[np.argmax(res[:, 3] == got_code), 4])
        assert (got_code, got_who) == (code, who), what
        np.testing.assert_allclose(res[:, :3].max(axis=0), [v2, a2, dev], rtol=1e-12)
        seen.append(code)
    assert seen == [G.OK, G.DENSITY, G.LEFT_DOMAIN, G.IN_WALL, G.NONFINITE]


def test_the_loop_cache_drops_modules_unused_for_two_weeks(tmp_path):
    """A module no process loaded for UNUSED_DAYS goes, with numba's files for it; a recent one
    and its files stay, and so does anything that is not a generated module."""
    import time

    from sph import compose
    (tmp_path / "__pycache__").mkdir()
    for stem, age_days in (("sphvof_loops_old", 20), ("sphvof_loops_new", 1)):
        py = tmp_path / f"{stem}.py"
        py.write_text("")
        for suffix in (".advance-1.py311.nbi", ".advance-1.py311.1.nbc"):
            (tmp_path / "__pycache__" / f"{stem}{suffix}").write_text("")
        t = time.time() - age_days * 86400
        os.utime(py, (t, t))
    (tmp_path / "notes.txt").write_text("")
    assert compose.prune_cache(tmp_path) == ["sphvof_loops_old"]
    left = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    assert left == ["notes.txt", "sphvof_loops_new.advance-1.py311.1.nbc",
                    "sphvof_loops_new.advance-1.py311.nbi", "sphvof_loops_new.py"], left
    assert compose.prune_cache(tmp_path) == []      # once per process and folder


def test_the_state_gather_moves_every_array():
    """The neighbour sort's gather (one parallel pass over the state's arrays but the cell ids,
    which the counting sort writes) against numpy's fancy indexing, for a random permutation,
    with the threads numba has."""
    import numpy as np

    from sph.neighbours import empty_state, gather
    n = 30011
    rng = np.random.default_rng(0)
    a, b = empty_state(n), empty_state(n)
    for arr in a:
        arr[:] = rng.integers(0, 1000, n) if arr.dtype.kind == "i" else rng.normal(size=n)
    for arr in b:
        arr[:] = 0
    order = rng.permutation(n).astype(np.int32)
    gather(order, a, b)
    for name, aa, bb in zip(a._fields, a, b):
        if name == "cell":
            assert not bb.any(), "the gather leaves the cell ids to the counting sort"
            continue
        assert np.array_equal(bb, aa[order]), name


def test_the_counting_sort_is_numpys_stable_argsort():
    """The neighbour sort's counting sort against numpy's stable argsort: the permutation, the
    cell ids it writes in slot order, and each cell's slots, for random cells with empty ones
    between (and the sink cell past the grid)."""
    import numpy as np

    from sph.neighbours import counting_sort
    n, n_cells = 20011, 50000
    rng = np.random.default_rng(1)
    cell = rng.integers(0, n_cells + 1, n).astype(np.int32)
    cell_start = np.full(n_cells + 2, -1, np.int32)
    order = np.zeros(n, np.int32)
    sorted_cell = np.zeros(n, np.int32)
    counting_sort(cell, cell_start, order, sorted_cell)
    expected = np.argsort(cell, kind="stable")
    assert np.array_equal(order, expected)
    assert np.array_equal(sorted_cell, cell[expected])
    assert np.array_equal(cell_start[:-1], np.searchsorted(cell[expected], np.arange(n_cells + 1)))
    assert cell_start[-1] == n

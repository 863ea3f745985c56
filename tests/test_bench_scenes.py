"""The benchmark's weak-scaling scene (bench/flume.toml, lengthened by bench/bench_sph.py): it
loads as any user scene does, and lengthening it grows the work at a near-constant wall share,
which is what makes its exponent a measure of the code and not of the particle mix."""
import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _bench(name: str = "bench_sph"):
    """bench/<name>.py, loaded by path (bench/ on sys.path, where the benches import each other)."""
    import sys
    if str(ROOT / "bench") not in sys.path:
        sys.path.append(str(ROOT / "bench"))
    spec = importlib.util.spec_from_file_location(name, ROOT / "bench" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_weak_scaling_flume_keeps_its_wall_share():
    """At the shortest and longest of bench_sph.toml's lengths: 20 k and 320 k particles (within
    3 %, the counts the bench's defaults name), the fluid 16 times more (the column's length),
    and the wall particles' share within a factor of two (11 % and 6 %), where refining the
    dam break's tank at the same particle counts takes it from 32 % to 10 %."""
    from scenes import load_scene
    from sph.particles import make_particles
    from sph.effects.base import FLUID
    bench = _bench()
    lengths = bench.DEFAULTS["weak"]["lengths"]
    counts = []
    for length in (lengths[0], lengths[-1]):
        scene = load_scene(ROOT / bench.DEFAULTS["weak"]["scene"], preset="modern",
                           overrides=bench.flume_overrides(length))
        assert scene.geometry.domain.upper[0] == length
        pa = make_particles(scene)
        counts.append((pa.kind.size, int(np.count_nonzero(pa.kind == FLUID))))
    (n0, f0), (n1, f1) = counts
    assert abs(n0 / 20_000 - 1) < 0.03 and abs(n1 / 320_000 - 1) < 0.03, counts
    assert abs(f1 / f0 - lengths[-1] / lengths[0]) < 0.05 * lengths[-1] / lengths[0], counts
    share0, share1 = 1 - f0 / n0, 1 - f1 / n1
    assert share1 > share0 / 2, (share0, share1)


def test_the_bench_keeps_every_round_and_reports_the_best_and_the_median():
    """measure_many times ``repeats`` rounds of every run and reports the best round's time per
    step (the throughput) beside the rounds' median (how far the machine's speed moved): the
    best can be no slower than the median, and both are times of real steps (positive, finite).
    The weak rows' defaults are many short rounds (bench_sph.toml)."""
    from scenes import load_scene
    bench = _bench()
    scene = load_scene("dam_break", preset="modern", overrides=["numerics.dx=0.01"])
    (row,) = bench.measure_many([scene], steps=3, warm=2, repeats=4)
    assert row["rounds"] == 4
    assert 0.0 < row["seconds_per_step"] <= row["seconds_per_step_median"] < np.inf
    assert row["particle_steps_per_s"] == row["particles"] / row["seconds_per_step"]
    weak = bench.DEFAULTS["weak"]
    assert weak["rounds"] > bench.DEFAULTS["rounds"] and weak["steps"] < bench.DEFAULTS["steps"]


def test_the_pair_layouts_bench_compares_one_computation():
    """bench/pair_layouts.py times one force pass with the fields in separate arrays, packed in
    records and reached through a sort index: its ratios mean something only if the three
    compute the same rates (to round-off: 1e-12 of the largest, the same sums in the same order),
    and those rates are not zero (the column is jittered and moved, so pressure, viscosity and
    diffusion all act)."""
    layouts = _bench("pair_layouts")
    n, calls, rates = layouts.passes(0.1)
    assert set(calls) == {"separate", "packed", "indexed"} and n == 25 * 100
    assert (np.abs(rates["separate"]).max(axis=1) > 0).all()
    assert layouts.disagreement(rates) < 1e-12
    # --solver-state: the same two loops on the solver's state of a short weak flume
    n, calls, rates = layouts.solver_passes(0.2)
    assert set(calls) == {"separate", "packed"} and n > 1000
    assert (np.abs(rates["separate"]).max(axis=1) > 0).all()
    assert layouts.disagreement(rates) < 1e-12


def test_against_imports_the_other_tree_and_puts_this_one_back(tmp_path):
    """``bench_sph.py --against`` builds the other commit's runs in this process: inside
    ``packages_from(tree)`` the checkout's packages import from ``tree`` (here a stand-in ``sph``
    package with one module), and afterwards this checkout's modules are the ones imported
    before, the very objects, so the runs built from them are untouched."""
    import importlib
    import sys

    import sph.solver
    bench = _bench()
    assert {"sph", "scenes", "compare", "foam_cases", "sphvof"} <= set(bench.TREE_PACKAGES)
    (tmp_path / "sph").mkdir()
    (tmp_path / "sph" / "solver.py").write_text("TREE = 'other'\n")
    ours = sys.modules["sph.solver"]
    with bench.packages_from(tmp_path):
        other = importlib.import_module("sph.solver")
        assert other is not ours and other.TREE == "other"
        assert Path(other.__file__).parent == tmp_path / "sph"
    assert sys.modules["sph.solver"] is ours is importlib.import_module("sph.solver")
    assert str(tmp_path) not in sys.path


def test_huge_pages_bench_runs_the_same_steps():
    """``bench/huge_pages.py`` times a run whose arrays it has copied into huge pages: that run
    takes the same steps as the run it was copied from, to the last bit (only where the arrays
    live differs)."""
    from scenes import load_scene
    from sph.solver import Simulation
    huge = _bench("huge_pages")
    scene = load_scene("dam_break", overrides=["numerics.dx=0.01"])
    plain, moved = Simulation(scene), huge.rehome(Simulation(scene))

    def owner(a):
        while isinstance(a, np.ndarray) and a.base is not None:
            a = a.base
        return a.obj if isinstance(a, memoryview) else a
    assert all(isinstance(owner(a), huge.mmap.mmap) for a in (*moved.state, *moved.back))
    assert not isinstance(owner(plain.state.x), huge.mmap.mmap)
    for sim in (plain, moved):
        sim.warm_up()
        sim._advance(1e9, max_steps=50)
    for name in ("x", "y", "vx", "vy", "rho", "pid"):
        assert np.array_equal(getattr(plain, name), getattr(moved, name)), name
    assert np.abs(plain.vy).max() > 0


def test_balanced_rounds_repeat_the_same_steps_from_one_state():
    """bench_timing.time_balanced_rounds: a restored snapshot takes the very same steps again
    (to the last bit: the rounds time the same work), a smaller run repeats its block about
    (largest count / its count) times, and every round gives each run one time per step."""
    from scenes import load_scene
    timing = _bench("bench_timing")
    sims = [timing.warmed(bench_sim, steps=2) for bench_sim in (
        _simulation(load_scene("dam_break", preset="modern", overrides=["numerics.dx=0.01"])),
        _simulation(load_scene("dam_break", preset="modern", overrides=["numerics.dx=0.02"])))]
    small = sims[1]
    snap = timing.snapshot(small)
    small._advance(1e9, max_steps=3)
    first = {name: getattr(small, name).copy() for name in small.PER_PARTICLE} | {"t": small.t}
    timing.restore(small, snap)
    assert small.t == snap["t"]
    small._advance(1e9, max_steps=3)
    for name in small.PER_PARTICLE:
        assert np.array_equal(getattr(small, name), first[name]), name
    assert small.t == first["t"]
    repeats = timing.block_repeats(sims)
    assert repeats[0] == 1 and repeats[1] == round(sims[0].x.size / small.x.size) > 1
    times = timing.time_balanced_rounds(sims, steps=2, rounds=3)
    assert [len(t) for t in times] == [3, 3]
    assert all(0.0 < v < np.inf for t in times for v in t)


def test_round_exponents_cancel_each_rounds_speed():
    """A round's exponent comes from that round's times alone: a host twice as slow in one round
    and three times as fast in another leaves every round's exponent at the cost's own, and a
    change of speed within one round moves that round's exponent only."""
    timing = _bench("bench_timing")
    counts = [20_000, 80_000, 320_000]
    speeds = [1.0, 2.0, 1.0 / 3.0]
    times = [[s * 1e-9 * n**1.07 for s in speeds] for n in counts]
    assert np.allclose(timing.round_exponents(counts, times), 1.07, atol=1e-12)
    # the slow round at the largest size only, the fast one at the smallest: best-of mixes them
    times[0][2] /= 3.0
    e = timing.round_exponents(counts, times)
    assert np.allclose(e[:2], 1.07) and e[2] > 1.07


def _simulation(scene):
    from sph.solver import Simulation
    return Simulation(scene)

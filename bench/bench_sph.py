"""SPH throughput: particle-steps per second, force passes per second, the exponent of cost per
step against N, the cost of single effects (ratios in the same run), and the start-up time of a
process with a cold and a warm loop cache.

    .venv/bin/python bench/bench_sph.py [--scene NAME] [--threads 2] [--steps 400]
                                        [--sizes 0.004,0.0017,0.0008] [--preset modern]
                                        [--rounds 3] [--json out.json] [--start-only] [--against REV]
                                        [--stages] [--memory DX] [--weak [L1,L2,...]]

``--against REV`` measures the named commit's solver (imported from a temporary git worktree) and
this tree's in one process, their runs timed in interleaved rounds, and prints their ratios: every
speed claim is a same-run ratio (with ``--weak``, on the flume's lengths). ``--stages`` times each compiled stage
of a step (cell ids, counting sort, gather, equation of state, forces, update, guards; and the
gather, equation of state and forces fused into one pass, as a step runs them past the largest cache) on this
tree at each size (with ``--weak``, at each flume length), and the force loop's traversal floor:
the same loop with the pair physics replaced by one multiply-add (:func:`traversal_floor`); the ns
per particle of each stage at the largest size over the smallest's shows which stage's cost per
particle grows with N. ``--memory DX`` builds the scene at that dx and reports the particles, the
bytes per particle of the state and the process's peak memory.
``--weak`` measures weak scaling: a dam break in a 0.4 m deep flume (bench/flume.toml) at one dx,
lengthened from 0.71 to 12 m (20 k to 320 k particles), so the wall particles' share stays near
6-11 % where refining the dam break's tall tank takes it from 32 % to 10 %: how the code's cost
per step grows with N, apart from the change of mix. Every row set is timed interleaved
(:func:`measure_many`).

The defaults (scene, sizes, effect-cost dx) are in bench/bench_sph.toml. Compile time is excluded
from the throughput (each variant is warmed up first). The start-up rows time a fresh Python
process from its start to the first step of the time loop (imports, scene, particles, loops):
"cold" with an empty loop cache (everything compiles), "warm" with the cache the cold one left
(sph.compose). The machine is shared and noisy: compare ratios measured in one run, not
absolute numbers across runs.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numba
import numpy as np

# this checkout's packages, not an editable install of another one (`python bench/...` puts only
# bench/ on sys.path), and bench/ itself when this file is loaded by path (the tests)
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
if str(Path(__file__).resolve().parent) not in sys.path:
    sys.path.append(str(Path(__file__).resolve().parent))

import bench_timing  # noqa: E402
from scenes import load_scene  # noqa: E402
from sph.solver import Simulation  # noqa: E402


def warmed(scene, steps: int = 20) -> Simulation:
    """The scene's run, warmed (:func:`bench_timing.warmed`)."""
    return bench_timing.warmed(Simulation(scene), steps)


def measure_many(scenes, steps: int, warm: int = 20, repeats: int = 3) -> list[dict]:
    """Time per step of each scene's run in ``repeats`` rounds of the same ``steps`` steps after
    ``warm`` (:func:`bench_timing.time_balanced_rounds`: every round from the same state, a
    smaller run repeating its steps until its block lasts about as long as the largest run's):
    the best round (the throughput), the rounds' median (how far the machine's speed moved during
    the run) and every round's time, from which :func:`print_rows` takes each round's exponent.
    The runs are built first and timed in turn, one block of every run in each round, so a
    drift of the machine's speed reaches every size alike: measured one size after the other,
    a shared machine that slows by 10 % during the largest size moves the exponent by 0.04.
    The host's speed changes within minutes (at 320 k particles a 200-step round takes 7-10 s),
    so more, shorter rounds (``--rounds``) give each size more chances at the fast state."""
    sims = [warmed(scene, warm) for scene in scenes]
    rounds = bench_timing.time_balanced_rounds(sims, steps, repeats)
    rows = []
    for scene, sim, per_round, block in zip(scenes, sims, rounds, bench_timing.block_repeats(sims)):
        per_step = min(per_round)
        passes = 2 if scene.numerics.integrator.value == "symplectic" else 1
        n = sim.x.size
        rows.append({"dx": scene.numerics.dx, "particles": n, "fluid": sim.num.n_fluid,
                     "seconds_per_step": per_step, "seconds_per_step_median": float(np.median(per_round)),
                     "seconds_per_step_rounds": [float(v) for v in per_round], "block_repeats": block,
                     "steps": steps, "rounds": len(per_round), "particle_steps_per_s": n / per_step,
                     "force_passes_per_s": passes / per_step, "effects": sim.effect_names()})
    return rows


def round_exponent_summary(rows: list[dict], count: str = "particles") -> dict:
    """The median and the quartiles of the rounds' exponents of time per step against
    ``row[count]`` (:func:`bench_timing.round_exponents`): each from one round's blocks, which
    share one state of the host."""
    e = bench_timing.round_exponents([r[count] for r in rows], [r["seconds_per_step_rounds"] for r in rows])
    q1, median, q3 = (float(v) for v in np.percentile(e, [25, 50, 75]))
    return {"median": median, "q1": q1, "q3": q3, "rounds": [float(v) for v in e]}


def log_slope(rows: list[dict], x: str, y: str) -> float:
    """Least-squares slope of log(row[y]) against log(row[x])."""
    return float(np.polyfit(np.log([r[x] for r in rows]), np.log([r[y] for r in rows]), 1)[0])


def exponents(rows: list[dict]) -> tuple[float, float]:
    """Least-squares slopes of log(time per step) against log(all particles) and against
    log(fluid particles)."""
    return log_slope(rows, "particles", "seconds_per_step"), log_slope(rows, "fluid", "seconds_per_step")


def kind_costs(rows: list[dict]) -> tuple[float, float, float]:
    """The least-squares fit of time per step = a N_fluid + b N_wall over the rows (relative
    residuals): (a, b) in seconds per particle-step, and the largest relative residual. A cost
    linear in the particle counts fits every size; one that grows faster than N at large N shows
    as a residual that the two terms cannot absorb, or as a negative b."""
    t = np.array([r["seconds_per_step"] for r in rows])
    a = np.array([[r["fluid"], r["particles"] - r["fluid"]] for r in rows], float) / t[:, None]
    (cost_fluid, cost_wall), *_ = np.linalg.lstsq(a, np.ones(len(rows)), rcond=None)
    return float(cost_fluid), float(cost_wall), float(np.abs(a @ [cost_fluid, cost_wall] - 1).max())


def flume_overrides(length: float) -> list[str]:
    """The weak-scaling scene (bench_sph.toml's ``weak.scene``) at flume length ``length`` [m]:
    the domain, the far wall and the open top to that length, the column over its first half;
    the wall height and the water depth are the file's."""
    raw = tomllib.loads((ROOT / DEFAULTS["weak"]["scene"]).read_text())
    top = raw["geometry"]["domain"]["upper"][1]
    depth = max(y for _, y in raw["geometry"]["water"][0]["polygon"])
    half = 0.5 * length
    return [f"geometry.domain.upper=[{length},{top}]", f"geometry.walls.0.segments.1.to=[{length},0.0]",
            f"geometry.walls.0.segments.2.to=[{length},{top}]", f"geometry.openings.0.end=[{length},{top}]",
            f"geometry.water.0.polygon=[[0.0,0.0],[{half},0.0],[{half},{depth}],[0.0,{depth}]]"]


def print_rows(rows: list[dict], label: str) -> None:
    for r in rows:
        print(f"{label}={r[label]:<8g} N={r['particles']:>7d} (fluid {r['fluid']:>7d})  "
              f"{r['seconds_per_step'] * 1e3:8.3f} ms/step  {r['particle_steps_per_s'] / 1e6:6.2f} M particle-steps/s  "
              f"{r['seconds_per_step'] / r['fluid'] * 1e9:6.1f} ns per fluid particle-step  "
              f"{r['force_passes_per_s']:8.1f} force passes/s  "
              f"(best of {r['rounds']} rounds of {r['block_repeats']} x {r['steps']} steps; "
              f"median {r['seconds_per_step_median'] / r['seconds_per_step'] - 1:+.0%})",
              flush=True)
    if len(rows) > 1:
        slope, slope_fluid = exponents(rows)
        share = [1 - r["fluid"] / r["particles"] for r in rows]
        mix = log_slope(rows, "particles", "fluid")
        print(f"cost per step ~ N^{slope:.3f} (all particles), ~ N_fluid^{slope_fluid:.3f} (fluid particles; "
              f"wall share {share[0]:.0%} -> {share[-1]:.0%}: a cost proportional to the fluid particles "
              f"reads N^{mix:.3f}), from each size's best round", flush=True)
        every, fluid = round_exponent_summary(rows), round_exponent_summary(rows, "fluid")
        print(f"cost per step ~ N^{every['median']:.3f} (quartiles {every['q1']:.3f}-{every['q3']:.3f}), "
              f"~ N_fluid^{fluid['median']:.3f} ({fluid['q1']:.3f}-{fluid['q3']:.3f}): the median of the "
              f"{len(every['rounds'])} rounds' exponents, each from one round's sizes", flush=True)
    if len(rows) > 2:
        cost_fluid, cost_wall, worst = kind_costs(rows)
        print(f"time per step = a N_fluid + b N_wall: a = {cost_fluid * 1e9:.1f} ns per fluid particle-step, "
              f"b = {cost_wall * 1e9:.1f} ns per wall particle-step, within {worst:.1%} at every size", flush=True)


DEFAULTS = tomllib.loads((Path(__file__).with_suffix(".toml")).read_text())
ROOT = Path(__file__).resolve().parents[1]

# the checkout's top-level packages (pyproject.toml's): what --against imports from the other
# commit's tree
TREE_PACKAGES = tuple(sorted({name.split(".")[0] for name in tomllib.loads(
    (ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]}))


@contextlib.contextmanager
def packages_from(tree: Path):
    """Inside the block, ``import sph`` (and every other package of the checkout) imports
    ``tree``'s: this process's modules of those packages are set aside and put back afterwards.
    What was built inside keeps its own modules (a Simulation made here runs ``tree``'s loops
    after the block); the loops numba compiles for ``tree`` live in its own files and in
    generated modules named by a digest of its sources, so the two trees share no compiled code."""
    ours = {name: mod for name, mod in sys.modules.items() if name.split(".")[0] in TREE_PACKAGES}
    for name in ours:
        del sys.modules[name]
    sys.path.insert(0, str(tree))
    try:
        yield
    finally:
        sys.path.remove(str(tree))
        for name in [n for n in sys.modules if n.split(".")[0] in TREE_PACKAGES]:
            del sys.modules[name]
        sys.modules.update(ours)


def against(rev: str, scene: str, preset: str, sizes: list[float], steps: int, rounds: int = 15,
            overrides=None, label: str = "dx") -> list[dict]:
    """Particle-steps per second of REV's solver and of this tree's, both in this process: REV's
    packages imported from a temporary git worktree (:func:`packages_from`), every run of both
    built and warmed, then timed in ``rounds`` interleaved rounds of ``steps`` steps (REV and
    this tree alternating at each size, the best round of each), and their ratio. The host's
    speed changes within minutes; measured in separate processes, one commit's runs can fall in
    a slow spell and the other's not, where here every round of one run has a round of the other
    beside it. ``overrides(size)`` gives a size's scene overrides (default:
    ``numerics.dx=size``); a scene path is this tree's file, which REV's loader reads like any
    user scene."""
    import importlib

    overrides = overrides or (lambda size: [f"numerics.dx={size}"])
    sims = {}
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "rev"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-f", str(tree), rev],
                       check=True, capture_output=True)
        try:
            with packages_from(tree):
                rev_load = importlib.import_module("scenes").load_scene
                rev_simulation = importlib.import_module("sph.solver").Simulation
                for dx in sizes:
                    sims[(dx, "rev")] = bench_timing.warmed(rev_simulation(
                        rev_load(scene, preset=preset or None, overrides=overrides(dx))))
            for dx in sizes:
                sims[(dx, "now")] = warmed(load_scene(scene, preset=preset or None, overrides=overrides(dx)))
            keys = [(dx, label) for dx in sizes for label in ("rev", "now")]
            times = dict(zip(keys, bench_timing.time_rounds([sims[k] for k in keys], steps, rounds)))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           capture_output=True)
    rows = []
    print(f"{label:>8} {'N':>8} {rev[:10] + ' M/s':>16} {'this tree M/s':>14} {'ratio':>6}  "
          f"(best of {rounds} interleaved rounds of {steps} steps)")
    for dx in sizes:
        n_old, n_new = sims[(dx, "rev")].x.size, sims[(dx, "now")].x.size
        old, new = n_old / min(times[(dx, "rev")]), n_new / min(times[(dx, "now")])
        rows.append({label: dx, "particles": n_new, "rev_particles": n_old, "rev_particle_steps_per_s": old,
                     "particle_steps_per_s": new, "ratio": new / old, "rounds": rounds, "steps": steps})
        print(f"{dx:8g} {n_new:8d} {old / 1e6:16.3f} {new / 1e6:14.3f} {new / old:6.3f}", flush=True)
    return rows


_FLOOR = None


def traversal_floor():
    """The force loop's structure with the physics taken out: the same half stencil, chunks,
    kernel value and gradient, direct writes into the chunk's own slots and its overflow rows
    past its end, and the settling of the slots an earlier chunk reaches, but one multiply-add
    per side for the pair terms (m_j F_ij x_ij). What a force pass costs before any effect's
    arithmetic: the floor of this loop design on this machine."""
    global _FLOOR
    if _FLOOR is None:
        from numba import njit, prange

        from sph.effects.base import F_NORM, FLUID, GONE, INV_H, SUPPORT2, W_NORM
        from sph.kernels import wendland_c2_fq, wendland_c2_w
        from sph.neighbours import chunk_spans, stencil

        @njit(parallel=True, fastmath={"nsz", "arcp", "contract", "afn", "reassoc"})
        def floor(s, cell, cell_start, grid, w, prm):
            acc = w.acc
            kind = s.kind
            x = s.x
            y = s.y
            m = s.m
            ax = w.ax
            n_chunks = acc.shape[0]
            row_len = grid.row_len
            spans = chunk_spans(kind, cell, cell_start, grid, n_chunks)
            for c in prange(n_chunks):
                lo = spans[c, 0]
                hi = spans[c, 1]
                over = acc[c]
                over[hi:spans[c, 2]] = 0.0
                ax[lo:hi] = 0.0
                for i in range(lo, hi):
                    if kind[i] == GONE:
                        continue
                    ci = cell[i]
                    cyi = ci // row_len
                    cy_lo, cy_hi, cx_lo, cx_hi = stencil(ci - cyi * row_len, cyi, grid)
                    sa = 0.0
                    for cy in range(cyi, cy_hi):
                        row = cy * row_len
                        j0 = i + 1 if cy == cyi else cell_start[row + cx_lo]
                        for j in range(j0, cell_start[row + cx_hi + 1]):
                            x_ij = x[i] - x[j]
                            y_ij = y[i] - y[j]
                            r2 = x_ij * x_ij + y_ij * y_ij
                            kj = kind[j]
                            if r2 >= prm[SUPPORT2] or (kj == kind[i] and kj != FLUID):
                                continue
                            q = np.sqrt(r2) * prm[INV_H]
                            f = prm[F_NORM] * wendland_c2_fq(q) + 0.0 * prm[W_NORM] * wendland_c2_w(q)
                            sa += m[j] * f * x_ij
                            if kj == FLUID:
                                if j < hi:
                                    ax[j] -= m[i] * f * x_ij
                                else:
                                    over[j, 0] -= m[i] * f * x_ij
                    ax[i] += sa
            for c in prange(1, n_chunks):
                for i in range(spans[c, 0], min(spans[c - 1, 2], spans[c, 1])):
                    for e in range(c):
                        if spans[e, 1] <= i < spans[e, 2]:
                            ax[i] += acc[e, i, 0]
        _FLOOR = floor
    return _FLOOR


FUSED_STAGE = "  gather, EOS and forces fused (a large step's)"
FUSED_PARTS = ("gather (the state in cell order)", "equation of state", "forces (pair and particle terms)")


def stages(scenes, repeats: int = 30, rounds: int = 3) -> list[dict]:
    """Milliseconds per call of each compiled stage of a Verlet step (the neighbour sort split
    into its three passes), on this tree, for each scene: the runs are built first, then every
    stage of every run is timed in turn, ``rounds`` times, the best of each kept (as
    :func:`measure_many`, so a drift of the machine reaches every size alike). Printed as ms
    per call and ns per particle; with several sizes, the last size's ns per particle over the
    first's: a stage whose cost per particle grows with N shows there."""
    from sph.guards import guard
    from sph.integrators import verlet_update
    from sph.neighbours import compute_cells, counting_sort, gather, gather_kind
    from sph.state import fields

    from sph import compose

    def calls_for(sim):
        mod, w, prm = sim.compiled.module, sim.work, sim.prm
        # the fused pass at every size, whichever structure the size's run chose
        fused = compose.compose(sim.kernel.name, sim.effects, integrator=sim.scene.numerics.integrator.value,
                                sensors=bool(sim.scene.outputs.sensors), fuse_gather=True).module
        dt = float(sim.info[5])
        return {
            "cell ids": lambda: compute_cells(sim.state, sim.grid),
            "counting sort (one thread)": lambda: counting_sort(sim.state.cell, w.cell_start, w.order, sim.back.cell),
            "gather (the state in cell order)": lambda: gather(w.order, sim.state, sim.back),
            "equation of state": lambda: mod.eos_loop(sim.state.rho, sim.state.m, w.p, w.p_rho2, w.vol, prm),
            "forces (pair and particle terms)": lambda: mod.force_loop(fields(sim.state, w), sim.state.cell,
                                                                       w.cell_start, sim.grid, w, prm),
            "  of which the traversal floor (no pair physics)": lambda: traversal_floor()(
                fields(sim.state, w), sim.state.cell, w.cell_start, sim.grid, w, prm),
            "update (Verlet, dt = 0)": lambda: verlet_update(0.0 * dt, False, sim.state, w, prm),
            "guards": lambda: guard(sim.state, w, prm, sim.bounds, sim.res),
        } | ({FUSED_STAGE: lambda: (gather_kind(w.order, sim.state.kind, sim.back.kind),
                                    fused.gather_force_loop(sim.state, sim.back, w.cell_start, w.order, sim.grid,
                                                            w, prm))}
             if hasattr(fused, "gather_force_loop") else {})
    sims = [warmed(scene) for scene in scenes]
    # the gather writes the spare state from the sorted one; the state is already in cell order,
    # so the permutation is the identity and every stage leaves the state as it found it
    calls = [calls_for(sim) for sim in sims]
    best = [{name: math.inf for name in c} for c in calls]
    for _ in range(rounds):
        for c, b in zip(calls, best):
            for name, fn in c.items():
                fn()
                t0 = time.perf_counter()
                for _ in range(repeats):
                    fn()
                b[name] = min(b[name], (time.perf_counter() - t0) / repeats * 1e3)
    rows = [{"particles": int(sim.x.size), "fluid": int(sim.num.n_fluid), "ms": b} for sim, b in zip(sims, best)]

    def growth(values) -> str:
        """The last size's value per particle over the first's (nothing for one size)."""
        if len(rows) < 2:
            return ""
        return f"   {(values[-1] / rows[-1]['particles']) / (values[0] / rows[0]['particles']):6.3f}"
    sizes = "  ".join(f"{r['particles']:>16d}" for r in rows)
    fluid = "  ".join(f"{r['fluid']:>16d}" for r in rows)
    print(f"stages ({numba.get_num_threads()} threads), ms per call | ns per particle, at N = ")
    print(f"  {'':<48} {sizes}" + ("   last/first per particle" if len(rows) > 1 else ""))
    print(f"  {'(fluid particles)':<48} {fluid}" + growth([r["fluid"] for r in rows]))
    for name in best[0]:
        cells = "  ".join(f"{r['ms'][name]:7.3f} |{r['ms'][name] / r['particles'] * 1e6:6.1f}" for r in rows)
        print(f"  {name:<48} {cells}" + growth([r["ms"][name] for r in rows]))
    totals = [sum(v for k, v in r["ms"].items() if not k.startswith(" ")) for r in rows]
    cells = "  ".join(f"{t:7.3f} |{t / r['particles'] * 1e6:6.1f}" for t, r in zip(totals, rows))
    print(f"  {'sum of the stages':<48} {cells}" + growth(totals))
    if FUSED_STAGE in best[0]:
        # a step runs the fused stage in place of the three it fuses
        fused_totals = [t - sum(r["ms"][k] for k in FUSED_PARTS) + r["ms"][FUSED_STAGE]
                        for t, r in zip(totals, rows)]
        cells = "  ".join(f"{t:7.3f} |{t / r['particles'] * 1e6:6.1f}" for t, r in zip(fused_totals, rows))
        print(f"  {'sum of the stages, the three fused':<48} {cells}" + growth(fused_totals))
    # the gather on a state already in cell order is a copy: per particle it reads and writes
    # every state array but the cell ids, and reads the permutation
    moved = [2 * sum(a.itemsize for name, a in sim.state._asdict().items() if name != "cell")
             + sim.work.order.itemsize for sim in sims]
    rates = [b * r["particles"] / (r["ms"]["gather (the state in cell order)"] * 1e-3) / 1e9
             for b, r in zip(moved, rows)]
    memory_rate = copy_bandwidth()
    print(f"  memory traffic: the gather moves {moved[0]} B per particle, at "
          + " | ".join(f"{v:.1f}" for v in rates)
          + f" GB/s; a parallel copy of 2 x {COPY_BYTES >> 20} MB (main memory, past every cache): "
          f"{memory_rate:.1f} GB/s")
    for r, rate in zip(rows, rates):
        r["gather_gb_per_s"] = rate
    rows[0]["main_memory_copy_gb_per_s"] = memory_rate
    return rows


COPY_BYTES = 128 << 20


def copy_bandwidth(repeats: int = 5) -> float:
    """GB/s (read plus written) of a parallel copy between two arrays of ``COPY_BYTES`` each,
    best of ``repeats``: what streaming a state that does not fit the caches can reach on this
    machine, the reference for the streaming stages' rate at the largest sizes."""
    from numba import njit, prange

    @njit(parallel=True)
    def copy(a, b):
        for k in prange(a.size):
            b[k] = a[k]
    a = np.ones(COPY_BYTES // 8)
    b = np.empty_like(a)
    copy(a, b)
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        copy(a, b)
        best = min(best, time.perf_counter() - t0)
    return 2 * COPY_BYTES / best / 1e9


def memory(scene) -> dict:
    """Particles, bytes per particle of the state arrays, and the peak memory of building the
    scene and taking a few steps."""
    import resource
    sim = warmed(scene, 3)
    w = sim.work
    # every per-particle array: both states, the evaluation's results, the sort permutation and
    # the force loop's overflow rows (one row set per thread, allocated for every slot but paged
    # in only past each chunk's end: the peak RSS shows it); the cell list is apart
    arrays = list(sim.state) + list(sim.back) + [a for name, a in w._asdict().items() if name != "cell_start"]
    per = sum(a.nbytes for a in arrays) / sim.x.size
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"memory: {sim.x.size} particles ({w.acc.shape[0]} force chunks), {per:.0f} bytes per "
          "particle in the state, "
          f"cell list {sim.work.cell_start.nbytes / 1e6:.1f} MB, peak RSS {peak:.0f} MB")
    return {"particles": int(sim.x.size), "bytes_per_particle": per, "peak_rss_mb": peak}

_START = """
import sys, time
t0 = float(sys.argv[1])
from scenes import load_scene
from sph.solver import Simulation
sim = Simulation(load_scene(sys.argv[2], preset=sys.argv[3], overrides=[f"numerics.dx={sys.argv[4]}"]))
sim.warm_up()
print(time.time() - t0, sim.stats.compile_seconds)
"""


def start_up(scene: str, preset: str, dx: float) -> dict:
    """Seconds from a new process's start to its first step, with a cold then a warm loop cache."""
    out = {}
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as cache:
        for label in ("cold", "warm"):
            r = subprocess.run([sys.executable, "-c", _START, repr(time.time()), scene, preset, repr(dx)],
                               capture_output=True, text=True, cwd=root, check=True,
                               env=os.environ | {"SPHVOF_CACHE_DIR": cache, "PYTHONPATH": str(root)})
            total, compile_s = (float(v) for v in r.stdout.split()[-2:])
            out[label] = {"to_first_step_s": total, "compile_or_load_s": compile_s}
            print(f"start-up, {label} loop cache: {total:6.2f} s to the first step "
                  f"({compile_s:.2f} s compiling or loading the loops)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=DEFAULTS["scene"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=None,
                    help="steps per timed round (default: bench_sph.toml's steps; with --weak, its weak.steps)")
    ap.add_argument("--rounds", type=int, default=None,
                    help="timed rounds of every size (with --against, of both commits' runs), interleaved, the best "
                         "counting (default: bench_sph.toml's)")
    ap.add_argument("--sizes", default=",".join(str(v) for v in DEFAULTS["sizes"]),
                    help="dx values [m] (default: bench_sph.toml)")
    ap.add_argument("--preset", default=DEFAULTS["preset"])
    ap.add_argument("--effect-dx", type=float, default=DEFAULTS["effect_dx"], help="dx of the effect-cost runs")
    ap.add_argument("--json", default=None)
    ap.add_argument("--start-only", action="store_true", help="only the cold and warm start-up times")
    ap.add_argument("--against", default=None, metavar="REV",
                    help="measure commit REV's solver and this tree's in the same run; print ratios")
    ap.add_argument("--stages", action="store_true", help="time each compiled stage of a step")
    ap.add_argument("--memory", type=float, default=None, metavar="DX", help="memory at this dx [m]")
    ap.add_argument("--weak", nargs="?", const=",".join(str(v) for v in DEFAULTS["weak"]["lengths"]),
                    default=None, metavar="L1,L2,...",
                    help="weak scaling: the flume of bench_sph.toml at these lengths [m] (default: its lengths)")
    args = ap.parse_args()
    timing = DEFAULTS["weak"] if args.weak else DEFAULTS
    args.steps = timing["steps"] if args.steps is None else args.steps
    args.rounds = timing["rounds"] if args.rounds is None else args.rounds
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    print(f"threads: {numba.get_num_threads()}, scene: {args.scene}, preset: {args.preset}")
    sizes = [float(v) for v in args.sizes.split(",")]
    lengths = [float(v) for v in args.weak.split(",")] if args.weak else []
    if args.against and lengths:
        rows = against(args.against, str(ROOT / DEFAULTS["weak"]["scene"]), args.preset, lengths, args.steps,
                       args.rounds, overrides=flume_overrides, label="length")
        if args.json:
            Path(args.json).write_text(json.dumps({"against": args.against, "weak": rows}, indent=2))
        return
    if args.against:
        rows = against(args.against, args.scene, args.preset, sizes, args.steps, args.rounds)
        if args.json:
            Path(args.json).write_text(json.dumps({"against": args.against, "rows": rows}, indent=2))
        return
    if args.stages:
        scenes = ([load_scene(ROOT / DEFAULTS["weak"]["scene"], preset=args.preset, overrides=flume_overrides(L))
                   for L in lengths] if lengths else
                  [load_scene(args.scene, preset=args.preset, overrides=[f"numerics.dx={dx}"]) for dx in sizes])
        rows = stages(scenes)
        if args.json:
            Path(args.json).write_text(json.dumps({"threads": numba.get_num_threads(), "stages": rows}, indent=2))
        return
    if args.memory:
        memory(load_scene(args.scene, preset=args.preset, overrides=[f"numerics.dx={args.memory}"]))
        return
    if lengths:
        weak_scenes = [load_scene(ROOT / DEFAULTS["weak"]["scene"], preset=args.preset,
                                  overrides=flume_overrides(L)) for L in lengths]
        weak = measure_many(weak_scenes, args.steps, repeats=args.rounds)
        for L, r in zip(lengths, weak):
            r["length"] = L
        print(f"weak scaling ({DEFAULTS['weak']['scene']}, dx = {weak[0]['dx']} m, the flume lengthened):")
        print_rows(weak, "length")
        if args.json:
            slope, slope_fluid = exponents(weak)
            Path(args.json).write_text(json.dumps({"threads": numba.get_num_threads(), "preset": args.preset,
                                                   "weak": weak, "exponent": slope,
                                                   "exponent_fluid": slope_fluid,
                                                   "round_exponents": round_exponent_summary(weak),
                                                   "round_exponents_fluid": round_exponent_summary(weak, "fluid"),
                                                   "fluid_wall_costs_fit": kind_costs(weak)}, indent=2))
        return
    start = start_up(args.scene, args.preset, float(args.sizes.split(",")[0]))
    if args.start_only:
        return
    rows = measure_many([load_scene(args.scene, preset=args.preset, overrides=[f"numerics.dx={dx}"])
                         for dx in sizes], args.steps, repeats=args.rounds)
    print_rows(rows, "dx")
    # the walls' share of the particles falls as dx does (a perimeter against an area), and a
    # wall particle costs less than a fluid one: the exponent against the fluid particles, and
    # the weak-scaling rows (--weak), separate that from how the code scales
    slope, slope_fluid = exponents(rows) if len(rows) > 1 else (None, None)
    # the cost of single effects: the same scene with and without one of them, in this run, each
    # pair built once and timed in turn, round by round (A, B, A, B, ...), so that a drift of the
    # machine's speed reaches both alike and cancels in the ratio
    from sph.effects import build_effects
    base = load_scene(args.scene, preset=args.preset, overrides=[f"numerics.dx={args.effect_dx}"])
    ratios = {}

    def cost_ratio(a, b) -> float:
        """Best time per step of b over that of a, in interleaved rounds."""
        row_a, row_b = measure_many([a, b], DEFAULTS["effect_steps"], repeats=DEFAULTS["effect_rounds"])
        return row_b["seconds_per_step"] / row_a["seconds_per_step"]
    required = {e.name for e in build_effects(base) if e.role in ("equation_of_state", "density", "wall_model")}
    needed = {r for e in build_effects(base) for r in e.requires}
    for name in base.effects.enabled():
        if name in required | needed:
            continue  # required structure, not an optional term
        without = load_scene(args.scene, preset=args.preset,
                             overrides=[f"numerics.dx={args.effect_dx}", f"effects.{name}=off"])
        ratios[name] = cost_ratio(without, base)
        print(f"with/without {name:<30} time per step ratio {ratios[name]:.3f}", flush=True)
    for name in DEFAULTS.get("extra_effects", []):
        with_it = load_scene(args.scene, preset=args.preset,
                             overrides=[f"numerics.dx={args.effect_dx}", f"effects.{name}={{}}"])
        ratios[name] = cost_ratio(base, with_it)
        print(f"with/without {name:<30} time per step ratio {ratios[name]:.3f} (added to the preset)", flush=True)
    preset_wall = [e.name for e in build_effects(base) if e.role == "wall_model"]
    for name in DEFAULTS.get("wall_models", []) if preset_wall else []:
        swapped = load_scene(args.scene, preset=args.preset,
                             overrides=[f"numerics.dx={args.effect_dx}", f"effects.{preset_wall[0]}=off",
                                        f"effects.{name}={{}}"])
        ratios[name] = cost_ratio(base, swapped)
        print(f"{name} for {preset_wall[0]:<12} time per step ratio {ratios[name]:.3f} (in place of the preset's)",
              flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"threads": numba.get_num_threads(), "scene": args.scene, "preset": args.preset,
                       "start_up": start, "sizes": rows, "exponent": slope, "exponent_fluid": slope_fluid,
                       "round_exponents": round_exponent_summary(rows) if len(rows) > 1 else None,
                       "fluid_wall_costs_fit": kind_costs(rows) if len(rows) > 2 else None,
                       "effect_cost_ratio": ratios},
                      fh, indent=2)


if __name__ == "__main__":
    main()

"""The benches' timing loop, apart from the solver it times: it imports nothing of the package, so
``bench_sph.py --against REV`` times runs of REV's solver and of this checkout's with it, side
by side in one process."""
from __future__ import annotations

import time

import numpy as np


def warmed(sim, steps: int = 20):
    """``sim`` (a ``sph.solver.Simulation``) with its loops compiled (or loaded) and ``steps``
    steps taken: past the start's transient, and with every stage's arrays in place."""
    sim.warm_up()
    sim._advance(1e9, max_steps=steps)
    return sim


def time_rounds(sims, steps: int, rounds: int) -> list[list[float]]:
    """Seconds per step of each run in each of ``rounds`` rounds of ``steps`` steps, the runs
    timed in turn, one round of every run before the next (a drift of the machine's speed
    reaches every run alike). A run whose guards trip stops the bench with their diagnosis."""
    times = [[] for _ in sims]
    for _ in range(rounds):
        for k, sim in enumerate(sims):
            t0 = time.perf_counter()
            n_steps, code = sim._advance(1e9, max_steps=steps)
            dt = time.perf_counter() - t0
            if code != 0:
                raise RuntimeError(sim.diagnose(code)["message"])
            times[k].append(dt / max(n_steps, 1))
    return times


def snapshot(sim) -> dict:
    """A copy of the run's dynamic state: every per-particle array (``sim.PER_PARTICLE``), the
    time and the values the step loop carries between calls (``sim.info``: the speeds that set
    the next dt, the Verlet phase)."""
    return {"arrays": {name: getattr(sim, name).copy() for name in sim.PER_PARTICLE},
            "t": sim.t, "info": sim.info.copy()}


def restore(sim, snap: dict) -> None:
    """Put ``snap`` (:func:`snapshot` of this run) back into the run's own arrays, in place: the
    next steps are the ones taken after the snapshot, on the same memory."""
    for name, saved in snap["arrays"].items():
        current = getattr(sim, name)
        if current.shape != saved.shape:
            raise ValueError(f"{name}: {current.shape[0]} particles now, {saved.shape[0]} in the snapshot")
        current[:] = saved
    sim.t = snap["t"]
    sim.info[:] = snap["info"]


def block_repeats(sims) -> list[int]:
    """How often each run repeats its steps in a round of :func:`time_balanced_rounds`: the
    largest run's particle count over its own (at least once), so that every run's block of a
    round does about the same work and lasts about as long."""
    largest = max(sim.x.size for sim in sims)
    return [max(1, round(largest / max(sim.x.size, 1))) for sim in sims]


def time_balanced_rounds(sims, steps: int, rounds: int) -> list[list[float]]:
    """Seconds per step of each run in each of ``rounds`` rounds, every run's steps the same
    ``steps`` steps from the same state in every round (restored from a :func:`snapshot` taken
    at the start), a smaller run repeating them :func:`block_repeats` times, so that all the
    runs' blocks of a round take about equally long (a 20 k run's 40 steps take 0.1 s, a
    320 k run's 1.5 s), in forward order in even rounds and backward in odd ones.

    A round's times of the runs then share one state of the host, a few seconds long, and their
    ratio (the cost per step against N, :func:`round_exponents`) cancels a slow spell that
    lasts longer than that, where the best round of each run taken apart can come from
    different states of the host (the best rounds of two weak-scaling runs ten minutes apart
    read N^1.048 and N^0.891). The block's time is its mean step, not its best repeat: the
    largest run has one repeat per block.
    A run whose guards trip stops the bench with their diagnosis."""
    snaps = [snapshot(sim) for sim in sims]
    repeats = block_repeats(sims)
    times = [[] for _ in sims]
    for r in range(rounds):
        order = range(len(sims)) if r % 2 == 0 else range(len(sims) - 1, -1, -1)
        for k in order:
            sim = sims[k]
            seconds = 0.0
            n_total = 0
            for _ in range(repeats[k]):
                restore(sim, snaps[k])
                t0 = time.perf_counter()
                n_steps, code = sim._advance(1e9, max_steps=steps)
                seconds += time.perf_counter() - t0
                if code != 0:
                    raise RuntimeError(sim.diagnose(code)["message"])
                n_total += n_steps
            times[k].append(seconds / max(n_total, 1))
    return times


def round_exponents(counts, times: list[list[float]]) -> np.ndarray:
    """Each round's least-squares slope of log(time per step) against log(count) over the runs
    (``times[k][r]``: run k's time per step in round r, :func:`time_balanced_rounds`)."""
    log_n = np.log(np.asarray(counts, float))
    per_round = np.log(np.asarray(times, float)).T
    return np.array([np.polyfit(log_n, row, 1)[0] for row in per_round])

"""The benches' timing loop, apart from the solver it times: it imports nothing of the package, so
``bench_sph.py --against REV`` times runs of REV's solver and of this checkout's with it, side
by side in one process."""
from __future__ import annotations

import time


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

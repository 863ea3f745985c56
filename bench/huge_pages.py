"""The step's arrays in 2 MB pages: whether the weak flume's cost per particle grows past the L3
for want of TLB reach.

At 320 k particles each float64 array of the state is 2.6 MB, below the 4 MB from which numpy
asks the kernel for transparent huge pages (madvise), so a step's 88 MB are mapped in 4 kB
pages: about 22 000 of them, against a few thousand TLB entries. This bench builds each flume
length's run twice, one as the solver allocates it and one with every state, spare-state and
per-particle work array copied into anonymous memory advised ``MADV_HUGEPAGE``, and times both in
interleaved rounds (:func:`bench_timing.time_rounds`). It prints the process's AnonHugePages (that
the kernel granted the pages) and each length's ratio.

    .venv/bin/python bench/huge_pages.py [--lengths 0.71,2.97,12] [--steps 40] [--rounds 15]
"""
from __future__ import annotations

import argparse
import mmap
import sys
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bench_timing  # noqa: E402
from bench_sph import DEFAULTS, ROOT, flume_overrides  # noqa: E402
from scenes import load_scene  # noqa: E402
from sph.solver import Simulation  # noqa: E402
from sph.state import State, Work  # noqa: E402

HUGE_PAGE = 2 << 20


_placed = 0


def in_huge_pages(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` in anonymous memory advised MADV_HUGEPAGE (whole 2 MB pages); the array
    keeps the mapping alive. Each array starts a different number of cache lines into its
    mapping: arrays that all start on a 2 MB boundary share their cache sets slot by slot, and a
    loop over a dozen of them evicts its own lines."""
    global _placed
    _placed += 1
    offset = (_placed * 17 % 61) * 64
    size = max(-(-(a.nbytes + offset) // HUGE_PAGE), 1) * HUGE_PAGE
    area = mmap.mmap(-1, size, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    area.madvise(mmap.MADV_HUGEPAGE)
    out = np.frombuffer(area, dtype=a.dtype, count=a.size, offset=offset).reshape(a.shape)
    out[...] = a
    return out


def rehome(sim: Simulation) -> Simulation:
    """``sim`` with its state, spare state and per-particle work arrays in huge pages (the work
    arrays of a few kB, the scene's empty ones, stay where they are)."""
    sim.state = State(*(in_huge_pages(a) for a in sim.state))
    sim.back = State(*(in_huge_pages(a) for a in sim.back))
    sim.work = Work(*(in_huge_pages(a) if a.nbytes > 1 << 16 else a for a in sim.work))
    return sim


def anon_huge_kb() -> int:
    for line in Path("/proc/self/smaps_rollup").read_text().splitlines():
        if line.startswith("AnonHugePages"):
            return int(line.split()[1])
    return 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", default=",".join(str(v) for v in DEFAULTS["weak"]["lengths"]))
    ap.add_argument("--steps", type=int, default=DEFAULTS["weak"]["steps"])
    ap.add_argument("--rounds", type=int, default=DEFAULTS["weak"]["rounds"])
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    lengths = [float(v) for v in args.lengths.split(",")]
    sims = []
    for length in lengths:
        scene = load_scene(ROOT / DEFAULTS["weak"]["scene"], preset=DEFAULTS["preset"],
                           overrides=flume_overrides(length))
        sims += [bench_timing.warmed(Simulation(scene)), bench_timing.warmed(rehome(Simulation(scene)))]
    print(f"threads: {numba.get_num_threads()}; AnonHugePages of this process: {anon_huge_kb() / 1024:.0f} MB")
    times = bench_timing.time_rounds(sims, args.steps, args.rounds)
    print(f"{'length':>7} {'N':>8} {'4 kB pages M/s':>15} {'2 MB pages M/s':>15} {'ratio':>6}  "
          f"(best of {args.rounds} interleaved rounds of {args.steps} steps)")
    for k, length in enumerate(lengths):
        n = sims[2 * k].x.size
        small, huge = min(times[2 * k]), min(times[2 * k + 1])
        print(f"{length:7g} {n:8d} {n / small / 1e6:15.2f} {n / huge / 1e6:15.2f} {small / huge:6.3f}", flush=True)


if __name__ == "__main__":
    main()

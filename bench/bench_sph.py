"""SPH throughput on the dam break: particle-steps per second, force passes per second, the
exponent of cost per step against N, and the cost of single effects (ratios in the same run).

    .venv/bin/python bench/bench_sph.py [--threads 2] [--steps 400] [--sizes 0.004,0.0017,0.0008]
                                        [--preset modern] [--json out.json]

Compile time is excluded (each variant is warmed up first). The machine is shared and noisy:
compare ratios measured in one run, not absolute numbers across runs.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

# this checkout's packages, not an editable install of another one (`python bench/...` puts only
# bench/ on sys.path)
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from scenes import load_scene  # noqa: E402
from sph.solver import Simulation  # noqa: E402


def measure(scene, steps: int, warm: int = 20, repeats: int = 3) -> dict:
    sim = Simulation(scene)
    sim.warm_up()
    sim._advance(1e9, max_steps=warm)   # leave the initial transient
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        n_steps, code = sim._advance(1e9, max_steps=steps)
        dt = time.perf_counter() - t0
        if code != 0:
            raise RuntimeError(sim.diagnose(code)["message"])
        best = min(best, dt / n_steps)
    passes = 2 if scene.numerics.integrator.value == "symplectic" else 1
    n = sim.x.size
    return {"dx": scene.numerics.dx, "particles": n, "fluid": sim.num.n_fluid,
            "seconds_per_step": best, "particle_steps_per_s": n / best,
            "force_passes_per_s": passes / best, "effects": sim.effect_names()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--sizes", default="0.004,0.0017,0.0008",
                    help="dx values [m]: about 5 k, 20 k and 80 k particles, as issue 2 asks")
    ap.add_argument("--preset", default="modern")
    ap.add_argument("--effect-dx", type=float, default=0.0015, help="dx of the effect-cost runs")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    print(f"threads: {numba.get_num_threads()}, preset: {args.preset}")
    rows = []
    for dx in [float(v) for v in args.sizes.split(",")]:
        scene = load_scene("dam_break", preset=args.preset, overrides=[f"numerics.dx={dx}"])
        r = measure(scene, args.steps)
        rows.append(r)
        print(f"dx={dx:<8g} N={r['particles']:>7d}  {r['seconds_per_step'] * 1e3:8.3f} ms/step  "
              f"{r['particle_steps_per_s'] / 1e6:6.2f} M particle-steps/s  "
              f"{r['force_passes_per_s']:8.1f} force passes/s", flush=True)
    if len(rows) > 1:
        N = np.array([r["particles"] for r in rows], float)
        c = np.array([r["seconds_per_step"] for r in rows])
        slope = float(np.polyfit(np.log(N), np.log(c), 1)[0])
        print(f"cost per step ~ N^{slope:.3f}")
    else:
        slope = None
    # the cost of single effects: the same scene with and without one of them, in this run
    base = load_scene("dam_break", preset=args.preset, overrides=[f"numerics.dx={args.effect_dx}"])
    ratios = {}
    ref = measure(base, args.steps)
    for name in base.effects.enabled():
        if name in ("tait_eos", "continuity_density", "summation_density", "dynamic_boundary",
                    "repulsive_wall"):
            continue  # required structure, not an optional term
        without = load_scene("dam_break", preset=args.preset,
                             overrides=[f"numerics.dx={args.effect_dx}", f"effects.{name}=off"])
        r = measure(without, args.steps)
        ratios[name] = ref["seconds_per_step"] / r["seconds_per_step"]
        print(f"with/without {name:<30} time per step ratio {ratios[name]:.3f}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"threads": numba.get_num_threads(), "preset": args.preset, "sizes": rows,
                       "exponent": slope, "effect_cost_ratio": ratios}, fh, indent=2)


if __name__ == "__main__":
    main()

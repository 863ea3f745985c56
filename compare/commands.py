"""``sphvof compare SCENE``: run what is missing (SPH and VOF), reuse what is on disk, write the
report. Registered by ``sphvof.cli`` through :func:`add_parser`."""
from __future__ import annotations

import math
import time
from pathlib import Path

from .runs import CACHE


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "compare", help="run SPH and interFoam on a scene (or reuse the runs) and write the comparison report",
        description="Run the scene with SPH and interFoam (VOF) where no run with the same inputs is on disk, "
                    "sample both with the same definitions and write report.html, report.md, figures and "
                    "CSV/JSON data (docs/compare.md).")
    p.add_argument("scene", metavar="SCENE", help="a built-in scene name (see `sphvof scenes`) or a TOML file")
    p.add_argument("--preset", default=None, help="a preset of the scene (default: its default_preset)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a dotted key of the scene file (repeatable)")
    p.add_argument("--dx", type=float, default=None,
                   help="SPH particle spacing [m] (default: the scene's report.compare.dx, else numerics.dx)")
    p.add_argument("--cell", type=float, default=None,
                   help="VOF cell size [m] (default: the scene's report.compare.cell, else numerics.vof_cell, "
                        "else 2.5 dx)")
    p.add_argument("--interval", type=float, default=None,
                   help="field output interval of both runs [s], the time grid (default: the scene's "
                        "report.compare.interval, else end_time / 100)")
    p.add_argument("--times", default=None, metavar="T1,T2,...",
                   help="snapshot and free-surface times [s] (default: the scene's report.compare.times, "
                        "else 4 evenly to end_time)")
    p.add_argument("--np", type=int, default=None,
                   help="VOF MPI processes (default: the cores not busy now; when both solvers must "
                        "run, half of them, SPH running at the same time on the rest)")
    p.add_argument("--cache", "--runs", dest="runs", default=str(CACHE),
                   help=f"the run cache, shared with the studies and the gallery (default {CACHE})")
    p.add_argument("--out", default=None, help="report folder (default runs/SCENE[_PRESET]/compare/report)")
    p.add_argument("--quiet", action="store_true", help="print nothing but errors")
    p.add_argument("--force", action="store_true",
                   help="run beyond the cost limits, or replace an --out folder of files sphvof did not write")
    p.set_defaults(func=cmd_compare)


def _sph_child(scene, root: Path, force: bool, threads: int, quiet: bool) -> None:
    """The SPH run of :func:`ensure_both` in a process of its own, on ``threads`` threads."""
    import signal

    import numba

    from . import runs

    def terminated(signum, frame):
        # outside the compiled loop SIGTERM unwinds like SIGINT, so no temporary folder is left
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, terminated)
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    say = (lambda *a, **k: None) if quiet else (lambda *a, **k: print(*a, **k, flush=True))
    try:
        runs.ensure_sph(scene, root, say=say, force=force)
    except KeyboardInterrupt as err:   # SIGINT or SIGTERM (RunInterrupted): the parent reports it
        raise SystemExit(getattr(err, "exit_code", 143)) from None


def ensure_both(scene, cell: float, root: Path, np: int | None, say, force: bool, quiet: bool = False):
    """(SPH run, VOF run, SPH ran now?, VOF ran now?). When both must run and the machine has cores
    beside VOF's ``np`` processes, SPH runs at the same time in a child process on the cores VOF
    leaves (numba's threads do not share cores well: a thread that waits for a busy core stalls
    the pass), so the comparison takes about as long as the slower solver, not as the two. An
    interrupt stops both: interFoam is killed by its runner, the SPH child ends at its next step
    boundary (SIGTERM) and keeps no half-written run."""
    import multiprocessing
    import os

    from foam_cases.runner import free_cores

    from . import runs
    both = not runs.complete(runs.entry(root, scene, "sph", scene.numerics.dx)) \
        and not runs.complete(runs.entry(root, scene, "foam", cell))
    if np is None:
        # VOF alone takes the free cores; beside an SPH run, half of them
        np = max(1, free_cores() // 2) if both else free_cores()
    spare = (os.cpu_count() or 1) - np
    if both and spare >= 1:
        say(f"running SPH ({spare} thread{'s' if spare > 1 else ''}) and interFoam ({np} process"
            f"{'es' if np > 1 else ''}) at the same time")
        child = multiprocessing.get_context("spawn").Process(
            target=_sph_child, args=(scene, root, force, spare, quiet), daemon=False)
        child.start()
        try:
            foam, ran_b = runs.ensure_foam(scene, cell, root, np=np, say=say, force=force)
        except BaseException:
            child.terminate()
            child.join()
            raise
        child.join()
        # a failed child left no entry: the run below repeats it here and raises its error
        sph, _ = runs.ensure_sph(scene, root, say=say, force=force)
        return sph, foam, True, ran_b
    sph, ran_a = runs.ensure_sph(scene, root, say=say, force=force)
    foam, ran_b = runs.ensure_foam(scene, cell, root, np=np, say=say, force=force)
    return sph, foam, ran_a, ran_b


def cmd_compare(args) -> int:
    from scenes import SceneError
    from . import runs
    from .report import build
    t0 = time.perf_counter()
    say = (lambda *a, **k: None) if args.quiet else print
    times = None
    if args.times:
        try:
            times = [float(v) for v in args.times.split(",") if v.strip()]
        except ValueError:
            raise SceneError(f"--times {args.times!r}: allowed: comma-separated times in seconds, e.g. 0.2,0.4")
    for name, v in (("--dx", args.dx), ("--cell", args.cell), ("--interval", args.interval)):
        if v is not None and not v > 0:
            raise SceneError(f"{name} {v!r}: allowed: a positive number")
    from scenes.provenance import atomic_folder, claim_output
    scene = runs.compare_scene(args.scene, args.preset, args.overrides, dx=args.dx, interval=args.interval,
                               force=args.force)
    cell = args.cell or runs.default_cell(scene)
    root = Path(args.runs)
    # the report folder is checked before the runs, not after them
    out = claim_output(Path(args.out) if args.out else runs.report_dir(scene), args.force)
    t_runs = time.perf_counter()
    sph, foam, ran_a, ran_b = ensure_both(scene, cell, root, args.np, say, args.force, args.quiet)
    if not (ran_a or ran_b):
        say(f"reusing SPH {sph} and VOF {foam}")
    stages = {"setting up (scene, report folder)": round(t_runs - t0, 2),
              f"runs ({'SPH ' if ran_a else ''}{'and ' if ran_a and ran_b else ''}{'VOF ' if ran_b else ''}"
              f"{'run now' if ran_a or ran_b else 'reused'})": round(time.perf_counter() - t_runs, 2)}
    with atomic_folder(out, args.force, kind="compare report") as tmp:
        summary = build(sph, foam, tmp, times=times, say=say, scene=scene, stages=stages)
    from .report import shown
    mm = lambda v: v * 1000 if v is not None and math.isfinite(v) else math.nan
    for r in summary["free_surface"]:
        say(f"  free surface t = {r['t']:g} s: agreement {shown(r['agreement_percent'], '.1f')} %, "
            f"RMSE {shown(mm(r['rmse_m']), '.1f')} mm")
    for r in summary["discrepancies"]:
        if r["quantity"] == "front":
            # a lag needs two series on one uniform time grid; an experiment's records are not
            why = ("the records have no time series to lag" if r["test"] in ("SPH", "VOF")
                   and r["reference"] not in ("SPH", "VOF") else "no common times")
            lag = shown(mm(r["lag_s"]), ".0f", why)
            say(f"  front {r['test']} vs {r['reference']}: RMSE {shown(mm(r['rmse']), '.1f')} mm, "
                f"rel. L2 {shown(r['rel_l2'], '.3f')}, lag {lag}{'' if lag.startswith('n/a') else ' ms'}")
    say(f"report: {out / 'report.html'} ({time.perf_counter() - t0:.0f} s)")
    return 0

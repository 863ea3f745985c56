"""``sphvof study cost SCENE`` and ``sphvof study stability``. Registered by ``sphvof.cli``
through :func:`add_parser` (as compare/commands.py)."""
from __future__ import annotations

import time
from pathlib import Path

from compare.runs import CACHE     # the run cache `sphvof compare` and the gallery use too


def _common(p) -> None:
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (e.g. tcp://host:8786); default: a local cluster of "
                        "one single-threaded worker process (runs one at a time, each with the whole machine)")
    p.add_argument("--workers", type=int, default=1,
                   help="local cluster workers (default 1: wall times are not disturbed by a neighbour run)")
    p.add_argument("--cache", "--runs", dest="cache", default=str(CACHE),
                   help=f"the run cache, shared with sphvof compare and the gallery (default {CACHE})")
    p.add_argument("--quiet", action="store_true", help="no progress display, no summary")


def add_parser(subparsers) -> None:
    ps = subparsers.add_parser("study", help="studies: cost of accuracy, stability of hard cases",
                               description="Studies that produce tables and figures for a validation "
                                           "report (docs/studies.md).")
    sub = ps.add_subparsers(dest="study_command", required=True, metavar="STUDY")

    p = sub.add_parser("cost", help="resolution ladders of SPH and VOF: error against wall time",
                       description="Run a resolution ladder per solver (halving dx and the cell size) and "
                                   "the SPH option sweep through Dask, reusing cached runs; write "
                                   "levels/options/convergence CSV, cost.md and pareto.png.")
    p.add_argument("scene", metavar="SCENE", help="a built-in scene name or a TOML file")
    p.add_argument("--preset", default=None)
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a dotted key of the scene for every run (repeatable)")
    p.add_argument("--levels", type=int, default=4, help="levels per solver (default 4; each halves dx/cell; "
                                                         "more levels go finer)")
    p.add_argument("--sph-dx", type=float, default=None,
                   help="coarsest SPH dx [m] (default: the scene's report.cost.sph_dx, else numerics.dx "
                        "x 2^(levels - 2))")
    p.add_argument("--cell", type=float, default=None,
                   help="coarsest VOF cell size [m] (default: the scene's report.cost.cell, else the "
                        "default cell x 2^(levels - 2))")
    p.add_argument("--end-time", type=float, default=None,
                   help="simulated time [s] (default: the scene's report.cost.end_time, else numerics.end_time)")
    p.add_argument("--option-dx", type=float, default=None,
                   help="dx of the SPH option sweep [m] (default: the scene's report.cost.option_dx, "
                        "else the coarsest dx / 4)")
    p.add_argument("--no-options", action="store_true", help="skip the SPH option sweep")
    p.add_argument("--solvers", default="sph,foam", help="comma-separated: sph, foam (default both)")
    p.add_argument("--out", default=None, help="study folder (default runs/study/cost/SCENE)")
    _common(p)
    p.set_defaults(func=cmd_cost)

    p = sub.add_parser("stability", help="the stability suite of hard cases, with pass/fail criteria",
                       description="Run the hard cases of sphvof/study/stability_cases.toml (hydrostatic "
                                   "tank, violent dam break, sluice jet, repulsive-wall exponents, dt above "
                                   "the limit, coarse dx, low c0, VOF volume) and write stability.csv/.md "
                                   "and figures.")
    p.add_argument("--quick", action="store_true", help="the low-resolution subset (about a minute)")
    p.add_argument("--out", default=None, help="suite folder (default runs/study/stability[_quick])")
    p.add_argument("--only", default=None, metavar="TEXT",
                   help="only the cases whose name contains TEXT (case-insensitive), e.g. 'dam break sweep'")
    _common(p)
    p.set_defaults(func=cmd_stability)


def _solvers(text: str) -> tuple[str, ...]:
    from scenes import SceneError
    vals = tuple(v.strip() for v in text.split(",") if v.strip())
    bad = [v for v in vals if v not in ("sph", "foam")]
    if bad or not vals:
        raise SceneError(f"--solvers {text!r}: allowed: sph, foam or sph,foam")
    return vals


def cmd_cost(args) -> int:
    from scenes import SceneError
    from .cost import CONV_COLS, LEVEL_COLS, make_plan, markdown, run_cost
    if args.workers < 1:
        raise SceneError(f"--workers {args.workers}: allowed: 1 or more")
    t0 = time.perf_counter()
    plan, scene = make_plan(args.scene, args.preset, args.overrides, levels=args.levels, sph_dx=args.sph_dx,
                            cell=args.cell, end_time=args.end_time, option_dx=args.option_dx,
                            options=not args.no_options, solvers=_solvers(args.solvers))
    out = Path(args.out) if args.out else Path("runs") / "study" / "cost" / scene.name
    s = run_cost(plan, scene, out, Path(args.cache), scheduler=args.scheduler, workers=args.workers,
                 quiet=args.quiet)
    if not args.quiet:
        print(markdown(s["levels"], LEVEL_COLS))
        print()
        print(markdown(s["convergence"], CONV_COLS))
        print(f"\n{s['computed_runs']} of {s['total_runs']} runs computed, the rest reused from {args.cache}; "
              f"{time.perf_counter() - t0:.0f} s -> {out}/cost.md, {out}/pareto.png")
    return 0


def cmd_stability(args) -> int:
    from scenes import SceneError
    from .stability import COLS, run_suite
    from .cost import markdown
    if args.workers < 1:
        raise SceneError(f"--workers {args.workers}: allowed: 1 or more")
    t0 = time.perf_counter()
    out = Path(args.out) if args.out else Path("runs") / "study" / ("stability_quick" if args.quick else "stability")
    s = run_suite(out, Path(args.cache), quick=args.quick, scheduler=args.scheduler, workers=args.workers,
                  quiet=args.quiet, only=args.only)
    if not args.quiet:
        print(markdown(s["rows"], COLS))
        n_fail = sum(r["verdict"] == "FAIL" for r in s["rows"])
        print(f"\n{len(s['rows'])} cases: {n_fail} failed; {s['computed_runs']} runs computed; "
              f"{time.perf_counter() - t0:.0f} s -> {out}/stability.md")
    return 0
